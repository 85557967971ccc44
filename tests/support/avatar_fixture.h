// Test avatars generated in code: full-body skinned glTF figures of the kind people bring
// (Ready Player Me, VRM, MPFB, Unreal naming), with ARKit-named morph targets, JPEG and PNG
// textures, masked and blended hair cards and eye joints. The avatars people actually use
// mostly carry non-commercial licences, so no test depends on them; these are made here, and
// the truth about each (where its eyes, mouth corners and head are) comes with it.
//
// Character space as in character.h: metres, +Y up, +Z toward the viewer (the figure's front),
// +X the figure's left. The Vrm0 variant is written facing -Z, as VRM 0.x files are; its truth
// is given as the importer must place it (turned to face +Z).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace vagus::test {

enum class AvatarNaming : std::uint8_t {
  ReadyPlayerMe,  // Hips, Spine, Spine1, Spine2, Neck, Head, LeftEye, LeftShoulder, LeftArm, ...
                  // meshes Wolf3D_Head, Wolf3D_Body, EyeLeft, EyeRight, Wolf3D_Teeth, Wolf3D_Hair
  Vrm0,           // extensions.VRM (humanoid.humanBones, blendShapeMaster), facing -Z
  Vrm1,           // extensions.VRMC_vrm (humanoid.humanBones, expressions.preset)
  Mpfb,           // MakeHuman / MPFB: root, spine05..spine01, neck01, head, eye.L, shoulder01.L ...
  Unreal,         // pelvis, spine_01.., neck_01, head, FACIAL_L_Eye, clavicle_l, upperarm_l ...
};

struct AvatarOptions {
  AvatarNaming naming = AvatarNaming::ReadyPlayerMe;
  // Tessellation of every body part: 1 gives about 6k triangles, 3 about 50k (the benchmark's
  // avatar). Clamped to 1..6.
  int detail = 1;
  bool face = true;             // the 52 ARKit shapes on the head, with eyes, eye joints and
                                // teeth; false: a plain ellipsoid head, none of those
  int extraMorphTargets = 0;    // Ready Player Me's viseme shapes beyond the 52 ARKit ones, in
                                // its order (viseme_sil, viseme_PP, ...; at most 15; the benchmark: 8)
  bool jpegSkin = true;         // the skin's base colour as JPEG (else PNG)
  bool hairCards = true;        // hair cards: one MASK material, one BLEND material (PNG, alpha)
  bool eightInfluences = false; // JOINTS_1/WEIGHTS_1 carry influences 5..8
  // KHR_texture_transform (scale 0.5) on both skins' base colour textures; the skin then fills
  // the texture's top-left quadrant and the rest is magenta, so that ignoring it shows.
  bool textureTransform = false;
  bool eyeJoints = true;        // eye meshes skinned to the LeftEye/RightEye joints; false: no
                                // eye joints, the eyes skinned to the head
};

// Where things are, in character space of the bind pose, after import. Names and colours are
// empty or zero for the parts an avatar was made without (no face: no eyes, no teeth).
struct AvatarTruth {
  glm::vec3 leftEyeCentre{0.0f}, rightEyeCentre{0.0f};
  float eyeRadius = 0.0f;
  glm::vec3 leftMouthCorner{0.0f}, rightMouthCorner{0.0f};
  glm::vec3 noseTip{0.0f}, chin{0.0f};
  glm::vec3 headMin{0.0f}, headMax{0.0f};  // the head's skin, crown to chin
  glm::vec3 bodyMin{0.0f}, bodyMax{0.0f};
  glm::vec3 hairColour{0.0f};     // sRGB 0..1 of the hair texture's opaque texels
  glm::vec3 skinColour{0.0f};     // sRGB 0..1 of the skin texture's face texels
  glm::vec3 scleraColour{0.0f}, irisColour{0.0f};  // sRGB 0..1 of the eye texture
  std::string headJoint, neckJoint, leftEyeJoint, rightEyeJoint, leftUpperArmJoint,
      rightUpperArmJoint;         // the names this naming scheme gave them
  std::string headMesh, hairMaskMaterial, hairBlendMaterial, eyeMaterial, teethMaterial;
  std::string skinMaterial;       // the head's skin
  int triangles = 0, morphTargets = 0, textures = 0;
  int joints = 0, materials = 0;  // the skin's joints, the file's materials
};

// The avatar as GLB bytes (glTF 2.0 binary, every buffer and image embedded).
std::vector<unsigned char> make_avatar_glb(const AvatarOptions& options, AvatarTruth* truth = nullptr);
// The same written to `file` (its folder must exist).
void write_avatar_glb(const std::filesystem::path& file, const AvatarOptions& options,
                      AvatarTruth* truth = nullptr);

}  // namespace vagus::test
