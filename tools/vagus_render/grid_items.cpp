// vagus_grid, items: a grid expanded into its items, their ids, parameters and BML; shards.
#include "grid.h"
#include "grid_detail.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <set>
#include <sstream>

#include <glm/gtc/matrix_transform.hpp>
#include <nlohmann/json.hpp>

#include "vagus/assets.h"
#include "vagus/character_io.h"
#include "vagus/expressions.h"
#include "vagus/realizer.h"
#include "vagus/rig.h"
#include "vagus/xml_escape.h"

namespace vagus::grid {
namespace {

using nlohmann::json;
using detail::autonomic_kind;
using detail::kind_name;
using detail::num;
using detail::slug;
using detail::small_number;

std::string hex64(std::uint64_t v, int digits) {
  static const char* kHex = "0123456789abcdef";
  std::string s(static_cast<std::size_t>(digits), '0');
  for (int i = digits - 1; i >= 0; --i, v >>= 4) s[static_cast<std::size_t>(i)] = kHex[v & 15u];
  return s;
}

}  // namespace

// ---- expansion and ids ----

std::uint64_t fnv1a64(std::string_view text) {
  std::uint64_t h = 14695981039346656037ull;
  for (char c : text) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  return h;
}

std::string item_parameters(const Grid& g, const Item& item) {
  json j;
  j["emotion"] = item.emotion;
  j["intensity"] = num(item.intensity);
  j["autonomic"] = {{"name", item.autonomic.name},
                    {"kind", autonomic_kind(item.autonomic)},
                    {"sympathetic", num(item.autonomic.sympathetic)},
                    {"parasympathetic", num(item.autonomic.parasympathetic)}};
  json w = json::array();
  for (float f : item.identity.weights) w.push_back(num(f));
  j["identity"] = {{"name", item.identity.name},  {"kind", kind_name(item.identity.kind)},
                   {"seed", item.identity.seed},  {"sigma", num(item.identity.sigma)},
                   {"weights", w},                {"melanin", num(item.identity.melanin)}};
  j["view"] = {{"name", item.view.name},
               {"yaw", num(item.view.yawDegrees)},
               {"pitch", num(item.view.pitchDegrees)},
               {"zoom", num(item.view.zoom)}};
  j["light"] = {{"name", item.light.name},
                {"luminance", num(item.light.luminance)},
                {"exposure", num(item.light.exposure)},
                {"keyIntensity", num(item.light.keyIntensity)},
                {"sceneExposure", item.light.sceneExposure},
                {"preset", light_preset_name(item.light.preset)}};
  j["hair"] = hair_style_name(item.hair);
  for (const auto& b : g.userBundles) {
    if (b.name != item.emotion) continue;
    // What the bundle is, not only its name: an edited bundle gives new ids.
    json aus = json::array();
    for (const auto& a : b.actionUnits)
      aus.push_back({a.au, a.side == Side::Left ? "LEFT" : a.side == Side::Right ? "RIGHT" : "BOTH",
                     num(a.weight)});
    j["bundle"] = {{"actionUnits", aus},
                   {"sympathetic", num(b.sympathetic)},
                   {"parasympathetic", num(b.parasympathetic)}};
  }
  j["seed"] = item.seed;
  j["output"] = {{"still", g.still ? json(num(g.stillTime)) : json(false)},
                 {"video", g.video ? json(num(g.videoDuration)) : json(false)},
                 {"size", std::to_string(g.width) + "x" + std::to_string(g.height)},
                 {"fps", num(g.frameRate)},
                 {"samples", g.samples},
                 {"fxaa", g.fxaa},
                 {"crf", g.crf},
                 {"character", g.character}};
  j["performance"] = {{"attack", num(g.attack)}, {"blinks", g.blinks}, {"gaze", g.gaze}};
  j["format"] = std::string(kGridFormat) + "/" + std::to_string(kGridVersion);
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);  // nlohmann::json sorts object keys: canonical
}

std::uint64_t item_count(const Grid& g) {
  // In doubles, which cannot overflow for 8 axes of at most 2^64 values each.
  const double rest = static_cast<double>(g.identities.size()) * static_cast<double>(g.views.size()) *
                      static_cast<double>(g.lights.size()) * static_cast<double>(g.hair.size()) *
                      static_cast<double>(g.seeds.size());
  const auto explicitTones = static_cast<double>(std::count_if(
      g.autonomic.begin(), g.autonomic.end(), [](const Autonomic& a) { return !a.mode; }));
  double n = 0.0;
  for (const auto& e : g.emotions)
    n += e == "neutral" ? explicitTones + (explicitTones < static_cast<double>(g.autonomic.size()) ? 1.0 : 0.0)
                        : static_cast<double>(g.intensities.size()) * static_cast<double>(g.autonomic.size());
  n *= rest;
  return n >= 18446744073709551615.0 ? UINT64_MAX : static_cast<std::uint64_t>(n);
}

std::vector<Item> expand(const Grid& g) {
  std::vector<Item> items;
  // The product is checked before anything is made (parse_grid refuses such a grid).
  const std::uint64_t count = item_count(g);
  if (count > kMaxGridItems) return items;
  items.reserve(static_cast<std::size_t>(count));
  std::set<std::string> seen;  // parameters of neutral items already emitted
  for (const auto& emotion : g.emotions) {
    const bool neutral = emotion == "neutral";
    const std::vector<float> intensities = neutral ? std::vector<float>{0.0f} : g.intensities;
    for (float intensity : intensities)
      for (const auto& ans : g.autonomic) {
        // A neutral face has no bundle tones: consistent, inconsistent and none are one item.
        Autonomic a = ans;
        if (neutral && a.mode) a = {"none", AnsMode::None, 0, 0};
        for (const auto& identity : g.identities)
          for (const auto& view : g.views)
            for (const auto& light : g.lights)
              for (HairStyle hair : g.hair)
              for (std::uint64_t seed : g.seeds) {
                Item it;
                it.emotion = emotion;
                it.intensity = intensity;
                it.autonomic = a;
                it.identity = identity;
                it.view = view;
                it.light = light;
                it.hair = hair;
                it.seed = seed;
                const std::string params = item_parameters(g, it);
                if (neutral && !seen.insert(params).second) continue;
                it.index = items.size();
                it.id = slug(emotion) + "_" + slug(num(std::round(intensity * 1000.0f) / 10.0f)) + "_" +
                        slug(a.name) + "_" + slug(identity.name) + "_" + slug(view.name) + "_" +
                        slug(light.name) +
                        (hair == HairStyle::Short ? "" : std::string("_hair-") + hair_style_name(hair)) +
                        "_s" + std::to_string(seed) + "_" +
                        hex64(fnv1a64(params), 12);
                items.push_back(std::move(it));
              }
      }
  }
  return items;
}

double item_hold_time(const Grid& g) {
  return std::max(g.still ? g.stillTime : 0.0, g.video ? g.videoDuration : 0.0) + 1.0;
}

std::string item_bml(const Grid& g, const Item& item) {
  const double hold = item_hold_time(g);
  const double peak = std::min(g.attack, hold - 0.01);
  std::ostringstream b;
  b << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<!-- Stimulus " << item.id << " of grid '" << slug(g.name) << "': " << slug(item.emotion);
  if (item.emotion != "neutral") b << " at " << num(item.intensity);
  // Slugs only inside the comment: a user's name could hold "--", which ends an XML comment.
  b << ", autonomic " << slug(item.autonomic.name) << ", seed " << item.seed
    << ". Generated from the item's parameters (docs/STIMULI.md). -->\n"
    << "<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\"\n"
    << "     xmlns:vg=\"urn:vagus:bml:1.0\"\n"
    << "     id=\"" << item.id << "\" characterId=\"vagus\">\n";
  if (!g.gaze.empty()) {
    b << "  <gazeShift id=\"look\" target=\"" << vagus::xml_escaped(g.gaze)
      << "\" influence=\"EYES\"";
    if (!g.blinks) b << " vg:blinkRate=\"0\" vg:fixation=\"1\"";
    b << " start=\"0\" end=\"0.25\"/>\n";
  }
  if (!item.autonomic.mode)
    b << "  <vg:ansShift id=\"tones\" sympathetic=\"" << num(item.autonomic.sympathetic)
      << "\" parasympathetic=\"" << num(item.autonomic.parasympathetic) << "\" start=\"0\" end=\""
      << num(peak) << "\"/>\n";
  if (item.emotion != "neutral") {
    const char* ans = ans_mode_name(item.autonomic.mode.value_or(AnsMode::None));
    b << "  <vg:emotion id=\"emotion\" name=\"" << vagus::xml_escaped(item.emotion)
      << "\" amount=\"" << num(item.intensity) << "\" ans=\"" << ans
      << "\" start=\"0\" attackPeak=\"" << num(peak) << "\" relax=\"" << num(hold) << "\" end=\""
      << num(hold + 1.0) << "\"/>\n";
  }
  if (item.light.luminance != kDefaultLuminance)
    b << "  <vg:light id=\"light\" luminance=\"" << num(item.light.luminance)
      << "\" start=\"0\" attackPeak=\"0.01\" relax=\"" << num(hold) << "\" end=\"" << num(hold + 1.0)
      << "\"/>\n";
  b << "</bml>\n";
  return b.str();
}

std::vector<float> identity_weights(const Identity& identity, std::size_t modes) {
  switch (identity.kind) {
    case Identity::Kind::Mean: return {};
    case Identity::Kind::Random: return random_identity(modes, identity.seed, identity.sigma);
    case Identity::Kind::Weights: break;
  }
  std::vector<float> w = identity.weights;
  if (w.size() > modes) w.resize(modes);  // modes the character lacks cannot be shown
  return w;
}

Camera view_camera(const View& view, const Character& character, float aspect) {
  Camera c = camera_preset(CameraView::Front, character, aspect);
  glm::vec3 offset = c.eye - c.target;
  const float yaw = glm::radians(view.yawDegrees), pitch = glm::radians(view.pitchDegrees);
  offset = glm::vec3(glm::rotate(glm::mat4(1.0f), yaw, glm::vec3(0, 1, 0)) * glm::vec4(offset, 0.0f));
  const glm::vec3 right = glm::normalize(glm::cross(glm::vec3(0, 1, 0), offset));
  // Positive pitch lifts the camera: rotate about the axis that turns +offset toward +Y.
  offset = glm::vec3(glm::rotate(glm::mat4(1.0f), -pitch, right) * glm::vec4(offset, 0.0f));
  c.eye = c.target + offset;
  if (view.zoom != 1.0f) {  // closer, as vagus-render --zoom moves it
    offset /= std::max(view.zoom, 0.01f);
    c.eye = c.target + offset;
    c.nearPlane = std::max(0.005f, glm::length(offset) * 0.3f);
  }
  return c;
}

// ---- shards ----

std::optional<Shard> parse_shard(std::string_view text) {
  const auto slash = text.find('/');
  if (slash == std::string_view::npos) return std::nullopt;
  const auto i = small_number(text.substr(0, slash)), n = small_number(text.substr(slash + 1));
  if (!i || !n) return std::nullopt;
  const Shard sh{*i, *n};
  if (sh.count < 1 || sh.count > kMaxShards || sh.index < 1 || sh.index > sh.count) return std::nullopt;
  return sh;
}

std::string manifest_name(const Shard& shard) {
  if (shard.count == 1) return "manifest.csv";
  return "manifest-" + std::to_string(shard.index) + "-of-" + std::to_string(shard.count) + ".csv";
}

}  // namespace vagus::grid
