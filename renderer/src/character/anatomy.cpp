// Anatomy of a character (anatomy.h): joints by role from the naming schemes, eyes fitted to
// eye meshes or joints, the head box, the face region and the landmarks placed from the
// ARKit shapes' displacement fields.
#include "vagus/anatomy.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <limits>
#include <array>
#include <cstddef>
#include <string_view>

#include "vagus/character.h"
#include "vagus/character_io.h"

namespace vagus {
namespace {

// A lid vertex belongs to the moved lid band when the blink moves it this fraction of the
// most it moves any vertex; the band's extreme x, where the blink brings them to rest (on the
// lower lid), are the eye corners.
constexpr float kLidBandFraction = 0.25f;
// The upper lid margin: of the vertices the blink moves at least this fraction of its most
// (the margin row of a lid that turns as a whole moves almost alike), the one at the middle of
// the band, over the pupil.
constexpr float kLidMarginFraction = 0.9f;
// The chin is looked for on skin that faces the viewer at least this much (normal z), so that
// the underside of the jaw and the throat are left out.
constexpr float kChinFacing = 0.3f;
// ... and no further behind the lower lip than this (the front of the throat faces the viewer
// too).
constexpr float kChinBehindLip = 0.025f;
// jawOpen moves a vertex "strongly" above this fraction of its largest displacement (the chin,
// the lower lip), "weakly" below kJawWeakFraction (the upper lip).
constexpr float kJawStrongFraction = 0.5f;
constexpr float kJawWeakFraction = 0.2f;
// The lips' midpoints are looked for within this distance of the midline (metres) and the
// upper lip within kUpperLipSearch above the lower lip.
constexpr float kMidlineHalfWidth = 0.0025f;
constexpr float kUpperLipSearch = 0.02f;
// The nose tip is looked for within this distance of the midline.
constexpr float kNoseHalfWidth = 0.02f;
// A vertex counts as skinned to a joint set when its weights there sum to this fraction.
constexpr float kHeadWeightFraction = 0.5f;
constexpr float kEyeWeightFraction = 0.999f;
// Fitted eyeball radii outside this range are not eyes (a flat plate, a whole head).
constexpr float kMinEyeRadius = 0.003f, kMaxEyeRadius = 0.05f;
// Without a head joint or neck joint, the head is the skin above the face region's bottom and
// within its width grown by this fraction on each side.
constexpr float kHeadFromFaceWidening = 0.3f;
// The face box is the moved vertices' box grown by this margin (metres).
constexpr float kFaceBoxMargin = 0.005f;
// Grid cells per kFaceWeightFalloff in the face weight's distance field.
constexpr float kFaceGridCellsPerFalloff = 6.0f;

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& ch : out) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return out;
}

// A joint's name without prefixes ("Armature|", "mixamorig:", "mixamorig1:"), lower case.
std::string joint_key(std::string_view name) {
  const auto cut = name.find_last_of("|:");
  if (cut != std::string_view::npos) name.remove_prefix(cut + 1);
  return lower(name);
}

struct NameEntry {
  JointRole role;
  const char* name;  // lower case
};

using R = JointRole;
constexpr NameEntry kReadyPlayerMeNames[] = {
    {R::Hips, "hips"},          {R::Spine, "spine"},           {R::Chest, "spine1"},
    {R::UpperChest, "spine2"},  {R::Neck, "neck"},             {R::Head, "head"},
    {R::LeftEye, "lefteye"},    {R::RightEye, "righteye"},     {R::LeftShoulder, "leftshoulder"},
    {R::RightShoulder, "rightshoulder"}, {R::LeftUpperArm, "leftarm"},
    {R::RightUpperArm, "rightarm"},     {R::LeftLowerArm, "leftforearm"},
    {R::RightLowerArm, "rightforearm"}, {R::LeftHand, "lefthand"},  {R::RightHand, "righthand"},
    {R::LeftUpperLeg, "leftupleg"},     {R::RightUpperLeg, "rightupleg"},
    {R::LeftLowerLeg, "leftleg"},       {R::RightLowerLeg, "rightleg"},
    {R::LeftFoot, "leftfoot"},          {R::RightFoot, "rightfoot"},
};
constexpr NameEntry kMpfbNames[] = {
    {R::Hips, "root"},            {R::Spine, "spine05"},          {R::Chest, "spine03"},
    {R::UpperChest, "spine01"},   {R::Neck, "neck01"},            {R::Head, "head"},
    {R::Jaw, "jaw"},              {R::LeftEye, "eye.l"},          {R::RightEye, "eye.r"},
    {R::LeftShoulder, "shoulder01.l"},  {R::RightShoulder, "shoulder01.r"},
    {R::LeftUpperArm, "upperarm01.l"},  {R::RightUpperArm, "upperarm01.r"},
    {R::LeftLowerArm, "lowerarm01.l"},  {R::RightLowerArm, "lowerarm01.r"},
    {R::LeftHand, "wrist.l"},           {R::RightHand, "wrist.r"},
    {R::LeftUpperLeg, "upperleg01.l"},  {R::RightUpperLeg, "upperleg01.r"},
    {R::LeftLowerLeg, "lowerleg01.l"},  {R::RightLowerLeg, "lowerleg01.r"},
    {R::LeftFoot, "foot.l"},            {R::RightFoot, "foot.r"},
};
constexpr NameEntry kUnrealNames[] = {
    {R::Hips, "pelvis"},          {R::Spine, "spine_01"},         {R::Chest, "spine_03"},
    {R::Chest, "spine_02"},       {R::UpperChest, "spine_05"},    {R::UpperChest, "spine_04"},
    {R::Neck, "neck_01"},         {R::Head, "head"},              {R::Jaw, "facial_c_jaw"},
    {R::LeftEye, "facial_l_eye"}, {R::RightEye, "facial_r_eye"},
    {R::LeftShoulder, "clavicle_l"},  {R::RightShoulder, "clavicle_r"},
    {R::LeftUpperArm, "upperarm_l"},  {R::RightUpperArm, "upperarm_r"},
    {R::LeftLowerArm, "lowerarm_l"},  {R::RightLowerArm, "lowerarm_r"},
    {R::LeftHand, "hand_l"},          {R::RightHand, "hand_r"},
    {R::LeftUpperLeg, "thigh_l"},     {R::RightUpperLeg, "thigh_r"},
    {R::LeftLowerLeg, "calf_l"},      {R::RightLowerLeg, "calf_r"},
    {R::LeftFoot, "foot_l"},          {R::RightFoot, "foot_r"},
};

struct Scheme {
  NamingScheme scheme;
  const NameEntry* begin;
  const NameEntry* end;
};
constexpr Scheme kSchemes[] = {
    {NamingScheme::ReadyPlayerMe, std::begin(kReadyPlayerMeNames), std::end(kReadyPlayerMeNames)},
    {NamingScheme::Mpfb, std::begin(kMpfbNames), std::end(kMpfbNames)},
    {NamingScheme::Unreal, std::begin(kUnrealNames), std::end(kUnrealNames)},
};

std::size_t role_index(JointRole r) { return static_cast<std::size_t>(r); }

bool finite(const glm::vec3& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

// Per vertex: the material kind of the first submesh whose triangles use it (Generic where
// none does).
std::vector<MaterialKind> vertex_kinds(const Character& c) {
  std::vector<MaterialKind> kinds(c.positions.size(), MaterialKind::Generic);
  std::vector<char> seen(c.positions.size(), 0);
  const std::uint32_t originals = c.seam_first();
  for (const Submesh& s : c.submeshes) {
    if (s.material < 0 || static_cast<std::size_t>(s.material) >= c.materials.size()) continue;
    const MaterialKind k = c.materials[static_cast<std::size_t>(s.material)].kind;
    const std::size_t end = std::min<std::size_t>(std::size_t{s.firstIndex} + s.indexCount, c.indices.size());
    for (std::size_t i = s.firstIndex; i < end; ++i) {
      std::uint32_t v = c.indices[i];
      if (v >= c.positions.size()) continue;
      if (v >= originals && v - originals < c.seamSources.size()) v = c.seamSources[v - originals];
      if (v < seen.size() && !seen[v]) {
        seen[v] = 1;
        kinds[v] = k;
      }
    }
  }
  return kinds;
}

// Skin, or a part a foreign file did not name (Generic): where faces, heads and noses are.
bool skin_like(MaterialKind k) { return k == MaterialKind::Skin || k == MaterialKind::Generic; }

// The world bind matrix of a joint: the inverse of its inverse bind matrix.
glm::vec3 bind_position(const Joint& j) { return glm::vec3(glm::inverse(j.inverseBind)[3]); }

// An ARKit shape by its base name and side, in either form: eyeBlink_L (ICT, Vagus) or
// eyeBlinkLeft (ARKit, Ready Player Me, VRoid). side: 'L', 'R' or 0 (no side).
int find_shape(const Character& c, std::string_view base, char side) {
  std::string forms[3];
  const std::string b = lower(base);
  if (side == 'L') {
    forms[0] = b + "_l";
    forms[1] = b + "left";
    forms[2] = b + ".l";
  } else if (side == 'R') {
    forms[0] = b + "_r";
    forms[1] = b + "right";
    forms[2] = b + ".r";
  } else {
    forms[0] = b;
  }
  for (std::size_t i = 0; i < c.expressions.size(); ++i) {
    const std::string name = lower(c.expressions[i].name);
    for (const auto& f : forms)
      if (!f.empty() && name == f) return static_cast<int>(i);
  }
  return -1;
}

// One shape's displacement field over skin-like original vertices.
struct Field {
  const MorphTarget* target = nullptr;
  float maxLength = 0.0f;
  std::size_t maxEntry = 0;
};
Field field_of(const Character& c, int shape, const std::vector<MaterialKind>& kinds) {
  Field f;
  if (shape < 0) return f;
  f.target = &c.expressions[static_cast<std::size_t>(shape)];
  const std::size_t k = std::min(f.target->vertices.size(), f.target->deltas.size());
  for (std::size_t i = 0; i < k; ++i) {
    const std::uint32_t v = f.target->vertices[i];
    if (v >= kinds.size() || !skin_like(kinds[v])) continue;
    const float len = glm::length(f.target->deltas[i]);
    if (std::isfinite(len) && len > f.maxLength && finite(c.positions[v])) {
      f.maxLength = len;
      f.maxEntry = i;
    }
  }
  if (f.maxLength < kFaceMoveThreshold) f.target = nullptr;
  return f;
}

void set(Anatomy& a, Landmark l, const glm::vec3& p) {
  a.landmarks[static_cast<std::size_t>(l)] = p;
  a.hasLandmark[static_cast<std::size_t>(l)] = true;
}

void note(std::string* log, const std::string& line) {
  if (log) *log += "anatomy: " + line + "\n";
}

std::string vec_text(const glm::vec3& p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.3f, %.3f, %.3f)", static_cast<double>(p.x),
                static_cast<double>(p.y), static_cast<double>(p.z));
  return buf;
}

// Eye landmarks from one eyeBlink field: the upper lid margin where the blink moves the lid
// most, the lower lid where that margin comes to rest, the corners at the moved band's extreme x.
void eye_landmarks(const Character& c, const Field& f, const std::vector<MaterialKind>& kinds,
                   Anatomy& a) {
  if (!f.target) return;
  const MorphTarget& t = *f.target;
  const glm::vec3 upper = c.positions[t.vertices[f.maxEntry]];
  const bool left = upper.x >= 0.0f;  // +X is the character's left, whatever the shape's name
  glm::vec3 minX(std::numeric_limits<float>::max()), maxX(-std::numeric_limits<float>::max());
  glm::vec3 minXRest(0.0f), maxXRest(0.0f);
  const std::size_t k = std::min(t.vertices.size(), t.deltas.size());
  for (std::size_t i = 0; i < k; ++i) {
    const std::uint32_t v = t.vertices[i];
    if (v >= kinds.size() || !skin_like(kinds[v]) || !finite(c.positions[v])) continue;
    if (glm::length(t.deltas[i]) < kLidBandFraction * f.maxLength) continue;
    const glm::vec3& p = c.positions[v];
    if ((p.x >= 0.0f) != left) continue;  // one eye's band only
    if (p.x < minX.x) {
      minX = p;
      minXRest = p + t.deltas[i];
    }
    if (p.x > maxX.x) {
      maxX = p;
      maxXRest = p + t.deltas[i];
    }
  }
  if (minX.x > maxX.x) return;
  // The margin vertex nearest the band's middle.
  const float midX = 0.5f * (minX.x + maxX.x);
  std::size_t margin = f.maxEntry;
  for (std::size_t i = 0; i < k; ++i) {
    const std::uint32_t v = t.vertices[i];
    if (v >= kinds.size() || !skin_like(kinds[v]) || !finite(c.positions[v])) continue;
    if (glm::length(t.deltas[i]) < kLidMarginFraction * f.maxLength || (c.positions[v].x >= 0.0f) != left) continue;
    if (std::fabs(c.positions[v].x - midX) < std::fabs(c.positions[t.vertices[margin]].x - midX)) margin = i;
  }
  const glm::vec3 lid = c.positions[t.vertices[margin]];
  set(a, left ? Landmark::LeftUpperLid : Landmark::RightUpperLid, lid);
  set(a, left ? Landmark::LeftLowerLid : Landmark::RightLowerLid, lid + t.deltas[margin]);
  {
    set(a, left ? Landmark::LeftEyeOuter : Landmark::RightEyeOuter, left ? maxXRest : minXRest);
    set(a, left ? Landmark::LeftEyeInner : Landmark::RightEyeInner, left ? minXRest : maxXRest);
  }
}

// faceWeight: 1 on the moved vertices, falling to 0 over kFaceWeightFalloff, through a chamfer
// distance field on a grid around the face box (bounded by kMaxFaceGridCells).
void face_weights(const Character& c, const std::vector<char>& moved, Anatomy& a) {
  const std::size_t n = moved.size();
  a.faceWeight.assign(c.positions.size(), 0.0f);
  const glm::vec3 lo = a.faceMin - glm::vec3(kFaceWeightFalloff);
  const glm::vec3 hi = a.faceMax + glm::vec3(kFaceWeightFalloff);
  const glm::vec3 size = hi - lo;
  float h = kFaceWeightFalloff / kFaceGridCellsPerFalloff;
  auto cells = [&](float cell) {
    return glm::dvec3(std::floor(size.x / cell) + 1.0, std::floor(size.y / cell) + 1.0,
                      std::floor(size.z / cell) + 1.0);
  };
  // Coarser cells for a larger face region, until the grid fits its bound.
  for (int guard = 0; guard < 256; ++guard) {
    const glm::dvec3 d = cells(h);
    if (d.x * d.y * d.z <= static_cast<double>(kMaxFaceGridCells)) break;
    h *= 1.25f;
  }
  const glm::dvec3 dims = cells(h);
  if (dims.x * dims.y * dims.z > static_cast<double>(kMaxFaceGridCells)) return;
  const int nx = static_cast<int>(dims.x), ny = static_cast<int>(dims.y), nz = static_cast<int>(dims.z);
  // A border of one far cell on every side: the passes read their neighbours unchecked.
  const std::ptrdiff_t px = nx + 2, py = ny + 2;
  auto at = [&](int x, int y, int z) {
    return static_cast<std::size_t>(((z + 1) * py + (y + 1)) * px + (x + 1));
  };
  auto cell_of = [&](const glm::vec3& p, int& x, int& y, int& z) {
    const glm::vec3 q = (p - lo) / h;
    if (!(q.x >= 0.0f && q.y >= 0.0f && q.z >= 0.0f)) return false;
    x = static_cast<int>(q.x);
    y = static_cast<int>(q.y);
    z = static_cast<int>(q.z);
    return x < nx && y < ny && z < nz;
  };
  // Far, and far plus a step rounds back to far: an unreached cell stays unreached.
  constexpr float kFar = std::numeric_limits<float>::max();
  std::vector<float> dist(static_cast<std::size_t>(px * py * (nz + 2)), kFar);
  for (std::size_t v = 0; v < n; ++v) {
    int x = 0, y = 0, z = 0;
    if (moved[v] && cell_of(c.positions[v], x, y, z)) dist[at(x, y, z)] = 0.0f;
  }
  // Two chamfer passes over the 26-neighbourhood: each takes the 13 neighbours already
  // visited in its order (the forward pass's offsets, negated for the backward one).
  std::array<std::ptrdiff_t, 13> offset{};
  std::array<float, 13> step{};
  {
    const float w[4] = {0.0f, h, h * std::sqrt(2.0f), h * std::sqrt(3.0f)};
    std::size_t k = 0;
    for (int dz = -1; dz <= 0; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          if (dz == 0 && (dy > 0 || (dy == 0 && dx >= 0))) continue;
          offset[k] = (dz * py + dy) * px + dx;
          step[k++] = w[(dx != 0) + (dy != 0) + (dz != 0)];
        }
  }
  auto pass = [&](int sign) {
    for (int zi = 0; zi < nz; ++zi)
      for (int yi = 0; yi < ny; ++yi) {
        const int z = sign > 0 ? zi : nz - 1 - zi, y = sign > 0 ? yi : ny - 1 - yi;
        float* row = dist.data() + at(0, y, z);
        for (int xi = 0; xi < nx; ++xi) {
          float* cell = row + (sign > 0 ? xi : nx - 1 - xi);
          float best = *cell;
          if (best == 0.0f) continue;
          for (std::size_t k = 0; k < offset.size(); ++k)
            best = std::min(best, cell[sign * offset[k]] + step[k]);
          *cell = best;
        }
      }
  };
  pass(1);
  pass(-1);
  for (std::size_t v = 0; v < n; ++v) {
    if (moved[v]) {
      a.faceWeight[v] = 1.0f;
      continue;
    }
    int x = 0, y = 0, z = 0;
    if (!finite(c.positions[v]) || !cell_of(c.positions[v], x, y, z)) continue;
    const float d = dist[at(x, y, z)];
    if (d == kFar) continue;
    // The cell's distance overstates a vertex's by up to half a cell.
    const float t = std::clamp((d - 0.5f * h) / kFaceWeightFalloff, 0.0f, 1.0f);
    a.faceWeight[v] = 1.0f - t * t * (3.0f - 2.0f * t);
  }
  const std::uint32_t first = c.seam_first();
  for (std::size_t k = 0; k < c.seamSources.size(); ++k)
    if (c.seamSources[k] < n) a.faceWeight[first + k] = a.faceWeight[c.seamSources[k]];
}

}  // namespace

NamingScheme find_joint_roles(const Character& c, std::array<int, kJointRoleCount>& joints) {
  joints.fill(-1);
  NamingScheme scheme = NamingScheme::None;
  // A VRM file's own map first.
  for (const auto& [bone, index] : c.humanoidBones) {
    if (index < 0 || static_cast<std::size_t>(index) >= c.joints.size()) continue;
    for (std::size_t r = 0; r < kJointRoleCount; ++r)
      if (bone == kJointRoleNames[r] && joints[r] < 0) joints[r] = index;
  }
  if (joints[role_index(JointRole::Head)] >= 0) scheme = NamingScheme::Vrm;
  // Then the names: every scheme's matches counted; of those that name the head, the one with
  // the most matches (the first on a tie) fills the roles still open, then the others.
  std::vector<std::string> keys;
  keys.reserve(c.joints.size());
  for (const auto& j : c.joints) keys.push_back(joint_key(j.name));
  std::array<std::array<int, kJointRoleCount>, std::size(kSchemes)> found{};
  std::array<int, std::size(kSchemes)> matches{};
  for (std::size_t s = 0; s < std::size(kSchemes); ++s) {
    found[s].fill(-1);
    for (const NameEntry* e = kSchemes[s].begin; e != kSchemes[s].end; ++e) {
      int& slot = found[s][role_index(e->role)];
      if (slot >= 0) continue;
      for (std::size_t j = 0; j < keys.size(); ++j)
        if (keys[j] == e->name) {
          slot = static_cast<int>(j);
          ++matches[s];
          break;
        }
    }
  }
  int best = -1;
  for (std::size_t s = 0; s < std::size(kSchemes); ++s)
    if (found[s][role_index(JointRole::Head)] >= 0 && (best < 0 || matches[s] > matches[static_cast<std::size_t>(best)]))
      best = static_cast<int>(s);
  if (best >= 0) {
    if (scheme == NamingScheme::None) scheme = kSchemes[static_cast<std::size_t>(best)].scheme;
    for (std::size_t r = 0; r < kJointRoleCount; ++r)
      if (joints[r] < 0) joints[r] = found[static_cast<std::size_t>(best)][r];
  }
  for (std::size_t s = 0; s < std::size(kSchemes); ++s)
    for (std::size_t r = 0; r < kJointRoleCount; ++r)
      if (joints[r] < 0) joints[r] = found[s][r];
  return scheme;
}

bool fit_avatar_eyes(Character& c, std::string* log) {
  if (c.leftEye.vertexCount > 0 && c.rightEye.vertexCount > 0) return false;
  std::array<int, kJointRoleCount> roles{};
  find_joint_roles(c, roles);
  const std::uint32_t originals = c.seam_first();
  const std::vector<MaterialKind> kinds = vertex_kinds(c);
  // The eyeball vertices of each side: [0] the character's left (+X), [1] its right.
  std::vector<std::uint32_t> sets[2];
  // A part named for the eyes: "EyeLeft", "Wolf3D_Eye", "SK_EyeRight", "eye.L", "Eyes"
  // (lashes, brows, sockets and lids are named otherwise).
  auto eye_named = [](const std::string& name) {
    const std::string k = joint_key(name);
    auto ends = [&](std::string_view e) {
      return k.size() >= e.size() && k.compare(k.size() - e.size(), e.size(), e) == 0;
    };
    return ends("eye") || ends("eyes") || ends("eyeleft") || ends("eyeright") || ends("lefteye") ||
           ends("righteye") || ends("eye_l") || ends("eye_r") || ends("eye.l") || ends("eye.r") ||
           k.find("eyeball") != std::string::npos;
  };
  std::vector<char> taken(c.positions.size(), 0);
  for (const Submesh& s : c.submeshes) {
    if (s.material < 0 || static_cast<std::size_t>(s.material) >= c.materials.size()) continue;
    const MaterialKind k = c.materials[static_cast<std::size_t>(s.material)].kind;
    if (k != MaterialKind::Eyeball && k != MaterialKind::Sclera && !eye_named(s.name) &&
        !eye_named(c.materials[static_cast<std::size_t>(s.material)].name))
      continue;
    const std::size_t end = std::min<std::size_t>(std::size_t{s.firstIndex} + s.indexCount, c.indices.size());
    for (std::size_t i = s.firstIndex; i < end; ++i) {
      std::uint32_t v = c.indices[i];
      if (v >= c.positions.size()) continue;
      if (v >= originals && v - originals < c.seamSources.size()) v = c.seamSources[v - originals];
      if (taken[v] || !finite(c.positions[v])) continue;
      taken[v] = 1;
      // By the vertex's own side: one part may hold both eyeballs.
      sets[c.positions[v].x >= 0.0f ? 0 : 1].push_back(v);
    }
  }
  // Vertices skinned wholly to an eye joint.
  const int eyeJoint[2] = {roles[role_index(JointRole::LeftEye)], roles[role_index(JointRole::RightEye)]};
  if (c.jointIndices.size() >= originals && c.jointWeights.size() >= originals)
    for (int side = 0; side < 2; ++side) {
      if (eyeJoint[side] < 0 || !sets[side].empty()) continue;
      for (std::uint32_t v = 0; v < originals; ++v) {
        const glm::vec4 w = c.jointWeights[v];
        const float total = w[0] + w[1] + w[2] + w[3];
        float on = 0.0f;
        for (int k = 0; k < 4; ++k)
          if (c.jointIndices[v][k] == eyeJoint[side]) on += w[k];
        if (total > 0.0f && on >= kEyeWeightFraction * total && finite(c.positions[v]))
          sets[side].push_back(v);
      }
    }
  bool changed = false;
  for (int side = 0; side < 2; ++side) {
    Eye& eye = side == 0 ? c.leftEye : c.rightEye;
    if (eye.vertexCount > 0) continue;
    const char* sideName = side == 0 ? "left" : "right";
    if (!sets[side].empty()) {
      std::vector<glm::vec3> pts;
      pts.reserve(sets[side].size());
      std::uint32_t lo = UINT32_MAX, hi = 0;
      for (std::uint32_t v : sets[side]) {
        pts.push_back(c.positions[v]);
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
      Eye e;
      if (fit_sphere(pts.data(), pts.size(), e.centre, e.radius) && e.radius >= kMinEyeRadius &&
          e.radius <= kMaxEyeRadius) {
        e.firstVertex = lo;
        e.vertexCount = hi - lo + 1;
        eye = e;
        changed = true;
        note(log, std::string(sideName) + " eye fitted to " + std::to_string(pts.size()) +
                      " eyeball vertices: centre " + vec_text(e.centre) + ", radius " +
                      std::to_string(e.radius * 1000.0f) + " mm");
        continue;
      }
    }
    if (eyeJoint[side] >= 0) {
      eye = Eye{};
      eye.centre = bind_position(c.joints[static_cast<std::size_t>(eyeJoint[side])]);
      changed = finite(eye.centre) || changed;
      if (!finite(eye.centre)) eye.centre = glm::vec3(0.0f);
      note(log, std::string(sideName) + " eye at its joint '" +
                    c.joints[static_cast<std::size_t>(eyeJoint[side])].name + "' " + vec_text(eye.centre));
    }
  }
  return changed;
}

Anatomy find_anatomy(const Character& c, std::string* log) {
  Anatomy a;
  a.scheme = find_joint_roles(c, a.joints);
  const std::uint32_t n = std::min<std::uint32_t>(c.seam_first(), static_cast<std::uint32_t>(c.positions.size()));
  if (!c.joints.empty()) {
    std::string roles;
    int count = 0;
    for (std::size_t r = 0; r < kJointRoleCount; ++r)
      if (a.joints[r] >= 0) ++count;
    roles = std::to_string(count) + " of " + std::to_string(kJointRoleCount) + " joint roles";
    note(log, roles + " named (" + kNamingSchemeNames[static_cast<std::size_t>(a.scheme)] + ")" +
                  (a.joint(JointRole::Head) < 0 ? "; no head joint" : ""));
  }
  const std::vector<MaterialKind> kinds = vertex_kinds(c);

  // The body in the bind pose.
  glm::vec3 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
  for (std::uint32_t v = 0; v < n; ++v)
    if (finite(c.positions[v])) {
      lo = glm::min(lo, c.positions[v]);
      hi = glm::max(hi, c.positions[v]);
    }
  if (lo.x <= hi.x) {
    a.bodyMin = lo;
    a.bodyMax = hi;
  }

  // The face region: every vertex an expression moves past kFaceMoveThreshold.
  std::vector<char> moved(n, 0);
  const float t2 = kFaceMoveThreshold * kFaceMoveThreshold;
  glm::vec3 flo(std::numeric_limits<float>::max()), fhi(-std::numeric_limits<float>::max());
  std::size_t movedCount = 0;
  for (const MorphTarget& t : c.expressions) {
    const std::size_t k = std::min(t.vertices.size(), t.deltas.size());
    for (std::size_t i = 0; i < k; ++i) {
      const std::uint32_t v = t.vertices[i];
      if (v >= n || moved[v] || !skin_like(kinds[v]) || !finite(c.positions[v])) continue;
      if (glm::dot(t.deltas[i], t.deltas[i]) > t2) {
        moved[v] = 1;
        ++movedCount;
        flo = glm::min(flo, c.positions[v]);
        fhi = glm::max(fhi, c.positions[v]);
      }
    }
  }
  if (movedCount > 0) {
    a.hasFace = true;
    a.faceMin = flo - glm::vec3(kFaceBoxMargin);
    a.faceMax = fhi + glm::vec3(kFaceBoxMargin);
    face_weights(c, moved, a);
    note(log, "face region: " + std::to_string(movedCount) + " vertices moved by the expressions, box " +
                  vec_text(a.faceMin) + " .. " + vec_text(a.faceMax));
  } else {
    note(log, "no face region (no expression moves the skin)");
  }

  // The head box.
  glm::vec3 hlo(std::numeric_limits<float>::max()), hhi(-std::numeric_limits<float>::max());
  auto grow = [&](std::uint32_t v) {
    hlo = glm::min(hlo, c.positions[v]);
    hhi = glm::max(hhi, c.positions[v]);
  };
  auto head_part = [&](std::uint32_t v) {
    return kinds[v] != MaterialKind::Hair && finite(c.positions[v]);
  };
  const int headJoint = a.joint(JointRole::Head), neckJoint = a.joint(JointRole::Neck);
  const bool skinned = !c.joints.empty() && c.jointIndices.size() >= n && c.jointWeights.size() >= n;
  std::string headFrom;
  if (headJoint >= 0 && skinned) {
    // The head joint and every joint below it (joints are stored parents first).
    std::vector<char> inHead(c.joints.size(), 0);
    for (std::size_t j = 0; j < c.joints.size(); ++j)
      inHead[j] = static_cast<int>(j) == headJoint ||
                  (c.joints[j].parent >= 0 && static_cast<std::size_t>(c.joints[j].parent) < j &&
                   inHead[static_cast<std::size_t>(c.joints[j].parent)]);
    for (std::uint32_t v = 0; v < n; ++v) {
      if (!head_part(v)) continue;
      const glm::vec4 w = c.jointWeights[v];
      const float total = w[0] + w[1] + w[2] + w[3];
      float on = 0.0f;
      for (int k = 0; k < 4; ++k)
        if (static_cast<std::size_t>(c.jointIndices[v][k]) < inHead.size() && inHead[c.jointIndices[v][k]]) on += w[k];
      if (total > 0.0f && on >= kHeadWeightFraction * total) grow(v);
    }
    headFrom = "the skin weighted to joint '" + c.joints[static_cast<std::size_t>(headJoint)].name + "'";
  } else if (neckJoint >= 0) {
    const float y = bind_position(c.joints[static_cast<std::size_t>(neckJoint)]).y;
    for (std::uint32_t v = 0; v < n; ++v)
      if (head_part(v) && c.positions[v].y >= y) grow(v);
    headFrom = "the skin above joint '" + c.joints[static_cast<std::size_t>(neckJoint)].name + "'";
  } else if (a.hasFace) {
    const float widen = kHeadFromFaceWidening * (a.faceMax.x - a.faceMin.x);
    for (std::uint32_t v = 0; v < n; ++v) {
      const glm::vec3& p = c.positions[v];
      if (head_part(v) && skin_like(kinds[v]) && p.y >= a.faceMin.y && p.x >= a.faceMin.x - widen &&
          p.x <= a.faceMax.x + widen)
        grow(v);
    }
    headFrom = "the skin above the face region's bottom";
  }
  if (hlo.x <= hhi.x) {
    a.hasHead = true;
    a.headMin = hlo;
    a.headMax = hhi;
    note(log, "head " + vec_text(hlo) + " .. " + vec_text(hhi) + " from " + headFrom);
  } else {
    note(log, "no head found");
  }

  // Landmarks.
  for (char side : {'L', 'R'}) eye_landmarks(c, field_of(c, find_shape(c, "eyeBlink", side), kinds), kinds, a);
  for (char side : {'L', 'R'}) {
    const Field f = field_of(c, find_shape(c, "mouthSmile", side), kinds);
    if (!f.target) continue;
    const glm::vec3 p = c.positions[f.target->vertices[f.maxEntry]];
    set(a, p.x >= 0.0f ? Landmark::LeftMouthCorner : Landmark::RightMouthCorner, p);
  }
  const float midX = a.has(Landmark::LeftMouthCorner) && a.has(Landmark::RightMouthCorner)
                         ? 0.5f * (a.at(Landmark::LeftMouthCorner).x + a.at(Landmark::RightMouthCorner).x)
                         : 0.0f;
  const Field jaw = field_of(c, find_shape(c, "jawOpen", 0), kinds);
  if (jaw.target) {
    const MorphTarget& t = *jaw.target;
    const std::size_t k = std::min(t.vertices.size(), t.deltas.size());
    glm::vec3 chin(0.0f, std::numeric_limits<float>::max(), 0.0f);
    glm::vec3 lower(0.0f, -std::numeric_limits<float>::max(), 0.0f);
    std::vector<float> length(n, 0.0f);
    for (std::size_t i = 0; i < k; ++i) {
      const std::uint32_t v = t.vertices[i];
      if (v >= n || !skin_like(kinds[v]) || !finite(c.positions[v])) continue;
      length[v] = glm::length(t.deltas[i]);
      if (length[v] < kJawStrongFraction * jaw.maxLength) continue;
      const glm::vec3& p = c.positions[v];
      if (std::fabs(p.x - midX) < kMidlineHalfWidth && p.y > lower.y) lower = p;
    }
    if (lower.y > -std::numeric_limits<float>::max())
      for (std::size_t i = 0; i < k; ++i) {
        const std::uint32_t v = t.vertices[i];
        if (v >= n || length[v] < kJawStrongFraction * jaw.maxLength) continue;
        const glm::vec3& p = c.positions[v];
        const bool facing = v < c.normals.size() && c.normals[v].z >= kChinFacing;
        if (facing && std::fabs(p.x - midX) < kMidlineHalfWidth && p.z >= lower.z - kChinBehindLip &&
            p.y < chin.y)
          chin = p;
      }
    if (chin.y < std::numeric_limits<float>::max()) set(a, Landmark::Chin, chin);
    if (lower.y > -std::numeric_limits<float>::max()) {
      set(a, Landmark::LowerLip, lower);
      // The upper lip: the lowest midline skin vertex above the lower lip that the jaw
      // leaves almost still, at the front of the mouth.
      glm::vec3 upper(0.0f, std::numeric_limits<float>::max(), 0.0f);
      for (std::uint32_t v = 0; v < n; ++v) {
        const glm::vec3& p = c.positions[v];
        if (!skin_like(kinds[v]) || !finite(p) || std::fabs(p.x - midX) >= kMidlineHalfWidth) continue;
        if (p.y <= lower.y || p.y > lower.y + kUpperLipSearch || p.z < lower.z - kUpperLipSearch) continue;
        if (length[v] >= kJawWeakFraction * jaw.maxLength) continue;
        if (p.y < upper.y) upper = p;
      }
      if (upper.y < std::numeric_limits<float>::max()) set(a, Landmark::UpperLip, upper);
    }
  } else {
    // mouthClose alone presses the lips together: the upper lip moves down most, the lower up.
    const Field close = field_of(c, find_shape(c, "mouthClose", 0), kinds);
    if (close.target) {
      const MorphTarget& t = *close.target;
      const std::size_t k = std::min(t.vertices.size(), t.deltas.size());
      float down = 0.0f, up = 0.0f;
      for (std::size_t i = 0; i < k; ++i) {
        const std::uint32_t v = t.vertices[i];
        if (v >= n || !skin_like(kinds[v]) || std::fabs(c.positions[v].x - midX) >= kMidlineHalfWidth) continue;
        if (-t.deltas[i].y > down) {
          down = -t.deltas[i].y;
          set(a, Landmark::UpperLip, c.positions[v]);
        }
        if (t.deltas[i].y > up) {
          up = t.deltas[i].y;
          set(a, Landmark::LowerLip, c.positions[v]);
        }
      }
    }
  }
  // The nose tip: the frontmost skin vertex of the face between the eyes and the mouth.
  if (a.hasFace) {
    float top = a.faceMin.y + 0.7f * (a.faceMax.y - a.faceMin.y);
    float bottom = a.faceMin.y + 0.3f * (a.faceMax.y - a.faceMin.y);
    if (a.has(Landmark::LeftUpperLid) && a.has(Landmark::RightUpperLid))
      top = 0.5f * (a.at(Landmark::LeftUpperLid).y + a.at(Landmark::RightUpperLid).y);
    else if (c.leftEye.centre != c.rightEye.centre)
      top = 0.5f * (c.leftEye.centre.y + c.rightEye.centre.y);
    if (a.has(Landmark::UpperLip)) bottom = a.at(Landmark::UpperLip).y;
    else if (a.has(Landmark::LeftMouthCorner) && a.has(Landmark::RightMouthCorner))
      bottom = 0.5f * (a.at(Landmark::LeftMouthCorner).y + a.at(Landmark::RightMouthCorner).y);
    glm::vec3 tip(0.0f, 0.0f, -std::numeric_limits<float>::max());
    for (std::uint32_t v = 0; v < n; ++v) {
      const glm::vec3& p = c.positions[v];
      if (!skin_like(kinds[v]) || !finite(p) || p.y > top || p.y < bottom) continue;
      if (std::fabs(p.x - midX) > kNoseHalfWidth) continue;
      if (p.z > tip.z) tip = p;
    }
    if (tip.z > -std::numeric_limits<float>::max()) set(a, Landmark::NoseTip, tip);
  }
  int found = 0;
  std::string missing;
  for (std::size_t l = 0; l < kLandmarkCount; ++l) {
    if (a.hasLandmark[l]) ++found;
    else missing += std::string(missing.empty() ? "" : ", ") + kLandmarkNames[l];
  }
  note(log, std::to_string(found) + " of " + std::to_string(kLandmarkCount) + " landmarks" +
                (missing.empty() ? "" : " (not found: " + missing + ")"));
  return a;
}

}  // namespace vagus
