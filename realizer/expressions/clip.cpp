// Key-frame clips: the "vagus-clip" format (reader, writer), curve evaluation and the library.
#include "vagus/clip.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>
#include <sstream>

#include "json_support.h"

namespace vagus {

using detail::json;
using detail::pointer_append;

namespace {

constexpr double kDegrees = 180.0 / std::numbers::pi;

// Reader limits beyond kMaxClipTracks and kMaxKeysPerTrack (clip.h). A clip is untrusted
// input (a shared recording, a file named in BML): these bound its cost before it is parsed.
// Keys of all tracks and the gaze together (about 64 bytes each in memory): 5 tracks at the
// kMaxKeysPerTrack limit, and far beyond a recorded minute at 60 fps on 100 tracks.
constexpr std::size_t kMaxClipKeys = 500000;
// JSON nesting: the format needs 5 levels; the issue locator walks the text recursively.
constexpr int kMaxClipJsonDepth = 64;
// A gaze position coordinate, in metres (the time range is 1e6 s for the same reason).
constexpr double kMaxGazeCoordinate = 1e6;

// The deepest nesting of arrays and objects in JSON text, outside strings; stops past `limit`.
int nesting_depth(std::string_view text, int limit) {
  int depth = 0, deepest = 0;
  bool quoted = false;
  for (std::size_t i = 0; i < text.size() && deepest <= limit; ++i) {
    const char ch = text[i];
    if (quoted) {
      if (ch == '\\') ++i;
      else quoted = ch != '"';
    } else if (ch == '"') {
      quoted = true;
    } else if (ch == '[' || ch == '{') {
      deepest = std::max(deepest, ++depth);
    } else if (ch == ']' || ch == '}') {
      --depth;
    }
  }
  return deepest;
}

std::optional<Interpolation> parse_interpolation(std::string_view text) {
  const std::string s = detail::lower(text);
  if (s == "step") return Interpolation::Step;
  if (s == "linear") return Interpolation::Linear;
  if (s == "bezier") return Interpolation::Bezier;
  return std::nullopt;
}

const char* tone_name(Tone tone) {
  return tone == Tone::Sympathetic ? "sympathetic" : "parasympathetic";
}
const char* axis_name(HeadAxis axis) {
  switch (axis) {
    case HeadAxis::Pitch: return "pitch";
    case HeadAxis::Roll: return "roll";
    case HeadAxis::Yaw: break;
  }
  return "yaw";
}
const char* eye_axis_name(EyeAxis axis) {
  switch (axis) {
    case EyeAxis::Pitch: return "pitch";
    case EyeAxis::Lid: return "lid";
    case EyeAxis::Yaw: break;
  }
  return "yaw";
}
const char* kind_name(TrackKind kind) {
  switch (kind) {
    case TrackKind::Eye: return "eye";
    case TrackKind::Tone: return "tone";
    case TrackKind::Effector: return "effector";
    case TrackKind::Head: return "head";
    case TrackKind::ActionUnit: break;
  }
  return "au";
}

// Value range of a track in file units.
std::pair<double, double> value_range(const ClipTrack& track) {
  switch (track.kind) {
    case TrackKind::Tone: return {0.0, 100.0};
    case TrackKind::Head: return {-180.0, 180.0};
    case TrackKind::Eye:
      if (track.eyeAxis != EyeAxis::Lid) return {-90.0, 90.0};
      break;
    case TrackKind::ActionUnit:
    case TrackKind::Effector: break;
  }
  return {0.0, 1.0};
}

// Cubic Bezier between keys a and b; t inside [a.time, b.time].
double bezier(const ClipKey& a, const ClipKey& b, double t) {
  const double span = b.time - a.time;
  BezierHandle out = a.out.value_or(BezierHandle{span / 3.0, 0.0});
  BezierHandle in = b.in.value_or(BezierHandle{-span / 3.0, 0.0});
  // A handle reaching past its segment is shortened along its own direction so that the
  // curve's time stays monotonic (what animation tools do).
  if (out.dt > span) {
    out.dv *= span / out.dt;
    out.dt = span;
  }
  if (-in.dt > span) {
    in.dv *= span / -in.dt;
    in.dt = -span;
  }
  out.dt = std::max(out.dt, 0.0);
  in.dt = std::min(in.dt, 0.0);
  const double x0 = a.time, x1 = a.time + out.dt, x2 = b.time + in.dt, x3 = b.time;
  const double y0 = a.value, y1 = a.value + out.dv, y2 = b.value + in.dv, y3 = b.value;
  auto x_at = [&](double s) {
    const double r = 1.0 - s;
    return r * r * r * x0 + 3.0 * r * r * s * x1 + 3.0 * r * s * s * x2 + s * s * s * x3;
  };
  // x(s) is monotonic on [0, 1]: bisection is safe; Newton steps speed it up where the
  // derivative is healthy. 1e-12 of the segment is far below a float's resolution.
  double lo = 0.0, hi = 1.0, s = span > 0.0 ? (t - x0) / span : 0.0;
  s = std::clamp(s, 0.0, 1.0);
  for (int i = 0; i < 64; ++i) {
    const double x = x_at(s) - t;
    if (std::abs(x) <= 1e-12 * std::max(span, 1e-9)) break;
    if (x > 0.0) hi = s; else lo = s;
    const double r = 1.0 - s;
    const double dx = 3.0 * r * r * (x1 - x0) + 6.0 * r * s * (x2 - x1) + 3.0 * s * s * (x3 - x2);
    double next = dx > 1e-12 ? s - x / dx : 0.5 * (lo + hi);
    if (next <= lo || next >= hi) next = 0.5 * (lo + hi);
    s = next;
  }
  const double r = 1.0 - s;
  return r * r * r * y0 + 3.0 * r * r * s * y1 + 3.0 * r * s * s * y2 + s * s * s * y3;
}

json handle_json(const BezierHandle& h) { return json{{"dt", h.dt}, {"dv", h.dv}}; }

}  // namespace

const char* interpolation_name(Interpolation i) {
  switch (i) {
    case Interpolation::Step: return "step";
    case Interpolation::Bezier: return "bezier";
    case Interpolation::Linear: break;
  }
  return "linear";
}

float effector_neutral(Effector e) {
  switch (e) {
    case Effector::SkinTone:
    case Effector::Pupil:
    case Effector::ScleraRedness: return 0.5f;
    case Effector::Sweat:
    case Effector::TearLine: break;
  }
  return 0.0f;
}

float ClipTrack::value_at(double t) const {
  if (keys.empty()) return 0.0f;
  if (t <= keys.front().time) return keys.front().value;
  if (t >= keys.back().time) return keys.back().value;
  // First key strictly after t; the segment is [k - 1, k].
  const auto it = std::upper_bound(keys.begin(), keys.end(), t,
                                   [](double x, const ClipKey& k) { return x < k.time; });
  const ClipKey& b = *it;
  const ClipKey& a = *(it - 1);
  switch (a.interpolation) {
    case Interpolation::Step: return a.value;
    case Interpolation::Linear: {
      const double u = (t - a.time) / (b.time - a.time);
      return static_cast<float>(a.value + (static_cast<double>(b.value) - a.value) * u);
    }
    case Interpolation::Bezier: return static_cast<float>(bezier(a, b, t));
  }
  return a.value;
}

double Clip::duration() const {
  double d = 0.0;
  for (const auto& track : tracks) {
    if (!track.keys.empty()) d = std::max(d, track.keys.back().time);
  }
  if (!gaze.empty()) d = std::max(d, gaze.back().time);
  return d;
}

ClipSample Clip::sample(double t, float amount) const {
  amount = std::clamp(amount, 0.0f, 1.0f);
  ClipSample out;
  out.actionUnits.reserve(tracks.size());
  for (const auto& track : tracks) {
    const float v = track.value_at(t);
    switch (track.kind) {
      case TrackKind::ActionUnit:
        out.actionUnits.push_back({track.au, track.side, std::clamp(v * amount, 0.0f, 1.0f)});
        break;
      case TrackKind::Tone: {
        const float tone = std::clamp(v * amount, 0.0f, 100.0f);
        (track.tone == Tone::Sympathetic ? out.sympathetic : out.parasympathetic) = tone;
        break;
      }
      case TrackKind::Effector: {
        const float n = effector_neutral(track.effector);
        out.effectors[static_cast<std::size_t>(track.effector)] =
            std::clamp(n + amount * (v - n), 0.0f, 1.0f);
        break;
      }
      case TrackKind::Head: {
        const float rad = static_cast<float>(v / kDegrees) * amount;
        (track.axis == HeadAxis::Yaw     ? out.headYaw
         : track.axis == HeadAxis::Pitch ? out.headPitch
                                         : out.headRoll) = rad;
        break;
      }
      case TrackKind::Eye:
        out.eyes[static_cast<std::size_t>(eye_channel(track.eye, track.eyeAxis))] =
            track.eyeAxis == EyeAxis::Lid ? std::clamp(v, 0.0f, 1.0f)
                                          : static_cast<float>(v / kDegrees);
        break;
    }
  }
  if (!gaze.empty()) {
    auto it = std::upper_bound(gaze.begin(), gaze.end(), t,
                               [](double x, const GazeKey& k) { return x < k.time; });
    const GazeKey& a = it == gaze.begin() ? gaze.front() : *(it - 1);
    GazeSample g;
    g.target = a.target;
    g.position = a.position;
    if (it != gaze.begin() && it != gaze.end() && a.interpolation == Interpolation::Linear &&
        a.position && it->position) {
      const float u = static_cast<float>((t - a.time) / (it->time - a.time));
      const Vec3f& p = *a.position;
      const Vec3f& q = *it->position;
      g.position = Vec3f{p.x + (q.x - p.x) * u, p.y + (q.y - p.y) * u, p.z + (q.z - p.z) * u};
    }
    out.gaze = std::move(g);
  }
  return out;
}

// ---- Reading ----

namespace {

bool parse_handle(detail::JsonContext& ctx, const json& key, const std::string& pointer,
                  std::string_view name, std::optional<BezierHandle>& out) {
  const json* h = ctx.member(key, pointer, name, false);
  if (h == nullptr) return true;
  const std::string where = pointer_append(pointer, name);
  if (!ctx.is_object(*h, where)) return false;
  ctx.unknown_fields(*h, where, {"dt", "dv"});
  const double lo = name == "in" ? -1e6 : 0.0, hi = name == "in" ? 0.0 : 1e6;
  const auto dt = ctx.number(*h, where, "dt", true, lo, hi);
  const auto dv = ctx.number(*h, where, "dv", true, -1e6, 1e6);
  if (!dt || !dv) return false;
  out = BezierHandle{*dt, *dv};
  return true;
}

void parse_track(detail::JsonContext& ctx, const json& object, const std::string& where,
                 int version, Clip& clip, std::size_t& keysLeft) {
  if (!ctx.is_object(object, where)) return;
  ctx.unknown_fields(object, where, {"type", "au", "side", "tone", "effector", "axis", "eye",
                                     "interpolation", "keys", "note"});
  ClipTrack track;
  const auto type = ctx.string(object, where, "type", true);
  if (!type) return;
  const std::string t = detail::lower(*type);
  if (t == "au") {
    track.kind = TrackKind::ActionUnit;
    const auto au = ctx.number(object, where, "au", true, 1, kMaxActionUnit);
    if (au && std::floor(*au) != *au) ctx.error(pointer_append(where, "au"), "AU number must be an integer");
    if (au) track.au = static_cast<int>(*au);
    track.side = ctx.side(object, where, "side").value_or(Side::Both);
  } else if (t == "tone") {
    track.kind = TrackKind::Tone;
    if (const auto tone = ctx.string(object, where, "tone", true)) {
      const std::string s = detail::lower(*tone);
      if (s == "sympathetic") track.tone = Tone::Sympathetic;
      else if (s == "parasympathetic") track.tone = Tone::Parasympathetic;
      else ctx.error(pointer_append(where, "tone"), "tone \"" + *tone + "\" is not sympathetic or parasympathetic");
    }
  } else if (t == "effector") {
    track.kind = TrackKind::Effector;
    if (const auto name = ctx.string(object, where, "effector", true)) {
      const auto it = std::find_if(kEffectorNames.begin(), kEffectorNames.end(),
                                   [&](const char* n) { return *name == n; });
      if (it == kEffectorNames.end()) {
        ctx.error(pointer_append(where, "effector"),
                  "effector \"" + *name + "\" is not skinTone, pupil, scleraRedness, sweat or tearLine");
      } else {
        track.effector = static_cast<Effector>(it - kEffectorNames.begin());
      }
    }
  } else if (t == "head") {
    track.kind = TrackKind::Head;
    if (const auto axis = ctx.string(object, where, "axis", true)) {
      const std::string s = detail::lower(*axis);
      if (s == "yaw") track.axis = HeadAxis::Yaw;
      else if (s == "pitch") track.axis = HeadAxis::Pitch;
      else if (s == "roll") track.axis = HeadAxis::Roll;
      else ctx.error(pointer_append(where, "axis"), "axis \"" + *axis + "\" is not yaw, pitch or roll");
    }
  } else if (t == "eye" && version >= 2) {
    track.kind = TrackKind::Eye;
    if (const auto eye = ctx.string(object, where, "eye", true)) {
      const std::string s = detail::lower(*eye);
      if (s == "left") track.eye = Side::Left;
      else if (s == "right") track.eye = Side::Right;
      else ctx.error(pointer_append(where, "eye"), "eye \"" + *eye + "\" is not left or right");
    }
    if (const auto axis = ctx.string(object, where, "axis", true)) {
      const std::string s = detail::lower(*axis);
      if (s == "yaw") track.eyeAxis = EyeAxis::Yaw;
      else if (s == "pitch") track.eyeAxis = EyeAxis::Pitch;
      else if (s == "lid") track.eyeAxis = EyeAxis::Lid;
      else ctx.error(pointer_append(where, "axis"), "eye axis \"" + *axis + "\" is not yaw, pitch or lid");
    }
  } else if (t == "eye") {
    ctx.error(pointer_append(where, "type"), "eye tracks need \"version\": 2");
    return;
  } else {
    ctx.error(pointer_append(where, "type"),
              "track type \"" + *type + "\" is not au, tone, effector, head or eye (gaze goes in /gaze)");
    return;
  }
  Interpolation fallback = Interpolation::Linear;
  if (const auto i = ctx.string(object, where, "interpolation", false)) {
    if (const auto p = parse_interpolation(*i)) fallback = *p;
    else ctx.error(pointer_append(where, "interpolation"), "interpolation \"" + *i + "\" is not step, linear or bezier");
  }
  const json* keys = ctx.member(object, where, "keys", true);
  const std::string kwhere = pointer_append(where, "keys");
  if (keys == nullptr) return;
  if (!keys->is_array() || keys->empty()) {
    ctx.error(kwhere, "expected a non-empty array of keys");
    return;
  }
  if (keys->size() > kMaxKeysPerTrack) {
    ctx.error(kwhere, std::to_string(keys->size()) + " keys exceed kMaxKeysPerTrack (" +
                          std::to_string(kMaxKeysPerTrack) + ")");
    return;
  }
  if (keys->size() > keysLeft) {
    ctx.error(kwhere, "the clip's keys exceed kMaxClipKeys (" + std::to_string(kMaxClipKeys) + ") in all");
    return;
  }
  keysLeft -= keys->size();
  track.keys.reserve(keys->size());
  const auto [lo, hi] = value_range(track);
  for (std::size_t k = 0; k < keys->size(); ++k) {
    const std::string e = pointer_append(kwhere, k);
    const json& key = (*keys)[k];
    if (!ctx.is_object(key, e)) continue;
    ctx.unknown_fields(key, e, {"time", "value", "interpolation", "in", "out"});
    ClipKey ck;
    const auto time = ctx.number(key, e, "time", true, 0.0, 1e6);
    const auto value = ctx.number(key, e, "value", true, lo, hi);
    ck.interpolation = fallback;
    if (const auto i = ctx.string(key, e, "interpolation", false)) {
      if (const auto p = parse_interpolation(*i)) ck.interpolation = *p;
      else ctx.error(pointer_append(e, "interpolation"), "interpolation \"" + *i + "\" is not step, linear or bezier");
    }
    parse_handle(ctx, key, e, "in", ck.in);
    parse_handle(ctx, key, e, "out", ck.out);
    if (!time || !value) continue;
    ck.time = *time;
    ck.value = static_cast<float>(*value);
    if (!track.keys.empty() && ck.time <= track.keys.back().time) {
      std::ostringstream msg;
      msg << "time " << ck.time << " is not after the previous key's " << track.keys.back().time;
      ctx.error(pointer_append(e, "time"), msg.str());
      continue;
    }
    // Handles only shape Bezier segments: one that nothing uses is probably a mistake.
    const bool lastKey = k + 1 == keys->size();
    if (ck.out && (ck.interpolation != Interpolation::Bezier || lastKey)) {
      ctx.warn(pointer_append(e, "out"), "out handle unused: no Bezier segment leaves this key");
    }
    if (ck.in && (track.keys.empty() || track.keys.back().interpolation != Interpolation::Bezier)) {
      ctx.warn(pointer_append(e, "in"), "in handle unused: no Bezier segment enters this key");
    }
    track.keys.push_back(ck);
  }
  clip.tracks.push_back(std::move(track));
}

void parse_gaze(detail::JsonContext& ctx, const json& array, Clip& clip, std::size_t& keysLeft) {
  if (!array.is_array()) {
    ctx.error("/gaze", "expected an array of gaze keys");
    return;
  }
  if (array.size() > kMaxKeysPerTrack) {
    ctx.error("/gaze", "too many gaze keys (kMaxKeysPerTrack is " + std::to_string(kMaxKeysPerTrack) + ")");
    return;
  }
  if (array.size() > keysLeft) {
    ctx.error("/gaze", "the clip's keys exceed kMaxClipKeys (" + std::to_string(kMaxClipKeys) + ") in all");
    return;
  }
  keysLeft -= array.size();
  clip.gaze.reserve(array.size());
  for (std::size_t k = 0; k < array.size(); ++k) {
    const std::string e = pointer_append("/gaze", k);
    const json& key = array[k];
    if (!ctx.is_object(key, e)) continue;
    ctx.unknown_fields(key, e, {"time", "target", "position", "interpolation"});
    GazeKey g;
    const auto time = ctx.number(key, e, "time", true, 0.0, 1e6);
    const auto target = ctx.string(key, e, "target", false);
    const json* position = ctx.member(key, e, "position", false);
    if (target.has_value() == (position != nullptr)) {
      ctx.error(e, "a gaze key needs exactly one of \"target\" (a name) or \"position\" ([x, y, z])");
      continue;
    }
    if (target) {
      if (target->empty()) ctx.error(pointer_append(e, "target"), "target name is empty");
      g.target = *target;
    } else {
      const std::string p = pointer_append(e, "position");
      // Finite and bounded before the narrowing to float.
      if (!position->is_array() || position->size() != 3 ||
          !std::all_of(position->begin(), position->end(), [](const json& v) {
            return v.is_number() && std::isfinite(v.get<double>()) && std::abs(v.get<double>()) <= kMaxGazeCoordinate;
          })) {
        ctx.error(p, "expected [x, y, z] in metres, each within +-kMaxGazeCoordinate (1e6)");
        continue;
      }
      g.position = Vec3f{(*position)[0].get<float>(), (*position)[1].get<float>(), (*position)[2].get<float>()};
    }
    if (const auto i = ctx.string(key, e, "interpolation", false)) {
      const auto parsed = parse_interpolation(*i);
      if (!parsed || *parsed == Interpolation::Bezier) {
        ctx.error(pointer_append(e, "interpolation"), "gaze interpolation \"" + *i + "\" is not step or linear");
      } else {
        g.interpolation = *parsed;
      }
    }
    if (!time) continue;
    g.time = *time;
    if (!clip.gaze.empty() && g.time <= clip.gaze.back().time) {
      std::ostringstream msg;
      msg << "time " << g.time << " is not after the previous gaze key's " << clip.gaze.back().time;
      ctx.error(pointer_append(e, "time"), msg.str());
      continue;
    }
    clip.gaze.push_back(std::move(g));
  }
}

}  // namespace

ClipReadResult read_clip(std::string_view text, const std::string& file) {
  ClipReadResult result;
  // Text from memory gets the bounds a file gets from read_text_file().
  if (text.size() > kMaxDataFileBytes) {
    result.issues.push_back({file, 1, "", std::to_string(text.size()) + " bytes exceed kMaxDataFileBytes (" +
                                              std::to_string(kMaxDataFileBytes) + ")"});
    return result;
  }
  if (nesting_depth(text, kMaxClipJsonDepth) > kMaxClipJsonDepth) {
    result.issues.push_back({file, 1, "", "JSON nested deeper than kMaxClipJsonDepth (" +
                                              std::to_string(kMaxClipJsonDepth) + ")"});
    return result;
  }
  detail::JsonContext ctx(text, file, result.issues);
  std::optional<json> root = ctx.parse();
  if (!root || !ctx.is_object(*root, "")) return result;
  int version = kClipVersion;
  if (!ctx.header(*root, kClipFormat, kClipVersion, kOldestClipVersion, &version)) return result;
  ctx.unknown_fields(*root, "", {"format", "version", "name", "description", "tracks", "gaze", "note"});
  Clip clip;
  std::size_t keysLeft = kMaxClipKeys;
  clip.file = file;
  clip.name = ctx.string(*root, "", "name", false).value_or("");
  if (clip.name.empty() && !file.empty()) clip.name = std::filesystem::path(file).stem().string();
  clip.description = ctx.string(*root, "", "description", false).value_or("");
  if (const json* tracks = ctx.member(*root, "", "tracks", false)) {
    if (!tracks->is_array()) {
      ctx.error("/tracks", "expected an array of tracks");
    } else if (tracks->size() > kMaxClipTracks) {
      ctx.error("/tracks", std::to_string(tracks->size()) + " tracks exceed kMaxClipTracks (" +
                               std::to_string(kMaxClipTracks) + ")");
    } else {
      for (std::size_t i = 0; i < tracks->size(); ++i) {
        parse_track(ctx, (*tracks)[i], pointer_append("/tracks", i), version, clip, keysLeft);
      }
    }
  }
  if (const json* gaze = ctx.member(*root, "", "gaze", false)) parse_gaze(ctx, *gaze, clip, keysLeft);
  if (!ctx.failed() && clip.tracks.empty() && clip.gaze.empty()) {
    // Legal (a recording of a still face), but worth saying.
    ctx.warn("", "the clip animates nothing (no \"tracks\", no \"gaze\")");
  }
  if (ctx.failed()) return result;
  result.clip = std::move(clip);
  return result;
}

ClipReadResult load_clip(const std::filesystem::path& file) {
  ClipReadResult result;
  const auto text = detail::read_text_file(file, result.issues);
  if (!text) return result;
  ClipReadResult parsed = read_clip(*text, file.string());
  parsed.issues.insert(parsed.issues.begin(), result.issues.begin(), result.issues.end());
  return parsed;
}

std::string write_clip(const Clip& clip) {
  json root = json::object();
  root["format"] = kClipFormat;
  root["version"] = kClipVersion;
  root["name"] = clip.name;
  if (!clip.description.empty()) root["description"] = clip.description;
  json tracks = json::array();
  for (const auto& track : clip.tracks) {
    json t = json::object();
    t["type"] = kind_name(track.kind);
    switch (track.kind) {
      case TrackKind::ActionUnit:
        t["au"] = track.au;
        t["side"] = detail::side_name(track.side);
        break;
      case TrackKind::Tone: t["tone"] = tone_name(track.tone); break;
      case TrackKind::Effector:
        t["effector"] = kEffectorNames[static_cast<std::size_t>(track.effector)];
        break;
      case TrackKind::Head: t["axis"] = axis_name(track.axis); break;
      case TrackKind::Eye:
        t["eye"] = track.eye == Side::Right ? "right" : "left";
        t["axis"] = eye_axis_name(track.eyeAxis);
        break;
    }
    json keys = json::array();
    for (const auto& key : track.keys) {
      // A float widened to double prints with enough digits to read back bit-exact.
      json k = {{"time", key.time}, {"value", static_cast<double>(key.value)}};
      k["interpolation"] = interpolation_name(key.interpolation);
      if (key.in) k["in"] = handle_json(*key.in);
      if (key.out) k["out"] = handle_json(*key.out);
      keys.push_back(std::move(k));
    }
    t["keys"] = std::move(keys);
    tracks.push_back(std::move(t));
  }
  root["tracks"] = std::move(tracks);
  if (!clip.gaze.empty()) {
    json gaze = json::array();
    for (const auto& g : clip.gaze) {
      json k = {{"time", g.time}};
      if (g.position) {
        k["position"] = {static_cast<double>(g.position->x), static_cast<double>(g.position->y),
                         static_cast<double>(g.position->z)};
      } else {
        k["target"] = g.target;
      }
      k["interpolation"] = interpolation_name(g.interpolation);
      gaze.push_back(std::move(k));
    }
    root["gaze"] = std::move(gaze);
  }
  return root.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

// ---- Library ----

ClipLibrary ClipLibrary::with_builtin() {
  ClipLibrary library;
  library.add_directory(data_directory() / "clips");
  return library;
}

void ClipLibrary::add(Clip clip) {
  const std::string key = detail::lower(clip.name);
  const std::size_t index = clips_.size();
  if (auto it = index_.find(key); it != index_.end()) {
    const Clip& old = clips_[it->second];
    issues_.push_back({clip.file, 0, "", "clip \"" + key + "\" replaces the one from " +
                                             (old.file.empty() ? std::string("code") : old.file),
                       true});
    it->second = index;
  } else {
    index_.emplace(key, index);
  }
  failed_.erase(key);
  clips_.push_back(std::move(clip));
}

std::size_t ClipLibrary::add_directory(const std::filesystem::path& dir) {
  std::size_t taken = 0;
  std::set<std::string> seen;
  for (const auto& file : detail::json_files(dir, issues_)) {
    ClipReadResult r = load_clip(file);
    const bool usable = r.clip.has_value();
    if (!usable) {
      // Remember why, so that vg:animation name="<stem>" can say what went wrong.
      const std::string stem = detail::lower(file.stem().string());
      for (const auto& issue : r.issues) {
        if (!issue.warning) {
          failed_.emplace(stem, issue.to_string());
          break;
        }
      }
    }
    issues_.insert(issues_.end(), r.issues.begin(), r.issues.end());
    if (!usable) continue;
    const std::string key = detail::lower(r.clip->name);
    if (!seen.insert(key).second) {
      issues_.push_back({file.string(), 0, "/name",
                         "clip \"" + key + "\" is already defined in this directory; file skipped"});
      continue;
    }
    add(std::move(*r.clip));
    ++taken;
  }
  return taken;
}

const Clip* ClipLibrary::find(std::string_view name, std::string* reason) const {
  const std::string key = detail::lower(name);
  if (const auto it = index_.find(key); it != index_.end()) return &clips_[it->second];
  if (reason != nullptr) {
    if (const auto f = failed_.find(key); f != failed_.end()) {
      *reason = "clip \"" + std::string(name) + "\" could not be read: " + f->second;
    } else {
      std::string known;
      for (const auto& n : names()) known += (known.empty() ? "" : ", ") + n;
      *reason = "no clip named \"" + std::string(name) + "\"" +
                (known.empty() ? std::string(" (no clips loaded)") : " (known: " + known + ")");
    }
  }
  return nullptr;
}

std::vector<std::string> ClipLibrary::names() const {
  std::vector<std::string> out;
  for (const auto& [key, index] : index_) out.push_back(key);
  return out;
}

}  // namespace vagus
