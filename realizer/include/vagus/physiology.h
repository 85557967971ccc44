// Physiology: the autonomic nervous system's synergy model and its effectors' dynamics,
// the pupillary light reflex, and the sweat and tear simulation (paper, section 3.1).
#pragma once

#include <cstdint>
#include <memory>

#include "vagus/channel_targets.h"
#include "vagus/face_state.h"

namespace vagus {

struct PhysiologyOptions {
  bool instant = false;      // the paper's direct mapping: no latency, no time constants
  std::uint64_t seed = 1;
  int textureSize = 512;     // sweat/tear texture, square
  int maxParticles = 2000;   // bound on sweat droplets and tears together
};

class Physiology {
 public:
  explicit Physiology(PhysiologyOptions options = {});
  ~Physiology();
  Physiology(Physiology&&) noexcept;
  Physiology& operator=(Physiology&&) noexcept;

  // Advances from the previous call to time t (seconds, non-decreasing). Reads the tone and
  // effector targets, light and tears from `targets`, the head pose and lid closure already in
  // `state` (blinks feed the lacrimal system), and writes sympathetic, parasympathetic,
  // effectors, pupilDiameterMm, luminance and sweatTear into `state`.
  void step(double t, const ChannelTargets& targets, FaceState& state);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vagus
