// The oculomotor system's per-tick update. Layers, from slow to fast:
//  - head: persistent direction + the head's share of gaze shifts + gestures;
//  - gaze: where in character space the eyes fixate, moved by main-sequence saccades;
//  - gaze aversion: eyes-only looks away when the fixation percentage is below 1;
//  - fixation: drift (random walk) and corrective microsaccades, conjugate, in the head frame;
//  - lids: the blink generator, gaze-evoked blinks, lid AUs and lid-eye coupling.
// Every movement is stored as (onset, duration, endpoints) and evaluated analytically at t, so
// the shape of a saccade or blink does not depend on the tick rate. The layers share one state
// and run in a fixed order each tick (a gaze shift may evoke a blink, a saccade in flight defers
// the microsaccades), so they stay together here; the pure timing functions, head gestures
// and the options' ranges are in main_sequence.cpp, head_motion.cpp and options.cpp.
#include "vagus/oculomotor.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <limits>
#include <string>
#include <string_view>
#include <utility>

#include "detail.h"

namespace vagus {

using namespace oculomotor_detail;

namespace {

constexpr double kNever = std::numeric_limits<double>::infinity();
constexpr double kPi = 3.14159265358979323846;
// Saccades smaller than this are not counted or reported (a re-request of the same target).
constexpr float kMinReportedSaccadeDeg = 0.05f;
// Shortest duration any planned movement is given, so that a shift asked to arrive at once
// still has a defined (very fast) trajectory.
constexpr double kMinMovementDuration = 0.005;
// Distance used for targets "at infinity" (inverse distance clamped to 1 / this).
constexpr double kFarDistance = 1000.0;
// Log-normal spread of microsaccade amplitudes and angular scatter of their direction about
// the corrective one (Engbert & Kliegl 2004 report mostly corrective microsaccades).
constexpr double kMicrosaccadeLogSigma = 0.45;
constexpr double kMicrosaccadeDirectionSigma = 35.0 * kPi / 180.0;
constexpr double kMicrosaccadeMinAmplitude = 0.05;  // deg
// Aversions go sideways more than up and down (Argyle & Cook 1976): vertical component scale.
constexpr double kAversionVerticalScale = 0.6;

double wrap_pi(double a) {
  while (a > kPi) a -= 2.0 * kPi;
  while (a < -kPi) a += 2.0 * kPi;
  return a;
}

float finite_or(float v, float fallback) { return std::isfinite(v) ? v : fallback; }

// A fixation point as seen from the rest cyclopean eye: direction and inverse distance
// (inverse distance interpolates like vergence does).
struct GazePoint {
  double yaw = 0.0, pitch = 0.0, invDist = 1.0;
};

struct Vec3d {
  double x = 0.0, y = 0.0, z = 0.0;
};

Vec3d to_d(const Vec3f& v) { return {v.x, v.y, v.z}; }

// Rotation of the head pose, R = Ry(yaw) * Rx(-pitch) * Rz(-roll) (see oculomotor.h).
struct Rotation {
  double m[3][3];
  static Rotation of(const HeadPose& h) {
    const double cy = std::cos(h.yaw), sy = std::sin(h.yaw);
    const double a = -static_cast<double>(h.pitch), b = -static_cast<double>(h.roll);
    const double cx = std::cos(a), sx = std::sin(a), cz = std::cos(b), sz = std::sin(b);
    // Ry * Rx
    const double ry[3][3] = {{cy, 0, sy}, {0, 1, 0}, {-sy, 0, cy}};
    const double rx[3][3] = {{1, 0, 0}, {0, cx, -sx}, {0, sx, cx}};
    const double rz[3][3] = {{cz, -sz, 0}, {sz, cz, 0}, {0, 0, 1}};
    double yx[3][3];
    Rotation r{};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        yx[i][j] = 0.0;
        for (int k = 0; k < 3; ++k) yx[i][j] += ry[i][k] * rx[k][j];
      }
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        r.m[i][j] = 0.0;
        for (int k = 0; k < 3; ++k) r.m[i][j] += yx[i][k] * rz[k][j];
      }
    return r;
  }
  Vec3d transposed_times(const Vec3d& v) const {
    return {m[0][0] * v.x + m[1][0] * v.y + m[2][0] * v.z,
            m[0][1] * v.x + m[1][1] * v.y + m[2][1] * v.z,
            m[0][2] * v.x + m[1][2] * v.y + m[2][2] * v.z};
  }
};

// A movement between two sets of angles, with a saccade or minimum-jerk profile.
template <int N>
struct Movement {
  std::array<double, N> from{}, to{};
  double onset = -kNever, duration = kMinMovementDuration, ramp = 0.5;
  bool minimumJerk = false;

  double progress(double t) const {
    const double u = (t - onset) / duration;
    return minimumJerk ? min_jerk(u) : saccade_profile(u, ramp);
  }
  std::array<double, N> at(double t) const {
    const double s = progress(t);
    std::array<double, N> v{};
    for (int i = 0; i < N; ++i) v[i] = from[i] + (to[i] - from[i]) * s;
    return v;
  }
  bool moving(double t) const { return t >= onset && t < onset + duration; }
  double end() const { return onset + duration; }
};

// What identifies one gaze behaviour: a change means a new gaze shift.
struct RequestKey {
  bool present = false;
  double start = 0.0, ready = 0.0;
  GazeInfluence influence = GazeInfluence::Eyes;
  float offsetAngle = 0.0f;
  std::string offsetDirection;

  bool same_behaviour(const std::optional<GazeRequest>& g) const {
    if (!g) return !present;
    return present && g->start == start && g->ready == ready && g->influence == influence &&
           g->offsetAngle == offsetAngle && g->offsetDirection == offsetDirection;
  }
  void assign(const std::optional<GazeRequest>& g) {
    present = g.has_value();
    if (!g) return;
    start = g->start, ready = g->ready, influence = g->influence;
    offsetAngle = g->offsetAngle;
    if (offsetDirection != g->offsetDirection) offsetDirection = g->offsetDirection;
  }
};

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::toupper(static_cast<unsigned char>(a[i])) !=
        std::toupper(static_cast<unsigned char>(b[i])))
      return false;
  return true;
}

// BML offsetDirection as (yaw, pitch) unit components; RIGHT is the character's right
// (negative yaw). POLAR and unknown directions give no offset.
std::pair<double, double> offset_components(std::string_view dir) {
  constexpr double d = 0.70710678118654752;
  if (iequals(dir, "RIGHT")) return {-1.0, 0.0};
  if (iequals(dir, "LEFT")) return {1.0, 0.0};
  if (iequals(dir, "UP")) return {0.0, 1.0};
  if (iequals(dir, "DOWN")) return {0.0, -1.0};
  if (iequals(dir, "UPRIGHT")) return {-d, d};
  if (iequals(dir, "UPLEFT")) return {d, d};
  if (iequals(dir, "DOWNRIGHT")) return {-d, -d};
  if (iequals(dir, "DOWNLEFT")) return {d, -d};
  return {0.0, 0.0};
}

}  // namespace

struct Oculomotor::Impl {
  OculomotorOptions o;
  Vec3d origin;  // rest cyclopean eye
  float blinkRateSetting, fixationSetting, eyeSpeedSetting;
  float blinkRate, fixation, eyeSpeed;  // in force this step
  OculomotorOptions timing;             // o with the eye speed in force (for the pure functions)

  Rng blinkRng, evokedRng, msRng, driftRng, aversionRng;
  std::function<void(const OculomotorEvent&)> listener;
  std::uint64_t blinks = 0, saccades = 0, microsaccades = 0;

  bool started = false;
  double now = 0.0;

  // Gaze.
  RequestKey request;
  Movement<3> gaze;  // yaw, pitch, inverse distance
  float gazeAmplitude = 0.0f;
  bool gazeReported = true;

  // Head.
  HeadPose directionSeen;
  Movement<3> headBase;  // persistent direction
  Movement<2> headGaze;  // the head's share of gaze shifts

  // Aversion.
  Movement<2> aversion;
  bool away = false, aversionReported = true;
  float aversionAmplitude = 0.0f;
  double nextAversion = kNever;

  // Fixation.
  double fixYaw = 0.0, fixPitch = 0.0;  // drift + completed microsaccades, radians
  Movement<2> micro;                    // offsets relative to (fixYaw, fixPitch)
  bool microActive = false;
  double nextMicro = kNever;

  // Blinks.
  double blinkOnset = -kNever;
  double blinkRef = 0.0;     // the next spontaneous interval counts from here
  double blinkUnit = 1.0;    // interval draw, in units of the mean interval
  double nextBlink = kNever;
  double pendingEvoked = kNever;
  bool lidWasClosedByAu = false;
  float blinkRateBefore = 0.0f;

  // Ranges in radians.
  double eyeYawMax, eyeUpMax, eyeDownMax, headYawMax, headPitchMax, headRollMax;

  explicit Impl(const OculomotorOptions& opts)
      : o(sanitised(opts)),
        blinkRng(make_stream(opts.seed, Stream::Blink)),
        evokedRng(make_stream(opts.seed, Stream::GazeEvokedBlink)),
        msRng(make_stream(opts.seed, Stream::Microsaccade)),
        driftRng(make_stream(opts.seed, Stream::Drift)),
        aversionRng(make_stream(opts.seed, Stream::Aversion)) {
    const Vec3f& l = o.leftEyeCentre;
    const Vec3f& r = o.rightEyeCentre;
    origin = {0.5 * (l.x + r.x), 0.5 * (l.y + r.y), 0.5 * (l.z + r.z)};
    blinkRateSetting = o.blinkRatePerMinute;
    fixationSetting = o.fixationPercentage;
    eyeSpeedSetting = o.eyeSpeed;
    blinkRate = blinkRateSetting, fixation = fixationSetting, eyeSpeed = eyeSpeedSetting;
    timing = o;
    eyeYawMax = o.ocularMotorRangeYaw * kRadPerDeg;
    eyeUpMax = o.ocularMotorRangeUp * kRadPerDeg;
    eyeDownMax = o.ocularMotorRangeDown * kRadPerDeg;
    headYawMax = o.headRangeYaw * kRadPerDeg;
    headPitchMax = o.headRangePitch * kRadPerDeg;
    headRollMax = o.headRangeRoll * kRadPerDeg;
    const GazePoint rest = gaze_point(o.restTarget);
    gaze.from = gaze.to = {rest.yaw, rest.pitch, rest.invDist};
    blinkUnit = draw_blink_unit();
    blinkRateBefore = blinkRate;
  }

  // ---- helpers ----
  void emit(const OculomotorEvent& e) {
    if (listener) listener(e);
  }

  GazePoint gaze_point(const Vec3f& target) const {
    const Vec3d d{target.x - origin.x, target.y - origin.y, target.z - origin.z};
    const double n = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
    if (!std::isfinite(n) || n < 1e-9) return {0.0, 0.0, 1.0 / std::max(0.01f, o.nearPoint)};
    GazePoint g;
    g.yaw = std::atan2(d.x, d.z);
    g.pitch = std::atan2(d.y, std::sqrt(d.x * d.x + d.z * d.z));
    g.invDist = 1.0 / std::clamp(n, static_cast<double>(std::max(0.01f, o.nearPoint)), kFarDistance);
    return g;
  }
  Vec3d point_of(double yaw, double pitch, double invDist) const {
    const double dist = 1.0 / std::max(invDist, 1.0 / kFarDistance);
    const double cp = std::cos(pitch);
    return {origin.x + dist * std::sin(yaw) * cp, origin.y + dist * std::sin(pitch),
            origin.z + dist * std::cos(yaw) * cp};
  }
  static Vec3f to_f(const Vec3d& v) {
    return {static_cast<float>(v.x), static_cast<float>(v.y), static_cast<float>(v.z)};
  }

  // Destination of a gaze request: its target, turned by the BML offset.
  GazePoint destination(const std::optional<GazeRequest>& g) const {
    if (!g) return gaze_point(o.restTarget);
    GazePoint p = gaze_point(g->target);
    const float angle = finite_or(g->offsetAngle, 0.0f) * kRadPerDeg;
    if (angle != 0.0f) {
      const auto [cy, cp] = offset_components(g->offsetDirection);
      p.yaw = wrap_pi(p.yaw + cy * angle);
      p.pitch = std::clamp(p.pitch + cp * angle, -kPi / 2, kPi / 2);
    }
    return p;
  }

  bool saccade_in_flight(double t) const {
    return gaze.moving(t) || aversion.moving(t);
  }

  // Time to the next microsaccade onset, counted from a moment `busy` seconds before the
  // fixation began (the duration of the microsaccade that just started, or 0 after a
  // saccade): a refractory period then exponential, so that onsets come at the configured
  // rate on average.
  double micro_interval(double busy = 0.0) {
    const double rate = std::max(0.0f, o.microsaccadeRatePerSecond);
    if (rate <= 0.0) return kNever;
    const double mean = 1.0 / rate;
    const double refractory = busy + std::max(0.0f, o.minFixationDuration);
    if (mean > refractory) return refractory + msRng.exponential(mean - refractory);
    return refractory + msRng.exponential(mean);
  }
  // Gamma(2) draw with mean 1: right-skewed like observed inter-blink intervals.
  double draw_blink_unit() { return 0.5 * (blinkRng.exponential(1.0) + blinkRng.exponential(1.0)); }
  double blink_duration() const {
    return std::max(0.0f, o.blinkCloseDuration) + std::max(0.0f, o.blinkClosedDuration) +
           std::max(0.0f, o.blinkOpenDuration);
  }
  double blink_interval() const {
    if (!(blinkRate > 0.0f)) return kNever;
    // Never shorter than a blink (blinks do not overlap) nor than 50 ms (the loop in
    // update_blinks always advances).
    const double minimum = std::max({static_cast<double>(o.blinkMinInterval), blink_duration(), 0.05});
    const double mean = std::max(60.0 / blinkRate, minimum);
    return minimum + blinkUnit * (mean - minimum);
  }
  // Time on target before the next aversion, and time spent away (means give the
  // fixation percentage: on / (on + away) = p).
  double on_target_duration() {
    const double p = fixation;
    const double away = std::max(0.05f, o.aversionMeanDuration);
    const double mean = away * p / std::max(1e-6, 1.0 - p);
    return fixation_period(mean);
  }
  double away_duration() { return fixation_period(std::max(0.05f, o.aversionMeanDuration)); }
  double fixation_period(double mean) {
    const double minimum = std::max(0.0f, o.minFixationDuration);
    if (mean <= minimum) return std::max(mean, 0.0);
    return minimum + aversionRng.exponential(mean - minimum);
  }

  void update_settings(const ChannelTargets& targets) {
    blinkRate = std::clamp(finite_or(targets.blinkRatePerMinute, blinkRateSetting), 0.0f,
                           kMaxBlinkRatePerMinute);
    fixation = std::clamp(finite_or(targets.fixationPercentage, fixationSetting), 0.0f, 1.0f);
    eyeSpeed = std::clamp(finite_or(targets.eyeSpeed, eyeSpeedSetting), 0.25f, 4.0f);
    timing.eyeSpeed = eyeSpeed;
  }

  // ---- head ----
  // A direction that changes slowly (the scheduler ramping a headDirectionShift) is followed
  // as it comes; a step is turned into a minimum-jerk head movement. While a movement runs,
  // slow changes retarget it in place.
  void update_head_direction(double t, double dt, const HeadPose& wanted) {
    const HeadPose w{finite_or(wanted.yaw, 0.0f), finite_or(wanted.pitch, 0.0f),
                     finite_or(wanted.roll, 0.0f)};
    if (w.yaw == directionSeen.yaw && w.pitch == directionSeen.pitch &&
        w.roll == directionSeen.roll)
      return;
    const double change = std::sqrt(std::pow(w.yaw - directionSeen.yaw, 2.0) +
                                    std::pow(w.pitch - directionSeen.pitch, 2.0) +
                                    std::pow(w.roll - directionSeen.roll, 2.0)) * kDegPerRad;
    directionSeen = w;
    const std::array<double, 3> target{w.yaw, w.pitch, w.roll};
    if (dt > 0.0 && change / dt <= o.headFollowVelocity) {
      if (!headBase.moving(t)) {
        headBase.from = target;
        headBase.onset = -kNever;
      }
      headBase.to = target;
      return;
    }
    const auto current = headBase.at(t);
    double sq = 0.0;
    for (int i = 0; i < 3; ++i) sq += (target[i] - current[i]) * (target[i] - current[i]);
    headBase.from = current;
    headBase.to = target;
    headBase.onset = t;
    headBase.duration = head_movement_duration(static_cast<float>(std::sqrt(sq)) * kDegPerRad, o);
    headBase.minimumJerk = true;
  }

  // ---- gaze shifts ----
  // Plans a saccade from where the gaze is at time tp to `to`. With `ready` after `start`
  // the motion is timed to arrive at `ready` (compressed if it cannot); otherwise it begins
  // one saccadic latency after `start`.
  void plan_shift(double tp, const GazePoint& to, double start, double ready, float headShare,
                  bool headReturns) {
    // Fold the current aversion into the starting point: the new shift replaces it.
    auto cur = gaze.at(tp);
    const auto av = aversion.at(tp);
    cur[0] += av[0];
    cur[1] += av[1];
    aversion.from = aversion.to = {0.0, 0.0};
    aversion.onset = -kNever;
    away = false;
    aversionReported = true;

    const Vec3f pFrom = to_f(point_of(cur[0], cur[1], cur[2]));
    const Vec3f pTo = to_f(point_of(to.yaw, to.pitch, to.invDist));
    const float amplitude = gaze_shift_amplitude(pFrom, pTo, o);
    double saccade = saccade_duration(amplitude, timing);

    // The head's share: of the rotation from the persistent head direction to the target.
    const auto headNow = headGaze.at(tp);
    std::array<double, 2> headTo = headNow;
    if (headShare > 0.0f) {
      headTo = {headShare * wrap_pi(to.yaw - directionSeen.yaw),
                headShare * (to.pitch - directionSeen.pitch)};
    } else if (headReturns) {
      headTo = {0.0, 0.0};
    }
    const double headAmp =
        std::hypot(headTo[0] - headNow[0], headTo[1] - headNow[1]) * kDegPerRad;
    const bool headMoves = headAmp > 1e-3;
    double head = headMoves ? head_movement_duration(static_cast<float>(headAmp), o) : 0.0;
    const double total = std::max(saccade, head);

    double onset;
    if (ready > start) {
      onset = std::max(tp, ready - total);
      const double scale = std::min(1.0, std::max(0.0, ready - onset) / total);
      saccade = std::max(kMinMovementDuration, saccade * scale);
      head = std::max(kMinMovementDuration, head * scale);
    } else {
      onset = std::max(tp, start + std::max(0.0f, o.saccadeLatency));
    }

    gaze.from = cur;
    gaze.to = {to.yaw, to.pitch, to.invDist};
    // Shortest way round in yaw.
    gaze.to[0] = gaze.from[0] + wrap_pi(gaze.to[0] - gaze.from[0]);
    gaze.onset = onset;
    gaze.duration = saccade;
    const double peak = saccade_peak_velocity(amplitude, timing) * saccade_duration(amplitude, timing) / saccade;
    gaze.ramp = ramp_for(amplitude, peak, saccade);
    gazeAmplitude = amplitude;
    gazeReported = amplitude < kMinReportedSaccadeDeg;

    if (headMoves) {
      headGaze.from = headNow;
      headGaze.to = headTo;
      headGaze.onset = onset;
      headGaze.duration = head;
      headGaze.minimumJerk = true;
    }

    // One draw per shift keeps the stream aligned whatever the amplitudes.
    const bool evoked = evokedRng.bernoulli(gaze_evoked_blink_probability(amplitude, o));
    pendingEvoked = evoked ? onset : kNever;

    const double arrival = onset + std::max(saccade, headMoves ? head : 0.0);
    nextMicro = arrival + micro_interval();
    nextAversion = fixation < 1.0f ? arrival + on_target_duration() : kNever;
  }

  // `previous`: time of the last step. A behaviour that began before it and only now comes
  // into force (a persistent gazeShift taking over again after a gaze's relax) is a new
  // target now: its shift starts now, with the latency, and its past `ready` is ignored.
  void update_gaze(double t, double previous, const std::optional<GazeRequest>& g) {
    if (!request.same_behaviour(g)) {
      const bool hadHead = request.present && request.influence != GazeInfluence::Eyes;
      request.assign(g);
      const GazePoint to = destination(g);
      if (g) {
        const bool fresh = std::isfinite(g->start) && g->start >= previous;
        const double start = fresh ? g->start : t;
        const double ready = fresh && std::isfinite(g->ready) && g->ready > t ? g->ready : start;
        plan_shift(t, to, start, ready, gaze_head_share(g->influence, o), false);
      } else {
        plan_shift(t, to, t, t, 0.0f, hadHead);
      }
      return;
    }
    if (!g) return;
    // Same behaviour: follow a moving target; jump after it when it moved far.
    const GazePoint to = destination(g);
    const double dyaw = wrap_pi(to.yaw - gaze.to[0]);
    const double dpitch = to.pitch - gaze.to[1];
    const double moved = std::hypot(dyaw * std::cos(to.pitch), dpitch) * kDegPerRad;
    if (moved > o.catchUpSaccadeThreshold) {
      plan_shift(t, to, t, t, gaze_head_share(g->influence, o), false);
    } else if (moved > 0.0 || to.invDist != gaze.to[2]) {
      gaze.to = {gaze.to[0] + dyaw, to.pitch, to.invDist};
    }
  }

  // ---- aversion ----
  void update_aversion(double t) {
    if (fixation < 1.0f && nextAversion == kNever && !away) nextAversion = t + on_target_duration();
    if (fixation >= 1.0f && !away) nextAversion = kNever;
    while (nextAversion <= t) {
      const double at = nextAversion;
      if (gaze.moving(at) || at < gaze.onset) {  // never during a gaze shift
        nextAversion = gaze.end() + on_target_duration();
        continue;
      }
      const auto cur = aversion.at(at);
      std::array<double, 2> to{0.0, 0.0};
      bool goAway = !away || fixation <= 0.0f;
      if (fixation >= 1.0f) goAway = false;
      if (goAway) {
        const double amp = aversionRng.uniform(std::min(o.aversionMinAmplitude, o.aversionMaxAmplitude),
                                               std::max(o.aversionMinAmplitude, o.aversionMaxAmplitude));
        const double dir = aversionRng.uniform(0.0, 2.0 * kPi);
        to = {amp * kRadPerDeg * std::cos(dir), amp * kRadPerDeg * kAversionVerticalScale * std::sin(dir)};
      }
      const float amplitude =
          static_cast<float>(std::hypot(to[0] - cur[0], to[1] - cur[1]) * kDegPerRad);
      aversion.from = cur;
      aversion.to = to;
      aversion.onset = at;
      aversion.duration = std::max(kMinMovementDuration, saccade_duration(amplitude, timing));
      aversion.ramp = ramp_for(amplitude, saccade_peak_velocity(amplitude, timing), aversion.duration);
      aversionAmplitude = amplitude;
      aversionReported = false;
      away = goAway;
      const double landed = aversion.end();
      if (goAway) {
        nextAversion = landed + away_duration();
      } else {
        nextAversion = fixation < 1.0f ? landed + on_target_duration() : kNever;
      }
      if (gaze_evoked_blink_probability(amplitude, o) > 0.0f &&
          evokedRng.bernoulli(gaze_evoked_blink_probability(amplitude, o)))
        pendingEvoked = at;
      nextMicro = landed + micro_interval();
    }
  }

  // ---- fixation: drift and microsaccades ----
  void finish_micro() {
    fixYaw += micro.to[0];
    fixPitch += micro.to[1];
    microActive = false;
  }

  void update_fixation(double t, double dt) {
    const double bound = std::max(0.0f, o.maxFixationalOffset) * kRadPerDeg;
    if (dt > 0.0 && o.driftDiffusion > 0.0f && !saccade_in_flight(t)) {
      const double sigma = std::sqrt(2.0 * o.driftDiffusion * dt) * kRadPerDeg;
      fixYaw += sigma * driftRng.normal();
      fixPitch += sigma * driftRng.normal();
      const double n = std::hypot(fixYaw, fixPitch);
      if (n > bound && n > 0.0) fixYaw *= bound / n, fixPitch *= bound / n;
    }
    if (microActive && t >= micro.end()) finish_micro();
    if (o.microsaccadeRatePerSecond <= 0.0f) nextMicro = kNever;
    else if (nextMicro == kNever) nextMicro = t + micro_interval();
    while (nextMicro <= t) {
      const double at = nextMicro;
      if (microActive) {
        if (micro.end() > at) {  // still moving: queue after it
          nextMicro = micro.end() + micro_interval();
          continue;
        }
        finish_micro();
      }
      if (saccade_in_flight(at) || at < gaze.onset) {
        nextMicro = std::max(gaze.end(), aversion.end()) + micro_interval();
        continue;
      }
      double amp = std::exp(std::log(std::max(0.01f, o.microsaccadeMedianAmplitude)) +
                            kMicrosaccadeLogSigma * msRng.normal());
      amp = std::clamp(amp, kMicrosaccadeMinAmplitude,
                       static_cast<double>(std::max(o.microsaccadeMaxAmplitude, 0.06f)));
      const double offset = std::hypot(fixYaw, fixPitch) * kDegPerRad;
      const double scatter = kMicrosaccadeDirectionSigma * msRng.normal();
      double dir = msRng.uniform(0.0, 2.0 * kPi);
      if (offset > kMicrosaccadeMinAmplitude) dir = std::atan2(-fixPitch, -fixYaw) + scatter;
      double dy = amp * kRadPerDeg * std::cos(dir), dp = amp * kRadPerDeg * std::sin(dir);
      if (std::hypot(fixYaw + dy, fixPitch + dp) > bound) {  // never leave the bound
        const double back = std::atan2(-fixPitch, -fixYaw);
        dy = amp * kRadPerDeg * std::cos(back), dp = amp * kRadPerDeg * std::sin(back);
      }
      micro.from = {0.0, 0.0};
      micro.to = {dy, dp};
      micro.onset = at;
      micro.duration = saccade_duration(static_cast<float>(amp), timing);
      micro.ramp = ramp_for(amp, saccade_peak_velocity(static_cast<float>(amp), timing), micro.duration);
      microActive = true;
      ++microsaccades;
      emit({OculomotorEventKind::Microsaccade, at, micro.duration, static_cast<float>(amp), false, false});
      nextMicro = at + micro_interval(micro.duration);
      if (micro.end() <= t) finish_micro();
    }
  }

  // ---- blinks ----
  void start_blink(double at, bool evoked) {
    blinkOnset = at;
    blinkRef = at;
    blinkUnit = draw_blink_unit();
    ++blinks;
    emit({OculomotorEventKind::Blink, at, blink_duration(), 1.0f, evoked, false});
  }

  // `previous`: the time of the last step. Onsets are never placed before it: a rate raised at
  // run time may make the next interval already elapsed, which gives one blink now, not a
  // burst of blinks in the past.
  void update_blinks(double t, double previous) {
    if (blinkRate > 0.0f && !(blinkRateBefore > 0.0f)) blinkRef = previous;  // blinking resumes
    blinkRateBefore = blinkRate;
    for (;;) {
      nextBlink = blinkRate > 0.0f ? std::max(previous, blinkRef + blink_interval()) : kNever;
      const bool evoked = pendingEvoked <= nextBlink;
      const double at = evoked ? pendingEvoked : nextBlink;
      if (!(at <= t)) break;
      if (evoked) pendingEvoked = kNever;
      if (at < blinkOnset + blink_duration()) {
        // Lids already moving: an evoked blink merges into it; a spontaneous one restarts
        // its interval from the blink in progress.
        if (!evoked) {
          blinkRef = blinkOnset;
          blinkUnit = draw_blink_unit();
        }
        continue;
      }
      start_blink(at, evoked);
    }
  }

  float blink_closure(double t) const {
    const double tau = t - blinkOnset;
    const double c = std::max(1e-3f, o.blinkCloseDuration);
    const double h = std::max(0.0f, o.blinkClosedDuration);
    const double op = std::max(1e-3f, o.blinkOpenDuration);
    if (!(tau >= 0.0) || tau >= c + h + op) return 0.0f;
    if (tau < c) return static_cast<float>(cosine_ease(tau / c));
    if (tau < c + h) return 1.0f;
    return static_cast<float>(1.0 - cosine_ease((tau - c - h) / op));
  }

  // ---- the tick ----
  void step(double tIn, const ChannelTargets& targets, FaceState& state) {
    double t = std::isfinite(tIn) ? tIn : now;
    if (!started) {
      started = true;
      now = t;
      blinkRef = t;
    }
    if (t < now) t = now;  // time never runs backwards
    const double previous = now;
    const double dt = t - now;
    now = t;

    update_settings(targets);
    update_head_direction(t, dt, targets.headDirection);
    update_gaze(t, previous, targets.gaze);
    update_aversion(t);
    update_fixation(t, dt);

    // Reports for movements whose onset has come.
    if (!gazeReported && t >= gaze.onset) {
      gazeReported = true;
      ++saccades;
      emit({OculomotorEventKind::Saccade, gaze.onset, gaze.duration, gazeAmplitude, false, false});
    }
    if (!aversionReported && t >= aversion.onset) {
      aversionReported = true;
      if (aversionAmplitude >= kMinReportedSaccadeDeg) {
        ++saccades;
        emit({OculomotorEventKind::Saccade, aversion.onset, aversion.duration, aversionAmplitude,
              false, true});
      }
    }
    update_blinks(t, previous);

    // Head pose.
    const auto base = headBase.at(t);
    const auto share = headGaze.at(t);
    double yaw = base[0] + share[0], pitch = base[1] + share[1], roll = base[2];
    for (const HeadGesture& g : targets.headGestures) {
      const double a =
          head_gesture_angle(g, t, head_gesture_amplitude(g.lexeme, g.amount, o)) * kRadPerDeg;
      switch (g.lexeme) {
        case HeadLexeme::Nod: pitch += a; break;
        case HeadLexeme::Shake: yaw += a; break;
        case HeadLexeme::Tilt: roll += a; break;
      }
    }
    HeadPose head;
    head.yaw = static_cast<float>(std::clamp(yaw, -headYawMax, headYawMax));
    head.pitch = static_cast<float>(std::clamp(pitch, -headPitchMax, headPitchMax));
    head.roll = static_cast<float>(std::clamp(roll, -headRollMax, headRollMax));

    // Fixation point in character space.
    const auto gz = gaze.at(t);
    const auto av = aversion.at(t);
    const Vec3d fix = point_of(gz[0] + av[0], gz[1] + av[1], gz[2]);

    // Each eye from its own centre, in the head frame (this is also the VOR).
    const Rotation r = Rotation::of(head);
    const Vec3d pivot = to_d(o.headPivot);
    const Vec3d rel = r.transposed_times({fix.x - pivot.x, fix.y - pivot.y, fix.z - pivot.z});
    const Vec3d inHead{rel.x + pivot.x, rel.y + pivot.y, rel.z + pivot.z};
    double offYaw = fixYaw, offPitch = fixPitch;
    if (microActive) {
      const auto m = micro.at(t);
      offYaw += m[0];
      offPitch += m[1];
    }
    const float blink = blink_closure(t);
    auto aim = [&](const Vec3f& centre, Side side, EyeState& eye) {
      const double dx = inHead.x - centre.x, dy = inHead.y - centre.y, dz = inHead.z - centre.z;
      double ey = std::atan2(dx, dz) + offYaw;
      double ep = std::atan2(dy, std::sqrt(dx * dx + dz * dz)) + offPitch;
      ey = std::clamp(ey, -eyeYawMax, eyeYawMax);
      ep = std::clamp(ep, -eyeDownMax, eyeUpMax);
      eye.yaw = static_cast<float>(ey);
      eye.pitch = static_cast<float>(ep);
      const ActionUnits& au = state.actionUnits;
      auto unit = [](float v) { return std::isfinite(v) ? std::clamp(v, 0.0f, 1.0f) : 0.0f; };
      const float lidAu = std::max({unit(au.get(43, side)), unit(au.get(45, side)), unit(au.get(46, side))});
      // Upper lid follows the eye down (lid-eye coupling); it cannot open beyond 0.
      const float follow = std::clamp(static_cast<float>(-ep) * o.lidPitchCoupling, 0.0f, 1.0f);
      const float closed = std::max(lidAu, blink);
      eye.lidClosure = std::clamp(1.0f - (1.0f - closed) * (1.0f - follow), 0.0f, 1.0f);
    };
    aim(o.leftEyeCentre, Side::Left, state.leftEye);
    aim(o.rightEyeCentre, Side::Right, state.rightEye);

    // A lid AU blink (AU45 rising through half closure) counts as a blink too.
    const float auBlink = std::max(state.actionUnits.get(45, Side::Left), state.actionUnits.get(45, Side::Right));
    const bool auClosed = std::isfinite(auBlink) && auBlink >= 0.5f;
    if (auClosed && !lidWasClosedByAu && blink_closure(t) <= 0.0f) {
      ++blinks;
      emit({OculomotorEventKind::Blink, t, 0.0, 1.0f, false, false});
    }
    lidWasClosedByAu = auClosed;

    state.gazeTarget = to_f(fix);
    state.head = head;
    state.blinkCount = blinks;
    apply_eye_override(targets.eyeOverride, state);
  }

  // Eyes given directly (a clip's eye tracks) move the model's output toward them by the
  // override's weight; the model's own state (fixation, saccades, blinks) runs on beneath.
  void apply_eye_override(const EyeOverride& e, FaceState& state) const {
    const float w = std::isfinite(e.weight) ? std::clamp(e.weight, 0.0f, 1.0f) : 0.0f;
    if (w <= 0.0f || !e.any()) return;
    auto blend = [&](float& own, EyeChannel c, double lo, double hi) {
      const float v = e.value[static_cast<std::size_t>(c)];
      if (!std::isfinite(v)) return;
      const float to = w >= 1.0f ? v : own + (v - own) * w;  // exact at full weight
      own = static_cast<float>(std::clamp(static_cast<double>(to), lo, hi));
    };
    for (Side side : {Side::Left, Side::Right}) {
      EyeState& eye = side == Side::Left ? state.leftEye : state.rightEye;
      const int base = side == Side::Left ? 0 : 3;
      blend(eye.yaw, static_cast<EyeChannel>(base), -eyeYawMax, eyeYawMax);
      blend(eye.pitch, static_cast<EyeChannel>(base + 1), -eyeDownMax, eyeUpMax);
      blend(eye.lidClosure, static_cast<EyeChannel>(base + 2), 0.0, 1.0);
    }
    if (e.fixation) {
      Vec3f& g = state.gazeTarget;
      const Vec3f& f = *e.fixation;
      g = w >= 1.0f ? f : Vec3f{g.x + (f.x - g.x) * w, g.y + (f.y - g.y) * w, g.z + (f.z - g.z) * w};
    }
  }
};

Oculomotor::Oculomotor(OculomotorOptions options) : impl_(std::make_unique<Impl>(options)) {}
Oculomotor::~Oculomotor() = default;
Oculomotor::Oculomotor(Oculomotor&&) noexcept = default;
Oculomotor& Oculomotor::operator=(Oculomotor&&) noexcept = default;

void Oculomotor::step(double t, const ChannelTargets& targets, FaceState& state) {
  impl_->step(t, targets, state);
}

void Oculomotor::set_blink_rate(float v) {
  if (std::isfinite(v)) impl_->blinkRateSetting = std::clamp(v, 0.0f, kMaxBlinkRatePerMinute);
}
void Oculomotor::set_fixation_percentage(float v) {
  if (std::isfinite(v)) impl_->fixationSetting = std::clamp(v, 0.0f, 1.0f);
}
void Oculomotor::set_eye_speed(float v) {
  if (std::isfinite(v)) impl_->eyeSpeedSetting = std::clamp(v, 0.25f, 4.0f);
}
float Oculomotor::blink_rate() const { return impl_->blinkRate; }
float Oculomotor::fixation_percentage() const { return impl_->fixation; }
float Oculomotor::eye_speed() const { return impl_->eyeSpeed; }
void Oculomotor::set_event_listener(std::function<void(const OculomotorEvent&)> listener) {
  impl_->listener = std::move(listener);
}
std::uint64_t Oculomotor::blink_count() const { return impl_->blinks; }
std::uint64_t Oculomotor::saccade_count() const { return impl_->saccades; }
std::uint64_t Oculomotor::microsaccade_count() const { return impl_->microsaccades; }
double Oculomotor::next_event_time() const {
  return std::min({impl_->nextBlink, impl_->pendingEvoked, impl_->nextMicro});
}
const OculomotorOptions& Oculomotor::options() const { return impl_->o; }

}  // namespace vagus
