// Internals of the oculomotor system shared by its source files: a portable random stream,
// movement profiles, angle helpers and the options' ranges.
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>

#include "vagus/channel_targets.h"
#include "vagus/oculomotor.h"

namespace vagus::oculomotor_detail {

inline constexpr float kDegPerRad = 180.0f / std::numbers::pi_v<float>;
inline constexpr float kRadPerDeg = std::numbers::pi_v<float> / 180.0f;

// SplitMix64 with hand-written distributions: std:: distributions differ between standard
// libraries, and "same seed, same motion" must hold on every platform.
class Rng {
 public:
  explicit Rng(std::uint64_t seed = 0) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  double exponential(double mean) { return -mean * std::log1p(-uniform()); }
  double normal() {  // Box-Muller, one value per call (keeps the stream position simple)
    const double u1 = 1.0 - uniform();  // (0, 1]
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }
  bool bernoulli(double p) { return uniform() < p; }

 private:
  std::uint64_t state_;
};

// Independent streams per process: changing one process' parameters never changes another's
// draws.
enum class Stream : std::uint64_t { Blink = 1, GazeEvokedBlink, Microsaccade, Drift, Aversion };
inline Rng make_stream(std::uint64_t seed, Stream stream) {
  Rng mix(seed ^ (static_cast<std::uint64_t>(stream) * 0xD1B54A32D192ED03ull));
  return Rng(mix.next());
}

// Saccade position profile, 0..1 over normalised time u in 0..1: velocity rises along a
// half-cosine for a share `ramp` (<= 0.5) of the duration, holds its peak, and falls back
// the same way. ramp = 0.5 is a raised cosine (peak = 2x mean velocity); smaller ramps give
// the flatter, saturated profiles of large saccades. Velocity and acceleration are
// continuous, velocity is zero at both ends.
inline double saccade_profile(double u, double ramp) {
  if (u <= 0.0) return 0.0;
  if (u >= 1.0) return 1.0;
  const double area = 1.0 - ramp;  // integral of the unit-peak velocity over u in 0..1
  const double pi = std::numbers::pi;
  auto rampArea = [&](double x) {  // integral of (1 - cos(pi x / ramp)) / 2 from 0 to x
    return 0.5 * (x - ramp / pi * std::sin(pi * x / ramp));
  };
  double s;
  if (u < ramp) {
    s = rampArea(u);
  } else if (u <= 1.0 - ramp) {
    s = 0.5 * ramp + (u - ramp);
  } else {
    s = area - rampArea(1.0 - u);
  }
  return s / area;
}

// Minimum-jerk position profile (head movements; Flash & Hogan 1985).
inline double min_jerk(double u) {
  if (u <= 0.0) return 0.0;
  if (u >= 1.0) return 1.0;
  return u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
}

// Half-cosine ease between keyframes: zero velocity at both ends, so every keyframe is a
// stationary point (a head gesture's extremes fall exactly on its stroke times).
inline double cosine_ease(double u) {
  if (u <= 0.0) return 0.0;
  if (u >= 1.0) return 1.0;
  return 0.5 * (1.0 - std::cos(std::numbers::pi * u));
}

// The velocity-ramp share of a saccade with peak velocity vp, amplitude a and duration d:
// the profile's area (1 - ramp) * vp * d must equal a.
inline double ramp_for(double amplitude, double peak, double duration) {
  if (amplitude <= 0.0 || peak <= 0.0 || duration <= 0.0) return 0.5;
  const double ramp = 1.0 - amplitude / (peak * duration);
  return std::fmin(0.5, std::fmax(0.05, ramp));
}

// The options with non-finite values at their defaults and every value in its range
// (options.cpp).
OculomotorOptions sanitised(OculomotorOptions options);

// Angle (degrees) of one head gesture at time t: NOD pitch, SHAKE yaw, TILT roll, each with
// the sign of FaceState's conventions. Zero outside [start, end]. No allocation.
float head_gesture_angle(const HeadGesture& gesture, double t, float amplitudeDeg);

}  // namespace vagus::oculomotor_detail
