// Recording a performance: FaceState sequence -> clip with reduced linear keys.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "vagus/clip.h"

namespace vagus {

std::vector<std::size_t> reduce_linear_keys(const std::vector<double>& times,
                                            const std::vector<float>& values, std::size_t dims,
                                            const std::vector<float>& tolerance) {
  const std::size_t n = times.size();
  std::vector<std::size_t> kept;
  if (n == 0 || dims == 0 || values.size() != n * dims || tolerance.size() != dims) return kept;
  kept.push_back(0);
  // Every segment starts at a kept sample (exact) and ends at one. Each sample i strictly
  // inside a segment from anchor a bounds the segment's slope to
  // [(v_i - tol - v_a) / (t_i - t_a), (v_i + tol - v_a) / (t_i - t_a)]; the running
  // intersection of those bounds makes each extension O(dims), the whole pass O(n dims).
  std::vector<double> lo(dims), hi(dims);
  std::size_t a = 0;
  while (a + 1 < n) {
    std::fill(lo.begin(), lo.end(), -std::numeric_limits<double>::infinity());
    std::fill(hi.begin(), hi.end(), std::numeric_limits<double>::infinity());
    std::size_t e = a + 1;
    while (e + 1 < n) {
      // Would the segment a -> e + 1 still hold sample e (and all before it)?
      bool ok = true;
      const double dte = times[e] - times[a];
      const double dtn = times[e + 1] - times[a];
      for (std::size_t d = 0; d < dims; ++d) {
        const double va = values[a * dims + d];
        // Shrink the tolerance a little so float rounding on replay stays inside it.
        const double tol = static_cast<double>(tolerance[d]) * (1.0 - 1e-4);
        lo[d] = std::max(lo[d], (values[e * dims + d] - tol - va) / dte);
        hi[d] = std::min(hi[d], (values[e * dims + d] + tol - va) / dte);
        const double slope = (values[(e + 1) * dims + d] - va) / dtn;
        if (slope < lo[d] || slope > hi[d]) ok = false;
      }
      if (!ok) break;
      ++e;
    }
    kept.push_back(e);
    a = e;
  }
  return kept;
}

ClipRecorder::ClipRecorder(RecorderOptions options) : options_(options) {}

void ClipRecorder::add(const FaceState& state) {
  RecordedState f;
  f.actionUnits = state.actionUnits;
  f.sympathetic = state.sympathetic;
  f.parasympathetic = state.parasympathetic;
  f.effectors = state.effectors;
  f.head = state.head;
  f.gaze = state.gazeTarget;
  f.leftEye = state.leftEye;
  f.rightEye = state.rightEye;
  if (!times_.empty() && state.time <= times_.back()) {
    frames_.back() = f;  // same instant (or a clock that did not advance): newest wins
    return;
  }
  times_.push_back(state.time);
  frames_.push_back(f);
}

Clip ClipRecorder::finish(const std::string& name) const {
  Clip clip;
  clip.name = name;
  clip.description = "recorded performance, " + std::to_string(frames_.size()) + " frames";
  if (frames_.empty()) return clip;
  std::vector<double> t(times_.size());
  for (std::size_t i = 0; i < t.size(); ++i) t[i] = times_[i] - times_.front();

  // One scalar channel: skipped when it never leaves `rest` by more than tol.
  auto scalar = [&](auto get, float rest, float tol, ClipTrack track) {
    std::vector<float> v(frames_.size());
    bool moves = false;
    for (std::size_t i = 0; i < frames_.size(); ++i) {
      v[i] = get(frames_[i]);
      moves = moves || std::abs(v[i] - rest) > tol;
    }
    if (!moves) return;
    for (std::size_t i : reduce_linear_keys(t, v, 1, {tol})) {
      track.keys.push_back({t[i], v[i], Interpolation::Linear, std::nullopt, std::nullopt});
    }
    clip.tracks.push_back(std::move(track));
  };

  if (options_.actionUnits) {
    for (int au = 1; au <= kMaxActionUnit; ++au) {
      bool symmetric = true;
      for (const auto& f : frames_) symmetric = symmetric && f.actionUnits.left[au] == f.actionUnits.right[au];
      ClipTrack track;
      track.kind = TrackKind::ActionUnit;
      track.au = au;
      const float tol = options_.actionUnitTolerance;
      if (symmetric) {
        track.side = Side::Both;
        scalar([au](const RecordedState& f) { return f.actionUnits.left[au]; }, 0.0f, tol, track);
      } else {
        track.side = Side::Left;
        scalar([au](const RecordedState& f) { return f.actionUnits.left[au]; }, 0.0f, tol, track);
        track.side = Side::Right;
        scalar([au](const RecordedState& f) { return f.actionUnits.right[au]; }, 0.0f, tol, track);
      }
    }
  }
  if (options_.tones) {
    ClipTrack track;
    track.kind = TrackKind::Tone;
    track.tone = Tone::Sympathetic;
    scalar([](const RecordedState& f) { return f.sympathetic; }, 0.0f, options_.toneTolerance,
           track);
    track.tone = Tone::Parasympathetic;
    scalar([](const RecordedState& f) { return f.parasympathetic; }, 0.0f, options_.toneTolerance,
           track);
  }
  if (options_.effectors) {
    for (int e = 0; e < kEffectorCount; ++e) {
      ClipTrack track;
      track.kind = TrackKind::Effector;
      track.effector = static_cast<Effector>(e);
      scalar([e](const RecordedState& f) { return f.effectors[static_cast<Effector>(e)]; },
             effector_neutral(track.effector), options_.effectorTolerance, track);
    }
  }
  if (options_.head) {
    constexpr float kDeg = static_cast<float>(180.0 / std::numbers::pi);
    ClipTrack track;
    track.kind = TrackKind::Head;
    const float tol = options_.headToleranceDegrees;
    track.axis = HeadAxis::Yaw;
    scalar([](const RecordedState& f) { return f.head.yaw * kDeg; }, 0.0f, tol, track);
    track.axis = HeadAxis::Pitch;
    scalar([](const RecordedState& f) { return f.head.pitch * kDeg; }, 0.0f, tol, track);
    track.axis = HeadAxis::Roll;
    scalar([](const RecordedState& f) { return f.head.roll * kDeg; }, 0.0f, tol, track);
  }
  if (options_.eyes) {
    constexpr float kDeg = static_cast<float>(180.0 / std::numbers::pi);
    const float angle = options_.eyeToleranceDegrees, lid = options_.lidTolerance;
    for (Side eye : {Side::Left, Side::Right}) {
      ClipTrack track;
      track.kind = TrackKind::Eye;
      track.eye = eye;
      auto of = [eye](const RecordedState& f) -> const EyeState& {
        return eye == Side::Right ? f.rightEye : f.leftEye;
      };
      track.eyeAxis = EyeAxis::Yaw;
      scalar([&](const RecordedState& f) { return of(f).yaw * kDeg; }, 0.0f, angle, track);
      track.eyeAxis = EyeAxis::Pitch;
      scalar([&](const RecordedState& f) { return of(f).pitch * kDeg; }, 0.0f, angle, track);
      track.eyeAxis = EyeAxis::Lid;
      scalar([&](const RecordedState& f) { return of(f).lidClosure; }, 0.0f, lid, track);
    }
  }
  if (options_.gaze) {
    const Vec3f rest = FaceState{}.gazeTarget;
    const float tol = options_.gazeToleranceMetres;
    std::vector<float> v;
    v.reserve(frames_.size() * 3);
    bool moves = false;
    for (const auto& f : frames_) {
      v.insert(v.end(), {f.gaze.x, f.gaze.y, f.gaze.z});
      moves = moves || std::abs(f.gaze.x - rest.x) > tol || std::abs(f.gaze.y - rest.y) > tol ||
              std::abs(f.gaze.z - rest.z) > tol;
    }
    if (moves) {
      for (std::size_t i : reduce_linear_keys(t, v, 3, {tol, tol, tol})) {
        clip.gaze.push_back({t[i], "", frames_[i].gaze, Interpolation::Linear});
      }
    }
  }
  return clip;
}

}  // namespace vagus
