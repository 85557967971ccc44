// Skin and eye maps generated in code: ICT-FaceKit and the built-in head carry no textures.
// Everything here is plain CPU data (testable without GL); mesh_upload.cpp and
// skin_textures.cpp upload it.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "vagus/character.h"

namespace vagus::gl {

// Pre-integrated skin diffuse (Penner 2011): rgb per texel, linear, row-major, row 0 first.
// x: N.L mapped from [-1, 1] to [0, 1]; y: curvature, 1/r = kLutMaxCurvaturePerMm * y^2.
// The diffusion profile is the six-Gaussian skin fit of d'Eon & Luebke (GPU Gems 3, ch. 14).
inline constexpr float kLutMaxCurvaturePerMm = 0.5f;
std::vector<float> make_skin_lut(int width, int height);

// Tileable detail texture, RGBA8: R low-frequency albedo variation, G pore height,
// B wrinkle ridges (horizontal creases in UV; the fallback where the CreaseField gives no
// direction), A vein pattern for the sclera.
std::vector<std::uint8_t> make_detail_texture(int size, std::uint32_t seed);

// Per-vertex skin attributes from the rest mesh: x blood perfusion (cheeks, nose, lips,
// ears, forehead; 0..1), y curvature LUT coordinate (0..1), z cavity/ambient occlusion
// (0.5..1), w eyebrow density (0..1; the heads carry no hair). Vertices outside
// [0, skinVertexCount) get (0, 0, 1, 0); UV-seam copies take their original's values.
std::vector<glm::vec4> compute_skin_attributes(const Character& character);

// Per-vertex vermilion (the red part of the lips), 0..1, for skin vertices: from the
// mouth's opening in the skin (its boundary edges between the eyes' level and the chin), a
// band around it in the frontal plane whose height follows the adult lip (upper vermilion
// about 0.13, lower 0.15 interocular distances at the midline, narrowing toward the corners
// and ending at them). All zero when the skin has no mouth opening.
std::vector<float> compute_vermilion(const Character& character);

// Per-vertex curvature in 1/m from neighbouring normals (exposed for tests).
std::vector<float> vertex_curvature(const Character& character);

}  // namespace vagus::gl
