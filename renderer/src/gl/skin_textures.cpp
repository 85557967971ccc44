#include "gl/skin_textures.h"

#include <vector>

#include "gl/skin_maps.h"

namespace vagus::gl {
namespace {

constexpr int kLutWidth = 128, kLutHeight = 64;
constexpr int kDetailSize = 512;

}  // namespace

void SkinTextures::create(std::uint32_t mapSeed) {
  const std::vector<float> lut = make_skin_lut(kLutWidth, kLutHeight);
  lut_ = GlTexture::create();
  glBindTexture(GL_TEXTURE_2D, lut_.id());
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB16F, kLutWidth, kLutHeight, 0, GL_RGB, GL_FLOAT,
               lut.data());
  set_texture_sampling(GL_LINEAR, GL_CLAMP_TO_EDGE);

  detail_ = GlTexture::create();
  upload_detail(mapSeed);

  const std::uint8_t black[4] = {0, 0, 0, 0};
  blackTexture_ = GlTexture::create();
  glBindTexture(GL_TEXTURE_2D, blackTexture_.id());
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RG8, 1, 1, 0, GL_RG, GL_UNSIGNED_BYTE, black);
  // The same sampler state as the real sweat/tear texture: llvmpipe keys its compiled shader
  // variants on it, so switching between the two must not cost a compile mid-run.
  set_texture_sampling(GL_LINEAR, GL_CLAMP_TO_EDGE);
  sweatTear_ = GlTexture::create();
}

void SkinTextures::upload_detail(std::uint32_t mapSeed) {
  const std::uint32_t seed = mapSeed ? mapSeed : 1u;
  const auto pixels = make_detail_texture(kDetailSize, seed);
  glBindTexture(GL_TEXTURE_2D, detail_.id());
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, kDetailSize, kDetailSize, 0, GL_RGBA,
               GL_UNSIGNED_BYTE, pixels.data());
  glGenerateMipmap(GL_TEXTURE_2D);
  set_texture_sampling(GL_LINEAR_MIPMAP_LINEAR, GL_REPEAT);
}

void SkinTextures::update_sweat_tear(const SweatTearTexture& st) {
  const bool valid = st.width > 0 && st.height > 0 &&
                     st.rg.size() == static_cast<std::size_t>(st.width) * st.height * 2 &&
                     st.width <= 4096 && st.height <= 4096;
  if (!valid) {
    sweatPresent_ = false;
  } else if (!sweatPresent_ || st.revision != sweatRevision_ || st.width != sweatW_ ||
             st.height != sweatH_) {
    glBindTexture(GL_TEXTURE_2D, sweatTear_.id());
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    if (st.width != sweatW_ || st.height != sweatH_ || !sweatPresent_) {
      glTexImage2D(GL_TEXTURE_2D, 0, GL_RG8, st.width, st.height, 0, GL_RG, GL_UNSIGNED_BYTE,
                   st.rg.data());
      set_texture_sampling(GL_LINEAR, GL_CLAMP_TO_EDGE);
    } else {
      glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, st.width, st.height, GL_RG, GL_UNSIGNED_BYTE,
                      st.rg.data());
    }
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    sweatW_ = st.width;
    sweatH_ = st.height;
    sweatRevision_ = st.revision;
    sweatPresent_ = true;
  }
}

void SkinTextures::bind() const {
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, lut_.id());
  glActiveTexture(GL_TEXTURE1);
  glBindTexture(GL_TEXTURE_2D, detail_.id());
  glActiveTexture(GL_TEXTURE2);
  glBindTexture(GL_TEXTURE_2D, sweatPresent_ ? sweatTear_.id() : blackTexture_.id());
}

}  // namespace vagus::gl
