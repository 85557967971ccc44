// EffectorResponse: latency (a delay line of target changes) followed by first-order lags.
#include <algorithm>
#include <cmath>

#include "vagus/physiology.h"

namespace vagus {

namespace {
// Longest integration piece relative to the shortest stage time constant, for cascades (one
// stage is integrated exactly over any length), and a cap on pieces per update.
constexpr double kPieceFraction = 0.5;
constexpr int kMaxPieces = 2048;
}  // namespace

EffectorResponse::EffectorResponse(EffectorDynamics dynamics, float initial)
    : dynamics_(dynamics) {
  dynamics_.stages = std::clamp(dynamics_.stages, 1, EffectorDynamics::kMaxStages);
  if (!(dynamics_.latency >= 0.0)) dynamics_.latency = 0.0;
  if (!(dynamics_.rise >= 0.0)) dynamics_.rise = 0.0;
  if (!(dynamics_.fall >= 0.0)) dynamics_.fall = 0.0;
  stages_.fill(initial);
  // Before the first target the body rested at `initial`.
  history_.push_back({-1e300, initial});
}

void EffectorResponse::record(double t, float target) {
  if (!std::isfinite(target)) target = history_.back().value;
  Sample& last = history_.back();
  if (last.value == target) return;
  if (last.time >= t) {
    last.value = target;  // several targets at one instant: the last one counts
    // Collapse with the previous sample if equal, to keep the line short.
    if (history_.size() - head_ > 1 && history_[history_.size() - 2].value == target)
      history_.pop_back();
    return;
  }
  history_.push_back({t, target});
  if (history_.size() - head_ > kMaxHistory) {
    // Too many changes within the latency: merge the two oldest live changes.
    history_.erase(history_.begin() + static_cast<std::ptrdiff_t>(head_) + 1);
  }
}

float EffectorResponse::delayed(double t) const {
  // Last sample at or before t.
  auto first = history_.begin() + static_cast<std::ptrdiff_t>(head_);
  auto it = std::upper_bound(first, history_.end(), t,
                             [](double x, const Sample& s) { return x < s.time; });
  if (it == first) return first->value;
  return std::prev(it)->value;
}

void EffectorResponse::advance(double t) {
  const double dt = t - now_;
  if (dt <= 0.0) return;
  const int n = dynamics_.stages;
  const double shortest = std::max(1e-6, std::min(dynamics_.rise, dynamics_.fall));
  const double maxPiece = n > 1 ? std::max(shortest * kPieceFraction, dt / kMaxPieces) : dt;

  double a = now_;
  while (a < t) {
    // The delayed input changes where a recorded change plus the latency falls: end the
    // piece there so the input is constant over it.
    double b = std::min(t, a + maxPiece);
    const double delayedA = a - dynamics_.latency;
    auto first = history_.begin() + static_cast<std::ptrdiff_t>(head_);
    auto next = std::upper_bound(first, history_.end(), delayedA,
                                 [](double x, const Sample& s) { return x < s.time; });
    if (next != history_.end()) b = std::min(b, next->time + dynamics_.latency);
    if (b <= a) b = std::min(t, a + maxPiece);  // guard against rounding
    const float input = delayed(delayedA);
    const double h = b - a;
    float in = input;
    for (int k = 0; k < n; ++k) {
      float& s = stages_[static_cast<std::size_t>(k)];
      const double tau = in > s ? dynamics_.rise : dynamics_.fall;
      if (tau <= 0.0) {
        s = in;
      } else {
        s += static_cast<float>((in - s) * (1.0 - std::exp(-h / tau)));
      }
      in = s;
    }
    a = b;
  }
  now_ = t;
  // Drop changes that can no longer be reached (keep the one in force at now - latency).
  const double horizon = now_ - dynamics_.latency;
  while (head_ + 1 < history_.size() && history_[head_ + 1].time <= horizon) ++head_;
  if (head_ > 64 && head_ * 2 > history_.size()) {
    history_.erase(history_.begin(), history_.begin() + static_cast<std::ptrdiff_t>(head_));
    head_ = 0;
  }
}

float EffectorResponse::update(double t, float target) {
  if (!started_) {
    started_ = true;
    now_ = t;
  }
  if (t < now_) t = now_;
  // The target sampled at t is taken as in force since the previous update (zero-order hold
  // backward), so a response without latency or lag equals its target at once.
  record(now_, target);
  advance(t);
  return value();
}

void EffectorResponse::hold(double t, float target, float value) {
  if (!started_) {
    started_ = true;
    now_ = t;
  }
  if (t < now_) t = now_;
  record(now_, target);
  advance(t);
  if (std::isfinite(value)) stages_.fill(value);
}

}  // namespace vagus
