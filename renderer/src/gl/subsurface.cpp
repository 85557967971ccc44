#include "gl/subsurface.h"

#include <cmath>
#include <cstddef>

namespace vagus::gl {
namespace {

// d'Eon and Luebke's skin profile (GPU Gems 3, ch. 14): six Gaussians, variance in mm^2,
// with their red, green and blue weights (each channel's sum to 1).
struct ProfileGaussian {
  float variance;
  glm::vec3 weight;
};
constexpr ProfileGaussian kSkinProfile[] = {
    {0.0064f, {0.233f, 0.455f, 0.649f}}, {0.0484f, {0.100f, 0.336f, 0.344f}},
    {0.187f, {0.118f, 0.198f, 0.000f}},  {0.567f, {0.113f, 0.007f, 0.007f}},
    {1.99f, {0.358f, 0.004f, 0.000f}},   {7.41f, {0.078f, 0.000f, 0.000f}},
};
constexpr float kPi = 3.14159265f;

}  // namespace

glm::vec3 skin_profile(float mm) {
  glm::vec3 sum(0.0f);
  for (const ProfileGaussian& g : kSkinProfile)
    sum += g.weight * (std::exp(-mm * mm / (2.0f * g.variance)) / std::sqrt(2.0f * kPi * g.variance));
  return sum;
}

SssKernel sss_kernel() {
  // Offsets: 0, then +-range * (k / half)^2 for k = 1..half, denser near the centre.
  constexpr int half = (kSssSamples - 1) / 2;
  std::array<float, half + 1> offset{};
  for (int k = 0; k <= half; ++k) {
    const float t = static_cast<float>(k) / static_cast<float>(half);
    offset[static_cast<std::size_t>(k)] = kSssRangeMm * t * t;
  }
  SssKernel kernel{};
  glm::vec3 total(0.0f);
  for (int k = 0; k <= half; ++k) {
    const auto i = static_cast<std::size_t>(k);
    // The stretch of skin this tap stands for: halfway to each neighbour (the last one's
    // outer half is as wide as its inner half).
    const float inner = k == 0 ? 0.0f : 0.5f * (offset[i] - offset[i - 1]);
    const float outer = k == half ? inner : 0.5f * (offset[i + 1] - offset[i]);
    const glm::vec3 w = skin_profile(offset[i]) * (inner + outer);
    if (k == 0) {
      kernel[0] = {w, 0.0f};
      total += w;
    } else {
      kernel[static_cast<std::size_t>(2 * k - 1)] = {w, offset[i]};
      kernel[static_cast<std::size_t>(2 * k)] = {w, -offset[i]};
      total += 2.0f * w;
    }
  }
  for (SssTap& tap : kernel) tap.weight /= total;
  return kernel;
}

bool SubsurfacePass::load(const std::filesystem::path& shaderDir, std::string& error) {
  kernel_ = sss_kernel();
  // VAGUS_DEFERRED puts the full-screen triangle at the far plane (fullscreen.vert): tested
  // GREATER against the skin's depth, only the skin's pixels run.
  if (!blur_.load(shaderDir, "fullscreen.vert", "sss.frag", error,
                  "#define VAGUS_DEFERRED 1\n#define VAGUS_SSS_SAMPLES " +
                      std::to_string(kSssSamples) + "\n"))
    return false;
  // The kernel and the sampler units never change: set once (a program keeps its uniforms).
  std::array<glm::vec4, kSssSamples> taps{};
  for (std::size_t i = 0; i < taps.size(); ++i)
    taps[i] = glm::vec4(kernel_[i].weight, kernel_[i].offsetMm);
  glUseProgram(blur_.id());
  glUniform4fv(blur_.uniform("uKernel"), kSssSamples, &taps[0].x);
  glUniform1i(blur_.uniform("uDiffuse"), kSssFirstUnit);
  return true;
}

bool SubsurfacePass::create_targets(int width, int height, GLuint depth, std::string& error) {
  Targets& t = targets_;
  auto colour = [&](GlTexture& tex) {
    tex = GlTexture::create();
    glBindTexture(GL_TEXTURE_2D, tex.id());
    glTexStorage2D(GL_TEXTURE_2D, 1, GL_RGBA16F, width, height);
    set_texture_sampling(GL_NEAREST, GL_CLAMP_TO_EDGE);
  };
  colour(t.diffuse);
  colour(t.specular);
  colour(t.temporary);
  auto framebuffer = [&](GlFramebuffer& fb, std::initializer_list<GLuint> textures) {
    fb = GlFramebuffer::create();
    glBindFramebuffer(GL_FRAMEBUFFER, fb.id());
    std::array<GLenum, 2> attachments{};
    GLsizei n = 0;
    for (GLuint tex : textures) {
      attachments[static_cast<std::size_t>(n)] = GL_COLOR_ATTACHMENT0 + static_cast<GLenum>(n);
      glFramebufferTexture2D(GL_FRAMEBUFFER, attachments[static_cast<std::size_t>(n)],
                             GL_TEXTURE_2D, tex, 0);
      ++n;
    }
    glDrawBuffers(n, attachments.data());
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth);
    return glCheckFramebufferStatus(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE;
  };
  if (!framebuffer(t.shading, {t.diffuse.id(), t.specular.id()}) ||
      !framebuffer(t.horizontal, {t.temporary.id()}) ||
      !framebuffer(t.vertical, {t.diffuse.id()})) {
    error = "subsurface targets incomplete at " + std::to_string(width) + "x" +
            std::to_string(height);
    return false;
  }
  return true;
}

void SubsurfacePass::release_targets() { targets_ = {}; }

void SubsurfacePass::begin_shading() {
  glBindFramebuffer(GL_FRAMEBUFFER, targets_.shading.id());
  // Alpha 0 marks the pixels off the skin for the blur; the temporary's too, which the
  // second pass reads.
  const GLfloat zero[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  glClearBufferfv(GL_COLOR, 0, zero);
  glClearBufferfv(GL_COLOR, 1, zero);
  glBindFramebuffer(GL_FRAMEBUFFER, targets_.horizontal.id());
  glClearBufferfv(GL_COLOR, 0, zero);
  glBindFramebuffer(GL_FRAMEBUFFER, targets_.shading.id());
}

void SubsurfacePass::blur(const glm::vec3& cameraPos, float pixelFootprint, int positionsUnit) {
  glUseProgram(blur_.id());
  glUniform3f(blur_.uniform("uCameraPos"), cameraPos.x, cameraPos.y, cameraPos.z);
  glUniform1f(blur_.uniform("uPixelFootprint"), pixelFootprint);
  glUniform1i(blur_.uniform("uGPosition"), positionsUnit);
  glActiveTexture(GL_TEXTURE0 + kSssFirstUnit);
  struct Axis {
    GLuint source, target;
    float x, y;
  };
  const Axis axes[2] = {{targets_.diffuse.id(), targets_.horizontal.id(), 1.0f, 0.0f},
                        {targets_.temporary.id(), targets_.vertical.id(), 0.0f, 1.0f}};
  for (const Axis& a : axes) {
    glBindFramebuffer(GL_FRAMEBUFFER, a.target);
    glBindTexture(GL_TEXTURE_2D, a.source);
    glUniform2f(blur_.uniform("uAxis"), a.x, a.y);
    glDrawArrays(GL_TRIANGLES, 0, 3);
  }
}

}  // namespace vagus::gl
