// Named limits that more than one module checks against: the BML vocabulary refuses or clamps
// attribute values with them, and the module that owns the behaviour applies the same bound.
// Limits that only one module uses stay in its own header.
#pragma once

namespace vagus {

// vg:animation speed: slower or faster is clamped, with a warning (realizer/expressions/clip).
inline constexpr double kMinAnimationSpeed = 0.01;
inline constexpr double kMaxAnimationSpeed = 100.0;

// Highest accepted blink rate; higher values are clamped (one blink every 0.5 s;
// realizer/oculomotor).
inline constexpr float kMaxBlinkRatePerMinute = 120.0f;

}  // namespace vagus
