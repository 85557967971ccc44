// The ICT-FaceKit face in UV space. Every figure comes from the vt coordinates of the
// Multi-PIE 68 landmark vertices of generic_neutral_mesh.obj (README, "Facial Landmarks"),
// e.g. brow 17-21 at v 0.80-0.81, eye corners 36/39 at (0.315, 0.719)/(0.401, 0.714), nose
// bridge 27 (0.500, 0.723) to alae 31/35 (0.433/0.567, 0.543), mouth corners 48/54
// (0.388/0.612, 0.442), lips 51/57 at v 0.510/0.359, chin 8 at v 0.283; and from the face's
// vertex positions: v 0.85-0.96 is forehead (hairline near v 1), u < 0.15 the jaw and ears.
// Landmarks with x < 0 (the character's right) have u < 0.5. Shapes are mirrored at u = 0.5.
#include "vagus/physiology.h"

namespace vagus {

namespace {
UvPoint mirror(UvPoint p) { return {1.0f - p.u, p.v}; }
UvCapsule mirror(const UvCapsule& c) { return {mirror(c.a), mirror(c.b), c.radius}; }
}  // namespace

FaceUvLayout FaceUvLayout::ict_facekit() {
  FaceUvLayout l;
  // Eccrine sweat glands are densest on the forehead; temples and upper lip follow.
  l.sweatRegions = {
      {{0.500f, 0.905f}, 0.170f, 0.050f, 1.0f},   // forehead
      {{0.195f, 0.810f}, 0.028f, 0.045f, 0.8f},   // right temple
      {{0.805f, 0.810f}, 0.028f, 0.045f, 0.8f},   // left temple
      {{0.500f, 0.526f}, 0.045f, 0.008f, 0.6f},   // upper lip (philtrum, under the nose)
  };
  // Right-side shapes (u < 0.5); the left side is mirrored below.
  const UvCapsule right[] = {
      // Brow ridge along landmarks 17-21.
      {{0.243f, 0.800f}, {0.298f, 0.816f}, 0.012f},
      {{0.298f, 0.816f}, {0.353f, 0.816f}, 0.012f},
      {{0.353f, 0.816f}, {0.415f, 0.811f}, 0.012f},
      {{0.415f, 0.811f}, {0.460f, 0.804f}, 0.012f},
      // Eye opening between corners 36 and 39 (lids 37-41).
      {{0.325f, 0.717f}, {0.391f, 0.717f}, 0.011f},
      // Side wall of the nose from near the inner canthus down to the ala (31).
      {{0.463f, 0.700f}, {0.449f, 0.590f}, 0.010f},
      {{0.449f, 0.578f}, {0.428f, 0.552f}, 0.016f},
  };
  for (const UvCapsule& c : right) {
    l.colliders.push_back(c);
    l.colliders.push_back(mirror(c));
  }
  // The lips as one stadium over corners 48-54 and lip landmarks 51, 57.
  l.colliders.push_back({{0.462f, 0.435f}, {0.538f, 0.435f}, 0.075f});
  // Caruncle just outside the inner corner of the eye opening; lower lid just below its
  // margin (landmarks 40, 41 / 46, 47).
  l.caruncle[1] = {0.406f, 0.708f};
  l.caruncle[0] = mirror(l.caruncle[1]);
  l.lowerLid[1] = {0.350f, 0.700f};
  l.lowerLid[0] = mirror(l.lowerLid[1]);
  l.exitBelowV = 0.24f;
  l.metresPerUv = 0.25f;
  return l;
}

}  // namespace vagus
