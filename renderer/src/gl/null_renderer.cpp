#include "gl/null_renderer.h"

#include <chrono>
#include <optional>

#include "vagus/rig.h"

namespace vagus::gl {
namespace {

class NullRenderer final : public Renderer {
 public:
  NullRenderer(const RendererDesc& desc, std::shared_ptr<const Character> character,
               std::optional<CharacterRig> rig, int width, int height)
      : character_(std::move(character)), rig_(std::move(rig)), width_(width), height_(height),
        light_(desc.light), skin_(desc.skin), quality_(desc.quality) {
    camera_ = camera_preset(desc.view, *character_, static_cast<float>(width) / height);
  }

  Image draw(const FaceState& state) override {
    if (rig_) rig_->update(state);
    Image frame;
    frame.width = width_;
    frame.height = height_;
    frame.sequence = ++sequence_;
    null_frame_content(state, frame);
    return frame;
  }
  bool resize(int width, int height) override {
    if (width < 1 || height < 1 || width > kMaxFrameWidth || height > kMaxFrameHeight)
      return false;
    width_ = width;
    height_ = height;
    return true;
  }
  void set_camera(const Camera& camera) override { camera_ = camera; }
  void set_view(CameraView view) override {
    camera_ = camera_preset(view, *character_, static_cast<float>(width_) / height_);
  }
  Camera camera() const override { return camera_; }
  void set_light(const LightRig& light) override { light_ = light; }
  void set_skin(const SkinDesc& skin) override { skin_ = skin; }
  void set_hair(const HairDesc&) override {}
  void set_debug_view(DebugView) override {}
  RendererInfo info() const override {
    RendererInfo info;
    info.backend = "null";
    info.device = "none";
    info.version = "none";
    info.samples = 1;
    info.software = true;
    // The tier asked for, so that sidecars name it as the GL backends' do; the null
    // backend draws the same test pattern in both.
    info.quality = quality_;
    info.startupSeconds = startupSeconds;
    return info;
  }
  const Character& character() const override { return *character_; }
  int width() const override { return width_; }
  int height() const override { return height_; }

  double startupSeconds = 0.0;

 private:
  std::shared_ptr<const Character> character_;
  std::optional<CharacterRig> rig_;
  int width_, height_;
  Camera camera_;
  LightRig light_;
  SkinDesc skin_;
  Quality quality_;
  std::uint64_t sequence_ = 0;
};

}  // namespace

CreateResult create_null_renderer(const RendererDesc& desc,
                                  std::shared_ptr<const Character> character) {
  const auto start = std::chrono::steady_clock::now();
  const int width = desc.width ? desc.width : kDefaultFrameWidth;
  const int height = desc.height ? desc.height : kDefaultFrameHeight;
  if (width < 1 || height < 1 || width > kMaxFrameWidth || height > kMaxFrameHeight)
    return {nullptr, "frame size " + std::to_string(width) + "x" + std::to_string(height) +
                         " outside 1x1 .. " + std::to_string(kMaxFrameWidth) + "x" +
                         std::to_string(kMaxFrameHeight)};
  std::string log;
  auto rig = CharacterRig::create(*character, &log);
  if (!rig) return {nullptr, "rig: " + log};
  auto renderer = std::make_unique<NullRenderer>(desc, std::move(character), std::move(rig),
                                                 width, height);
  renderer->startupSeconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return {std::move(renderer), {}};
}

}  // namespace vagus::gl
