// Oculomotor system: gaze (saccades, vergence, fixational drift, microsaccades), blinks and
// head motion (paper, section 3.2.2). Models, parameters and their sources: docs/OCULOMOTOR.md.
//
//   vagus::Oculomotor eyes({.seed = 7});
//   eyes.step(t, targets, state);   // every tick, after the scheduler, before Physiology
//
// The eyes are aimed, each from its own rotation centre, at a fixation point in character
// space; they rotate in the head frame, so the head pose is accounted for and the
// vestibulo-ocular reflex (eyes counter-rotating while the head moves) needs no special case.
// Every stochastic process (blinks, microsaccades, drift, gaze aversion) draws from its own
// seeded stream and is scheduled as events in time, so the same seed and the same ticks give
// the same motion, and the blink and microsaccade statistics do not depend on the tick rate.
//
// Conventions are FaceState's (face_state.h). Head pose rotation order: the head is rolled,
// then pitched, then yawed (R = Ry(yaw) * Rx(-pitch) * Rz(-roll) in a right-handed frame with
// +X left, +Y up, +Z forward), about OculomotorOptions::headPivot. Eye yaw and pitch are Fick
// angles in the head frame (yaw about the head's vertical axis, then pitch); torsion is not
// modelled.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "vagus/channel_targets.h"
#include "vagus/face_state.h"
#include "vagus/limits.h"

namespace vagus {

// Blink rates, blinks per minute (Bentivoglio et al. 1997).
inline constexpr float kBlinkRateRest = 17.0f;
inline constexpr float kBlinkRateConversation = 26.0f;
inline constexpr float kBlinkRateReading = 4.5f;
// The highest accepted blink rate is kMaxBlinkRatePerMinute (vagus/limits.h).
// Most repetitions of one head gesture that are realised; more are clamped.
inline constexpr int kMaxHeadRepetitions = 32;

struct OculomotorOptions {
  std::uint64_t seed = 1;
  float blinkRatePerMinute = kBlinkRateRest;  // spontaneous blinks (Bentivoglio 1997)
  // Share of time the eyes stay on the gaze target; the rest is spent in gaze aversions
  // (short looks away, eyes only). 1: always on target. Clamped to 0..1.
  float fixationPercentage = 1.0f;
  float eyeSpeed = 1.0f;  // scales saccade velocity (durations divide by it); 0.25..4

  // Geometry, character space (metres). The eyes' rest position is the one given here.
  Vec3f leftEyeCentre{0.032f, 0.0f, 0.0f};
  Vec3f rightEyeCentre{-0.032f, 0.0f, 0.0f};
  Vec3f headPivot{0.0f, -0.09f, -0.08f};  // head-neck rotation centre, below and behind the eyes
  Vec3f restTarget{0.0f, 0.0f, 1.0f};      // fixated when no gaze behaviour is in force
  float nearPoint = 0.1f;                  // m; nearer targets are fixated at this distance

  // Saccades: main sequence D = D0 + d * A (Carpenter 1988; Baloh 1975).
  float saccadeLatency = 0.19f;             // s, target onset to movement (180-200 ms)
  float saccadeDurationIntercept = 0.025f;  // D0, s
  float saccadeDurationSlope = 0.0024f;     // d, s per degree
  float saccadePeakVelocityLimit = 500.0f;  // deg/s, saturation of the peak velocity
  float ocularMotorRangeYaw = 45.0f;        // deg, each side of the head's midline
  float ocularMotorRangeUp = 35.0f;         // deg
  float ocularMotorRangeDown = 45.0f;       // deg
  // A gaze target that moves further than this from where the eyes are going, within one
  // behaviour, causes a new (catch-up) saccade; smaller motion is followed directly.
  float catchUpSaccadeThreshold = 5.0f;     // deg

  // Fixation: drift and microsaccades (Martinez-Conde et al. 2004; Engbert & Kliegl 2004).
  float microsaccadeRatePerSecond = 1.5f;   // 1-2 per second; 0 disables
  float microsaccadeMedianAmplitude = 0.3f; // deg (log-normal amplitudes)
  float microsaccadeMaxAmplitude = 0.9f;    // deg, below 1
  float minFixationDuration = 0.2f;         // s, no (micro)saccade sooner after one ends
  float driftDiffusion = 0.005f;            // deg^2/s per axis (random walk); 0 disables
  float maxFixationalOffset = 1.0f;         // deg, bound on drift + microsaccade offset

  // Gaze aversion, used when fixationPercentage < 1.
  float aversionMeanDuration = 1.0f;        // s, mean time spent looking away
  float aversionMinAmplitude = 5.0f;        // deg
  float aversionMaxAmplitude = 15.0f;       // deg

  // Blinks (Sforza et al. 2008; Evinger et al. 1994).
  float blinkCloseDuration = 0.10f;         // s, lid closing
  float blinkClosedDuration = 0.05f;        // s, fully closed
  float blinkOpenDuration = 0.145f;         // s, opening (closing is ~45 % faster)
  float blinkMinInterval = 0.4f;            // s, shortest time between blink onsets
  float gazeEvokedBlinkAmplitude = 33.0f;   // deg; shifts this large blink with...
  float gazeEvokedBlinkProbability = 0.97f; // ...this probability
  float gazeEvokedBlinkOnset = 15.0f;       // deg; probability rises linearly from 0 here
  float lidPitchCoupling = 0.8f;            // lid closure per radian of downward eye pitch

  // Head.
  float nodAmplitude = 20.0f;               // deg of pitch at amount 1
  float shakeAmplitude = 20.0f;             // deg of yaw at amount 1
  float tiltAmplitude = 15.0f;              // deg of roll at amount 1
  float headMovementDurationIntercept = 0.20f;  // s (head main sequence, Zangemeister 1981)
  float headMovementDurationSlope = 0.005f;     // s per degree
  // Share of a gaze shift's rotation the head takes, by influence (eyes take the rest).
  float headShareHead = 0.6f;
  float headShareNeck = 0.75f;
  float headShareBody = 0.9f;  // SHOULDER, WAIST, WHOLE: no body, the head takes more
  float headRangeYaw = 80.0f;    // deg
  float headRangePitch = 60.0f;  // deg
  float headRangeRoll = 40.0f;   // deg
  // headDirection changing no faster than this (deg/s, e.g. a ramped headDirectionShift) is
  // followed as it comes; a faster change (a step) becomes a minimum-jerk head movement.
  float headFollowVelocity = 150.0f;
};

enum class OculomotorEventKind : std::uint8_t { Saccade, Microsaccade, Blink };

// Something the oculomotor system did, reported when it begins.
struct OculomotorEvent {
  OculomotorEventKind kind = OculomotorEventKind::Saccade;
  double start = 0.0;       // global time the movement begins
  double duration = 0.0;    // s (blink: closing + closed + opening)
  float amplitude = 0.0f;   // deg (saccades); 1 for blinks
  bool gazeEvoked = false;  // blink: came with a large gaze shift
  bool aversion = false;    // saccade: to or from a gaze aversion
};

class Oculomotor {
 public:
  explicit Oculomotor(OculomotorOptions options = {});
  ~Oculomotor();
  Oculomotor(Oculomotor&&) noexcept;
  Oculomotor& operator=(Oculomotor&&) noexcept;

  // Advances to time t (non-decreasing; an earlier t is treated as the last one). Reads
  // gaze, head gestures, head direction and the run-time settings from `targets` and the lid
  // AUs (43/45/46) from state.actionUnits; writes leftEye, rightEye, gazeTarget, head and
  // blinkCount. targets.eyeOverride, where given, moves the eyes' output toward its values
  // (its weight) without stopping the model beneath.
  void step(double t, const ChannelTargets& targets, FaceState& state);

  // Run-time settings (the options' values until changed). ChannelTargets fields with the
  // same names, where set (not NaN), take precedence while they are set.
  void set_blink_rate(float blinksPerMinute);
  void set_fixation_percentage(float share);
  void set_eye_speed(float factor);
  float blink_rate() const;  // in force at the last step
  float fixation_percentage() const;
  float eye_speed() const;

  // Called for every saccade, microsaccade and blink as it begins (tests, the lacrimal
  // system, logs). Runs inside step(); must not call back into this object.
  void set_event_listener(std::function<void(const OculomotorEvent&)> listener);
  std::uint64_t blink_count() const;
  std::uint64_t saccade_count() const;       // gaze shifts, catch-up and aversion saccades
  std::uint64_t microsaccade_count() const;
  // Global time of the next blink or microsaccade onset already drawn (+inf: none). Lets a
  // caller that ticks on events sample every blink.
  double next_event_time() const;

  const OculomotorOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// ---- Pure functions (no state), for the scheduler and tests ----

// Main-sequence saccade duration (s) and peak velocity (deg/s) for an amplitude in degrees.
double saccade_duration(float amplitudeDeg, const OculomotorOptions& options = {});
float saccade_peak_velocity(float amplitudeDeg, const OculomotorOptions& options = {});
// Duration (s) of a head movement of the given amplitude (degrees).
double head_movement_duration(float amplitudeDeg, const OculomotorOptions& options = {});
// Share of a gaze shift taken by the head for an influence (0 for EYES).
float gaze_head_share(GazeInfluence influence, const OculomotorOptions& options = {});
// Seconds from a gaze behaviour's start until the motion arrives: latency plus the saccade,
// or for HEAD/NECK/... influence the longer of saccade and head movement. Place the gaze
// `ready` sync point at start + this.
double predict_gaze_shift_duration(float amplitudeDeg, GazeInfluence influence,
                                   const OculomotorOptions& options = {});
// Angle (degrees) of the gaze shift from fixating `from` to fixating `to`, with the head at
// rest: the largest rotation of either eye or of the cyclopean direction.
float gaze_shift_amplitude(const Vec3f& from, const Vec3f& to,
                           const OculomotorOptions& options = {});
// Probability that a gaze shift of this amplitude (degrees) comes with a blink.
float gaze_evoked_blink_probability(float amplitudeDeg, const OculomotorOptions& options = {});
// Peak angle (degrees) of a head gesture at `amount` (0..1).
float head_gesture_amplitude(HeadLexeme lexeme, float amount,
                             const OculomotorOptions& options = {});
// Period between repetitions used when a gesture's stroke phase is degenerate (s); also the
// suggested spacing when the scheduler lays out a gesture from its defaults.
double head_gesture_default_period(HeadLexeme lexeme);
// Global times of the extremes (stroke:1 .. stroke:N) of a head gesture, by this rule:
// stroke:1 is at `stroke`; repetitions are one period P apart, P = (strokeEnd - stroke) /
// (N - 0.5), so that the last extreme is half a period before strokeEnd (where the head is
// back at neutral). With strokeEnd <= stroke, P is head_gesture_default_period. The
// scheduler lays a gesture out with strokeStart = stroke - P/2 and strokeEnd = stroke +
// (N - 0.5) P. NOD: pitch down at each extreme; SHAKE: yaw left, right, left, ...; TILT: roll
// toward the left shoulder, held until relax.
std::vector<double> head_stroke_times(const HeadGesture& gesture);

}  // namespace vagus
