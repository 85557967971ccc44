// Physiology: the synergy model with effector dynamics, the pupillary light reflex, the
// lacrimal system and the sweat and tear simulation, stepped on the caller's clock.
#include "vagus/physiology.h"

#include <algorithm>
#include <cmath>

namespace vagus {

namespace {
float unit(float x) { return std::clamp(x, 0.0f, 1.0f); }
bool has_override(float v) { return std::isfinite(v); }
}  // namespace

struct Physiology::Impl {
  explicit Impl(PhysiologyOptions o)
      : options(std::move(o)),
        plr(options.pupil),
        lacrimal(options.lacrimal),
        fluid(options.layout, options.fluid, options.textureSize, options.maxParticles,
              options.seed) {
    const Effectors rest = synergy(0.0f, 0.0f);
    for (int i = 0; i < kEffectorCount; ++i)
      responses[static_cast<std::size_t>(i)] =
          EffectorResponse(options.dynamics[static_cast<std::size_t>(i)], rest[static_cast<Effector>(i)]);
  }

  PhysiologyOptions options;
  std::array<EffectorResponse, kEffectorCount> responses;
  PupillaryLightReflex plr;
  LacrimalSystem lacrimal;
  SurfaceFluid fluid;
  std::vector<LacrimalSystem::Tear> tears;
  std::size_t caruncleTears = 0, lowerLidTears = 0;
  double last = 0.0;
  bool started = false;
};

Physiology::Physiology(PhysiologyOptions options)
    : impl_(std::make_unique<Impl>(std::move(options))) {}
Physiology::~Physiology() = default;
Physiology::Physiology(Physiology&&) noexcept = default;
Physiology& Physiology::operator=(Physiology&&) noexcept = default;

const PhysiologyOptions& Physiology::options() const { return impl_->options; }
const SurfaceFluid& Physiology::fluid() const { return impl_->fluid; }
std::size_t Physiology::tears_at_caruncle() const { return impl_->caruncleTears; }
std::size_t Physiology::tears_at_lower_lid() const { return impl_->lowerLidTears; }

void Physiology::step(double t, const ChannelTargets& targets, FaceState& state) {
  Impl& m = *impl_;
  if (!std::isfinite(t)) t = m.last;
  if (!m.started) {
    m.started = true;
    m.last = t;
  }
  if (t < m.last) t = m.last;
  const double dt = t - m.last;
  m.last = t;

  const float s = std::isfinite(targets.sympathetic) ? std::clamp(targets.sympathetic, 0.0f, 100.0f) : 0.0f;
  const float p = std::isfinite(targets.parasympathetic) ? std::clamp(targets.parasympathetic, 0.0f, 100.0f) : 0.0f;
  const float luminance = std::isfinite(targets.luminance) ? std::max(targets.luminance, 0.0f) : 100.0f;
  const bool tearsOn = std::isfinite(targets.tearFrequency) && targets.tearFrequency > 0.0f;

  Effectors target = synergy(s, p);
  target.tearLine = tearsOn ? 1.0f : 0.0f;

  // Each effector: an override wins at once while it lasts; otherwise the tone-driven target
  // through the effector's latency and lags. The response keeps recording the tone target
  // under an override, so it relaxes from the override value once the override ends.
  Effectors e;
  for (int i = 0; i < kEffectorCount; ++i) {
    const auto k = static_cast<Effector>(i);
    const float o = targets.effectorOverride[static_cast<std::size_t>(i)];
    EffectorResponse& r = m.responses[static_cast<std::size_t>(i)];
    if (has_override(o)) {
      if (!m.options.instant) r.hold(t, target[k], unit(o));
      e[k] = unit(o);
    } else if (m.options.instant) {
      e[k] = target[k];
    } else {
      e[k] = unit(r.update(t, target[k]));
    }
  }

  // Pupil: the autonomic drive a (0.5 neutral) and the light reflex diameter D_L combine as
  //   effectors.pupil  = a + (D_L - D_ref) / (D_max - D_min)       (clamped 0..1)
  //   pupilDiameterMm  = D_L + (a - 0.5) * autonomicSpanMm          (clamped D_min..D_max)
  // with D_ref the steady diameter at the reference luminance, so that at that luminance
  // the effector is exactly the synergy value. An override of the pupil is final.
  const PupilOptions& po = m.plr.options();
  float lightDiameter;
  if (m.options.instant) {
    m.plr.settle(t, luminance);
    lightDiameter = m.plr.diameter_mm();
  } else {
    lightDiameter = m.plr.update(t, luminance);
  }
  const float reference = std::clamp(PupillaryLightReflex::steady_diameter_mm(po.referenceLuminance),
                                     po.minDiameterMm, po.maxDiameterMm);
  const float drive = e.pupil;
  if (!has_override(targets.effectorOverride[static_cast<std::size_t>(Effector::Pupil)]))
    e.pupil = unit(drive + (lightDiameter - reference) / (po.maxDiameterMm - po.minDiameterMm));
  state.pupilDiameterMm = std::clamp(lightDiameter + (drive - 0.5f) * po.autonomicSpanMm,
                                     po.minDiameterMm, po.maxDiameterMm);

  // Tears: the lacrimal system decides when and where; the fluid simulation runs them.
  m.tears.clear();
  m.lacrimal.step(dt, targets.tearFrequency, targets.tearSide, state, m.tears);
  const FaceUvLayout& layout = m.fluid.layout();
  for (const LacrimalSystem::Tear& tear : m.tears) {
    const bool caruncle = tear.origin == LacrimalSystem::Origin::Caruncle;
    const UvPoint at = caruncle ? layout.caruncle[tear.eye] : layout.lowerLid[tear.eye];
    m.fluid.add(at, m.options.fluid.tearVolumeMm3, FluidKind::Tear);
    ++(caruncle ? m.caruncleTears : m.lowerLidTears);
  }
  m.fluid.step(dt, gravity_on_face(state.head), e.sweat);
  m.fluid.rasterise(state.sweatTear);

  state.sympathetic = s;
  state.parasympathetic = p;
  state.effectors = e;
  state.luminance = luminance;
}

}  // namespace vagus
