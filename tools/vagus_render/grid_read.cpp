// vagus_grid, reading: grid files (JSON, or YAML through grid_yaml.cpp) into a Grid, every
// problem with its place.
#include "grid.h"
#include "grid_detail.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include <glm/gtc/matrix_transform.hpp>
#include <nlohmann/json.hpp>

#include "vagus/expressions.h"
#include "vagus/realizer.h"

namespace vagus::grid {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using detail::num;
using detail::LineMap;
using detail::slug;
using detail::yaml_to_json;

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

int line_of_offset(std::string_view text, std::size_t offset) {
  offset = std::min(offset, text.size());
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(offset), '\n'));
}

// ---- the grid reader: every problem collected with its JSON pointer ----

// The line (1-based) of each node of a YAML grid, by the JSON pointer the reader builds for it
// (pointer + "/" + key, unescaped, as Reader's callers do; "" is the root).

class Reader {
 public:
  Reader(std::string file, std::vector<std::string>& errors, const LineMap* lines = nullptr)
      : file_(std::move(file)), errors_(errors), lines_(lines) {}

  void error(const std::string& pointer, const std::string& message) {
    std::string where = file_;
    if (const int line = line_of(pointer); line > 0) where += ":" + std::to_string(line);
    errors_.push_back(where + ": " + (pointer.empty() ? std::string("/") : pointer) + ": " + message);
  }

  // A missing field ("/autonomic/0/parasympathetic: required") has no node: its nearest
  // ancestor's line is where it belongs.
  int line_of(std::string pointer) const {
    if (!lines_) return 0;
    for (;;) {
      if (const auto it = lines_->find(pointer); it != lines_->end()) return it->second;
      if (pointer.empty()) return 0;
      pointer.erase(pointer.rfind('/'));
    }
  }

  // Fields of an object not among `known` are errors: a typo must never be silent.
  void only(const json& object, const std::string& pointer, std::initializer_list<const char*> known) {
    for (auto it = object.begin(); it != object.end(); ++it) {
      bool ok = false;
      for (const char* k : known) ok = ok || it.key() == k;
      if (!ok) {
        std::string list;
        for (const char* k : known) list += std::string(list.empty() ? "" : ", ") + k;
        error(pointer + "/" + it.key(), "unknown field (known: " + list + ")");
      }
    }
  }

  std::optional<double> number(const json& v, const std::string& pointer, double lo, double hi) {
    if (!v.is_number()) {
      error(pointer, "wants a number, got " + std::string(v.type_name()));
      return std::nullopt;
    }
    const double d = v.get<double>();
    if (!(d >= lo && d <= hi)) {
      error(pointer, "value " + num(d) + " outside " + num(lo) + " .. " + num(hi));
      return std::nullopt;
    }
    return d;
  }

  std::optional<std::uint64_t> integer(const json& v, const std::string& pointer) {
    if (v.is_number_unsigned()) return v.get<std::uint64_t>();
    if (v.is_number_integer() && v.get<std::int64_t>() >= 0) return static_cast<std::uint64_t>(v.get<std::int64_t>());
    error(pointer, "wants a non-negative integer");
    return std::nullopt;
  }

  std::optional<std::string> string(const json& v, const std::string& pointer) {
    if (!v.is_string() || v.get<std::string>().empty()) {
      error(pointer, "wants a non-empty string");
      return std::nullopt;
    }
    return v.get<std::string>();
  }

  std::optional<bool> boolean(const json& v, const std::string& pointer) {
    if (!v.is_boolean()) {
      error(pointer, "wants true or false");
      return std::nullopt;
    }
    return v.get<bool>();
  }

  // An axis: one value or an array of values, each read by `read`; empty arrays are errors.
  template <typename F>
  void axis(const json& v, const std::string& pointer, F read) {
    if (!v.is_array()) {
      read(v, pointer);
      return;
    }
    if (v.empty()) error(pointer, "an axis needs at least one value");
    if (v.size() > kMaxAxisValues) {
      error(pointer, "more than " + std::to_string(kMaxAxisValues) + " values");
      return;
    }
    for (std::size_t i = 0; i < v.size(); ++i) read(v[i], pointer + "/" + std::to_string(i));
  }

 private:
  std::string file_;
  std::vector<std::string>& errors_;
  const LineMap* lines_;
};

template <typename T>
void unique_names(Reader& r, const std::vector<T>& values, const std::string& pointer) {
  std::set<std::string> seen;
  for (const auto& v : values)
    if (!seen.insert(slug(v.name)).second)
      r.error(pointer, "two values named '" + v.name + "' (names must differ after slugging)");
}

}  // namespace

// ---- parsing ----

GridSyntax grid_syntax_of(const std::string& file) {
  const std::string ext = lower(fs::path(file).extension().string());
  return ext == ".yaml" || ext == ".yml" ? GridSyntax::Yaml : GridSyntax::Json;
}

GridReadResult parse_grid(std::string_view text, const std::string& file, GridSyntax syntax) {
  GridReadResult result;
  std::vector<std::string>& errors = result.errors;
  if (text.size() > kMaxGridFileBytes) {
    errors.push_back(file + ": larger than " + std::to_string(kMaxGridFileBytes) + " bytes");
    return result;
  }
  if (syntax == GridSyntax::Auto) syntax = grid_syntax_of(file);
  json root;
  LineMap lines;  // YAML only: JSON field errors name the pointer alone
  if (syntax == GridSyntax::Yaml) {
    auto converted = yaml_to_json(text, file, lines, errors);
    if (!converted) return result;
    root = std::move(*converted);
  } else {
    try {
      root = json::parse(text.begin(), text.end());
    } catch (const json::parse_error& e) {
      errors.push_back(file + ":" + std::to_string(line_of_offset(text, e.byte > 0 ? e.byte - 1 : 0)) +
                       ": not JSON: " + e.what());
      return result;
    } catch (const json::exception& e) {  // e.g. out_of_range: a number beyond a double
      errors.push_back(file + ": not a usable JSON grid: " + e.what());
      return result;
    }
  }
  Reader r(file, errors, syntax == GridSyntax::Yaml ? &lines : nullptr);
  if (!root.is_object()) {
    r.error("", syntax == GridSyntax::Yaml ? "a grid is a YAML mapping" : "a grid is a JSON object");
    return result;
  }
  r.only(root, "", {"format", "version", "name", "description", "expressions", "emotions",
                    "intensities", "autonomic", "identities", "views", "lights", "hair", "seed", "output",
                    "performance"});
  if (!root.contains("format") || root["format"] != kGridFormat)
    r.error("/format", std::string("must be \"") + kGridFormat + "\"");
  if (!root.contains("version") || root["version"] != kGridVersion)
    r.error("/version", "must be " + std::to_string(kGridVersion));

  Grid g;
  g.file = file;
  if (root.contains("name"))
    if (auto s = r.string(root["name"], "/name")) g.name = *s;
  if (root.contains("description")) {
    if (root["description"].is_string()) g.description = root["description"].get<std::string>();
    else r.error("/description", "wants a string");
  }

  // User bundles first: the emotions axis may name them.
  ExpressionLibrary library = ExpressionLibrary::with_builtin();
  const ExpressionLibrary builtin = library;
  if (root.contains("expressions")) {
    const json& dirs = root["expressions"];
    if (!dirs.is_array()) {
      r.error("/expressions", "wants an array of directories");
    } else {
      for (std::size_t i = 0; i < dirs.size(); ++i) {
        const std::string p = "/expressions/" + std::to_string(i);
        auto d = r.string(dirs[i], p);
        if (!d) continue;
        fs::path dir(*d);
        if (dir.is_relative()) dir = fs::path(file).parent_path() / dir;
        std::error_code ec;
        if (!fs::is_directory(dir, ec)) {
          r.error(p, "'" + dir.string() + "' is not a directory");
          continue;
        }
        g.expressionDirectories.push_back(dir.lexically_normal().string());
        library.add_directory(dir);
      }
    }
  }
  if (root.contains("emotions")) {
    g.emotions.clear();
    r.axis(root["emotions"], "/emotions", [&](const json& v, const std::string& p) {
      auto s = r.string(v, p);
      if (!s) return;
      const std::string name = lower(*s);
      if (name != "neutral") {
        std::string reason;
        const ExpressionBundle* b = library.find(name, &reason);
        if (!b) {
          r.error(p, "unknown emotion '" + *s + "': " + reason + " (or \"neutral\")");
          return;
        }
        g.emotions.push_back(b->name);  // aliases resolve to the bundle's own name
        const ExpressionBundle* same = builtin.find(b->name);
        if (!same || same->file != b->file) g.userBundles.push_back(*b);
        return;
      }
      g.emotions.push_back(name);
    });
    std::set<std::string> seen;
    for (const auto& e : g.emotions)
      if (!seen.insert(e).second) r.error("/emotions", "'" + e + "' given twice (aliases count)");
  }

  if (root.contains("intensities")) {
    g.intensities.clear();
    r.axis(root["intensities"], "/intensities", [&](const json& v, const std::string& p) {
      if (auto d = r.number(v, p, 0.0, 1.0)) g.intensities.push_back(static_cast<float>(*d));
    });
    std::set<float> seen;
    for (float f : g.intensities)
      if (!seen.insert(f).second) r.error("/intensities", "intensity " + num(f) + " given twice");
  }

  if (root.contains("autonomic")) {
    r.axis(root["autonomic"], "/autonomic", [&](const json& v, const std::string& p) {
      Autonomic a;
      if (v.is_string()) {
        const std::string s = lower(v.get<std::string>());
        const auto mode = parse_ans_mode(s);
        if (!mode) {
          r.error(p, "'" + v.get<std::string>() +
                         "' is not consistent, inconsistent or none (or an object with tones)");
          return;
        }
        a.mode = *mode;
        a.name = ans_mode_name(*mode);
      } else if (v.is_object()) {
        r.only(v, p, {"name", "sympathetic", "parasympathetic"});
        a.mode = std::nullopt;
        std::optional<double> s, q;
        if (v.contains("sympathetic")) s = r.number(v["sympathetic"], p + "/sympathetic", 0, 100);
        else r.error(p + "/sympathetic", "required (0..100)");
        if (v.contains("parasympathetic")) q = r.number(v["parasympathetic"], p + "/parasympathetic", 0, 100);
        else r.error(p + "/parasympathetic", "required (0..100)");
        if (!s || !q) return;
        a.sympathetic = static_cast<float>(*s);
        a.parasympathetic = static_cast<float>(*q);
        a.name = "S" + num(*s) + "-P" + num(*q);
        if (v.contains("name"))
          if (auto n = r.string(v["name"], p + "/name")) a.name = *n;
      } else {
        r.error(p, "wants \"consistent\", \"inconsistent\", \"none\" or {sympathetic, parasympathetic}");
        return;
      }
      g.autonomic.push_back(a);
    });
    unique_names(r, g.autonomic, "/autonomic");
  }
  if (g.autonomic.empty()) g.autonomic.push_back({"consistent", AnsMode::Consistent, 0, 0});

  if (root.contains("identities")) {
    r.axis(root["identities"], "/identities", [&](const json& v, const std::string& p) {
      if (v.is_string() && v.get<std::string>() == "mean") {
        g.identities.push_back({"mean", Identity::Kind::Mean, 0, 1.0f, {}, -1.0f});
        return;
      }
      if (!v.is_object()) {
        r.error(p, "wants \"mean\" or an object (seed, random, weights, melanin)");
        return;
      }
      r.only(v, p, {"name", "seed", "random", "sigma", "weights", "melanin"});
      Identity id;
      float melanin = -1.0f;
      if (v.contains("melanin"))
        if (auto d = r.number(v["melanin"], p + "/melanin", 0, 1)) melanin = static_cast<float>(*d);
      float sigma = 1.0f;
      if (v.contains("sigma"))
        if (auto d = r.number(v["sigma"], p + "/sigma", 0, 10)) sigma = static_cast<float>(*d);
      std::optional<std::string> name;
      if (v.contains("name")) name = r.string(v["name"], p + "/name");
      const int kinds = int(v.contains("seed")) + int(v.contains("weights"));
      if (kinds > 1) {
        r.error(p, "give seed (random) or weights (named), not both");
        return;
      }
      if (v.contains("random")) {
        // {"random": n, "seed": first}: n seeded random identities, seeds first .. first+n-1.
        auto n = r.integer(v["random"], p + "/random");
        std::uint64_t first = 1;
        if (v.contains("seed"))
          if (auto s = r.integer(v["seed"], p + "/seed")) first = *s;
        if (v.contains("weights")) r.error(p + "/weights", "not with random");
        if (name) r.error(p + "/name", "random identities are named r<seed>");
        if (!n || *n == 0 || *n > kMaxAxisValues) {
          if (n) r.error(p + "/random", "wants 1 .. " + std::to_string(kMaxAxisValues));
          return;
        }
        for (std::uint64_t k = 0; k < *n; ++k)
          g.identities.push_back({"r" + std::to_string(first + k), Identity::Kind::Random,
                                  first + k, sigma, {}, melanin});
        return;
      }
      id.melanin = melanin;
      id.sigma = sigma;
      if (v.contains("seed")) {
        auto s = r.integer(v["seed"], p + "/seed");
        if (!s) return;
        id.kind = Identity::Kind::Random;
        id.seed = *s;
        id.name = name ? *name : "r" + std::to_string(*s);
      } else if (v.contains("weights")) {
        const json& w = v["weights"];
        if (!w.is_array() || w.size() > kMaxIdentityWeights) {
          r.error(p + "/weights", "wants an array of at most " + std::to_string(kMaxIdentityWeights) + " numbers");
          return;
        }
        for (std::size_t i = 0; i < w.size(); ++i)
          if (auto d = r.number(w[i], p + "/weights/" + std::to_string(i), -10, 10))
            id.weights.push_back(static_cast<float>(*d));
        if (!name) {
          r.error(p + "/name", "named identities (weights) need a name");
          return;
        }
        id.kind = Identity::Kind::Weights;
        id.name = *name;
      } else {
        id.kind = Identity::Kind::Mean;
        id.name = name ? *name : (melanin >= 0 ? "mean-m" + num(melanin) : "mean");
      }
      g.identities.push_back(id);
    });
    unique_names(r, g.identities, "/identities");
  }
  if (g.identities.empty()) g.identities.push_back({"mean", Identity::Kind::Mean, 0, 1.0f, {}, -1.0f});

  if (root.contains("views")) {
    r.axis(root["views"], "/views", [&](const json& v, const std::string& p) {
      View view;
      if (v.is_string()) {
        const std::string s = v.get<std::string>();
        // The renderer's presets, at camera_preset's own angles (0.61 and 1.5708 rad), so a
        // preset view here frames the face exactly as vagus-render --view does.
        if (s == "front") view = {"front", 0.0f, 0.0f, 1.0f};
        else if (s == "three-quarter") view = {"three-quarter", glm::degrees(0.61f), 0.0f, 1.0f};
        else if (s == "profile") view = {"profile", glm::degrees(1.5708f), 0.0f, 1.0f};
        else {
          r.error(p, "'" + s + "' is not front, three-quarter or profile (or {name, yaw, pitch, zoom})");
          return;
        }
      } else if (v.is_object()) {
        r.only(v, p, {"name", "yaw", "pitch", "zoom"});
        if (auto n = v.contains("name") ? r.string(v["name"], p + "/name") : std::nullopt) view.name = *n;
        else if (!v.contains("name")) r.error(p + "/name", "required");
        if (v.contains("yaw"))
          if (auto d = r.number(v["yaw"], p + "/yaw", -180, 180)) view.yawDegrees = static_cast<float>(*d);
        if (v.contains("pitch"))
          if (auto d = r.number(v["pitch"], p + "/pitch", -80, 80)) view.pitchDegrees = static_cast<float>(*d);
        if (v.contains("zoom"))
          if (auto d = r.number(v["zoom"], p + "/zoom", 0.1, 20)) view.zoom = static_cast<float>(*d);
        if (view.name.empty()) return;
      } else {
        r.error(p, "wants a preset name or {name, yaw, pitch, zoom}");
        return;
      }
      g.views.push_back(view);
    });
    unique_names(r, g.views, "/views");
  }
  if (g.views.empty()) g.views.push_back({"front", 0.0f, 0.0f, 1.0f});

  if (root.contains("lights")) {
    r.axis(root["lights"], "/lights", [&](const json& v, const std::string& p) {
      Light l;
      if (v.is_number()) {
        auto d = r.number(v, p, 0.001, 1e6);
        if (!d) return;
        l.luminance = static_cast<float>(*d);
        l.name = "L" + num(*d);
      } else if (v.is_object()) {
        r.only(v, p, {"name", "luminance", "exposure", "keyIntensity", "sceneExposure", "preset"});
        if (v.contains("luminance"))
          if (auto d = r.number(v["luminance"], p + "/luminance", 0.001, 1e6)) l.luminance = static_cast<float>(*d);
        if (v.contains("exposure"))
          if (auto d = r.number(v["exposure"], p + "/exposure", 0.01, 100)) l.exposure = static_cast<float>(*d);
        if (v.contains("keyIntensity"))
          if (auto d = r.number(v["keyIntensity"], p + "/keyIntensity", 0.01, 100)) l.keyIntensity = static_cast<float>(*d);
        if (v.contains("sceneExposure"))
          if (auto b = r.boolean(v["sceneExposure"], p + "/sceneExposure")) l.sceneExposure = *b;
        if (v.contains("preset"))
          if (auto n = r.string(v["preset"], p + "/preset"))
            if (!parse_light_preset(*n, l.preset)) r.error(p + "/preset", "'" + *n + "' is not studio or even");
        l.name = "L" + num(l.luminance) + (l.preset == LightPreset::Studio ? "" : std::string("-") + light_preset_name(l.preset));
        if (v.contains("name"))
          if (auto n = r.string(v["name"], p + "/name")) l.name = *n;
      } else {
        r.error(p, "wants a luminance (cd/m2) or {name, luminance, exposure, keyIntensity, sceneExposure, preset}");
        return;
      }
      g.lights.push_back(l);
    });
    unique_names(r, g.lights, "/lights");
  }
  if (g.lights.empty()) g.lights.push_back({"L100", kDefaultLuminance, 0.0f, 0.0f, false});

  if (root.contains("hair")) {
    g.hair.clear();
    r.axis(root["hair"], "/hair", [&](const json& v, const std::string& p) {
      const auto name = r.string(v, p);
      if (!name) return;
      HairStyle style;
      if (!parse_hair_style(*name, style)) {
        r.error(p, "'" + *name + "' is not short or none");
        return;
      }
      if (std::find(g.hair.begin(), g.hair.end(), style) != g.hair.end())
        r.error(p, "hair '" + *name + "' given twice");
      else
        g.hair.push_back(style);
    });
  }

  if (root.contains("seed")) {
    g.seeds.clear();
    r.axis(root["seed"], "/seed", [&](const json& v, const std::string& p) {
      if (auto s = r.integer(v, p)) g.seeds.push_back(*s);
    });
    std::set<std::uint64_t> seen;
    for (auto s : g.seeds)
      if (!seen.insert(s).second) r.error("/seed", "seed " + std::to_string(s) + " given twice");
  }

  if (root.contains("output")) {
    const json& o = root["output"];
    if (!o.is_object()) {
      r.error("/output", "wants an object");
    } else {
      r.only(o, "/output",
             {"still", "video", "size", "fps", "samples", "fxaa", "crf", "character", "quality"});
      if (o.contains("still")) {
        if (o["still"].is_boolean()) g.still = o["still"].get<bool>();
        else if (auto d = r.number(o["still"], "/output/still", 0, kMaxItemTime)) g.stillTime = *d;
      }
      if (o.contains("video")) {
        if (o["video"].is_boolean() && !o["video"].get<bool>()) {
          g.video = false;
        } else if (auto d = r.number(o["video"], "/output/video", 0.001, kMaxItemTime)) {
          g.video = true;
          g.videoDuration = *d;
        }
      }
      if (o.contains("size")) {
        const json& s = o["size"];
        int w = 0, h = 0;
        bool ok = false;
        if (s.is_string()) {
          char tail = 0;
          ok = std::sscanf(s.get<std::string>().c_str(), "%dx%d%c", &w, &h, &tail) == 2;
        } else if (s.is_array() && s.size() == 2 && s[0].is_number_integer() && s[1].is_number_integer()) {
          w = s[0].get<int>();
          h = s[1].get<int>();
          ok = true;
        }
        if (!ok || w < 1 || h < 1 || w > kMaxFrameWidth || h > kMaxFrameHeight)
          r.error("/output/size", "wants \"WxH\" or [W, H] within 1x1 .. " + std::to_string(kMaxFrameWidth) +
                                      "x" + std::to_string(kMaxFrameHeight));
        else {
          g.width = w;
          g.height = h;
        }
      }
      if (o.contains("fps"))
        if (auto d = r.number(o["fps"], "/output/fps", 1, 240)) g.frameRate = *d;
      if (o.contains("samples"))
        if (auto d = r.number(o["samples"], "/output/samples", 0, 16)) g.samples = static_cast<int>(*d);
      if (o.contains("fxaa"))
        if (auto b = r.boolean(o["fxaa"], "/output/fxaa")) g.fxaa = *b;
      if (o.contains("quality"))
        if (auto s = r.string(o["quality"], "/output/quality"); s && !parse_quality(*s, g.quality))
          r.error("/output/quality", "wants \"live\" or \"still\"");
      if (o.contains("crf"))
        if (auto d = r.number(o["crf"], "/output/crf", 0, 51)) g.crf = static_cast<int>(*d);
      if (o.contains("character"))
        if (auto s = r.string(o["character"], "/output/character")) g.character = *s;
    }
  }
  if (!g.still && !g.video) r.error("/output", "neither a still nor a video: nothing to render");
  if (g.video && (g.width % 2 || g.height % 2))
    r.error("/output/size", "video (yuv420p) needs an even width and height");

  if (root.contains("performance")) {
    const json& p = root["performance"];
    if (!p.is_object()) {
      r.error("/performance", "wants an object");
    } else {
      r.only(p, "/performance", {"attack", "blinks", "gaze"});
      if (p.contains("attack"))
        if (auto d = r.number(p["attack"], "/performance/attack", 0.01, 60)) g.attack = *d;
      if (p.contains("blinks"))
        if (auto b = r.boolean(p["blinks"], "/performance/blinks")) g.blinks = *b;
      if (p.contains("gaze")) {
        if (p["gaze"].is_string()) g.gaze = p["gaze"].get<std::string>();
        else r.error("/performance/gaze", "wants a target name (\"\" leaves the gaze alone)");
      }
    }
  }
  if (!g.blinks && g.gaze.empty())
    r.error("/performance", "blinks off needs a gaze target (the gazeShift carries vg:blinkRate)");

  if (errors.empty()) {
    const std::uint64_t n = item_count(g);
    if (n > kMaxGridItems)
      r.error("", (n == UINT64_MAX ? std::string("over 2^64") : std::to_string(n)) + " items: more than " +
                      std::to_string(kMaxGridItems) + " (split the grid)");
  }
  if (errors.empty()) result.grid = std::move(g);
  return result;
}

GridReadResult load_grid(const std::filesystem::path& file) {
  GridReadResult result;
  std::error_code ec;
  const auto size = fs::file_size(file, ec);
  if (ec) {
    result.errors.push_back(file.string() + ": cannot read: " + ec.message());
    return result;
  }
  if (size > kMaxGridFileBytes) {
    result.errors.push_back(file.string() + ": larger than " + std::to_string(kMaxGridFileBytes) + " bytes");
    return result;
  }
  std::ifstream in(file, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  if (!in && !in.eof()) {
    result.errors.push_back(file.string() + ": cannot read");
    return result;
  }
  return parse_grid(ss.str(), file.string());
}

}  // namespace vagus::grid
