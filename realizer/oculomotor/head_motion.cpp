// Head gestures (NOD, SHAKE, TILT) as keyframes at their sync points, eased with half-cosines
// so that each extreme is a stationary point exactly at its stroke time.
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "detail.h"
#include "vagus/oculomotor.h"

namespace vagus {

namespace {

// The gesture's sync points made non-decreasing and finite (bad input must not crash), and
// its repetition clamped.
struct Timing {
  double start, strokeStart, stroke, strokeEnd, relax, end, period;
  int repetitions;
};

double finite_or(double v, double fallback) { return std::isfinite(v) ? v : fallback; }

Timing sanitise(const HeadGesture& g) {
  Timing s{};
  s.start = finite_or(g.start, 0.0);
  const double ready = std::max(s.start, finite_or(g.ready, s.start));
  s.strokeStart = std::max(ready, finite_or(g.strokeStart, ready));
  s.stroke = std::max(s.strokeStart, finite_or(g.stroke, s.strokeStart));
  s.strokeEnd = std::max(s.stroke, finite_or(g.strokeEnd, s.stroke));
  s.relax = std::max(s.strokeEnd, finite_or(g.relax, s.strokeEnd));
  s.end = std::max(s.relax, finite_or(g.end, s.relax));
  s.repetitions = std::clamp(g.repetition, 1, kMaxHeadRepetitions);
  const double p = (s.strokeEnd - s.stroke) / (s.repetitions - 0.5);
  s.period = p > 1e-3 ? p : head_gesture_default_period(g.lexeme);
  return s;
}

struct Key {
  double t;
  float v;
};
// start, strokeStart, N extremes, N-1 midpoints, back to neutral (or held tilt), end.
inline constexpr int kMaxKeys = 2 * kMaxHeadRepetitions + 5;

int build_keys(const HeadGesture& g, float amplitude, std::array<Key, kMaxKeys>& keys) {
  const Timing s = sanitise(g);
  int n = 0;
  auto push = [&](double t, float v) {
    // Keys stay ordered and inside [start, end]; a key at an earlier time than the last one
    // (a degenerate layout) is moved onto it, which makes a step rather than a reversal.
    t = std::clamp(t, s.start, s.end);
    if (n > 0) t = std::max(t, keys[n - 1].t);
    keys[n++] = Key{t, v};
  };
  push(s.start, 0.0f);
  if (s.strokeStart > s.start) push(s.strokeStart, 0.0f);
  float last = 0.0f;
  for (int k = 0; k < s.repetitions; ++k) {
    const double tk = s.stroke + k * s.period;
    switch (g.lexeme) {
      case HeadLexeme::Nod: last = -amplitude; break;   // pitch down
      case HeadLexeme::Shake: last = (k % 2 == 0) ? amplitude : -amplitude; break;
      case HeadLexeme::Tilt: last = amplitude; break;   // toward the left shoulder
    }
    push(tk, last);
    // Between repetitions a nod or tilt comes back to neutral; a shake swings straight
    // through to the other side.
    if (k + 1 < s.repetitions && g.lexeme != HeadLexeme::Shake) push(tk + 0.5 * s.period, 0.0f);
  }
  const double lastStroke = s.stroke + (s.repetitions - 1) * s.period;
  if (g.lexeme == HeadLexeme::Tilt) {
    push(s.relax, last);  // a tilt is held through the stroke phase
  } else {
    push(std::min(lastStroke + 0.5 * s.period, s.end), 0.0f);
  }
  push(s.end, 0.0f);
  return n;
}

}  // namespace

namespace oculomotor_detail {

float head_gesture_angle(const HeadGesture& gesture, double t, float amplitudeDeg) {
  if (!std::isfinite(t)) return 0.0f;
  std::array<Key, kMaxKeys> keys;
  const int n = build_keys(gesture, amplitudeDeg, keys);
  if (n == 0 || t <= keys[0].t || t >= keys[n - 1].t) return 0.0f;
  // Last key at or before t (keys are few; a linear scan beats a search at this size).
  int i = 0;
  while (i + 1 < n && keys[i + 1].t <= t) ++i;
  if (i + 1 >= n) return keys[n - 1].v;
  const Key& a = keys[i];
  const Key& b = keys[i + 1];
  const double span = b.t - a.t;
  if (span <= 0.0) return b.v;
  return a.v + (b.v - a.v) * static_cast<float>(cosine_ease((t - a.t) / span));
}

}  // namespace oculomotor_detail

double head_gesture_default_period(HeadLexeme lexeme) {
  switch (lexeme) {
    case HeadLexeme::Nod: return 0.4;    // one down-up cycle
    case HeadLexeme::Shake: return 0.3;  // one side to the other
    case HeadLexeme::Tilt: return 0.8;
  }
  return 0.4;
}

float head_gesture_amplitude(HeadLexeme lexeme, float amount, const OculomotorOptions& o) {
  const float a = std::isfinite(amount) ? std::clamp(amount, 0.0f, 1.0f) : 0.0f;
  switch (lexeme) {
    case HeadLexeme::Nod: return a * o.nodAmplitude;
    case HeadLexeme::Shake: return a * o.shakeAmplitude;
    case HeadLexeme::Tilt: return a * o.tiltAmplitude;
  }
  return 0.0f;
}

std::vector<double> head_stroke_times(const HeadGesture& gesture) {
  const Timing s = sanitise(gesture);
  std::vector<double> times;
  times.reserve(static_cast<std::size_t>(s.repetitions));
  for (int k = 0; k < s.repetitions; ++k) times.push_back(std::min(s.stroke + k * s.period, s.end));
  return times;
}

}  // namespace vagus
