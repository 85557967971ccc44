// Where the scalp hair grows and which way it lies, from the rest mesh alone: the heads
// carry no hair, and a fitted skull makes the same rule work on any head with two eyes.
// Plain CPU data (testable without GL); hair_pass.cpp uploads it.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "vagus/character.h"

namespace vagus::gl {

// The cranial vault: a sphere fitted (least squares) to the skin above the brows.
struct Skull {
  glm::vec3 centre{0.0f};
  float radius = 0.0f;
  glm::vec3 eyeMid{0.0f};  // midpoint of the eye centres
  float interocular = 0.0f;
  bool valid = false;
};
Skull fit_skull(const Character& character);

// The hairline as an elevation (radians, from the skull centre; 0 at its equator, up
// positive) per azimuth (0 straight ahead, pi at the back), for a short male-pattern
// crop: the forehead line, the temple points, the sideburns, the arc over the ears and the
// nape. Elevations are offsets from the eye centres' own elevation, so the line follows
// where the head carries its face.
struct Hairline {
  // About 6 cm above the brows (a third of the face's height) on an adult vault.
  float front = 0.95f;       // at the midline
  float temple = 1.05f;      // the receded corners either side of the forehead
  float temporal = 0.80f;    // the line's dip above the temple, toward the sideburn
  float sideburn = -0.12f;   // in front of the ear, down to the tragus' top
  float overEar = 0.12f;     // the arc above the ear, a finger's width over it
  float behindEar = -0.30f;  // down behind the ear, over the mastoid
  float nape = -0.55f;       // the back hairline
  float feather = 0.05f;     // half-width of the soft edge (radians)
  // Short back and sides: the hair is this fraction of the crown's length up to the arc over
  // the ears and reaches full length taperHeight (radians) above it.
  float sideLength = 0.35f;
  float taperHeight = 0.6f;
};
float hairline_elevation(const Hairline& line, float azimuth);

// How the brows' hair differs from the scalp's: shorter, and lying almost flat along the skin
// from the brow's head by the nose out toward its tail.
// Strand spacing: scalp hair grows at about 200 per cm^2 (0.7 mm apart), a strand here stands
// for a small tuft; brow hairs are finer and denser.
inline constexpr float kScalpLean = 1.8f;      // along the skin per unit of height: ~30 degrees
inline constexpr float kScalpCell = 0.0009f;   // metres between strands
inline constexpr float kBrowLength = 0.0022f;  // metres off the skin, whatever the scalp's
inline constexpr float kBrowLean = 5.0f;       // ~11 degrees: brow hairs lie almost flat
inline constexpr float kBrowCell = 0.00035f;

struct HairLayout {
  Skull skull;
  // Per vertex: the comb direction in the rest pose (unit, tangent to the skin; zero where no
  // hair grows) and the coverage in w (0 bare skin .. 1 full density).
  std::vector<glm::vec4> strands;
  // Per vertex: the length (a fraction of HairDesc::length, the crown's; 0: a brow, whose
  // hairs are kBrowLength whatever the scalp's), the lean (kScalpLean,
  // kBrowLean), the strand spacing (kScalpCell, kBrowCell) and the roots' shade (how much the
  // innermost layer darkens the skin: the scalp's 1, the brows' less, their skin is painted).
  std::vector<glm::vec4> shape;
  // The skin triangles with any hair (indices into Character::positions): the brows' first
  // (browIndexCount of them), then the scalp's. The brows stay with HairStyle::None.
  std::vector<std::uint32_t> indices;
  std::size_t browIndexCount = 0;
};
// Empty (no indices) when the character has no skin or no eyes to place the skull by.
HairLayout compute_hair_layout(const Character& character, const Hairline& line = {});

// The strands' roots: one per cell of a periodic 3D lattice, jittered within 0.1..0.9 of its
// cell, sampled at `texelsPerCell` texels per cell edge into a tileable RGBA8 volume of
// (cells * texelsPerCell)^3 texels, x fastest: R the distance to the nearest root in cells
// (0..kStrandFieldRange mapped to 0..255), G, B and A that root's three random numbers
// (its length, whether it grows at a thin hairline, its shade). One trilinear fetch in the
// shader instead of a search of the neighbouring cells.
inline constexpr float kStrandFieldRange = 1.0f;
std::vector<std::uint8_t> make_strand_field(int cells, int texelsPerCell, std::uint32_t seed);

}  // namespace vagus::gl
