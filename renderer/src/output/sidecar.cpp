#include "vagus/sidecar.h"

#include <cmath>
#include <fstream>

namespace vagus {
namespace {

nlohmann::json vec(const glm::vec3& v) { return nlohmann::json::array({v.x, v.y, v.z}); }
nlohmann::json vec(const Vec3f& v) { return nlohmann::json::array({v.x, v.y, v.z}); }

// JSON has no NaN/Inf: such values are written as null rather than breaking the file.
nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

nlohmann::json eye(const EyeState& e) {
  return {{"yaw", num(e.yaw)}, {"pitch", num(e.pitch)}, {"lidClosure", num(e.lidClosure)}};
}

}  // namespace

nlohmann::json make_sidecar(const FaceState& state, const SidecarInfo& info) {
  nlohmann::json j;
  j["format"] = "vagus-sidecar";
  j["formatVersion"] = kSidecarFormatVersion;
  j["software"] = {{"name", "vagus"}, {"version", VAGUS_VERSION}};
  j["renderer"] = {{"backend", info.renderer.backend},
                   {"device", info.renderer.device},
                   {"glVersion", info.renderer.version},
                   {"samples", info.renderer.samples},
                   {"software", info.renderer.software},
                   {"quality", quality_name(info.renderer.quality)},
                   {"supersample", info.renderer.supersample},
                   {"deferredSkin", info.renderer.deferredSkin},
                   {"subsurface", info.renderer.subsurface}};
  j["image"] = {{"width", info.width},
                {"height", info.height},
                {"file", info.imageFile},
                {"frameRate", num(info.frameRate)},
                {"frames", info.frames}};
  j["character"] = {{"name", state.character}, {"identity", nlohmann::json::array()}};
  for (float w : state.identity) j["character"]["identity"].push_back(num(w));
  // Which head file drew it: the full ICT-FaceKit folder, the compact copy, or another glTF.
  j["character"]["source"] = info.characterSource;
  j["time"] = num(state.time);
  // Seeds are 64-bit: written as a string too, since many JSON readers hold only 53 bits.
  j["seed"] = state.seed;
  j["seedString"] = std::to_string(state.seed);
  j["source"] = info.source;

  nlohmann::json aus = nlohmann::json::array();
  for (int au = 1; au <= kMaxActionUnit; ++au) {
    const float l = state.actionUnits.left[static_cast<std::size_t>(au)];
    const float r = state.actionUnits.right[static_cast<std::size_t>(au)];
    if (l == 0.0f && r == 0.0f) continue;
    if (l == r) {
      aus.push_back({{"au", au}, {"side", "both"}, {"intensity", num(l)}});
    } else {
      if (l != 0.0f) aus.push_back({{"au", au}, {"side", "left"}, {"intensity", num(l)}});
      if (r != 0.0f) aus.push_back({{"au", au}, {"side", "right"}, {"intensity", num(r)}});
    }
  }
  j["actionUnits"] = aus;
  j["autonomic"] = {{"sympathetic", num(state.sympathetic)},
                    {"parasympathetic", num(state.parasympathetic)}};
  nlohmann::json eff;
  for (int e = 0; e < kEffectorCount; ++e)
    eff[kEffectorNames[static_cast<std::size_t>(e)]] = num(state.effectors[static_cast<Effector>(e)]);
  j["effectors"] = eff;
  j["pupilDiameterMm"] = num(state.pupilDiameterMm);
  j["luminance"] = num(state.luminance);
  j["gaze"] = {{"target", vec(state.gazeTarget)},
               {"leftEye", eye(state.leftEye)},
               {"rightEye", eye(state.rightEye)}};
  j["head"] = {{"yaw", num(state.head.yaw)}, {"pitch", num(state.head.pitch)},
               {"roll", num(state.head.roll)}};
  j["sweatTear"] = {{"width", state.sweatTear.width}, {"height", state.sweatTear.height},
                    {"revision", state.sweatTear.revision}};
  j["camera"] = {{"view", info.view},
                 {"eye", vec(info.camera.eye)},
                 {"target", vec(info.camera.target)},
                 {"up", vec(info.camera.up)},
                 {"fovY", num(info.camera.fovY)}};
  const LightRig& L = info.light;
  j["light"] = {{"preset", light_preset_name(L.preset)},
                {"keyDirection", vec(L.keyDirection)},   {"keyColour", vec(L.keyColour)},
                {"keyIntensity", num(L.keyIntensity)},   {"fillDirection", vec(L.fillDirection)},
                {"fillIntensity", num(L.fillIntensity)}, {"rimDirection", vec(L.rimDirection)},
                {"rimIntensity", num(L.rimIntensity)},   {"environment", num(L.environment)},
                {"exposure", num(L.exposure)},           {"useSceneLuminance", L.useSceneLuminance},
                {"keyShadowSoftness", num(L.keyShadowSoftness)}, {"keySpread", num(L.keySpread)},
                {"note", "zero values mean the defaults documented in renderer.h"}};
  j["skin"] = {{"melanin", num(info.skin.melanin)},
               {"perfusionGain", num(info.skin.perfusionGain)},
               {"poreStrength", num(info.skin.poreStrength)},
               {"wrinkleStrength", num(info.skin.wrinkleStrength)},
               {"fineLines", num(info.skin.fineLines)},
               {"mapSeed", info.skin.mapSeed}};
  j["hair"] = {{"style", hair_style_name(info.hair.style)},
               {"colour", vec(info.hair.colour)},
               {"length", num(info.hair.length)},
               {"shells", info.hair.shells},
               {"note", "zero values mean the defaults documented in renderer.h"}};
  return j;
}

std::string sidecar_text(const nlohmann::json& sidecar) {
  return sidecar.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

bool write_sidecar(const std::filesystem::path& file, const nlohmann::json& sidecar,
                   std::string* error) {
  std::filesystem::path tmp = file;
  tmp += ".part";
  {
    std::ofstream out(tmp, std::ios::trunc);
    if (!out) {
      if (error) *error = "cannot open " + tmp.string() + " for writing";
      return false;
    }
    out << sidecar_text(sidecar);
    if (!out) {
      if (error) *error = "cannot write " + tmp.string();
      return false;
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) {
    if (error) *error = "cannot rename to " + file.string() + ": " + ec.message();
    std::filesystem::remove(tmp, ec);
    return false;
  }
  return true;
}

}  // namespace vagus
