// The AU mapping file: parsing, validation and the built-in data folder.
#include "vagus_paths.h"  // generated: where the tree lies
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "vagus/rig.h"

namespace vagus {
namespace {

using nlohmann::json;

constexpr float kDegToRad = 0.017453292519943295f;
// FACS numbers AUs up to the 90s; anything beyond FaceState's array cannot be driven.
constexpr int kLowestActionUnit = 1;

bool fail(std::string* error, const std::string& message) {
  if (error) *error = message;
  return false;
}

// An angle given as "degrees" or "radians" (radians in the result).
bool read_angle(const json& j, float& radians, const std::string& where, std::string* error) {
  if (j.contains("degrees") && j["degrees"].is_number()) {
    radians = j["degrees"].get<float>() * kDegToRad;
    return true;
  }
  if (j.contains("radians") && j["radians"].is_number()) {
    radians = j["radians"].get<float>();
    return true;
  }
  return fail(error, where + ": an angle term needs \"degrees\" or \"radians\"");
}

bool read_term(const json& j, RigTerm& term, const std::string& where, std::string* error) {
  if (!j.is_object()) return fail(error, where + ": a term must be an object");
  if (j.contains("weight")) {
    if (!j["weight"].is_number()) return fail(error, where + ": \"weight\" must be a number");
    term.weight = j["weight"].get<float>();
  }
  if (j.contains("optional")) {
    if (!j["optional"].is_boolean()) return fail(error, where + ": \"optional\" must be true or false");
    term.optional = j["optional"].get<bool>();
  }
  if (j.contains("morph")) {
    if (!j["morph"].is_string() || j["morph"].get<std::string>().empty())
      return fail(error, where + ": \"morph\" must be a non-empty string");
    term.channel = RigChannel::Morph;
    term.target = j["morph"].get<std::string>();
    return true;
  }
  if (j.contains("joint")) {
    if (!j["joint"].is_string()) return fail(error, where + ": \"joint\" must be a string");
    term.channel = RigChannel::Joint;
    term.target = j["joint"].get<std::string>();
    const json axis = j.value("axis", json::array({1.0, 0.0, 0.0}));
    if (!axis.is_array() || axis.size() != 3 || !axis[0].is_number() || !axis[1].is_number() ||
        !axis[2].is_number())
      return fail(error, where + ": \"axis\" must be [x, y, z]");
    glm::vec3 a{axis[0].get<float>(), axis[1].get<float>(), axis[2].get<float>()};
    if (glm::length(a) < 1e-6f) return fail(error, where + ": \"axis\" has zero length");
    term.axis = glm::normalize(a);
    return read_angle(j, term.weight, where, error);
  }
  if (j.contains("head")) {
    const std::string axis = j["head"].is_string() ? j["head"].get<std::string>() : "";
    if (axis == "yaw") term.channel = RigChannel::HeadYaw;
    else if (axis == "pitch") term.channel = RigChannel::HeadPitch;
    else if (axis == "roll") term.channel = RigChannel::HeadRoll;
    else return fail(error, where + ": \"head\" must be yaw, pitch or roll");
    return read_angle(j, term.weight, where, error);
  }
  if (j.contains("eyes")) {
    const std::string axis = j["eyes"].is_string() ? j["eyes"].get<std::string>() : "";
    if (axis == "yaw") term.channel = RigChannel::EyeYaw;
    else if (axis == "pitch") term.channel = RigChannel::EyePitch;
    else return fail(error, where + ": \"eyes\" must be yaw or pitch");
    return read_angle(j, term.weight, where, error);
  }
  return fail(error, where + ": a term needs one of \"morph\", \"joint\", \"head\", \"eyes\"");
}

bool read_terms(const json& parent, const char* key, std::vector<RigTerm>& out,
                const std::string& where, std::string* error) {
  if (!parent.contains(key)) return true;
  const json& list = parent[key];
  if (!list.is_array()) return fail(error, where + "." + key + " must be an array");
  for (std::size_t i = 0; i < list.size(); ++i) {
    RigTerm term;
    if (!read_term(list[i], term, where + "." + key + "[" + std::to_string(i) + "]", error))
      return false;
    out.push_back(std::move(term));
  }
  return true;
}

bool read_gaze(const json& j, GazeLids& g, const std::string& where, std::string* error) {
  if (!j.is_object()) return fail(error, where + " must be an object");
  for (auto [key, field] : {std::pair<const char*, std::string*>{"up", &g.up},
                            {"down", &g.down}, {"in", &g.in}, {"out", &g.out}}) {
    if (!j.contains(key)) continue;
    if (!j[key].is_string()) return fail(error, where + "." + key + " must be a string");
    *field = j[key].get<std::string>();
  }
  return true;
}

bool read_limit(const json& limits, const char* key, float& radians, std::string* error) {
  if (!limits.contains(key)) return true;
  if (!limits[key].is_number() || limits[key].get<float>() < 0.0f)
    return fail(error, std::string("limits.") + key + " must be a non-negative number");
  radians = limits[key].get<float>() * kDegToRad;
  return true;
}

}  // namespace

int AuMapping::covered_action_units() const {
  std::set<int> aus;
  for (const auto& a : actionUnits)
    if (!a.left.empty() || !a.right.empty() || !a.both.empty()) aus.insert(a.actionUnit);
  return static_cast<int>(aus.size());
}

std::optional<AuMapping> parse_au_mapping(std::string_view text, std::string* error) {
  json j = json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) {
    fail(error, "mapping: not valid JSON");
    return std::nullopt;
  }
  if (!j.is_object()) {
    fail(error, "mapping: the top level must be an object");
    return std::nullopt;
  }
  if (j.value("format", std::string()) != "vagus-au-mapping") {
    fail(error, "mapping: \"format\" must be \"vagus-au-mapping\"");
    return std::nullopt;
  }
  if (!j.contains("version") || !j["version"].is_number_integer() || j["version"].get<int>() != 1) {
    fail(error, "mapping: unsupported \"version\" (this build reads version 1)");
    return std::nullopt;
  }
  AuMapping m;
  m.name = j.value("name", std::string("unnamed"));
  if (j.contains("lidClosure")) {
    const json& lc = j["lidClosure"];
    if (!lc.is_object() || !read_terms(lc, "left", m.lidClosureLeft, "lidClosure", error) ||
        !read_terms(lc, "right", m.lidClosureRight, "lidClosure", error)) {
      if (!lc.is_object()) fail(error, "mapping: lidClosure must be an object");
      return std::nullopt;
    }
  }
  if (j.contains("gazeLids")) {
    const json& g = j["gazeLids"];
    if (!g.is_object()) {
      fail(error, "mapping: gazeLids must be an object");
      return std::nullopt;
    }
    if ((g.contains("left") && !read_gaze(g["left"], m.gazeLidsLeft, "gazeLids.left", error)) ||
        (g.contains("right") && !read_gaze(g["right"], m.gazeLidsRight, "gazeLids.right", error)))
      return std::nullopt;
    if (!read_limit(g, "fullYawDegrees", m.gazeLidFullYaw, error) ||
        !read_limit(g, "fullPitchDegrees", m.gazeLidFullPitch, error))
      return std::nullopt;
    if (m.gazeLidFullYaw <= 0.0f || m.gazeLidFullPitch <= 0.0f) {
      fail(error, "mapping: gazeLids full angles must be positive");
      return std::nullopt;
    }
  }
  if (j.contains("limits")) {
    const json& l = j["limits"];
    if (!l.is_object() || !read_limit(l, "eyeYawDegrees", m.maxEyeYaw, error) ||
        !read_limit(l, "eyePitchDegrees", m.maxEyePitch, error) ||
        !read_limit(l, "headYawDegrees", m.maxHeadYaw, error) ||
        !read_limit(l, "headPitchDegrees", m.maxHeadPitch, error) ||
        !read_limit(l, "headRollDegrees", m.maxHeadRoll, error)) {
      if (!l.is_object()) fail(error, "mapping: limits must be an object");
      return std::nullopt;
    }
    if (l.contains("morphWeight")) {
      const json& w = l["morphWeight"];
      if (!w.is_number() || w.get<float>() < 1.0f || w.get<float>() > kMaxMorphWeightLimit) {
        fail(error, "mapping: limits.morphWeight must be a number in [1, " +
                        std::to_string(static_cast<int>(kMaxMorphWeightLimit)) + "]");
        return std::nullopt;
      }
      m.maxMorphWeight = w.get<float>();
    }
  }
  if (!j.contains("actionUnits") || !j["actionUnits"].is_array()) {
    fail(error, "mapping: \"actionUnits\" must be an array");
    return std::nullopt;
  }
  std::set<int> seen;
  const json& list = j["actionUnits"];
  for (std::size_t i = 0; i < list.size(); ++i) {
    const json& a = list[i];
    const std::string where = "actionUnits[" + std::to_string(i) + "]";
    if (!a.is_object() || !a.contains("au") || !a["au"].is_number_integer()) {
      fail(error, "mapping: " + where + " needs an integer \"au\"");
      return std::nullopt;
    }
    ActionUnitRig rig;
    rig.actionUnit = a["au"].get<int>();
    if (rig.actionUnit < kLowestActionUnit || rig.actionUnit > kMaxActionUnit) {
      fail(error, "mapping: " + where + ": AU " + std::to_string(rig.actionUnit) +
                      " is outside 1.." + std::to_string(kMaxActionUnit));
      return std::nullopt;
    }
    if (!seen.insert(rig.actionUnit).second) {
      fail(error, "mapping: AU " + std::to_string(rig.actionUnit) + " is listed twice");
      return std::nullopt;
    }
    rig.name = a.value("name", std::string());
    std::string err;
    if (!read_terms(a, "left", rig.left, where, &err) ||
        !read_terms(a, "right", rig.right, where, &err) ||
        !read_terms(a, "both", rig.both, where, &err)) {
      fail(error, "mapping: " + err);
      return std::nullopt;
    }
    m.actionUnits.push_back(std::move(rig));
  }
  return m;
}

std::optional<AuMapping> load_au_mapping(const std::filesystem::path& file, std::string* error) {
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    fail(error, "mapping: cannot open " + file.string());
    return std::nullopt;
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  std::string err;
  auto m = parse_au_mapping(ss.str(), &err);
  if (!m) {
    fail(error, file.string() + ": " + err);
    return std::nullopt;
  }
  m->source = file.string();
  return m;
}

std::filesystem::path rig_data_dir() {
  if (const char* env = std::getenv("VAGUS_RIG_DATA"); env && *env) return env;
  return std::filesystem::path(VAGUS_SOURCE_DIR) / "renderer" / "data";
}

std::optional<AuMapping> default_au_mapping(const Character& character, std::string* log) {
  if (!character.auMapping.empty()) {  // a character pack's own (vagus/character_pack.h)
    std::string err;
    auto m = parse_au_mapping(character.auMapping, &err);
    if (m) m->source = character.source + " (character pack)";
    if (log)
      *log += m ? "rig: mapping '" + m->name + "' from the character pack (" +
                      std::to_string(m->covered_action_units()) + " AUs)\n"
                : "rig: the character pack's mapping: " + err + "\n";
    return m;
  }
  const char* file = character.name == "ict-facekit" ? "au_mapping_ict.json"
                                                      : "au_mapping_arkit.json";
  std::string err;
  auto m = load_au_mapping(rig_data_dir() / file, &err);
  if (log) {
    if (m)
      *log += "rig: mapping '" + m->name + "' from " + m->source + " (" +
              std::to_string(m->covered_action_units()) + " AUs)\n";
    else
      *log += "rig: " + err + "\n";
  }
  return m;
}

}  // namespace vagus
