#include <array>

#include "enum_names.h"
#include "vagus/renderer.h"

namespace vagus {
namespace {
constexpr std::array<const char*, 2> kLightPresetNames{"studio", "even"};
}  // namespace

const char* light_preset_name(LightPreset preset) {
  return detail::enum_name(kLightPresetNames, preset);
}

bool parse_light_preset(const std::string& name, LightPreset& preset) {
  return detail::parse_enum_name(kLightPresetNames, name, preset);
}

LightRig apply_light_preset(LightRig L) {
  if (L.preset != LightPreset::Even) return L;
  auto fill = [](float& v, float preset) {
    if (v == 0.0f) v = preset;
  };
  auto fill3 = [](glm::vec3& v, glm::vec3 preset) {
    if (v == glm::vec3(0.0f)) v = preset;
  };
  // A large softbox just above the camera, a fill from below it, a faint rim: the shadows
  // under the brows, nose and chin stay soft and short, and both sides of the face match.
  fill3(L.keyDirection, {0.0f, 0.35f, 1.0f});
  fill(L.keyIntensity, 1.7f);
  fill(L.keySpread, 0.35f);
  fill(L.keyShadowSoftness, 0.008f);
  fill3(L.fillDirection, {0.0f, -0.25f, 1.0f});
  fill(L.fillIntensity, 1.1f);
  fill(L.rimIntensity, 0.5f);
  fill(L.environment, 0.55f);
  return L;
}

}  // namespace vagus
