// Pupillary light reflex: Moon & Spencer steady state, Pamplona et al. latency, asymmetric
// first-order dynamics (constriction faster than dilation).
#include <algorithm>
#include <cmath>
#include <numbers>

#include "vagus/physiology.h"

namespace vagus {

namespace {
constexpr float kMinLuminance = 1e-6f;         // cd/m2, floor before the logarithms
constexpr float kCdM2PerFootLambert = 3.426f;  // 1 fL = 1/pi cd/ft2 = 3.426 cd/m2
constexpr std::size_t kMaxHistory = 4096;

float sane_luminance(float l) {
  return std::isfinite(l) ? std::max(l, kMinLuminance) : 100.0f;
}
}  // namespace

PupillaryLightReflex::PupillaryLightReflex(PupilOptions options) : options_(options) {
  if (!(options_.minDiameterMm > 0.0f)) options_.minDiameterMm = 1.85f;
  if (!(options_.maxDiameterMm > options_.minDiameterMm))
    options_.maxDiameterMm = options_.minDiameterMm + 6.0f;
  options_.minLatency = std::max(0.0f, options_.minLatency);
  options_.maxLatency = std::max(options_.minLatency, options_.maxLatency);
  diameter_ = std::clamp(steady_diameter_mm(options_.referenceLuminance),
                         options_.minDiameterMm, options_.maxDiameterMm);
}

float PupillaryLightReflex::steady_diameter_mm(float luminanceCdM2) {
  const float blondels = sane_luminance(luminanceCdM2) * std::numbers::pi_v<float>;
  return 4.9f - 3.0f * std::tanh(0.4f * (std::log10(blondels) - 0.5f));
}

float PupillaryLightReflex::latency_s(float luminanceCdM2) const {
  const float footLamberts = sane_luminance(luminanceCdM2) / kCdM2PerFootLambert;
  const float ms = 253.0f - 14.0f * std::log(footLamberts);
  return std::clamp(ms / 1000.0f, options_.minLatency, options_.maxLatency);
}

void PupillaryLightReflex::settle(double t, float luminanceCdM2) {
  const float l = sane_luminance(luminanceCdM2);
  history_.clear();
  history_.push_back({-1e300, l});
  diameter_ = std::clamp(steady_diameter_mm(l), options_.minDiameterMm, options_.maxDiameterMm);
  now_ = t;
  started_ = true;
}

float PupillaryLightReflex::update(double t, float luminanceCdM2) {
  const float l = sane_luminance(luminanceCdM2);
  if (!started_) {
    // The eye arrives adapted to the first luminance it sees.
    settle(t, l);
    return diameter_;
  }
  if (t < now_) t = now_;
  // Zero-order hold backward: the luminance sampled now has been in force since the last call.
  if (history_.back().luminance != l) {
    if (history_.back().time >= now_) history_.back().luminance = l;
    else history_.push_back({now_, l});
    if (history_.size() > kMaxHistory) history_.erase(history_.begin() + 1);
  }
  // The retina answers the current stimulus after its latency (shorter for brighter light).
  const double latency = latency_s(l);
  auto luminanceAt = [&](double x) {
    auto it = std::upper_bound(history_.begin(), history_.end(), x,
                               [](double v, const Sample& s) { return v < s.time; });
    return it == history_.begin() ? history_.front().luminance : std::prev(it)->luminance;
  };
  double a = now_;
  while (a < t) {
    double b = t;
    auto next = std::upper_bound(history_.begin(), history_.end(), a - latency,
                                 [](double v, const Sample& s) { return v < s.time; });
    if (next != history_.end()) b = std::min(b, next->time + latency);
    if (b <= a) b = t;
    const float target = std::clamp(steady_diameter_mm(luminanceAt(a - latency)),
                                    options_.minDiameterMm, options_.maxDiameterMm);
    const double tau = target < diameter_ ? options_.constrictionTime : options_.dilationTime;
    if (tau <= 0.0) diameter_ = target;
    else diameter_ += static_cast<float>((target - diameter_) * (1.0 - std::exp(-(b - a) / tau)));
    a = b;
  }
  now_ = t;
  // Keep only the change in force at now - maxLatency and later ones.
  const double horizon = now_ - options_.maxLatency;
  std::size_t drop = 0;
  while (drop + 1 < history_.size() && history_[drop + 1].time <= horizon) ++drop;
  if (drop > 0) history_.erase(history_.begin(), history_.begin() + static_cast<std::ptrdiff_t>(drop));
  diameter_ = std::clamp(diameter_, options_.minDiameterMm, options_.maxDiameterMm);
  return diameter_;
}

}  // namespace vagus
