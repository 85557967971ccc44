// Rig evaluation (FaceState -> RigPose) and CPU deformation (RigPose -> DeformedMesh).
#include "vagus/rig.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <glm/gtc/matrix_transform.hpp>

#include "vagus/character_io.h"

namespace vagus {
namespace {

// Morph weights below this are skipped: their largest ICT delta (3.5 cm) moves under 4 um.
constexpr float kMorphWeightEpsilon = 1e-4f;
// Identity weights are compared with this tolerance before the blended base is rebuilt.
constexpr float kIdentityEpsilon = 1e-6f;
// An antagonist yields in full once the shape's positive sum P is this share of the antagonists'
// sum N (rig.h): the weight is P - max(0, N - P / ratio). The rule scales with intensity (both
// sums times t give the weight times t), so AU1+4 at FACS grade B has the shape of AU1+4 at E,
// smaller; a rule in P alone (P - N (1 - min(P, 1))) cancelled AU1's raise at low intensities.
constexpr float kAntagonistYieldRatio = 0.5f;

float clamp01(float v) { return std::isfinite(v) ? std::clamp(v, 0.0f, 1.0f) : 0.0f; }
float clamp_abs(float v, float limit) {
  return std::isfinite(v) ? std::clamp(v, -limit, limit) : 0.0f;
}

// Eye and head rotations in character space (+X left, +Y up, +Z toward the viewer).
glm::quat eye_rotation(float yaw, float pitch) {
  // yaw > 0 turns +Z toward +X (left), pitch > 0 turns +Z toward +Y (up).
  return glm::angleAxis(yaw, glm::vec3(0, 1, 0)) * glm::angleAxis(-pitch, glm::vec3(1, 0, 0));
}
glm::quat head_rotation(const HeadPose& h) {
  // roll > 0 tips the top of the head toward the character's left shoulder (+X).
  return glm::angleAxis(h.yaw, glm::vec3(0, 1, 0)) * glm::angleAxis(-h.pitch, glm::vec3(1, 0, 0)) *
         glm::angleAxis(-h.roll, glm::vec3(0, 0, 1));
}

// A skinned character: every original vertex has joint indices and weights.
bool skinned(const Character& c) {
  const std::size_t n = c.seam_first();
  return !c.joints.empty() && c.jointIndices.size() >= n && c.jointWeights.size() >= n;
}

// The joint the anatomy gives a role, -1 when none (or out of range).
int role_joint(const Character& c, JointRole role) {
  const int j = c.anatomy.joint(role);
  return j >= 0 && static_cast<std::size_t>(j) < c.joints.size() ? j : -1;
}

// The eye joint that carries an eyeball: one with no vertices of its own, or whose vertices are
// mostly skinned to the joint. -1: the eyeball's vertices are rotated about its centre instead.
int eyeball_joint(const Character& c, JointRole role, const Eye& eye) {
  const int j = role_joint(c, role);
  if (j < 0 || !skinned(c)) return -1;
  if (eye.vertexCount == 0) return j;
  const std::uint32_t end = std::min<std::uint32_t>(eye.firstVertex + eye.vertexCount, c.seam_first());
  std::uint32_t on = 0;
  for (std::uint32_t v = eye.firstVertex; v < end; ++v) {
    const glm::vec4 w = c.jointWeights[v];
    float mine = 0.0f;
    for (int k = 0; k < 4; ++k)
      if (c.jointIndices[v][k] == j) mine += w[k];
    if (mine >= 0.5f * (w[0] + w[1] + w[2] + w[3]) && mine > 0.0f) ++on;
  }
  return 2 * on > eye.vertexCount ? j : -1;
}

float smoothstep(float e0, float e1, float x) {
  if (e1 <= e0) return x >= e1 ? 1.0f : 0.0f;
  float t = std::clamp((x - e0) / (e1 - e0), 0.0f, 1.0f);
  return t * t * (3.0f - 2.0f * t);
}

}  // namespace

// ---------------------------------------------------------------------------------------- Rig

Rig::Rig(const Character& character, AuMapping mapping, BodyPoseOptions body)
    : mapping_(std::move(mapping)), body_(body) {
  expressionCount_ = character.expressions.size();
  identityCount_ = character.identities.size();
  for (const auto& j : character.joints) restRotations_.push_back(j.restRotation);
  if (skinned(character)) {
    // The rest pose in character space (joints are stored parents first).
    const std::size_t jn = character.joints.size();
    restWorld_.resize(jn);
    std::vector<glm::mat4> world(jn);
    for (std::size_t j = 0; j < jn; ++j) {
      const Joint& jt = character.joints[j];
      const glm::mat4 local = glm::translate(glm::mat4(1.0f), jt.restTranslation) *
                              glm::mat4_cast(jt.restRotation) * glm::scale(glm::mat4(1.0f), jt.restScale);
      const bool child = jt.parent >= 0 && static_cast<std::size_t>(jt.parent) < j;
      world[j] = child ? world[static_cast<std::size_t>(jt.parent)] * local : local;
      restWorld_[j] = glm::normalize(child ? restWorld_[static_cast<std::size_t>(jt.parent)] * jt.restRotation
                                           : jt.restRotation);
    }
    auto position = [&](int j) { return glm::vec3(world[static_cast<std::size_t>(j)][3]); };
    eyeJoint_[0] = role_joint(character, JointRole::LeftEye);
    eyeJoint_[1] = role_joint(character, JointRole::RightEye);
    headJoint_ = role_joint(character, JointRole::Head);
    neckJoint_ = role_joint(character, JointRole::Neck);
    for (JointRole r : {JointRole::UpperChest, JointRole::Chest, JointRole::Spine})
      if (chestJoint_ < 0) chestJoint_ = role_joint(character, r);
    const JointRole shoulders[2] = {JointRole::LeftShoulder, JointRole::RightShoulder};
    const JointRole uppers[2] = {JointRole::LeftUpperArm, JointRole::RightUpperArm};
    const JointRole lowers[2] = {JointRole::LeftLowerArm, JointRole::RightLowerArm};
    for (int s = 0; s < 2; ++s) {
      shoulderJoint_[s] = role_joint(character, shoulders[s]);
      upperArmJoint_[s] = role_joint(character, uppers[s]);
      if (upperArmJoint_[s] < 0) continue;
      int elbow = role_joint(character, lowers[s]);
      for (std::size_t j = 0; j < jn && elbow < 0; ++j)
        if (character.joints[j].parent == upperArmJoint_[s]) elbow = static_cast<int>(j);
      // The axis that brings the arm to the side, from the shoulder-to-elbow direction, so any
      // naming and any rest pose works.
      if (elbow >= 0) {
        const glm::vec3 along = position(elbow) - position(upperArmJoint_[s]);
        const glm::vec3 down(0.0f, -1.0f, 0.0f);
        const glm::vec3 axis = glm::cross(along, down);
        if (glm::length(along) > 1e-6f && glm::length(axis) > 1e-6f * glm::length(along)) {
          const float fromDown = std::acos(std::clamp(glm::dot(glm::normalize(along), down), -1.0f, 1.0f));
          const float lower = std::max(0.0f, fromDown - kRelaxedArmFromVertical);
          armRelax_[s] = glm::angleAxis(lower, glm::normalize(axis));
        }
      }
      if (shoulderJoint_[s] >= 0) {
        const glm::vec3 out = position(upperArmJoint_[s]) - position(shoulderJoint_[s]);
        const glm::vec3 axis = glm::cross(out, glm::vec3(0.0f, 1.0f, 0.0f));
        if (glm::length(axis) > 1e-6f) shoulderRiseAxis_[s] = glm::normalize(axis);
      }
    }
  }
  auto find_joint = [&](const std::string& name) {
    for (std::size_t i = 0; i < character.joints.size(); ++i)
      if (character.joints[i].name == name) return static_cast<int>(i);
    return -1;
  };
  auto resolve = [&](const ActionUnitRig* au, int side, const RigTerm& t) {
    Resolved r;
    r.au = au ? au->actionUnit : 0;
    r.side = side;
    r.channel = t.channel;
    r.weight = t.weight;
    r.axis = t.axis;
    if (t.channel == RigChannel::Morph) {
      r.index = character.find_expression(t.target);
      if (r.index < 0) {
        if (!t.optional)
          warnings_.push_back((au ? "AU" + std::to_string(au->actionUnit) : std::string("lids")) +
                              ": no morph target '" + t.target + "'");
        return std::optional<Resolved>{};
      }
    } else if (t.channel == RigChannel::Joint) {
      r.index = find_joint(t.target);
      if (r.index < 0) {
        warnings_.push_back((au ? "AU" + std::to_string(au->actionUnit) : std::string("lids")) +
                            ": no joint '" + t.target + "'");
        return std::optional<Resolved>{};
      }
    }
    return std::optional<Resolved>{r};
  };
  for (const auto& au : mapping_.actionUnits) {
    const std::vector<RigTerm>* lists[3] = {&au.left, &au.right, &au.both};
    for (int side = 0; side < 3; ++side)
      for (const auto& t : *lists[side])
        if (auto r = resolve(&au, side, t)) terms_.push_back(*r);
  }
  for (const auto& t : terms_)
    if (t.channel == RigChannel::Morph && t.weight < 0.0f) hasAntagonists_ = true;
  auto resolve_lids = [&](const std::vector<RigTerm>& in, std::vector<int>& out) {
    for (const auto& t : in) {
      if (t.channel != RigChannel::Morph) continue;
      int idx = character.find_expression(t.target);
      if (idx < 0 && !t.optional)
        warnings_.push_back("lidClosure: no morph target '" + t.target + "'");
      else out.push_back(idx);
    }
  };
  resolve_lids(mapping_.lidClosureLeft, lidLeft_);
  resolve_lids(mapping_.lidClosureRight, lidRight_);
  auto resolve_gaze = [&](const GazeLids& g, ResolvedGaze& r) {
    auto one = [&](const std::string& name) {
      if (name.empty()) return -1;
      int idx = character.find_expression(name);
      if (idx < 0) warnings_.push_back("gazeLids: no morph target '" + name + "'");
      return idx;
    };
    r.up = one(g.up);
    r.down = one(g.down);
    r.in = one(g.in);
    r.out = one(g.out);
  };
  resolve_gaze(mapping_.gazeLidsLeft, gazeLeft_);
  resolve_gaze(mapping_.gazeLidsRight, gazeRight_);
}

RigPose Rig::evaluate(const FaceState& state) const {
  RigPose pose;
  evaluate(state, pose);
  return pose;
}

void Rig::evaluate(const FaceState& state, RigPose& out) const {
  out.expressionWeights.assign(expressionCount_, 0.0f);
  out.identityWeights.assign(identityCount_, 0.0f);
  for (std::size_t i = 0; i < identityCount_ && i < state.identity.size(); ++i)
    out.identityWeights[i] = std::isfinite(state.identity[i]) ? state.identity[i] : 0.0f;
  out.jointRotations = restRotations_;

  HeadPose head = state.head;
  float eyeYaw = 0.0f, eyePitch = 0.0f;
  // The antagonists' sum per shape, kept apart from the positive sum (rig.h); a per-thread
  // scratch, so that no frame allocates.
  thread_local std::vector<float> against;
  against.assign(hasAntagonists_ ? expressionCount_ : 0, 0.0f);
  for (const auto& t : terms_) {
    float intensity = 0.0f;
    switch (t.side) {
      case 0: intensity = state.actionUnits.get(t.au, Side::Left); break;
      case 1: intensity = state.actionUnits.get(t.au, Side::Right); break;
      default: intensity = state.actionUnits.get(t.au, Side::Both); break;
    }
    intensity = clamp01(intensity);
    if (intensity <= 0.0f) continue;
    const float v = intensity * t.weight;
    switch (t.channel) {
      case RigChannel::Morph:
        if (v < 0.0f)
          against[static_cast<std::size_t>(t.index)] -= v;
        else
          out.expressionWeights[static_cast<std::size_t>(t.index)] += v;
        break;
      case RigChannel::Joint: {
        auto& q = out.jointRotations[static_cast<std::size_t>(t.index)];
        q = glm::normalize(q * glm::angleAxis(v, t.axis));
        break;
      }
      case RigChannel::HeadYaw: head.yaw += v; break;
      case RigChannel::HeadPitch: head.pitch += v; break;
      case RigChannel::HeadRoll: head.roll += v; break;
      case RigChannel::EyeYaw: eyeYaw += v; break;
      case RigChannel::EyePitch: eyePitch += v; break;
    }
  }
  for (std::size_t e = 0; e < against.size(); ++e) {
    if (against[e] <= 0.0f) continue;
    float& w = out.expressionWeights[e];
    w -= std::max(0.0f, against[e] - w / kAntagonistYieldRatio);
  }
  out.head.yaw = clamp_abs(head.yaw, mapping_.maxHeadYaw);
  out.head.pitch = clamp_abs(head.pitch, mapping_.maxHeadPitch);
  out.head.roll = clamp_abs(head.roll, mapping_.maxHeadRoll);

  auto eye = [&](const EyeState& in, EyeState& o) {
    o.yaw = clamp_abs(in.yaw + eyeYaw, mapping_.maxEyeYaw);
    o.pitch = clamp_abs(in.pitch + eyePitch, mapping_.maxEyePitch);
    o.lidClosure = clamp01(in.lidClosure);
  };
  eye(state.leftEye, out.leftEye);
  eye(state.rightEye, out.rightEye);

  // The lids follow the eyeball: yaw toward the character's left is "out" for the left eye and
  // "in" for the right eye.
  auto gaze = [&](const ResolvedGaze& g, const EyeState& e, bool leftEye) {
    const float h = e.yaw / mapping_.gazeLidFullYaw;
    const float vtc = e.pitch / mapping_.gazeLidFullPitch;
    const int toLeft = leftEye ? g.out : g.in;
    const int toRight = leftEye ? g.in : g.out;
    if (h > 0.0f && toLeft >= 0) out.expressionWeights[static_cast<std::size_t>(toLeft)] += h;
    if (h < 0.0f && toRight >= 0) out.expressionWeights[static_cast<std::size_t>(toRight)] += -h;
    if (vtc > 0.0f && g.up >= 0) out.expressionWeights[static_cast<std::size_t>(g.up)] += vtc;
    if (vtc < 0.0f && g.down >= 0) out.expressionWeights[static_cast<std::size_t>(g.down)] += -vtc;
  };
  gaze(gazeLeft_, out.leftEye, true);
  gaze(gazeRight_, out.rightEye, false);
  if (!restWorld_.empty()) pose_body(state, out);

  for (auto& w : out.expressionWeights)
    w = std::isfinite(w) ? std::clamp(w, -mapping_.maxMorphWeight, mapping_.maxMorphWeight) : 0.0f;
  for (int idx : lidLeft_) {
    auto& w = out.expressionWeights[static_cast<std::size_t>(idx)];
    w = std::max(w, out.leftEye.lidClosure);
  }
  for (int idx : lidRight_) {
    auto& w = out.expressionWeights[static_cast<std::size_t>(idx)];
    w = std::max(w, out.rightEye.lidClosure);
  }
}

void Rig::pose_body(const FaceState& state, RigPose& out) const {
  // A rotation given in character space about a joint's own origin, as the change of its
  // local rotation: local' = local * (W_rest^-1 * R * W_rest).
  auto turn = [&](int j, const glm::quat& r) {
    if (j < 0 || static_cast<std::size_t>(j) >= out.jointRotations.size()) return;
    const glm::quat& w = restWorld_[static_cast<std::size_t>(j)];
    auto& q = out.jointRotations[static_cast<std::size_t>(j)];
    q = glm::normalize(q * (glm::inverse(w) * r * w));
  };
  const glm::quat id(1.0f, 0.0f, 0.0f, 0.0f);
  turn(eyeJoint_[0], eye_rotation(out.leftEye.yaw, out.leftEye.pitch));
  turn(eyeJoint_[1], eye_rotation(out.rightEye.yaw, out.rightEye.pitch));
  if (headJoint_ >= 0) {
    const glm::quat h = head_rotation(out.head);
    if (neckJoint_ >= 0) {
      turn(neckJoint_, glm::slerp(id, h, 1.0f - kHeadJointShare));
      turn(headJoint_, glm::slerp(id, h, kHeadJointShare));
    } else {
      turn(headJoint_, h);
    }
  }
  if (body_.relaxArms)
    for (int s = 0; s < 2; ++s) turn(upperArmJoint_[s], armRelax_[s]);
  if (body_.breathe && std::isfinite(state.time)) {
    // 0 at exhalation (time 0), 1 at full inhalation; double phase: exact over long runs.
    const double phase = 6.283185307179586 * static_cast<double>(kBreathingRateHz) * state.time;
    const float inhale = static_cast<float>(0.5 - 0.5 * std::cos(std::fmod(phase, 6.283185307179586)));
    turn(chestJoint_, glm::angleAxis(-kBreathChestPitch * inhale, glm::vec3(1.0f, 0.0f, 0.0f)));
    for (int s = 0; s < 2; ++s)
      if (glm::length(shoulderRiseAxis_[s]) > 0.5f)
        turn(shoulderJoint_[s], glm::angleAxis(kBreathShoulderRise * inhale, shoulderRiseAxis_[s]));
  }
}

// ------------------------------------------------------------------------------------ Normals

namespace {

void accumulate_normals(const glm::vec3* p, const std::uint32_t* idx, std::size_t indexCount,
                        glm::vec3* n, std::size_t vertexCount) {
  std::memset(static_cast<void*>(n), 0, vertexCount * sizeof(glm::vec3));
  for (std::size_t t = 0; t + 2 < indexCount; t += 3) {
    const std::uint32_t a = idx[t], b = idx[t + 1], c = idx[t + 2];
    // The cross product's length is twice the area: area-weighted without a sqrt.
    const glm::vec3 fn = glm::cross(p[b] - p[a], p[c] - p[a]);
    n[a] += fn;
    n[b] += fn;
    n[c] += fn;
  }
  for (std::size_t v = 0; v < vertexCount; ++v) {
    const float len2 = glm::dot(n[v], n[v]);
    n[v] = len2 > 1e-30f ? n[v] * (1.0f / std::sqrt(len2)) : glm::vec3(0.0f, 0.0f, 1.0f);
  }
}

std::vector<std::uint32_t> weld_indices(const std::vector<std::uint32_t>& indices,
                                        std::size_t vertexCount,
                                        const std::vector<std::uint32_t>& seamSources) {
  std::vector<std::uint32_t> out(indices);
  const std::size_t first = vertexCount - seamSources.size();
  for (auto& i : out)
    if (i >= first && i < vertexCount) i = seamSources[i - first];
  return out;
}

}  // namespace

void compute_smooth_normals(const std::vector<glm::vec3>& positions,
                            const std::vector<std::uint32_t>& indices,
                            const std::vector<std::uint32_t>& seamSources,
                            std::vector<glm::vec3>& normals) {
  normals.resize(positions.size());
  if (positions.empty()) return;
  std::vector<std::uint32_t> welded;
  const std::vector<std::uint32_t>* idx = &indices;
  if (!seamSources.empty()) {
    welded = weld_indices(indices, positions.size(), seamSources);
    idx = &welded;
  }
  for (std::uint32_t i : *idx)
    if (i >= positions.size()) return;  // malformed: leave zeroed normals untouched below
  accumulate_normals(positions.data(), idx->data(), idx->size(), normals.data(),
                     positions.size());
  const std::size_t first = positions.size() - seamSources.size();
  for (std::size_t k = 0; k < seamSources.size(); ++k)
    normals[first + k] = normals[seamSources[k]];
}

// --------------------------------------------------------------------------------- Neck blend

NeckBlend estimate_neck(const Character& c) {
  NeckBlend nb;
  const std::size_t skin = std::min<std::size_t>(
      c.skinVertexCount ? c.skinVertexCount : c.seam_first(), c.seam_first());
  if (skin == 0) return nb;
  glm::vec3 lo(1e30f), hi(-1e30f);
  for (std::size_t i = 0; i < skin; ++i) {
    lo = glm::min(lo, c.positions[i]);
    hi = glm::max(hi, c.positions[i]);
  }
  glm::vec3 eyes = 0.5f * (c.leftEye.centre + c.rightEye.centre);
  if (c.leftEye.vertexCount == 0 && c.rightEye.vertexCount == 0)
    // No fitted eyes (a foreign glTF face): eye height at 60 % of the skin, near its front.
    eyes = glm::vec3(0.5f * (lo.x + hi.x), lo.y + 0.6f * (hi.y - lo.y), hi.z - 0.2f * (hi.z - lo.z));
  // Crown-to-eye height as the head's scale. Anthropometric ratios of an adult head: the
  // chin lies about one crown-to-eye height below the eyes, the atlanto-occipital joint (the
  // pivot) about 0.65 of it below and 0.85 of it behind the eyes.
  const float h = std::max(hi.y - eyes.y, 1e-3f);
  const float chinY = std::max(eyes.y - 1.05f * h, lo.y);
  nb.headPivot = glm::vec3(0.5f * (lo.x + hi.x), eyes.y - 0.65f * h,
                           std::max(eyes.z - 0.85f * h, lo.z));
  nb.neckTopY = chinY;
  nb.neckBaseY = lo.y + 0.25f * (chinY - lo.y);
  return nb;
}

// ------------------------------------------------------------------------------------ Deformer

Deformer::Deformer(const Character& character, DeformerOptions options)
    : character_(&character), options_(std::move(options)) {
  neck_ = estimate_neck(character);
  if (options_.headPivot) neck_.headPivot = *options_.headPivot;
  if (options_.neckBaseY) neck_.neckBaseY = *options_.neckBaseY;
  if (options_.neckTopY) neck_.neckTopY = *options_.neckTopY;
  const std::uint32_t n = character.seam_first();
  headWeights_.resize(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    const float w = smoothstep(neck_.neckBaseY, neck_.neckTopY, character.positions[i].y);
    headWeights_[i] = w;
    if (w >= 1.0f) headFull_.push_back(i);
    else if (w > 0.0f) headPartial_.push_back(i);
  }
  normalIndices_ = weld_indices(character.indices, character.positions.size(),
                                character.seamSources);
  // Indices out of range would read out of bounds every frame: drop such triangles once.
  std::vector<std::uint32_t> valid;
  valid.reserve(normalIndices_.size());
  for (std::size_t t = 0; t + 2 < normalIndices_.size(); t += 3)
    if (normalIndices_[t] < n && normalIndices_[t + 1] < n && normalIndices_[t + 2] < n)
      valid.insert(valid.end(), normalIndices_.begin() + static_cast<std::ptrdiff_t>(t),
                   normalIndices_.begin() + static_cast<std::ptrdiff_t>(t + 3));
  normalIndices_ = std::move(valid);
  identityBase_.assign(character.positions.begin(), character.positions.begin() + n);
  if (skinned(character)) {
    headJoint_ = role_joint(character, JointRole::Head);
    eyeJoint_[0] = eyeball_joint(character, JointRole::LeftEye, character.leftEye);
    eyeJoint_[1] = eyeball_joint(character, JointRole::RightEye, character.rightEye);
  }
}

void Deformer::update_identity_base(const std::vector<float>& weights) {
  const Character& c = *character_;
  bool same = identityValid_ && identityKey_.size() == weights.size();
  if (same)
    for (std::size_t i = 0; i < weights.size(); ++i)
      if (std::fabs(identityKey_[i] - weights[i]) > kIdentityEpsilon) {
        same = false;
        break;
      }
  if (same) return;
  const std::uint32_t n = c.seam_first();
  identityBase_.assign(c.positions.begin(), c.positions.begin() + n);
  for (std::size_t m = 0; m < c.identities.size() && m < weights.size(); ++m) {
    const float w = weights[m];
    if (w == 0.0f) continue;
    const MorphTarget& t = c.identities[m];
    const std::size_t k = std::min(t.vertices.size(), t.deltas.size());
    for (std::size_t i = 0; i < k; ++i)
      if (t.vertices[i] < n) identityBase_[t.vertices[i]] += w * t.deltas[i];
  }
  // The identity moves the eyeballs: shift their rotation centres with them.
  auto refit = [&](const Eye& e, glm::vec3& offset) {
    offset = glm::vec3(0.0f);
    if (e.vertexCount == 0 || e.firstVertex + e.vertexCount > n) return;
    glm::vec3 before(0.0f), after(0.0f);
    for (std::uint32_t i = e.firstVertex; i < e.firstVertex + e.vertexCount; ++i) {
      before += c.positions[i];
      after += identityBase_[i];
    }
    // Shift of the eyeball's centroid: robust where a fit of the partly flattened iris would
    // not be, and exact for the translation the identity modes mostly apply.
    offset = (after - before) / static_cast<float>(e.vertexCount);
  };
  refit(c.leftEye, leftEyeOffset_);
  refit(c.rightEye, rightEyeOffset_);
  identityKey_ = weights;
  identityValid_ = true;
}

void Deformer::deform(const RigPose& pose, DeformedMesh& out) {
  if (!character_) return;
  const Character& c = *character_;
  const std::uint32_t n = c.seam_first();
  const std::size_t total = c.positions.size();
  update_identity_base(pose.identityWeights);
  out.positions.resize(total);
  glm::vec3* p = out.positions.data();
  std::memcpy(static_cast<void*>(p), identityBase_.data(), n * sizeof(glm::vec3));

  // Expressions: sparse scatter-add, one target at a time (contiguous reads of each target).
  for (std::size_t e = 0; e < c.expressions.size() && e < pose.expressionWeights.size(); ++e) {
    const float w = pose.expressionWeights[e];
    if (std::fabs(w) < kMorphWeightEpsilon) continue;  // negative: an antagonist (rig.h)
    const MorphTarget& t = c.expressions[e];
    const std::uint32_t* vi = t.vertices.data();
    const glm::vec3* d = t.deltas.data();
    const std::size_t k = std::min(t.vertices.size(), t.deltas.size());
    for (std::size_t i = 0; i < k; ++i) p[vi[i]] += w * d[i];
  }

  // Eyeballs about their fitted centres.
  auto rotate_eye = [&](const Eye& eye, const glm::vec3& offset, const EyeState& s,
                        glm::vec3& centreOut) {
    const glm::vec3 centre = eye.centre + offset;
    centreOut = centre;
    if (eye.vertexCount == 0 || eye.firstVertex + eye.vertexCount > n) return;
    if (s.yaw == 0.0f && s.pitch == 0.0f) return;
    if (&eye == &c.leftEye ? eyeJoint_[0] >= 0 : eyeJoint_[1] >= 0) return;  // its joint turns it
    const glm::mat3 r = glm::mat3_cast(eye_rotation(s.yaw, s.pitch));
    for (std::uint32_t i = eye.firstVertex; i < eye.firstVertex + eye.vertexCount; ++i)
      p[i] = centre + r * (p[i] - centre);
  };
  rotate_eye(c.leftEye, leftEyeOffset_, pose.leftEye, out.leftEyeCentre);
  rotate_eye(c.rightEye, rightEyeOffset_, pose.rightEye, out.rightEyeCentre);

  // Skin (glTF): linear blend skinning with the posed joints.
  if (!c.joints.empty() && c.jointIndices.size() >= n && c.jointWeights.size() >= n) {
    const std::size_t jn = c.joints.size();
    jointWorld_.resize(jn);
    for (std::size_t j = 0; j < jn; ++j) {
      const Joint& jt = c.joints[j];
      const glm::quat q = j < pose.jointRotations.size() ? pose.jointRotations[j] : jt.restRotation;
      glm::mat4 local = glm::translate(glm::mat4(1.0f), jt.restTranslation) * glm::mat4_cast(q) *
                        glm::scale(glm::mat4(1.0f), jt.restScale);
      // Joints are stored parents first (the importer orders them so).
      jointWorld_[j] = (jt.parent >= 0 && static_cast<std::size_t>(jt.parent) < j)
                           ? jointWorld_[static_cast<std::size_t>(jt.parent)] * local
                           : local;
    }
    for (std::size_t j = 0; j < jn; ++j) jointWorld_[j] = jointWorld_[j] * c.joints[j].inverseBind;
    // Up to eight influences (JOINTS_0 and JOINTS_1); the sum of the weights used divides, so
    // that weights which do not sum to 1 (or name a missing joint) never scale the vertex.
    const bool eight = c.jointIndices1.size() >= n && c.jointWeights1.size() >= n;
    for (std::uint32_t i = 0; i < n; ++i) {
      glm::vec4 acc(0.0f);
      float sum = 0.0f;
      const glm::vec4 src(p[i], 1.0f);
      auto add = [&](const glm::u16vec4& ji, const glm::vec4& jw) {
        for (int k = 0; k < 4; ++k)
          if (jw[k] > 0.0f && ji[k] < jn) {
            acc += jw[k] * (jointWorld_[ji[k]] * src);
            sum += jw[k];
          }
      };
      add(c.jointIndices[i], c.jointWeights[i]);
      if (eight) add(c.jointIndices1[i], c.jointWeights1[i]);
      if (sum > 1e-6f) p[i] = glm::vec3(acc) / sum;
    }
  }

  // Head pose: rigid about the pivot, blended into the neck; or, on an avatar whose head joint
  // the Rig turned, that joint's skinning transform.
  const glm::quat hq = head_rotation(pose.head);
  const glm::vec3 pivot = neck_.headPivot;
  const bool byJoints = headJoint_ >= 0 && static_cast<std::size_t>(headJoint_) < jointWorld_.size();
  out.head = byJoints ? jointWorld_[static_cast<std::size_t>(headJoint_)]
                      : glm::translate(glm::mat4(1.0f), pivot) * glm::mat4_cast(hq) *
                            glm::translate(glm::mat4(1.0f), -pivot);
  if (!byJoints && (pose.head.yaw != 0.0f || pose.head.pitch != 0.0f || pose.head.roll != 0.0f)) {
    const glm::mat3 r = glm::mat3_cast(hq);
    for (std::uint32_t i : headFull_) p[i] = pivot + r * (p[i] - pivot);
    const glm::quat id(1.0f, 0.0f, 0.0f, 0.0f);
    for (std::uint32_t i : headPartial_) {
      // Spherical interpolation of the rotation, not of positions, so the neck keeps its girth.
      const glm::quat q = glm::slerp(id, hq, headWeights_[i]);
      p[i] = pivot + q * (p[i] - pivot);
    }
  }
  auto eye_transform = [&](int joint) -> const glm::mat4& {
    return joint >= 0 && static_cast<std::size_t>(joint) < jointWorld_.size()
               ? jointWorld_[static_cast<std::size_t>(joint)]
               : out.head;
  };
  out.leftEyeCentre = glm::vec3(eye_transform(eyeJoint_[0]) * glm::vec4(out.leftEyeCentre, 1.0f));
  out.rightEyeCentre = glm::vec3(eye_transform(eyeJoint_[1]) * glm::vec4(out.rightEyeCentre, 1.0f));

  for (std::size_t k = 0; k < c.seamSources.size(); ++k) p[n + k] = p[c.seamSources[k]];

  if (options_.normals) {
    out.normals.resize(total);
    accumulate_normals(p, normalIndices_.data(), normalIndices_.size(), out.normals.data(), n);
    for (std::size_t k = 0; k < c.seamSources.size(); ++k)
      out.normals[n + k] = out.normals[c.seamSources[k]];
  } else if (out.normals.size() != total) {
    out.normals = c.normals;
    out.normals.resize(total, glm::vec3(0.0f, 0.0f, 1.0f));
  }
}

// -------------------------------------------------------------------------------- CharacterRig

CharacterRig::CharacterRig(const Character& character, AuMapping mapping, DeformerOptions options)
    : character_(&character),
      rig_(character, std::move(mapping), options.body),
      deformer_(character, std::move(options)) {}

std::optional<CharacterRig> CharacterRig::create(const Character& character, std::string* log,
                                                 DeformerOptions options) {
  auto mapping = default_au_mapping(character, log);
  if (!mapping) return std::nullopt;
  CharacterRig rig(character, std::move(*mapping), std::move(options));
  if (log && !rig.rig().warnings().empty()) {
    *log += "rig: " + std::to_string(rig.rig().warnings().size()) +
            " mapping terms name what this character lacks (ignored):";
    for (const auto& w : rig.rig().warnings()) *log += " [" + w + "]";
    *log += "\n";
  }
  return rig;
}

const DeformedMesh& CharacterRig::update(const FaceState& state) {
  rig_.evaluate(state, pose_);
  deformer_.deform(pose_, mesh_);
  return mesh_;
}

// ---------------------------------------------------------------------------- Random identity

std::vector<float> random_identity(std::size_t modes, std::uint64_t seed, float sigma) {
  // splitmix64 + Box-Muller: fully specified here, unlike std::normal_distribution, whose
  // output differs between standard libraries.
  std::uint64_t state = seed;
  auto next = [&state]() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  };
  auto uniform = [&]() {  // (0, 1]
    return (static_cast<double>(next() >> 11) + 1.0) * (1.0 / 9007199254740992.0);
  };
  std::vector<float> w(modes);
  for (std::size_t i = 0; i < modes; i += 2) {
    const double r = std::sqrt(-2.0 * std::log(uniform()));
    const double a = 6.283185307179586 * uniform();
    w[i] = static_cast<float>(sigma * r * std::cos(a));
    if (i + 1 < modes) w[i + 1] = static_cast<float>(sigma * r * std::sin(a));
  }
  return w;
}

}  // namespace vagus
