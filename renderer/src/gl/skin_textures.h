// The skin's textures, bound on units 0..2 for the face programs: the pre-integrated skin
// LUT, the tileable detail (pores, wrinkles, veins; made again for a new map seed) and
// FaceState's sweat/tear texture, re-uploaded only when its revision changes (a black
// texture stands in while a state has none).
#pragma once

#include <cstdint>

#include "gl/gl_handles.h"
#include "vagus/face_state.h"

namespace vagus::gl {

class SkinTextures {
 public:
  // SkinDesc::mapSeed (0: 1) seeds the detail texture.
  void create(std::uint32_t mapSeed);
  void upload_detail(std::uint32_t mapSeed);
  void update_sweat_tear(const SweatTearTexture& st);
  // Unit 0 the LUT, 1 the detail, 2 the sweat/tear texture (see set_face_uniforms).
  void bind() const;

 private:
  GlTexture lut_, detail_, sweatTear_, blackTexture_;
  std::uint64_t sweatRevision_ = ~0ull;
  int sweatW_ = 0, sweatH_ = 0;
  bool sweatPresent_ = false;
};

}  // namespace vagus::gl
