// Physiology: the autonomic nervous system's synergy model and its effectors' dynamics,
// the pupillary light reflex, and the sweat and tear simulation (paper, section 3.1).
//
//   vagus::Physiology body({.seed = 7});
//   body.step(t, targets, state);   // every tick, after the oculomotor system
//
// Parts, each usable on its own (tests, tools):
//  - synergy(): tones S, P (0..100) -> effector targets (the paper's direct mapping);
//  - EffectorResponse: latency + cascaded first-order lags, separate rise and fall times;
//  - PupillaryLightReflex: Moon & Spencer steady state, Pamplona et al. latency, constriction
//    faster than dilation;
//  - LacrimalSystem: tear periods, blink detection, where a tear is born;
//  - SurfaceFluid: sweat droplets and tears as 2D particles in the face's UV space, rasterised
//    into FaceState::sweatTear (red: tears and their trails, green: sweat).
// docs/PHYSIOLOGY.md gives every figure with its source.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "vagus/channel_targets.h"
#include "vagus/face_state.h"

namespace vagus {

// ---------------------------------------------------------------------------------------
// Synergy model
// ---------------------------------------------------------------------------------------

// The paper's direct mapping from the tones (each clamped to 0..100) to the effectors:
//   skinTone      = 0.5 + (P - S) / 200   (P flushes, S pales; Eq. 1 prints the opposite sign)
//   pupil         = 0.5 + (S - P) / 200   (S dilates, P constricts)
//   scleraRedness = 0.5 + (P - S) / 200   (P reddens, S pales)
//   sweat         = S / 100               (S alone)
// tearLine is not a function of the tones (set to 0 here).
Effectors synergy(float sympathetic, float parasympathetic);

// ---------------------------------------------------------------------------------------
// Effector dynamics
// ---------------------------------------------------------------------------------------

// How one effector follows its target: a pure latency, then `stages` first-order lags in
// series, each with time constant rise (target above the stage) or fall (below). One stage is
// an exponential approach; many stages give the gamma-shaped response of Hoeks & Levelt.
struct EffectorDynamics {
  double latency = 0.0;  // seconds
  double rise = 0.0;     // seconds, time constant of each stage while increasing
  double fall = 0.0;     // seconds, while decreasing
  int stages = 1;        // 1..kMaxStages
  static constexpr int kMaxStages = 16;
};

// A target value delayed by `latency` and smoothed, on an explicit clock. The delay line keeps
// target changes for `latency` seconds, at most kMaxHistory of them (older ones are merged).
class EffectorResponse {
 public:
  static constexpr std::size_t kMaxHistory = 4096;

  explicit EffectorResponse(EffectorDynamics dynamics = {}, float initial = 0.0f);

  // Records the target in force from time t on and advances the output to t.
  float update(double t, float target);
  // Sets the output (and every stage) to `value` at time t: what an override does; the
  // delay line keeps recording so the response resumes from `value` when the override ends.
  void hold(double t, float target, float value);
  float value() const { return stages_[static_cast<std::size_t>(dynamics_.stages - 1)]; }
  const EffectorDynamics& dynamics() const { return dynamics_; }

 private:
  float delayed(double t) const;
  void record(double t, float target);
  void advance(double t);

  EffectorDynamics dynamics_;
  struct Sample { double time; float value; };
  std::vector<Sample> history_;  // ascending times; history_[head_..] is live
  std::size_t head_ = 0;
  std::array<float, EffectorDynamics::kMaxStages> stages_{};
  double now_ = 0.0;
  bool started_ = false;
};

// ---------------------------------------------------------------------------------------
// Pupillary light reflex
// ---------------------------------------------------------------------------------------

struct PupilOptions {
  float minDiameterMm = 1.85f;  // Pamplona et al. 2009 clamp
  float maxDiameterMm = 7.89f;
  float constrictionTime = 0.25f;  // s, first-order time constant toward a smaller pupil
  float dilationTime = 1.3f;       // s, toward a larger pupil (75 % recovery in 1.8 s)
  float minLatency = 0.15f;        // s, bounds on the Pamplona latency
  float maxLatency = 0.50f;
  // Luminance at which the light reflex leaves effectors.pupil at the synergy value.
  float referenceLuminance = 100.0f;  // cd/m2
  // Diameter span of the autonomic drive: pupil effector 0..1 adds -span/2..+span/2 mm.
  float autonomicSpanMm = 2.0f;
};

class PupillaryLightReflex {
 public:
  explicit PupillaryLightReflex(PupilOptions options = {});

  // Moon & Spencer 1944 steady state: D = 4.9 - 3 tanh(0.4 (log10 L_bl - 0.5)) mm, with
  // L in cd/m2 converted to blondels (x pi); luminance is floored at 1e-6 cd/m2.
  static float steady_diameter_mm(float luminanceCdM2);
  // Pamplona et al. 2009: tau = 253 - 14 ln L (ms), L in foot-lamberts (R = 0, no flicker),
  // clamped to [minLatency, maxLatency].
  float latency_s(float luminanceCdM2) const;

  // Advances to time t with the scene luminance in force from t on; returns the diameter.
  float update(double t, float luminanceCdM2);
  // Jumps to the steady state of the luminance (instant mode).
  void settle(double t, float luminanceCdM2);
  float diameter_mm() const { return diameter_; }
  const PupilOptions& options() const { return options_; }

 private:
  PupilOptions options_;
  struct Sample { double time; float luminance; };
  std::vector<Sample> history_;
  float diameter_ = 4.0f;
  double now_ = 0.0;
  bool started_ = false;
};

// ---------------------------------------------------------------------------------------
// Face layout in UV space, sweat and tears
// ---------------------------------------------------------------------------------------

struct UvPoint {
  float u = 0.0f, v = 0.0f;
};

// An elliptical spawn region for sweat; weight scales its share of the droplets (by area).
struct UvRegion {
  UvPoint centre;
  float radiusU = 0.0f, radiusV = 0.0f;
  float weight = 1.0f;
};

// A collider: the set of points within `radius` of the segment a-b (a circle when a == b).
// Droplets slide along its border instead of crossing it.
struct UvCapsule {
  UvPoint a, b;
  float radius = 0.0f;
};

// Where things are on the face, in the character's UV space (u, v in 0..1, v = 0 at texture
// row 0, v grows toward the top of the head, u grows toward the character's left). The
// default is the ICT-FaceKit layout, placed from the UVs of its Multi-PIE 68 landmarks.
struct FaceUvLayout {
  std::vector<UvRegion> sweatRegions;  // forehead, temples, upper lip
  std::vector<UvCapsule> colliders;    // brows, eyes, sides of the nose, lips
  UvPoint caruncle[2];                 // lacrimal caruncle (inner eye corner): [0] left, [1] right
  UvPoint lowerLid[2];                 // centre of the lower lid, below its margin
  float exitBelowV = 0.24f;            // droplets below this v have left the face (chin)
  float metresPerUv = 0.25f;           // physical size of one UV unit on the face

  static FaceUvLayout ict_facekit();
};

struct FluidOptions {
  // Spawning and growth.
  float sweatSpawnRate = 40.0f;     // droplets per second over all regions at sweat = 1
  float sweatSpawnRadiusMm = 0.25f; // radius of a new sweat droplet
  float sweatGrowthMm3PerS = 1.2f;  // secretion into each droplet per second at sweat = 1
  float tearVolumeMm3 = 14.0f;      // fluid of one tear (about a 1.9 mm hemisphere)
  // Physics (SI units on the face).
  float gravity = 9.81f;            // m/s2
  float pinning = 0.3f;             // contact-angle hysteresis factor (cos r - cos a)
  float surfaceTension = 0.072f;    // N/m, water
  float drag = 0.3f;                // m/s; viscous drag rate is drag / radius (1/s)
  float wander = 0.35f;             // lateral path noise, fraction of the driving force
  float wanderInterval = 0.15f;     // s between new wander directions
  // Colliders are ridges, not level ledges: a droplet against one is driven along its border
  // (downhill, else the way it slides, else toward the nearer end of the capsule) with this
  // fraction of the gravity along the face.
  float colliderShedding = 0.7f;
  float evaporationMm2PerS = 0.02f; // volume loss rate per mm of radius (diffusion-limited)
  float minRadiusMm = 0.08f;        // below this a droplet has evaporated
  double maxSubstep = 1.0 / 60.0;   // s; longer steps are subdivided
  double maxGap = 10.0;             // s; longer gaps simulate only their last maxGap seconds
  // Texture.
  float tearTrail = 0.55f;          // trail left by a moving tear, 0..1 of full red
  float tearTrailHalfLife = 8.0f;   // s
  float sweatTrail = 0.25f;         // wet path of a moving sweat droplet, 0..1 of full green
  float sweatTrailHalfLife = 3.0f;  // s
  float trailMinSpeed = 0.002f;     // m/s; slower droplets leave no trail
  float dropletFullHeightMm = 2.0f; // a droplet of this radius or more reaches 255
};

enum class FluidKind : std::uint8_t { Sweat, Tear };

struct Droplet {
  UvPoint position;
  UvPoint velocity;        // m/s along u and v
  float volumeMm3 = 0.0f;
  float radiusMm = 0.0f;   // of a hemispherical cap holding volumeMm3
  FluidKind kind = FluidKind::Sweat;
  float wanderAngle = 0.0f;
  float wanderClock = 0.0f;
  UvPoint contact;         // border tangent of the collider it touched last, or zero
};

// A small, fast, seedable generator (SplitMix64) so runs repeat exactly.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed = 1) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  float uniform() { return static_cast<float>(next() >> 40) * (1.0f / 16777216.0f); }  // [0,1)

 private:
  std::uint64_t state_;
};

// Sweat and tears on the face: 2D particles with mass and radius under gravity projected
// onto the face, pinning and viscous friction, merging on contact, colliders, evaporation and
// exit, at most maxParticles of them. Rasterised incrementally in 32x32 tiles.
class SurfaceFluid {
 public:
  static constexpr int kTile = 32;

  SurfaceFluid(FaceUvLayout layout, FluidOptions options, int textureSize, int maxParticles,
               std::uint64_t seed);

  // Advances by dt with the tangential gravity direction in UV (unit length or less: the
  // part of gravity along the face) and the sweat effector 0..1.
  void step(double dt, UvPoint gravityUv, float sweat);
  // Adds a droplet; when full, a tear replaces the smallest sweat droplet, sweat is dropped.
  // Returns false when nothing was added (full, or outside the texture).
  bool add(UvPoint position, float volumeMm3, FluidKind kind);
  std::span<const Droplet> droplets() const { return droplets_; }

  // Writes the texture; returns true when its content changed (then bumps revision). Keeps
  // the copy incremental while `texture` holds what the previous call wrote.
  bool rasterise(SweatTearTexture& texture);

  const FaceUvLayout& layout() const { return layout_; }
  const FluidOptions& options() const { return options_; }
  int texture_size() const { return size_; }
  int max_particles() const { return maxParticles_; }

 private:
  void substep(float dt, UvPoint gravityUv, float sweat);
  void spawn_sweat(float dt, float sweat);
  void merge();
  void collide(Droplet& d, UvPoint gravityUv) const;
  void deposit_trails(float dt);
  void decay_trails(float dt);

  FaceUvLayout layout_;
  FluidOptions options_;
  int size_;
  int tiles_;
  int maxParticles_;
  SplitMix64 rng_;
  std::vector<Droplet> droplets_;
  float regionAreaTotal_ = 0.0f;
  double spawnDebt_ = 0.0;
  double trailClock_ = 0.0;  // time since the trails last decayed
  // Texture layers: trails in 16-bit fixed point per channel (R tears, G sweat), the
  // composed RG8 image, and per-tile bookkeeping.
  std::vector<std::uint16_t> trail_;
  std::vector<std::uint8_t> image_;
  std::vector<std::uint8_t> trailTile_, dropTile_, prevDropTile_, dirtyTile_;
  std::vector<float> trailAge_;  // seconds since each tile's trail last decayed
  int trailSlice_ = 0;
  std::uint64_t revision_ = 0;
  bool firstImage_ = true;
  bool stepped_ = false;  // something changed since the last rasterise
  std::vector<std::uint32_t> grid_;  // scratch for merging
  std::vector<std::uint32_t> gridNext_;
};

// The lacrimal system of both eyes: every 1/frequency seconds each active eye sheds one tear;
// if the lid did not close during that period it wells up at the caruncle, else the blink
// has spread it and it drops from the centre of the lower lid. A blink is a rise of
// FaceState::blinkCount, or a lid closure or AU45 above blinkClosure at a step.
struct LacrimalOptions {
  float blinkClosure = 0.8f;      // lid closure (or AU45) above this counts as a blink
  float maxFrequency = 10.0f;     // tears per second, higher requests are clamped
};

class LacrimalSystem {
 public:
  enum class Origin : std::uint8_t { Caruncle, LowerLid };
  struct Tear { int eye; Origin origin; };  // eye 0 left, 1 right

  explicit LacrimalSystem(LacrimalOptions options = {}) : options_(options) {}
  // Advances by dt; appends the tears shed during it.
  void step(double dt, float frequency, Side side, const FaceState& state,
            std::vector<Tear>& tears);

 private:
  LacrimalOptions options_;
  std::array<double, 2> phase_{};
  std::array<bool, 2> blinked_{};
  std::array<bool, 2> active_{};
  std::uint64_t lastBlinkCount_ = 0;
  bool seenBlinks_ = false;
};

// ---------------------------------------------------------------------------------------
// Physiology
// ---------------------------------------------------------------------------------------

struct PhysiologyOptions {
  bool instant = false;      // the paper's direct mapping: no latency, no time constants
  std::uint64_t seed = 1;
  int textureSize = 512;     // sweat/tear texture, square, 32..4096 (rounded to tiles of 32)
  int maxParticles = 2000;   // bound on sweat droplets and tears together

  // Effector dynamics, in Effector order. Sources in docs/PHYSIOLOGY.md.
  std::array<EffectorDynamics, kEffectorCount> dynamics{{
      {0.5, 2.0, 4.0, 1},     // skinTone: blushing and pallor, no published constants
      {0.0, 0.092, 0.092, 11},// pupil (autonomic): Hoeks & Levelt, n = 10.1, tmax = 0.93 s
      {0.5, 3.0, 5.0, 1},     // scleraRedness: vasodilation, parameters
      {2.0, 1.0, 3.0, 2},     // sweat: SCR onset 1-3 s, peak about 3 s, fast decay 3 s
      {0.0, 3.0, 6.0, 1},     // tearLine: misty eyes grow and fade gradually
  }};
  PupilOptions pupil;
  LacrimalOptions lacrimal;
  FluidOptions fluid;
  FaceUvLayout layout = FaceUvLayout::ict_facekit();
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
  // effectors, pupilDiameterMm, luminance and sweatTear into `state`. A time earlier than
  // the previous one is treated as no time passing.
  void step(double t, const ChannelTargets& targets, FaceState& state);

  const PhysiologyOptions& options() const;
  const SurfaceFluid& fluid() const;
  // Tears shed since construction, by origin (for logs and tests).
  std::size_t tears_at_caruncle() const;
  std::size_t tears_at_lower_lid() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Gravity along the face, in UV axes, for a head pose: the face is taken as the plane facing
// +Z in head space, u along +X (character's left), v along +Y. Upright gives (0, -1); rolled
// 90 degrees toward the left shoulder gives (1, 0); looking straight up gives (0, 0).
UvPoint gravity_on_face(const HeadPose& head);

}  // namespace vagus
