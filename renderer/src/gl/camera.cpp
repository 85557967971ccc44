#include <algorithm>
#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

#include "enum_names.h"
#include "vagus/renderer.h"

namespace vagus {

namespace {
constexpr float kDefaultFovY = 25.0f * 3.14159265f / 180.0f;
// Without fitted eyes, the frame is this many head heights (crown to chin) tall, or this many
// face-box heights: the face (brow to chin) then spans about half the frame.
constexpr float kHeadBoxFrames = 1.25f;
constexpr float kFaceBoxFrames = 1.6f;
// A figure this tall (metres) with neither eyes, head nor face is a body: its head is taken as
// the top kHeadsPerFigure-th of it (adult proportions, about 7.5 heads tall).
constexpr float kMinFigureHeight = 1.0f;
constexpr float kHeadsPerFigure = 7.5f;
// Body view: the figure's height times this fills the frame.
constexpr float kBodyFrames = 1.08f;
// The camera sits slightly above the target (4 % of the distance), as a portrait would.
constexpr float kCameraRise = 0.04f;

struct Box {
  glm::vec3 lo{0.0f}, hi{0.0f};
  bool valid() const { return hi.y > lo.y; }
  glm::vec3 centre() const { return 0.5f * (lo + hi); }
  glm::vec3 size() const { return hi - lo; }
};

Box vertex_bounds(const Character& character) {
  Box b{glm::vec3(1e9f), glm::vec3(-1e9f)};
  for (const auto& p : character.positions) {
    b.lo = glm::min(b.lo, p);
    b.hi = glm::max(b.hi, p);
  }
  if (character.positions.empty()) b.lo = b.hi = glm::vec3(0.0f);
  return b;
}

Camera place(const glm::vec3& target, float halfHeight, float halfWidth, float yaw, float aspect) {
  const float halfFov = 0.5f * kDefaultFovY;
  float distance = halfHeight / std::tan(halfFov);
  if (aspect > 0.0f && aspect < 0.8f) distance *= 0.8f / aspect;  // portrait frames: fit width
  if (aspect > 0.0f && halfWidth > 0.0f)
    distance = std::max(distance, halfWidth / (aspect * std::tan(halfFov)));
  Camera camera;
  camera.target = target;
  camera.eye = target + distance * glm::vec3(std::sin(yaw), kCameraRise, std::cos(yaw));
  camera.fovY = kDefaultFovY;
  camera.nearPlane = std::max(0.05f, distance * 0.3f);
  camera.farPlane = distance * 4.0f;
  return camera;
}
}  // namespace

Camera camera_preset(CameraView view, const Character& character, float aspect) {
  const Anatomy& a = character.anatomy;
  Box body{a.bodyMin, a.bodyMax};
  if (!body.valid()) body = vertex_bounds(character);
  if (view == CameraView::Body) {
    const glm::vec3 size = body.size();
    return place(body.centre(), 0.5f * kBodyFrames * size.y, 0.5f * kBodyFrames * size.x, 0.0f, aspect);
  }
  float yaw = 0.0f;
  switch (view) {
    case CameraView::Front: yaw = 0.0f; break;
    case CameraView::ThreeQuarter: yaw = 0.61f; break;  // 35 degrees, to the character's left
    case CameraView::Profile: yaw = 1.5708f; break;
    case CameraView::Body: break;
  }
  // Frame the face from the eyes: the target sits between brows and chin, the distance fits
  // about 4.6 interocular distances vertically (brow to chin with a margin).
  const float iod = glm::length(character.leftEye.centre - character.rightEye.centre);
  if (iod >= 1e-3f) {
    const glm::vec3 mid = 0.5f * (character.leftEye.centre + character.rightEye.centre);
    return place(mid + glm::vec3(0.0f, -0.85f * iod, -0.4f * iod), 2.15f * iod, 0.0f, yaw, aspect);
  }
  // Else the head box, the face box, or the top of a figure, centred.
  Box head;
  float frames = kHeadBoxFrames;
  if (a.hasHead) {
    head = {a.headMin, a.headMax};
  } else if (a.hasFace) {
    head = {a.faceMin, a.faceMax};
    frames = kFaceBoxFrames;
  } else if (body.size().y >= kMinFigureHeight) {
    head = body;
    head.lo.y = body.hi.y - body.size().y / kHeadsPerFigure;
  }
  if (head.valid())
    return place(head.centre(), 0.5f * frames * head.size().y, 0.0f, yaw, aspect);
  // A small mesh with nothing known about it: its upper part, as a face.
  const float fallbackIod = 0.063f;
  const glm::vec3 mid(0.5f * (body.lo.x + body.hi.x), body.lo.y + 0.62f * (body.hi.y - body.lo.y),
                      body.hi.z - 0.03f);
  return place(mid + glm::vec3(0.0f, -0.85f * fallbackIod, -0.4f * fallbackIod), 2.15f * fallbackIod,
               0.0f, yaw, aspect);
}

glm::mat4 view_projection(const Camera& camera, float aspect) {
  const float fov = camera.fovY > 0.0f ? camera.fovY : kDefaultFovY;
  const float zn = camera.nearPlane > 0.0f ? camera.nearPlane : 0.05f;
  const float zf = camera.farPlane > zn ? camera.farPlane : 5.0f;
  const glm::mat4 proj = glm::perspective(fov, aspect > 0.0f ? aspect : 1.0f, zn, zf);
  return proj * glm::lookAt(camera.eye, camera.target, camera.up);
}

bool project_to_pixel(const Camera& camera, int width, int height, const glm::vec3& point,
                      glm::vec2& pixel) {
  const glm::vec4 clip =
      view_projection(camera, static_cast<float>(width) / static_cast<float>(height)) *
      glm::vec4(point, 1.0f);
  if (clip.w <= 0.0f) return false;
  const float x = clip.x / clip.w, y = clip.y / clip.w;
  pixel = glm::vec2((x * 0.5f + 0.5f) * static_cast<float>(width),
                    (0.5f - y * 0.5f) * static_cast<float>(height));
  return true;
}

bool parse_camera_view(const std::string& text, CameraView& view) {
  return detail::parse_enum_name(kCameraViewNames, text, view);
}

std::array<std::uint8_t, 3> material_id_colour(MaterialKind kind) {
  // Must match material_id_colour() in shaders/face.frag.
  static constexpr std::array<std::array<std::uint8_t, 3>, 13> kIds = {{{255, 0, 0},
                                                                        {0, 255, 0},
                                                                        {0, 0, 255},
                                                                        {255, 255, 0},
                                                                        {255, 0, 255},
                                                                        {0, 255, 255},
                                                                        {255, 128, 0},
                                                                        {128, 0, 255},
                                                                        {0, 128, 0},
                                                                        {128, 128, 128},
                                                                        {255, 255, 255},
                                                                        kHairIdColour,
                                                                        {0, 128, 255}}};
  const auto i = static_cast<std::size_t>(kind);
  return i < kIds.size() ? kIds[i] : kIds.back();
}

void null_frame_content(const FaceState& state, Image& frame) {
  const auto w = static_cast<std::size_t>(std::max(frame.width, 0));
  const auto h = static_cast<std::size_t>(std::max(frame.height, 0));
  frame.rgba.resize(w * h * 4);
  auto byte = [](float v) {
    return static_cast<std::uint8_t>(std::clamp(v, 0.0f, 1.0f) * 255.0f + 0.5f);
  };
  const std::uint8_t r = byte(state.effectors.skinTone), g = byte(state.effectors.pupil);
  for (std::size_t y = 0; y < h; ++y) {
    const std::uint8_t b = byte(h > 1 ? static_cast<float>(y) / static_cast<float>(h - 1) : 0.0f);
    std::uint8_t* row = frame.rgba.data() + y * w * 4;
    for (std::size_t x = 0; x < w; ++x) {
      row[x * 4 + 0] = r;
      row[x * 4 + 1] = g;
      row[x * 4 + 2] = b;
      row[x * 4 + 3] = 255;
    }
  }
}

}  // namespace vagus
