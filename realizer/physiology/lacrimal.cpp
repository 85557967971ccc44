// LacrimalSystem: tear periods and where each tear is born.
#include <algorithm>
#include <cmath>

#include "vagus/physiology.h"

namespace vagus {

namespace {
constexpr int kMaxTearsPerStep = 8;
}  // namespace

void LacrimalSystem::step(double dt, float frequency, Side side, const FaceState& state,
                          std::vector<Tear>& tears) {
  if (!std::isfinite(frequency)) frequency = 0.0f;
  const double f = std::clamp(static_cast<double>(frequency), 0.0,
                              static_cast<double>(std::max(0.0f, options_.maxFrequency)));
  if (!(dt > 0.0)) dt = 0.0;
  // Blinks the oculomotor system began since the last call, however briefly a tick saw the
  // lid closed (both eyes blink together).
  const bool counted = seenBlinks_ && state.blinkCount != lastBlinkCount_;
  lastBlinkCount_ = state.blinkCount;
  seenBlinks_ = true;
  for (int eye = 0; eye < 2; ++eye) {
    const Side eyeSide = eye == 0 ? Side::Left : Side::Right;
    const bool on = f > 0.0 && (side == Side::Both || side == eyeSide);
    auto e = static_cast<std::size_t>(eye);
    if (!on) {
      active_[e] = false;
      phase_[e] = 0.0;
      blinked_[e] = false;
      continue;
    }
    if (!active_[e]) {
      // Fluid collects for a whole period before the first tear.
      active_[e] = true;
      phase_[e] = 0.0;
      blinked_[e] = false;
    }
    const float lid = eye == 0 ? state.leftEye.lidClosure : state.rightEye.lidClosure;
    const float au45 = state.actionUnits.get(45, eyeSide);
    if (counted || lid > options_.blinkClosure || au45 > options_.blinkClosure) blinked_[e] = true;
    // A long gap sheds at most kMaxTearsPerStep tears, not one per missed period.
    phase_[e] = std::min(phase_[e] + dt * f, static_cast<double>(kMaxTearsPerStep));
    while (phase_[e] >= 1.0) {
      phase_[e] -= 1.0;
      tears.push_back({eye, blinked_[e] ? Origin::LowerLid : Origin::Caruncle});
      blinked_[e] = false;
    }
  }
}

}  // namespace vagus
