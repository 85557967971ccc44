// Key-frame clips (the paper's key-frame tool and "animation curve"), and recording a live
// performance back into a clip.
//
//   vagus::ClipLibrary clips = vagus::ClipLibrary::with_builtin();  // data/clips/
//   std::string reason;
//   const vagus::Clip* clip = clips.find("surprised_look", &reason);
//   if (!clip) warn(CANNOT_CREATE_BEHAVIOR, reason);
//   vagus::ClipSample s = clip->sample(t_local * speed, amount);     // vg:animation
//
//   vagus::ClipRecorder recorder;                 // a performance, FaceState by FaceState
//   for (const FaceState& f : frames) recorder.add(f);
//   std::string json = vagus::write_clip(recorder.finish("take1"));
//
// File format "vagus-clip" version 2 (docs/EXPRESSIONS.md; version 1, without eye tracks, is
// still read). Units in the file: AU 0..1, tones 0..100, effectors 0..1, head and eye angles
// in DEGREES, lid closure 0..1, gaze positions in metres in character space; times in seconds
// from the clip's start. ClipSample carries FaceState units (angles in radians). Pure data and functions: no clock, no GL.
#pragma once

#include <array>
#include <cstddef>
#include <deque>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vagus/expressions.h"
#include "vagus/face_state.h"
#include "vagus/limits.h"

namespace vagus {

inline constexpr const char* kClipFormat = "vagus-clip";
inline constexpr int kClipVersion = 2;        // written; eye tracks are new in 2
inline constexpr int kOldestClipVersion = 1;  // oldest read
inline constexpr std::size_t kMaxClipTracks = 512;       // more: the file is refused
inline constexpr std::size_t kMaxKeysPerTrack = 100000;  // more: the file is refused

// How the segment that LEAVES a key is interpolated.
enum class Interpolation { Step, Linear, Bezier };
const char* interpolation_name(Interpolation i);  // "step", "linear", "bezier"

// A Bezier handle relative to its key, as in common animation tools: (dt seconds, dv value
// units). The out handle of key k and the in handle of key k+1 are the inner control points
// of the cubic between them: P1 = key_k + out, P2 = key_k+1 + in. out.dt >= 0, in.dt <= 0;
// a handle longer than its segment is shortened to the segment (keeping its slope) so that
// time stays monotonic. Absent handles are flat with a third of the segment (ease in/out).
struct BezierHandle {
  double dt = 0.0;
  double dv = 0.0;
};

struct ClipKey {
  double time = 0.0;
  float value = 0.0f;
  Interpolation interpolation = Interpolation::Linear;
  std::optional<BezierHandle> in, out;
};

enum class TrackKind { ActionUnit, Tone, Effector, Head, Eye };
enum class Tone { Sympathetic, Parasympathetic };
enum class HeadAxis { Yaw, Pitch, Roll };
enum class EyeAxis { Yaw, Pitch, Lid };  // Fick angles in the head frame; lid closure 0..1

// Where an eye track's value goes in ClipSample::eyes (Side::Right: the right eye, else left).
inline EyeChannel eye_channel(Side eye, EyeAxis axis) {
  return static_cast<EyeChannel>((eye == Side::Right ? 3 : 0) + static_cast<int>(axis));
}

// One animated scalar.
struct ClipTrack {
  TrackKind kind = TrackKind::ActionUnit;
  int au = 0;                        // ActionUnit
  Side side = Side::Both;            // ActionUnit
  Tone tone = Tone::Sympathetic;     // Tone
  Effector effector = Effector::SkinTone;  // Effector
  HeadAxis axis = HeadAxis::Yaw;     // Head
  Side eye = Side::Left;             // Eye: Left or Right
  EyeAxis eyeAxis = EyeAxis::Yaw;    // Eye
  std::vector<ClipKey> keys;         // time strictly increasing, at least one

  // The track's value at clip time t (held before the first key and after the last).
  float value_at(double t) const;
};

// Gaze keys: a named target (vg:target / the scheduler's names) or a point; the gaze holds a
// key until the next one (step) or, between two point keys, moves linearly when the first
// says so.
struct GazeKey {
  double time = 0.0;
  std::string target;                // named target; empty when `position` is used
  std::optional<Vec3f> position;     // character space, metres
  Interpolation interpolation = Interpolation::Step;  // Step or Linear
};

struct ActionUnitValue {
  int au = 0;
  Side side = Side::Both;
  float value = 0.0f;  // 0..1
};

struct GazeSample {
  std::string target;              // named target, or empty
  std::optional<Vec3f> position;   // point, when the key is a point
};

// What a clip contributes at one instant; only the channels the clip animates are set.
struct ClipSample {
  std::vector<ActionUnitValue> actionUnits;      // one per AU track, in track order
  std::optional<float> sympathetic, parasympathetic;            // 0..100
  std::array<float, kEffectorCount> effectors{kUnset, kUnset, kUnset, kUnset, kUnset};
  std::optional<float> headYaw, headPitch, headRoll;            // radians
  std::optional<GazeSample> gaze;
  // Eye tracks, indexed by EyeChannel: angles in radians, lids 0..1; kUnset where not animated.
  std::array<float, kEyeChannelCount> eyes{kUnset, kUnset, kUnset, kUnset, kUnset, kUnset};

  static constexpr float kUnset = std::numeric_limits<float>::quiet_NaN();  // effector not animated
};

struct Clip {
  std::string name;
  std::string description;
  std::vector<ClipTrack> tracks;
  std::vector<GazeKey> gaze;       // empty: the clip does not move the gaze
  std::string file;

  double duration() const;         // time of the last key of any track (0 when none)

  // Contributions at clip time t (seconds from the clip's start; the caller applies speed).
  // `amount` (0..1, clamped) scales AUs, tones and head angles, and effectors about their
  // neutral value (skin tone, pupil and sclera 0.5; sweat and tear line 0). Gaze and eye
  // tracks (a record of where the eyes were) are not scaled. Values are clamped to their
  // channel's range.
  ClipSample sample(double t, float amount = 1.0f) const;
};

// Neutral value of an effector (what amount = 0 gives).
float effector_neutral(Effector e);

struct ClipReadResult {
  std::optional<Clip> clip;          // absent when the file cannot be used
  std::vector<DataIssue> issues;     // errors, and warnings (unknown fields) when usable
};

ClipReadResult read_clip(std::string_view text, const std::string& file = "");
ClipReadResult load_clip(const std::filesystem::path& file);
// JSON text of the clip, indented, every number written so that it reads back bit-exact.
std::string write_clip(const Clip& clip);

// Clips by name from a sequence of directories; the precedence of ExpressionLibrary (a
// later directory wins, first file in name order wins inside one directory).
class ClipLibrary {
 public:
  ClipLibrary() = default;
  static ClipLibrary with_builtin();  // data_directory()/clips
  std::size_t add_directory(const std::filesystem::path& dir);
  void add(Clip clip);

  // nullptr when unknown, with a reason fit for CANNOT_CREATE_BEHAVIOR in `reason`.
  const Clip* find(std::string_view name, std::string* reason = nullptr) const;
  std::vector<std::string> names() const;
  const std::vector<DataIssue>& issues() const { return issues_; }

 private:
  // A deque: adding a clip never moves the others, so the Clip* of scheduled vg:animation
  // behaviours stay valid (a replaced clip is kept for them too).
  std::deque<Clip> clips_;
  std::map<std::string, std::size_t, std::less<>> index_;
  std::map<std::string, std::string, std::less<>> failed_;  // file stem -> first error
  std::vector<DataIssue> issues_;
};

// ---- vg:animation ----

// Speeds outside kMinAnimationSpeed..kMaxAnimationSpeed (vagus/limits.h) are clamped, with a
// warning.

// What a vg:animation behaviour asks for, once checked against a library.
struct AnimationRequest {
  const Clip* clip = nullptr;  // never null in a returned request
  double speed = 1.0;          // clip seconds per timeline second
  float amount = 1.0f;         // 0..1
  // Timeline seconds from the behaviour's start to the clip's last key (duration / speed):
  // the natural length of the behaviour when its timing leaves the end open.
  double duration = 0.0;
  // Clip time at `elapsed` timeline seconds after the behaviour's start.
  double clip_time(double elapsed) const { return elapsed * speed; }
};

// Reads vg:animation name="clip" speed="1" amount="1". An unknown or unreadable clip gives
// nullopt with a CANNOT_CREATE_BEHAVIOR warning carrying ClipLibrary::find's reason; speed
// outside kMinAnimationSpeed..kMaxAnimationSpeed and amount outside 0..1 are clamped, and
// malformed numbers fall back to 1, each with a PARSING_FAILURE warning.
std::optional<AnimationRequest> resolve_animation(const bml::Behaviour& animation,
                                                  const ClipLibrary& library,
                                                  std::vector<bml::Warning>& warnings);

// ---- Recording ----

struct RecorderOptions {
  // A reduced track replays every recorded sample within these tolerances.
  float actionUnitTolerance = 0.005f;  // AU units (0..1)
  float toneTolerance = 0.5f;          // tone units (0..100)
  float effectorTolerance = 0.005f;    // 0..1
  float headToleranceDegrees = 0.1f;
  float gazeToleranceMetres = 0.002f;
  float eyeToleranceDegrees = 0.05f;   // eye yaw and pitch
  float lidTolerance = 0.005f;         // lid closure (0..1)
  // Channels whose value never leaves its rest value by more than the tolerance are not
  // written (an AU that stayed 0, a head that never moved). `eyes`: the eye angles and lids
  // as tracks, so that a replay shows the recorded saccades, drift and blinks themselves
  // rather than the replaying oculomotor system's own.
  bool actionUnits = true, tones = true, effectors = true, head = true, gaze = true, eyes = true;
};

// Turns the FaceState sequence the realizer produced into a clip with linear keys. Times are
// made relative to the first state. Redundant keys are removed greedily: a key is dropped
// when the line between its neighbours stays within tolerance of every sample it spans, so
// the clip replays every recorded frame within tolerance (and is exact at kept keys).
class ClipRecorder {
 public:
  explicit ClipRecorder(RecorderOptions options = {});
  // States must come in non-decreasing time; a state not later than the previous one
  // replaces it (same instant, newer value).
  void add(const FaceState& state);
  std::size_t frames() const { return times_.size(); }
  Clip finish(const std::string& name) const;

 private:
  // Only the channels a clip can hold, not whole states (textures, identity).
  struct RecordedState {
    ActionUnits actionUnits;
    float sympathetic = 0.0f, parasympathetic = 0.0f;
    Effectors effectors;
    HeadPose head;
    Vec3f gaze;
    EyeState leftEye, rightEye;
  };
  RecorderOptions options_;
  std::vector<double> times_;
  std::vector<RecordedState> frames_;
};

// Greedy linear key reduction used by ClipRecorder, exposed for tools and tests: indices of
// the kept samples of `values` (dims floats per sample) so that linear interpolation between
// kept samples is within `tolerance[d]` of every sample. First and last are always kept.
std::vector<std::size_t> reduce_linear_keys(const std::vector<double>& times,
                                            const std::vector<float>& values, std::size_t dims,
                                            const std::vector<float>& tolerance);

}  // namespace vagus
