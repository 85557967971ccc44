// The AU rig: the abstraction layer between FACS Action Units and a character's morph targets
// and joints (Tisserand et al. 2020, section 3). A mapping file (JSON, see docs/CHARACTERS.md)
// lists for each Action Unit and side the morph targets, joint rotations, head rotations or eye
// rotations it drives, each with a weight. Intensities are 0..1 and blend linearly; every morph
// weight is clamped to 0..limits.morphWeight (default 1) after summing. A negative morph weight
// is an antagonist: it pulls the shape past its rest, the other way (AU4 lowering the inner
// brows by browInnerUp's reverse), but only as far as no positive term lifts the shape: with P
// the positive sum and N the antagonists', the weight is P - max(0, N - 2 P), within
// -limits.morphWeight..limits.morphWeight. AU1+4 keeps AU1's raised inner brows at every
// intensity, since the rule scales with it: the combination at FACS grade B is the one at E,
// smaller.
//
// Use, once per character:
//     std::string log;
//     auto rig = vagus::CharacterRig::create(character, &log);   // finds the built-in mapping
// then per frame:
//     const vagus::DeformedMesh& mesh = rig->update(faceState);  // positions + normals
// The Character must outlive the CharacterRig. Lower-level pieces (Rig: FaceState -> RigPose,
// Deformer: RigPose -> DeformedMesh) are public for tests, benchmarks and other renderers.
//
// Order of deformation: neutral + identity modes + expression morphs, then eyeballs rotated
// about their fitted centres (FaceState eye yaw/pitch plus AU61-64), then joints (glTF skins),
// then the head pose (FaceState head plus AU51-58) as a rigid rotation about the head pivot,
// blended into the neck (weight 1 above neckTopY, 0 below neckBaseY), then smooth normals.
// On a skinned avatar whose anatomy names them, the eye joints carry the gaze and the head
// and neck joints the head pose instead, and the body is posed (BodyPoseOptions).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include "vagus/character.h"
#include "vagus/face_state.h"

namespace vagus {

// What one term of an Action Unit drives.
enum class RigChannel : std::uint8_t {
  Morph,      // a morph target (Character::expressions) by name; weight at intensity 1
  Joint,      // a joint (Character::joints) rotated about `axis`; weight in radians
  HeadYaw,    // added to FaceState::head; weight in radians at intensity 1
  HeadPitch,
  HeadRoll,
  EyeYaw,     // added to both eyes' yaw; weight in radians at intensity 1
  EyePitch,
};

struct RigTerm {
  RigChannel channel = RigChannel::Morph;
  std::string target;          // morph target or joint name (Morph, Joint)
  float weight = 1.0f;
  glm::vec3 axis{1.0f, 0.0f, 0.0f};  // Joint: rotation axis in the joint's local frame
  bool optional = false;  // a character without the target is not worth a warning
};

// The realisation of one Action Unit. Terms in `left` follow the AU's left intensity, `right`
// its right intensity, `both` the mean of the two (ActionUnits::get(au, Side::Both)).
struct ActionUnitRig {
  int actionUnit = 0;
  std::string name;  // FACS name, "Lip corner puller"
  std::vector<RigTerm> left, right, both;
};

// The eyeLook shapes that make the lids follow the eyeball (they do not rotate it).
struct GazeLids {
  std::string up, down, in, out;  // morph target names; empty: none
};

// Extrapolating a shape further than this breaks any mesh.
inline constexpr float kMaxMorphWeightLimit = 2.0f;

struct AuMapping {
  std::string name;    // "ict-facekit", "arkit"
  std::string source;  // file it was read from, or empty
  std::vector<ActionUnitRig> actionUnits;
  // EyeState::lidClosure (blinks merged with AU43/45/46 by the realizer) drives these terms;
  // each morph weight is the max of its AU-driven value and the lid closure.
  std::vector<RigTerm> lidClosureLeft, lidClosureRight;
  GazeLids gazeLidsLeft, gazeLidsRight;
  float gazeLidFullYaw = 0.61f;    // radians of eye yaw at which the eyeLookIn/Out weight is 1
  float gazeLidFullPitch = 0.52f;  // radians of eye pitch at which eyeLookUp/Down weight is 1
  // The largest summed morph weight (limits.morphWeight, 1 .. kMaxMorphWeightLimit): above 1 a
  // shape is extrapolated, for characters whose shapes stop short of the FACS appearance at
  // intensity E (docs/EXPRESSIONS.md, the AU calibration).
  float maxMorphWeight = 1.0f;
  // Limits applied to the summed rotations (radians).
  float maxEyeYaw = 0.79f, maxEyePitch = 0.61f;
  float maxHeadYaw = 1.40f, maxHeadPitch = 0.90f, maxHeadRoll = 0.70f;

  const ActionUnitRig* find(int au) const {
    for (const auto& a : actionUnits)
      if (a.actionUnit == au) return &a;
    return nullptr;
  }
  // How many distinct AUs have at least one term.
  int covered_action_units() const;
};

// The mapping file format (JSON). Returns nullopt and fills *error on malformed input.
std::optional<AuMapping> parse_au_mapping(std::string_view json, std::string* error);
std::optional<AuMapping> load_au_mapping(const std::filesystem::path& file, std::string* error);

// The folder of the built-in mapping files: $VAGUS_RIG_DATA if set, else renderer/data of the
// source tree (compile definition VAGUS_SOURCE_DIR).
std::filesystem::path rig_data_dir();

// The mapping for a character: a character pack's own (Character::auMapping), else the
// built-in au_mapping_ict.json for "ict-facekit", else au_mapping_arkit.json (ARKit names, the
// built-in head and most glTF faces).
std::optional<AuMapping> default_au_mapping(const Character& character, std::string* log);

// Everything the deformer needs from one FaceState.
struct RigPose {
  std::vector<float> expressionWeights;  // per Character::expressions, -limit..limit (rig.h top)
  std::vector<float> identityWeights;    // per Character::identities (unclamped PCA weights)
  HeadPose head;                         // radians, FaceState::head plus AU51-58, limited
  EyeState leftEye, rightEye;            // yaw/pitch plus AU61-64, limited; lid closure
  std::vector<glm::quat> jointRotations; // per Character::joints: local rotation (rest * AU)
};

// The body's pose on a skinned avatar (joints by role, Character::anatomy). Gaze turns the eye
// joints and the head pose the head and neck joints where the anatomy names them; the arms are
// lowered out of the bind T-pose into a relaxed A-pose, and the chest and shoulders breathe.
// Share of the head pose on the head joint; the neck joint takes the rest.
inline constexpr float kHeadJointShare = 0.6f;
// The relaxed upper arm's angle from straight down (radians, 25 degrees): a T-pose arm is
// lowered 65 degrees, an arm already nearer the side not at all.
inline constexpr float kRelaxedArmFromVertical = 0.436f;
// Breathing: 15 breaths a minute; at full inhalation the chest pitches back 0.6 degrees (the
// head rises and moves back about 3 mm) and each shoulder rises 1 degree (about 2 mm at the
// upper arm). Driven by FaceState::time, so the same time gives the same frame.
inline constexpr float kBreathingRateHz = 0.25f;
inline constexpr float kBreathChestPitch = 0.0105f;
inline constexpr float kBreathShoulderRise = 0.0175f;
struct BodyPoseOptions {
  bool relaxArms = true;
  bool breathe = true;
};

// Maps a FaceState to a RigPose for one character; names are resolved once at construction.
class Rig {
 public:
  Rig() = default;
  Rig(const Character& character, AuMapping mapping, BodyPoseOptions body = {});

  RigPose evaluate(const FaceState& state) const;
  void evaluate(const FaceState& state, RigPose& out) const;  // reuses out's storage

  const AuMapping& mapping() const { return mapping_; }
  // Terms whose morph target or joint the character lacks (they are ignored).
  const std::vector<std::string>& warnings() const { return warnings_; }

 private:
  struct Resolved {
    int au = 0;
    int side = 0;  // 0 left, 1 right, 2 both
    RigChannel channel = RigChannel::Morph;
    int index = -1;  // expression or joint index
    float weight = 0.0f;
    glm::vec3 axis{1.0f, 0.0f, 0.0f};
  };
  struct ResolvedGaze {
    int up = -1, down = -1, in = -1, out = -1;
  };
  AuMapping mapping_;
  std::vector<Resolved> terms_;
  bool hasAntagonists_ = false;  // a morph term with a negative weight
  std::vector<int> lidLeft_, lidRight_;  // expression indices
  ResolvedGaze gazeLeft_, gazeRight_;
  std::vector<glm::quat> restRotations_;
  // The body pose (joints by role): each joint's world rotation in the rest pose, the joints
  // turned, and the world rotations and axes fixed at construction.
  void pose_body(const FaceState& state, RigPose& out) const;
  BodyPoseOptions body_;
  std::vector<glm::quat> restWorld_;
  int eyeJoint_[2] = {-1, -1}, headJoint_ = -1, neckJoint_ = -1, chestJoint_ = -1;
  int shoulderJoint_[2] = {-1, -1}, upperArmJoint_[2] = {-1, -1};
  glm::quat armRelax_[2] = {glm::quat(1, 0, 0, 0), glm::quat(1, 0, 0, 0)};
  glm::vec3 shoulderRiseAxis_[2] = {glm::vec3(0.0f), glm::vec3(0.0f)};
  std::size_t expressionCount_ = 0, identityCount_ = 0;
  std::vector<std::string> warnings_;
};

// One frame of the deformed character, the same vertex count and order as Character.
struct DeformedMesh {
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;
  glm::vec3 leftEyeCentre{0.0f}, rightEyeCentre{0.0f};  // after identity and head pose
  glm::mat4 head{1.0f};  // the head's rigid transform (character space)
};

struct DeformerOptions {
  bool normals = true;  // recompute smooth normals every frame
  // Head pivot and the neck blend; unset: estimated from the eyes and the skin (see
  // estimate_neck()).
  std::optional<glm::vec3> headPivot;
  std::optional<float> neckBaseY, neckTopY;
  BodyPoseOptions body;  // the Rig's body pose (CharacterRig passes it on)
};

// The neck blend estimated from the skin: pivot at the top of the neck, behind the jaw.
struct NeckBlend {
  glm::vec3 headPivot{0.0f};
  float neckBaseY = 0.0f;  // below: weight 0 (moves not at all)
  float neckTopY = 0.0f;   // above: weight 1 (rigid with the head)
};
NeckBlend estimate_neck(const Character& character);

// RigPose -> positions and normals on the CPU. Holds per-character precomputation (head
// weights, triangle lists for normals, the identity-blended base, cached while the identity
// weights stay the same). Not thread-safe: one Deformer per thread.
class Deformer {
 public:
  Deformer() = default;
  explicit Deformer(const Character& character, DeformerOptions options = {});

  void deform(const RigPose& pose, DeformedMesh& out);

  const NeckBlend& neck() const { return neck_; }
  const std::vector<float>& head_weights() const { return headWeights_; }

 private:
  void update_identity_base(const std::vector<float>& weights);

  const Character* character_ = nullptr;
  DeformerOptions options_;
  NeckBlend neck_;
  std::vector<float> headWeights_;          // per original vertex, 0..1
  std::vector<std::uint32_t> headPartial_;  // vertices with 0 < weight < 1
  std::vector<std::uint32_t> headFull_;     // vertices with weight 1
  std::vector<std::uint32_t> normalIndices_;  // triangles with seam copies mapped to originals
  std::vector<glm::vec3> identityBase_;
  std::vector<float> identityKey_;
  bool identityValid_ = false;
  glm::vec3 leftEyeOffset_{0.0f}, rightEyeOffset_{0.0f};  // eye centre moved by identity
  std::vector<glm::mat4> jointWorld_;
  // Joints that carry the head pose and the eyeballs (Character::anatomy), -1: the rigid head
  // blend and the eyeball vertex rotation do it instead.
  int headJoint_ = -1;
  int eyeJoint_[2] = {-1, -1};
};

// Rig + Deformer + the storage of one frame: what a renderer holds per character.
class CharacterRig {
 public:
  CharacterRig(const Character& character, AuMapping mapping, DeformerOptions options = {});
  // With the built-in mapping for the character; nullopt (and the reason in *log) when the
  // mapping file cannot be read.
  static std::optional<CharacterRig> create(const Character& character, std::string* log,
                                            DeformerOptions options = {});

  const DeformedMesh& update(const FaceState& state);

  const Rig& rig() const { return rig_; }
  const RigPose& pose() const { return pose_; }
  const DeformedMesh& mesh() const { return mesh_; }
  Deformer& deformer() { return deformer_; }

 private:
  const Character* character_;
  Rig rig_;
  Deformer deformer_;
  RigPose pose_;
  DeformedMesh mesh_;
};

// Area-weighted smooth normals; seam copies get their original's normal.
void compute_smooth_normals(const std::vector<glm::vec3>& positions,
                            const std::vector<std::uint32_t>& indices,
                            const std::vector<std::uint32_t>& seamSources,
                            std::vector<glm::vec3>& normals);

// A random identity: `modes` weights drawn from N(0, sigma^2) with a seeded generator that is
// the same on every platform (so the same seed gives the same face).
std::vector<float> random_identity(std::size_t modes, std::uint64_t seed, float sigma = 1.0f);

}  // namespace vagus
