// The synergy model (paper, section 3.1) and gravity along the face.
#include <algorithm>
#include <cmath>

#include "vagus/physiology.h"

namespace vagus {

namespace {
float tone(float x) { return std::isfinite(x) ? std::clamp(x, 0.0f, 100.0f) : 0.0f; }
float unit(float x) { return std::clamp(x, 0.0f, 1.0f); }
}  // namespace

Effectors synergy(float sympathetic, float parasympathetic) {
  const float s = tone(sympathetic);
  const float p = tone(parasympathetic);
  Effectors e;
  // The printed Eq. 1 reads S/2 - P/2 + 0.5, which would flush the skin under sympathetic
  // tone; the paper's text and physiology (sympathetic vasoconstriction pales, parasympathetic
  // vasodilation flushes) give the opposite sign, which is what is used.
  e.skinTone = unit(0.5f + (p - s) / 200.0f);
  e.pupil = unit(0.5f + (s - p) / 200.0f);
  e.scleraRedness = unit(0.5f + (p - s) / 200.0f);
  e.sweat = unit(s / 100.0f);  // eccrine sweat glands are sympathetic only
  e.tearLine = 0.0f;
  return e;
}

UvPoint gravity_on_face(const HeadPose& head) {
  // Head-to-world rotation R = Ry(yaw) Rx(-pitch) Rz(-roll) (pitch > 0 looks up, roll > 0
  // brings the top of the head toward the left shoulder). Gravity in head space is
  // R^T (0, -1, 0) = (cos p sin r, -cos p cos r, -sin p); the face plane keeps x and y.
  const float p = std::isfinite(head.pitch) ? head.pitch : 0.0f;
  const float r = std::isfinite(head.roll) ? head.roll : 0.0f;
  return {std::cos(p) * std::sin(r), -std::cos(p) * std::cos(r)};
}

}  // namespace vagus
