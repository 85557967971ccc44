// SurfaceFluid: sweat droplets and tears as 2D particles in UV space, and their texture.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

#include "vagus/physiology.h"

namespace vagus {

namespace {

constexpr float kPi = std::numbers::pi_v<float>;
constexpr float kWaterDensity = 1000.0f;  // kg/m3
constexpr float kRestSpeed = 1e-5f;       // m/s: slower counts as resting
constexpr int kMinTextureSize = 32;
constexpr int kMaxTextureSize = 4096;
constexpr int kMaxSubsteps = 2400;
constexpr int kTrailSlices = 8;      // trail decay is spread over this many frames
constexpr float kMergeCellMm = 2.0f;  // merge grid cell, about the size of a running bead

// Radius of a hemispherical cap holding `volume` (both in mm units): V = 2/3 pi r^3.
float cap_radius(float volumeMm3) {
  return std::cbrt(std::max(volumeMm3, 0.0f) * (3.0f / (2.0f * kPi)));
}

UvPoint closest_on_segment(UvPoint p, UvPoint a, UvPoint b) {
  const float du = b.u - a.u, dv = b.v - a.v;
  const float len2 = du * du + dv * dv;
  float s = 0.0f;
  if (len2 > 0.0f) s = std::clamp(((p.u - a.u) * du + (p.v - a.v) * dv) / len2, 0.0f, 1.0f);
  return {a.u + s * du, a.v + s * dv};
}

bool inside_region(const UvRegion& r, UvPoint p) {
  if (r.radiusU <= 0.0f || r.radiusV <= 0.0f) return false;
  const float x = (p.u - r.centre.u) / r.radiusU, y = (p.v - r.centre.v) / r.radiusV;
  return x * x + y * y <= 1.0f;
}

int round_texture_size(int size) {
  size = std::clamp(size, kMinTextureSize, kMaxTextureSize);
  return (size + SurfaceFluid::kTile - 1) / SurfaceFluid::kTile * SurfaceFluid::kTile;
}

}  // namespace

SurfaceFluid::SurfaceFluid(FaceUvLayout layout, FluidOptions options, int textureSize,
                           int maxParticles, std::uint64_t seed)
    : layout_(std::move(layout)),
      options_(options),
      size_(round_texture_size(textureSize)),
      tiles_(size_ / kTile),
      maxParticles_(std::max(0, maxParticles)),
      rng_(seed ^ 0x5357454154ull) {  // a stream of its own, apart from other users of seed
  if (!(layout_.metresPerUv > 0.0f)) layout_.metresPerUv = 0.25f;
  for (const UvRegion& r : layout_.sweatRegions)
    regionAreaTotal_ += std::max(0.0f, r.weight) * std::max(0.0f, r.radiusU) *
                        std::max(0.0f, r.radiusV);
  droplets_.reserve(static_cast<std::size_t>(maxParticles_));
  const auto tileCount = static_cast<std::size_t>(tiles_ * tiles_);
  trailTile_.assign(tileCount, 0);
  dropTile_.assign(tileCount, 0);
  prevDropTile_.assign(tileCount, 0);
  dirtyTile_.assign(tileCount, 0);
  trailAge_.assign(tileCount, 0.0f);
}

bool SurfaceFluid::add(UvPoint p, float volumeMm3, FluidKind kind) {
  if (!(p.u >= 0.0f && p.u < 1.0f && p.v >= 0.0f && p.v < 1.0f)) return false;
  if (!(volumeMm3 > 0.0f) || !std::isfinite(volumeMm3)) return false;
  stepped_ = true;
  Droplet d;
  d.position = p;
  d.volumeMm3 = volumeMm3;
  d.radiusMm = cap_radius(volumeMm3);
  d.kind = kind;
  d.wanderAngle = rng_.uniform() * 2.0f * kPi;
  d.wanderClock = rng_.uniform() * options_.wanderInterval;
  if (static_cast<int>(droplets_.size()) < maxParticles_) {
    droplets_.push_back(d);
    return true;
  }
  if (kind != FluidKind::Tear) return false;
  // Full: a tear is worth more than the smallest bead of sweat.
  auto victim = droplets_.end();
  for (auto it = droplets_.begin(); it != droplets_.end(); ++it)
    if (it->kind == FluidKind::Sweat && (victim == droplets_.end() || it->volumeMm3 < victim->volumeMm3))
      victim = it;
  if (victim == droplets_.end()) return false;
  *victim = d;
  return true;
}

void SurfaceFluid::step(double dt, UvPoint gravityUv, float sweat) {
  if (!(dt > 0.0) || !std::isfinite(dt)) return;
  if (!std::isfinite(sweat)) sweat = 0.0f;
  sweat = std::clamp(sweat, 0.0f, 1.0f);
  if (!std::isfinite(gravityUv.u) || !std::isfinite(gravityUv.v)) gravityUv = {0.0f, -1.0f};
  dt = std::min(dt, std::max(options_.maxGap, 0.0));
  trailClock_ += dt;
  stepped_ = true;
  const double maxSub = std::max(options_.maxSubstep, 1e-4);
  const int n = std::clamp(static_cast<int>(std::ceil(dt / maxSub)), 1, kMaxSubsteps);
  const auto h = static_cast<float>(dt / n);
  for (int i = 0; i < n; ++i) substep(h, gravityUv, sweat);
}

void SurfaceFluid::spawn_sweat(float dt, float sweat) {
  if (regionAreaTotal_ <= 0.0f || sweat <= 0.0f) return;
  spawnDebt_ += static_cast<double>(options_.sweatSpawnRate) * sweat * dt;
  const float volume = 2.0f / 3.0f * kPi * std::pow(options_.sweatSpawnRadiusMm, 3.0f);
  while (spawnDebt_ >= 1.0) {
    spawnDebt_ -= 1.0;
    // A region by its weighted area, then a uniform point in its ellipse.
    float pick = rng_.uniform() * regionAreaTotal_;
    const UvRegion* region = &layout_.sweatRegions.back();
    for (const UvRegion& r : layout_.sweatRegions) {
      const float a = std::max(0.0f, r.weight) * std::max(0.0f, r.radiusU) * std::max(0.0f, r.radiusV);
      if (pick < a) { region = &r; break; }
      pick -= a;
    }
    const float radius = std::sqrt(rng_.uniform());
    const float angle = rng_.uniform() * 2.0f * kPi;
    const UvPoint p{region->centre.u + radius * region->radiusU * std::cos(angle),
                    region->centre.v + radius * region->radiusV * std::sin(angle)};
    add(p, volume, FluidKind::Sweat);
  }
}

void SurfaceFluid::collide(Droplet& d, UvPoint g) const {
  d.contact = {0.0f, 0.0f};
  // Two passes settle a droplet caught where colliders overlap.
  for (int pass = 0; pass < 2; ++pass) {
    bool moved = false;
    for (const UvCapsule& c : layout_.colliders) {
      const UvPoint q = closest_on_segment(d.position, c.a, c.b);
      float nu = d.position.u - q.u, nv = d.position.v - q.v;
      const float dist2 = nu * nu + nv * nv;
      if (dist2 >= c.radius * c.radius) continue;
      const float dist = std::sqrt(dist2);
      if (dist > 1e-9f) {
        nu /= dist;
        nv /= dist;
      } else {
        // On the spine: leave across the segment, toward the top of the face.
        float su = c.b.u - c.a.u, sv = c.b.v - c.a.v;
        const float len = std::sqrt(su * su + sv * sv);
        if (len > 0.0f) { nu = -sv / len; nv = su / len; } else { nu = 0.0f; nv = 1.0f; }
        if (nv < 0.0f) { nu = -nu; nv = -nv; }
      }
      d.position = {q.u + nu * c.radius, q.v + nv * c.radius};
      // Tangent of the border along which the ridge sheds the fluid: downhill where gravity
      // has a part along it, else the way the droplet already slides, else toward the nearer
      // end of the spine (so chains of capsules hand a droplet on instead of trapping it).
      float tu = -nv, tv = nu;
      const float gt = g.u * tu + g.v * tv;
      const float vt = d.velocity.u * tu + d.velocity.v * tv;
      float side;
      if (std::abs(gt) > 0.02f * std::sqrt(g.u * g.u + g.v * g.v)) {
        side = gt;
      } else if (std::abs(vt) > kRestSpeed) {
        side = vt;
      } else {
        const float su = c.b.u - c.a.u, sv = c.b.v - c.a.v;
        const float along = (d.position.u - 0.5f * (c.a.u + c.b.u)) * su +
                            (d.position.v - 0.5f * (c.a.v + c.b.v)) * sv;
        side = std::abs(along) > 1e-9f ? along * (tu * su + tv * sv) : d.position.u - q.u;
      }
      if (side < 0.0f) { tu = -tu; tv = -tv; }
      d.contact = {tu, tv};
      // Keep only the velocity along the border: the droplet slides around.
      const float vn = d.velocity.u * nu + d.velocity.v * nv;
      if (vn < 0.0f) {
        d.velocity.u -= vn * nu;
        d.velocity.v -= vn * nv;
      }
      moved = true;
    }
    if (!moved) break;
  }
}

void SurfaceFluid::substep(float dt, UvPoint g, float sweat) {
  spawn_sweat(dt, sweat);
  const float gAlong = options_.gravity * std::min(1.0f, std::sqrt(g.u * g.u + g.v * g.v));
  const float invScale = 1.0f / layout_.metresPerUv;
  const float growth = options_.sweatGrowthMm3PerS * sweat * dt;
  const float evaporation = options_.evaporationMm2PerS * dt;
  const float retention = options_.pinning * options_.surfaceTension * 2.0f;  // N per m of radius
  for (Droplet& d : droplets_) {
    // Volume: secretion from the glands under a sweat bead, diffusion-limited evaporation.
    if (d.kind == FluidKind::Sweat && growth > 0.0f) {
      for (const UvRegion& r : layout_.sweatRegions)
        if (inside_region(r, d.position)) { d.volumeMm3 += growth; break; }
    }
    d.volumeMm3 -= evaporation * d.radiusMm;
    d.radiusMm = cap_radius(d.volumeMm3);
    if (d.radiusMm < options_.minRadiusMm) { d.volumeMm3 = 0.0f; continue; }

    // Forces per unit mass (m/s2): gravity along the face plus path noise, held back by the
    // contact line (pinning, static and kinetic) and by viscous drag in the film.
    const float r = d.radiusMm * 1e-3f;
    const float mass = kWaterDensity * d.volumeMm3 * 1e-9f;
    const float hold = retention * r / mass;
    d.wanderClock += dt;
    if (d.wanderClock >= options_.wanderInterval) {
      d.wanderClock = 0.0f;
      d.wanderAngle = rng_.uniform() * 2.0f * kPi;
    }
    float au = options_.gravity * g.u + options_.wander * gAlong * std::cos(d.wanderAngle) +
               options_.colliderShedding * gAlong * d.contact.u;
    float av = options_.gravity * g.v + options_.wander * gAlong * std::sin(d.wanderAngle) +
               options_.colliderShedding * gAlong * d.contact.v;
    const float drive = std::sqrt(au * au + av * av);
    const float speed = std::sqrt(d.velocity.u * d.velocity.u + d.velocity.v * d.velocity.v);
    if (speed < kRestSpeed) {
      if (drive <= hold) {  // pinned: the contact line holds it
        d.velocity = {0.0f, 0.0f};
        continue;
      }
      au -= hold * au / drive;
      av -= hold * av / drive;
    } else {
      au -= hold * d.velocity.u / speed;
      av -= hold * d.velocity.v / speed;
    }
    const float beta = options_.drag / r;  // 1/s, implicit so stiff drag stays stable
    UvPoint v{(d.velocity.u + dt * au) / (1.0f + beta * dt),
              (d.velocity.v + dt * av) / (1.0f + beta * dt)};
    if (speed >= kRestSpeed && v.u * d.velocity.u + v.v * d.velocity.v <= 0.0f) v = {0.0f, 0.0f};
    d.velocity = v;
    d.position.u += v.u * dt * invScale;
    d.position.v += v.v * dt * invScale;
    collide(d, g);
    // Off the face (below the chin) or about to leave the texture.
    const float ruv = r * invScale;
    if (d.position.v < layout_.exitBelowV || d.position.u < ruv || d.position.u > 1.0f - ruv ||
        d.position.v < ruv || d.position.v > 1.0f - ruv)
      d.volumeMm3 = 0.0f;
  }
  merge();
  deposit_trails(dt);
  droplets_.erase(std::remove_if(droplets_.begin(), droplets_.end(),
                                 [](const Droplet& d) { return !(d.volumeMm3 > 0.0f); }),
                  droplets_.end());
}

void SurfaceFluid::merge() {
  if (droplets_.size() < 2) return;
  // Uniform grid of cells kMergeCellMm across; each pair is looked for by its larger droplet
  // within twice that droplet's radius, so one large drop costs a wider search for itself
  // alone instead of coarsening the grid for everyone.
  const float mmToUv = 1e-3f / layout_.metresPerUv;
  const float cell = std::max(kMergeCellMm * mmToUv, 1.0f / 1024.0f);
  const int cells = std::clamp(static_cast<int>(1.0f / cell), 1, 1024);
  const float cellUv = 1.0f / static_cast<float>(cells);
  constexpr std::uint32_t kNone = 0xFFFFFFFFu;
  grid_.assign(static_cast<std::size_t>(cells) * static_cast<std::size_t>(cells), kNone);
  gridNext_.assign(droplets_.size(), kNone);
  auto cellOf = [cells](float x) { return std::clamp(static_cast<int>(x * cells), 0, cells - 1); };
  for (std::uint32_t i = 0; i < droplets_.size(); ++i) {
    if (!(droplets_[i].volumeMm3 > 0.0f)) continue;
    const auto c = static_cast<std::size_t>(cellOf(droplets_[i].position.v)) * static_cast<std::size_t>(cells) +
                   static_cast<std::size_t>(cellOf(droplets_[i].position.u));
    gridNext_[i] = grid_[c];
    grid_[c] = i;
  }
  for (std::uint32_t i = 0; i < droplets_.size(); ++i) {
    Droplet& a = droplets_[i];
    if (!(a.volumeMm3 > 0.0f)) continue;
    const int cu = cellOf(a.position.u), cv = cellOf(a.position.v);
    const int k = std::max(1, static_cast<int>(std::ceil(2.0f * a.radiusMm * mmToUv / cellUv)));
    for (int y = std::max(0, cv - k); y <= std::min(cells - 1, cv + k); ++y) {
      for (int x = std::max(0, cu - k); x <= std::min(cells - 1, cu + k); ++x) {
        for (std::uint32_t j = grid_[static_cast<std::size_t>(y) * static_cast<std::size_t>(cells) +
                                     static_cast<std::size_t>(x)];
             j != kNone; j = gridNext_[j]) {
          if (j == i) continue;
          Droplet& b = droplets_[j];
          if (!(b.volumeMm3 > 0.0f)) continue;
          if (b.radiusMm > a.radiusMm || (b.radiusMm == a.radiusMm && j < i)) continue;
          const float du = a.position.u - b.position.u, dv = a.position.v - b.position.v;
          const float reach = (a.radiusMm + b.radiusMm) * mmToUv;
          if (du * du + dv * dv >= reach * reach) continue;
          // Coalescence: volume and momentum are kept, the centre moves to the centroid.
          const float va = a.volumeMm3, vb = b.volumeMm3, v = va + vb;
          a.position = {(a.position.u * va + b.position.u * vb) / v,
                        (a.position.v * va + b.position.v * vb) / v};
          a.velocity = {(a.velocity.u * va + b.velocity.u * vb) / v,
                        (a.velocity.v * va + b.velocity.v * vb) / v};
          if (vb > va) a.kind = b.kind;
          a.volumeMm3 = v;
          a.radiusMm = cap_radius(v);
          b.volumeMm3 = 0.0f;
        }
      }
    }
  }
}

void SurfaceFluid::deposit_trails(float /*dt*/) {
  if (trail_.empty()) {
    trail_.assign(static_cast<std::size_t>(size_) * static_cast<std::size_t>(size_) * 2, 0);
  }
  const float toPx = 1e-3f / layout_.metresPerUv * static_cast<float>(size_);
  for (const Droplet& d : droplets_) {
    if (!(d.volumeMm3 > 0.0f)) continue;
    const float speed = std::sqrt(d.velocity.u * d.velocity.u + d.velocity.v * d.velocity.v);
    if (speed < options_.trailMinSpeed) continue;
    const int channel = d.kind == FluidKind::Tear ? 0 : 1;
    const float strength = channel == 0 ? options_.tearTrail : options_.sweatTrail;
    if (strength <= 0.0f) continue;
    const auto value = static_cast<std::uint16_t>(std::clamp(strength, 0.0f, 1.0f) * 65535.0f);
    // The film behind a moving droplet is narrower than the droplet.
    const float rpx = std::max(0.6f * d.radiusMm * toPx, 0.75f);
    const float cx = d.position.u * static_cast<float>(size_) - 0.5f;
    const float cy = d.position.v * static_cast<float>(size_) - 0.5f;
    const int x0 = std::max(0, static_cast<int>(std::floor(cx - rpx)));
    const int x1 = std::min(size_ - 1, static_cast<int>(std::ceil(cx + rpx)));
    const int y0 = std::max(0, static_cast<int>(std::floor(cy - rpx)));
    const int y1 = std::min(size_ - 1, static_cast<int>(std::ceil(cy + rpx)));
    const float r2 = rpx * rpx;
    for (int y = y0; y <= y1; ++y) {
      const float dy = static_cast<float>(y) - cy;
      std::uint16_t* row = trail_.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(size_) * 2;
      for (int x = x0; x <= x1; ++x) {
        const float dx = static_cast<float>(x) - cx;
        if (dx * dx + dy * dy > r2) continue;
        std::uint16_t& t = row[x * 2 + channel];
        t = std::max(t, value);
      }
    }
    for (int ty = y0 / kTile; ty <= y1 / kTile; ++ty)
      for (int tx = x0 / kTile; tx <= x1 / kTile; ++tx)
        trailTile_[static_cast<std::size_t>(ty * tiles_ + tx)] = 1,
        dirtyTile_[static_cast<std::size_t>(ty * tiles_ + tx)] = 1;
  }
}

void SurfaceFluid::decay_trails(float dt) {
  if (trail_.empty()) return;
  // Trails fade slowly (half-lives of seconds), so each call decays one slice of the active
  // tiles by the time they have waited: kTrailSlices times less work per frame, and each
  // tile's decay stays exact in total.
  ++trailSlice_;
  for (int tile = 0; tile < tiles_ * tiles_; ++tile) {
    const auto t = static_cast<std::size_t>(tile);
    if (!trailTile_[t]) { trailAge_[t] = 0.0f; continue; }
    trailAge_[t] += dt;
    if ((tile + trailSlice_) % kTrailSlices != 0) continue;
    const float age = trailAge_[t];
    trailAge_[t] = 0.0f;
    if (age <= 0.0f) continue;
    auto factor = [age](float halfLife) -> std::uint32_t {
      if (!(halfLife > 0.0f)) return 0;
      return std::min<std::uint32_t>(
          static_cast<std::uint32_t>(std::exp(-std::numbers::ln2_v<float> * age / halfLife) * 65536.0f),
          65535);
    };
    const std::uint32_t fr = factor(options_.tearTrailHalfLife);
    const std::uint32_t fg = factor(options_.sweatTrailHalfLife);
    const int tx = tile % tiles_, ty = tile / tiles_;
    std::uint32_t any = 0;
    for (int y = ty * kTile; y < (ty + 1) * kTile; ++y) {
      std::uint16_t* p = trail_.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(size_) +
                                          static_cast<std::size_t>(tx * kTile)) * 2;
      for (int i = 0; i < kTile; ++i) {
        p[2 * i] = static_cast<std::uint16_t>((p[2 * i] * fr) >> 16);
        p[2 * i + 1] = static_cast<std::uint16_t>((p[2 * i + 1] * fg) >> 16);
        any |= static_cast<std::uint32_t>(p[2 * i]) | p[2 * i + 1];
      }
    }
    dirtyTile_[t] = 1;
    if (!any) trailTile_[t] = 0;
  }
}

bool SurfaceFluid::rasterise(SweatTearTexture& texture) {
  const auto n = static_cast<std::size_t>(size_);
  if (image_.empty()) {
    if (droplets_.empty() && trail_.empty()) return false;  // still nothing to show
    image_.assign(n * n * 2, 0);
    if (trail_.empty()) trail_.assign(n * n * 2, 0);
  }
  if (!stepped_ && !firstImage_) {
    // Nothing happened since the last call: the image stands; copy it if need be.
    if (texture.revision == revision_ && texture.width == size_ && texture.height == size_ &&
        texture.rg.size() == image_.size())
      return false;
    texture.width = size_;
    texture.height = size_;
    texture.rg = image_;
    texture.revision = revision_;
    return true;
  }
  stepped_ = false;
  decay_trails(static_cast<float>(trailClock_));
  trailClock_ = 0.0;

  // Tiles covered by droplets now; with those covered before and the trails, they are the
  // only ones whose content can change.
  std::fill(dropTile_.begin(), dropTile_.end(), 0);
  const float toPx = 1e-3f / layout_.metresPerUv * static_cast<float>(size_);
  const float fs = static_cast<float>(size_);
  for (const Droplet& d : droplets_) {
    const float rpx = std::max(d.radiusMm * toPx, 0.75f);
    const float cx = d.position.u * fs - 0.5f, cy = d.position.v * fs - 0.5f;
    const int x0 = std::clamp(static_cast<int>(std::floor(cx - rpx)), 0, size_ - 1);
    const int x1 = std::clamp(static_cast<int>(std::ceil(cx + rpx)), 0, size_ - 1);
    const int y0 = std::clamp(static_cast<int>(std::floor(cy - rpx)), 0, size_ - 1);
    const int y1 = std::clamp(static_cast<int>(std::ceil(cy + rpx)), 0, size_ - 1);
    for (int ty = y0 / kTile; ty <= y1 / kTile; ++ty)
      for (int tx = x0 / kTile; tx <= x1 / kTile; ++tx)
        dropTile_[static_cast<std::size_t>(ty * tiles_ + tx)] = 1;
  }
  bool changed = false;
  for (std::size_t i = 0; i < dirtyTile_.size(); ++i) {
    dirtyTile_[i] |= dropTile_[i] | prevDropTile_[i];
    changed |= dirtyTile_[i] != 0;
  }
  if (firstImage_) {
    std::fill(dirtyTile_.begin(), dirtyTile_.end(), 1);
    changed = true;
  }
  // Dirty tiles restart from the trails.
  for (int ty = 0; ty < tiles_; ++ty) {
    for (int tx = 0; tx < tiles_; ++tx) {
      if (!dirtyTile_[static_cast<std::size_t>(ty * tiles_ + tx)]) continue;
      for (int y = ty * kTile; y < (ty + 1) * kTile; ++y) {
        const std::size_t base = (static_cast<std::size_t>(y) * n + static_cast<std::size_t>(tx * kTile)) * 2;
        for (std::size_t i = 0; i < kTile * 2; ++i)
          image_[base + i] = static_cast<std::uint8_t>(trail_[base + i] >> 8);
      }
    }
  }
  // Each droplet is a spherical cap: height sqrt(1 - d^2), scaled by its size so that small
  // beads read as thin film; sub-texel beads keep their area as intensity.
  for (const Droplet& d : droplets_) {
    const float truePx = d.radiusMm * toPx;
    const float rpx = std::max(truePx, 0.75f);
    const float coverage = truePx < rpx ? (truePx * truePx) / (rpx * rpx) : 1.0f;
    const float peak = 255.0f * coverage *
                       std::min(1.0f, d.radiusMm / std::max(options_.dropletFullHeightMm, 1e-3f));
    const int channel = d.kind == FluidKind::Tear ? 0 : 1;
    const float cx = d.position.u * fs - 0.5f, cy = d.position.v * fs - 0.5f;
    const int x0 = std::max(0, static_cast<int>(std::floor(cx - rpx)));
    const int x1 = std::min(size_ - 1, static_cast<int>(std::ceil(cx + rpx)));
    const int y0 = std::max(0, static_cast<int>(std::floor(cy - rpx)));
    const int y1 = std::min(size_ - 1, static_cast<int>(std::ceil(cy + rpx)));
    const float inv2 = 1.0f / (rpx * rpx);
    for (int y = y0; y <= y1; ++y) {
      const float dy = static_cast<float>(y) - cy;
      std::uint8_t* row = image_.data() + static_cast<std::size_t>(y) * n * 2;
      for (int x = x0; x <= x1; ++x) {
        const float dx = static_cast<float>(x) - cx;
        const float q = 1.0f - (dx * dx + dy * dy) * inv2;
        if (q <= 0.0f) continue;
        const auto value = static_cast<std::uint8_t>(peak * std::sqrt(q) + 0.5f);
        std::uint8_t& t = row[x * 2 + channel];
        t = std::max(t, value);
      }
    }
  }
  prevDropTile_.swap(dropTile_);
  // The texture holds our last image when it carries our revision; then only dirty tiles
  // need copying, and nothing at all when nothing changed.
  const bool holdsLast = !firstImage_ && texture.revision == revision_ && texture.width == size_ &&
                         texture.height == size_ && texture.rg.size() == image_.size();
  if (!changed && holdsLast) return false;
  struct ClearDirty {  // every exit from here on has consumed the dirty set
    std::vector<std::uint8_t>& tiles;
    ~ClearDirty() { std::fill(tiles.begin(), tiles.end(), 0); }
  } clearDirty{dirtyTile_};
  if (changed) ++revision_;
  const bool incremental = changed && holdsLast;
  firstImage_ = false;
  if (incremental) {
    for (int ty = 0; ty < tiles_; ++ty) {
      for (int tx = 0; tx < tiles_; ++tx) {
        if (!dirtyTile_[static_cast<std::size_t>(ty * tiles_ + tx)]) continue;
        for (int y = ty * kTile; y < (ty + 1) * kTile; ++y) {
          const std::size_t base = (static_cast<std::size_t>(y) * n + static_cast<std::size_t>(tx * kTile)) * 2;
          std::memcpy(texture.rg.data() + base, image_.data() + base, kTile * 2);
        }
      }
    }
  } else {
    texture.width = size_;
    texture.height = size_;
    texture.rg = image_;
  }
  texture.revision = revision_;
  return true;
}

}  // namespace vagus
