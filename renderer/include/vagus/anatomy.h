// Anatomy: what the parts of an imported character are. The joints of its skeleton by role,
// found from the common naming schemes (Ready Player Me / Mixamo, VRM humanoid, MPFB /
// MakeHuman, Unreal / MetaHuman) or a VRM file's own humanoid map; the head, its face region
// and its landmarks, placed from the ARKit shapes' displacement fields (eyeBlink_L, jawOpen,
// mouthSmile_L, ...). The camera frames the head from it, the rig turns the eye and head
// joints named here, and the physiology effects are confined to the face region.
//
// CPU code without GL, like the rest of character.h.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace vagus {

struct Character;

// Skeleton roles, named as VRM's humanoid bones (VRM 1.0, VRMC_vrm.humanoid.humanBones).
enum class JointRole : std::uint8_t {
  Hips,
  Spine,
  Chest,
  UpperChest,
  Neck,
  Head,
  Jaw,
  LeftEye,
  RightEye,
  LeftShoulder,
  RightShoulder,
  LeftUpperArm,
  RightUpperArm,
  LeftLowerArm,
  RightLowerArm,
  LeftHand,
  RightHand,
  LeftUpperLeg,
  RightUpperLeg,
  LeftLowerLeg,
  RightLowerLeg,
  LeftFoot,
  RightFoot,
};
inline constexpr std::size_t kJointRoleCount = 23;
inline constexpr std::array<const char*, kJointRoleCount> kJointRoleNames = {
    "hips",          "spine",         "chest",        "upperChest",    "neck",
    "head",          "jaw",           "leftEye",      "rightEye",      "leftShoulder",
    "rightShoulder", "leftUpperArm",  "rightUpperArm", "leftLowerArm", "rightLowerArm",
    "leftHand",      "rightHand",     "leftUpperLeg", "rightUpperLeg", "leftLowerLeg",
    "rightLowerLeg", "leftFoot",      "rightFoot"};

// Which convention the joint names followed (the first scheme that named the head wins;
// a VRM file's own humanoid map comes before any name).
enum class NamingScheme : std::uint8_t { None, Vrm, ReadyPlayerMe, Mpfb, Unreal };
inline constexpr std::array<const char*, 5> kNamingSchemeNames = {"none", "vrm", "ready-player-me",
                                                                  "mpfb", "unreal"};

// Points of the face in character space (metres), each with whether it was found.
enum class Landmark : std::uint8_t {
  LeftEyeOuter,   // the character's left eye, lateral canthus
  LeftEyeInner,
  LeftUpperLid,   // upper lid margin, at the pupil
  LeftLowerLid,
  RightEyeOuter,
  RightEyeInner,
  RightUpperLid,
  RightLowerLid,
  NoseTip,
  LeftMouthCorner,
  RightMouthCorner,
  UpperLip,       // the upper lip's midpoint
  LowerLip,
  Chin,
};
inline constexpr std::size_t kLandmarkCount = 14;
inline constexpr std::array<const char*, kLandmarkCount> kLandmarkNames = {
    "leftEyeOuter",  "leftEyeInner",  "leftUpperLid",    "leftLowerLid",     "rightEyeOuter",
    "rightEyeInner", "rightUpperLid", "rightLowerLid",   "noseTip",          "leftMouthCorner",
    "rightMouthCorner", "upperLip",   "lowerLip",        "chin"};

struct Anatomy {
  NamingScheme scheme = NamingScheme::None;
  // Character::joints index per role, -1 where the skeleton has none.
  std::array<int, kJointRoleCount> joints{};
  // The head: an axis-aligned box around the skin above the neck, in the bind pose.
  bool hasHead = false;
  glm::vec3 headMin{0.0f}, headMax{0.0f};
  // The face region: where the ARKit shapes move the skin (every expression's moved
  // vertices, grown a little), as a box and per vertex (faceWeight[i] in 0..1, empty when no
  // face was found). The physiology effects (skin tone, sweat, tension) stay inside it.
  bool hasFace = false;
  glm::vec3 faceMin{0.0f}, faceMax{0.0f};
  std::vector<float> faceWeight;
  std::array<glm::vec3, kLandmarkCount> landmarks{};
  std::array<bool, kLandmarkCount> hasLandmark{};
  // The whole figure in the bind pose.
  glm::vec3 bodyMin{0.0f}, bodyMax{0.0f};

  Anatomy() { joints.fill(-1); }
  int joint(JointRole r) const { return joints[static_cast<std::size_t>(r)]; }
  bool has(Landmark l) const { return hasLandmark[static_cast<std::size_t>(l)]; }
  const glm::vec3& at(Landmark l) const { return landmarks[static_cast<std::size_t>(l)]; }
};

// A vertex belongs to the face region when some expression moves it more than this (metres):
// far above the shapes' numerical noise (ICT: 10 um), below any visible motion.
inline constexpr float kFaceMoveThreshold = 0.5e-3f;
// Anatomy::faceWeight falls from 1 at the face region to 0 over this distance (metres).
inline constexpr float kFaceWeightFalloff = 0.015f;
// The distance field behind faceWeight is computed on a grid of at most this many cells
// (the cell grows for a larger figure); 2^21 cells is 8 MB of floats.
inline constexpr std::size_t kMaxFaceGridCells = std::size_t{1} << 21;

// Joints by role from the VRM humanoid map, then the joint names (case-insensitive, after any
// "Armature|" or "mixamorig:" prefix). Returns the scheme that named the head.
NamingScheme find_joint_roles(const Character& character,
                              std::array<int, kJointRoleCount>& joints);

// Fits Character::leftEye/rightEye, where no sclera gave them, to an avatar's eye meshes
// (material kind Eyeball or Sclera, parts or materials named for the eyes: EyeLeft, Wolf3D_Eye,
// SK_EyeRight, eye.L; else the vertices skinned wholly to an eye joint), else places them at the eye joints' bind
// positions. +X is the character's left. True when it set either eye.
bool fit_avatar_eyes(Character& character, std::string* log = nullptr);

// Finds the anatomy of a character from its joints, parts and morph targets. `log` (optional)
// gets one line per finding and per thing not found. Cheap (one pass over the morph deltas):
// loaders call it, and it is not stored in caches.
Anatomy find_anatomy(const Character& character, std::string* log = nullptr);

}  // namespace vagus
