// The test-avatar generator (avatar_fixture.h): a skinned T-pose humanoid of parametric
// shapes, written as GLB through tinygltf. Every part is a grid of vertices over a closed or
// open surface; the face's features are displacements of the head's ellipsoid along its
// normal, so the landmarks in the truth are evaluated on the same surface the mesh samples.
#include "avatar_fixture.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <numbers>
#include <set>
#include <sstream>
#include <stdexcept>

#include <glm/gtc/matrix_transform.hpp>
#include <tiny_gltf.h>

#include "vagus/face_channels.h"
#include "vagus/image.h"
#include "vagus/image_io.h"

namespace vagus::test {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;
// detail is clamped to [1, kMaxDetail]: detail 6 is already ~200k triangles.
constexpr int kMaxDetail = 6;
// Influences per vertex the generator keeps (JOINTS_0 + JOINTS_1).
constexpr int kMaxInfluences = 8;
// Morph deltas shorter than this (10 um) are left out of the sparse accessors.
constexpr float kDeltaEpsilon = 1e-5f;
constexpr float kEyeRadius = 0.012f;

// ------------------------------------------------------------------------------ Naming

struct Names {
  const char* hips;
  std::vector<const char*> spine;  // bottom to top
  const char* neck;
  const char* head;
  const char* headTop;  // "" where the scheme has none
  std::array<const char*, 2> eye, shoulder, upperArm, lowerArm, hand, upperLeg, lowerLeg, foot,
      toes;  // [0] left (+X), [1] right
  // Meshes: head, body, eye left, eye right, teeth, hair.
  std::array<const char*, 6> meshes;
  // Materials: head skin, body skin, eye, teeth, hair (mask), hair (blend).
  std::array<const char*, 6> materials;
};

const Names& names_of(AvatarNaming n) {
  static const Names rpm{"Hips",
                         {"Spine", "Spine1", "Spine2"},
                         "Neck",
                         "Head",
                         "HeadTop_End",
                         {"LeftEye", "RightEye"},
                         {"LeftShoulder", "RightShoulder"},
                         {"LeftArm", "RightArm"},
                         {"LeftForeArm", "RightForeArm"},
                         {"LeftHand", "RightHand"},
                         {"LeftUpLeg", "RightUpLeg"},
                         {"LeftLeg", "RightLeg"},
                         {"LeftFoot", "RightFoot"},
                         {"LeftToeBase", "RightToeBase"},
                         {"Wolf3D_Head", "Wolf3D_Body", "EyeLeft", "EyeRight", "Wolf3D_Teeth",
                          "Wolf3D_Hair"},
                         {"Wolf3D_Skin", "Wolf3D_Body", "Wolf3D_Eye", "Wolf3D_Teeth", "Wolf3D_Hair",
                          "Wolf3D_Hair_Blend"}};
  static const Names vrm{"J_Bip_C_Hips",
                         {"J_Bip_C_Spine", "J_Bip_C_Chest", "J_Bip_C_UpperChest"},
                         "J_Bip_C_Neck",
                         "J_Bip_C_Head",
                         "",
                         {"J_Adj_L_FaceEye", "J_Adj_R_FaceEye"},
                         {"J_Bip_L_Shoulder", "J_Bip_R_Shoulder"},
                         {"J_Bip_L_UpperArm", "J_Bip_R_UpperArm"},
                         {"J_Bip_L_LowerArm", "J_Bip_R_LowerArm"},
                         {"J_Bip_L_Hand", "J_Bip_R_Hand"},
                         {"J_Bip_L_UpperLeg", "J_Bip_R_UpperLeg"},
                         {"J_Bip_L_LowerLeg", "J_Bip_R_LowerLeg"},
                         {"J_Bip_L_Foot", "J_Bip_R_Foot"},
                         {"J_Bip_L_ToeBase", "J_Bip_R_ToeBase"},
                         {"Face", "Body", "EyeIris_L", "EyeIris_R", "FaceMouth", "Hair"},
                         {"Face_00_SKIN", "Body_00_SKIN", "EyeIris_00_EYE", "FaceMouth_00_TEETH",
                          "Hair_00_HAIR", "HairBack_00_HAIR"}};
  static const Names mpfb{"root",
                          {"spine05", "spine04", "spine03", "spine02", "spine01"},
                          "neck01",
                          "head",
                          "",
                          {"eye.L", "eye.R"},
                          {"shoulder01.L", "shoulder01.R"},
                          {"upperarm01.L", "upperarm01.R"},
                          {"lowerarm01.L", "lowerarm01.R"},
                          {"wrist.L", "wrist.R"},
                          {"upperleg01.L", "upperleg01.R"},
                          {"lowerleg01.L", "lowerleg01.R"},
                          {"foot.L", "foot.R"},
                          {"toe1-1.L", "toe1-1.R"},
                          {"Human.head", "Human", "HighPolyEyes.L", "HighPolyEyes.R", "Teeth_base",
                           "Hair"},
                          {"head_skin", "body_skin", "eyes_brown", "teeth_material", "hair_mask",
                           "hair_blend"}};
  static const Names unreal{"pelvis",
                            {"spine_01", "spine_02", "spine_03"},
                            "neck_01",
                            "head",
                            "",
                            {"FACIAL_L_Eye", "FACIAL_R_Eye"},
                            {"clavicle_l", "clavicle_r"},
                            {"upperarm_l", "upperarm_r"},
                            {"lowerarm_l", "lowerarm_r"},
                            {"hand_l", "hand_r"},
                            {"thigh_l", "thigh_r"},
                            {"calf_l", "calf_r"},
                            {"foot_l", "foot_r"},
                            {"ball_l", "ball_r"},
                            {"SK_Head", "SK_Body", "SK_EyeLeft", "SK_EyeRight", "SK_Teeth", "SK_Hair"},
                            {"M_Head_Skin", "M_Body_Skin", "M_EyeRefractive", "M_Teeth",
                             "M_Hair_Cards", "M_Hair_Cards_Blend"}};
  switch (n) {
    case AvatarNaming::ReadyPlayerMe: return rpm;
    case AvatarNaming::Vrm0:
    case AvatarNaming::Vrm1: return vrm;
    case AvatarNaming::Mpfb: return mpfb;
    case AvatarNaming::Unreal: return unreal;
  }
  return rpm;
}

// The 52 ARKit shapes as Ready Player Me (and VRM "perfect sync") files name them: the face
// outputs' own table (vagus/face_channels.h), the one ARKit list of the project.
const auto& kArkitNames = vagus::kArkitShapeNames;

// Ready Player Me's Oculus visemes, in its order; extraMorphTargets takes the first n.
struct VisemeTerm {
  const char* shape;
  float weight;
};
struct Viseme {
  const char* name;
  std::vector<VisemeTerm> terms;  // the viseme as a mix of the ARKit shapes
};
const std::vector<Viseme>& visemes() {
  static const std::vector<Viseme> v{
      {"viseme_sil", {{"mouthClose", 0.2f}}},
      {"viseme_PP", {{"mouthPressLeft", 1.0f}, {"mouthPressRight", 1.0f}, {"mouthClose", 0.5f}}},
      {"viseme_FF", {{"mouthRollLower", 0.6f}, {"mouthUpperUpLeft", 0.3f}, {"mouthUpperUpRight", 0.3f}}},
      {"viseme_TH", {{"jawOpen", 0.2f}, {"tongueOut", 0.5f}}},
      {"viseme_DD", {{"jawOpen", 0.3f}, {"mouthStretchLeft", 0.2f}, {"mouthStretchRight", 0.2f}}},
      {"viseme_kk", {{"jawOpen", 0.35f}, {"mouthStretchLeft", 0.3f}, {"mouthStretchRight", 0.3f}}},
      {"viseme_CH", {{"mouthFunnel", 0.6f}, {"jawOpen", 0.2f}}},
      {"viseme_SS", {{"mouthSmileLeft", 0.3f}, {"mouthSmileRight", 0.3f}, {"jawOpen", 0.1f}}},
      {"viseme_nn", {{"jawOpen", 0.2f}, {"mouthShrugUpper", 0.3f}}},
      {"viseme_RR", {{"mouthPucker", 0.4f}, {"jawOpen", 0.2f}}},
      {"viseme_aa", {{"jawOpen", 0.8f}}},
      {"viseme_E", {{"jawOpen", 0.4f}, {"mouthStretchLeft", 0.5f}, {"mouthStretchRight", 0.5f}}},
      {"viseme_I", {{"jawOpen", 0.3f}, {"mouthSmileLeft", 0.5f}, {"mouthSmileRight", 0.5f}}},
      {"viseme_O", {{"jawOpen", 0.5f}, {"mouthFunnel", 0.7f}}},
      {"viseme_U", {{"mouthPucker", 0.9f}, {"jawOpen", 0.2f}}},
  };
  return v;
}

// ------------------------------------------------------------------------------ Proportions

// Character space, +Z facing, metres.
const glm::vec3 kHeadCentre{0.0f, 1.645f, 0.005f};
const glm::vec3 kHeadRadii{0.077f, 0.105f, 0.095f};  // crown at 1.75
constexpr float kMouthY = -0.060f;                    // relative to the head centre
constexpr float kMouthHalfWidth = 0.024f;
constexpr float kNoseY = -0.022f;
constexpr float kChinY = -0.092f;
constexpr float kEyeX = 0.032f, kEyeY = 0.012f;
constexpr float kSocketDepth = 0.012f;
// The jaw's hinge (relative to the head centre) and how far jawOpen turns it.
const glm::vec3 kJawHinge{0.0f, -0.025f, -0.01f};
constexpr float kJawOpenRadians = 14.0f * kPi / 180.0f;

float gauss2(float a, float b) { return std::exp(-0.5f * (a * a + b * b)); }
float ramp(float x, float a, float b) {  // smooth 0 at a to 1 at b (either order)
  const float t = std::clamp((x - a) / (b - a), 0.0f, 1.0f);
  return t * t * (3.0f - 2.0f * t);
}

// The undisplaced head surface point relative to the head centre in front at (x, y).
glm::vec3 front_dir(float x, float y) {
  const float dx = x / kHeadRadii.x, dy = y / kHeadRadii.y;
  return {dx, dy, std::sqrt(std::max(0.0f, 1.0f - dx * dx - dy * dy))};
}

glm::vec3 eye_centre(int side) {  // side 0 left (+X)
  const float x = side == 0 ? kEyeX : -kEyeX;
  const glm::vec3 q = kHeadRadii * front_dir(x, kEyeY);
  return kHeadCentre + q - glm::vec3(0.0f, 0.0f, kSocketDepth * 0.5f);
}

// Displacement along the ellipsoid normal at r (relative to the head centre, undisplaced).
float face_height(const glm::vec3& r, bool face) {
  if (!face) return 0.0f;
  const float front = ramp(r.z, 0.02f, 0.06f);
  float h = 0.0f;
  for (int side = 0; side < 2; ++side) {
    const glm::vec3 e = eye_centre(side) - kHeadCentre + glm::vec3(0, 0, kSocketDepth * 0.5f);
    const glm::vec3 d = (r - e) / 0.012f;
    h -= kSocketDepth * std::exp(-0.5f * glm::dot(d, d));
  }
  h += 0.020f * gauss2(r.x / 0.009f, (r.y - kNoseY) / 0.014f) * front;         // nose
  h += 0.006f * gauss2(r.x / 0.008f, (r.y - 0.0f) / 0.018f) * front;           // bridge
  h += 0.004f * gauss2(r.x / 0.018f, (r.y - (kMouthY + 0.007f)) / 0.005f) * front;  // upper lip
  h += 0.005f * gauss2(r.x / 0.017f, (r.y - (kMouthY - 0.007f)) / 0.005f) * front;  // lower lip
  h -= 0.004f * gauss2(r.x / 0.022f, (r.y - kMouthY) / 0.0025f) * front;       // mouth line
  h += 0.010f * gauss2(r.x / 0.018f, (r.y - kChinY) / 0.014f) * front;         // chin
  h += 0.004f * gauss2((std::abs(r.x) - 0.032f) / 0.02f, (r.y - 0.03f) / 0.006f) * front;  // brows
  return h;
}

// The head's surface in direction d (unit, in the ellipsoid's scaled frame).
glm::vec3 head_surface(const glm::vec3& d, bool face) {
  const glm::vec3 q = kHeadRadii * d;
  const glm::vec3 n = glm::normalize(d / kHeadRadii);
  return kHeadCentre + q + n * face_height(q, face);
}

// ------------------------------------------------------------------------------ Geometry

// Maps a uniform parameter t in [0, 1] onto [0, 1] with samples gathered around `centre`
// (density 1 + gain * exp(-((x - centre) / width)^2)): the face gets finer rows and columns
// than the back of the skull.
class Warp {
 public:
  Warp(float centre, float width, float gain) {
    cdf_[0] = 0.0f;
    for (std::size_t i = 1; i < kSteps; ++i) {
      const float x = (static_cast<float>(i) - 0.5f) / static_cast<float>(kSteps - 1);
      const float q = (x - centre) / width;
      cdf_[i] = cdf_[i - 1] + 1.0f + gain * std::exp(-q * q);
    }
    for (auto& c : cdf_) c /= cdf_[kSteps - 1];
  }
  float operator()(float t) const {
    t = std::clamp(t, 0.0f, 1.0f);
    const auto it = std::lower_bound(cdf_.begin(), cdf_.end(), t);
    const std::size_t i = static_cast<std::size_t>(std::max<std::ptrdiff_t>(1, it - cdf_.begin()));
    const float a = cdf_[i - 1], b = cdf_[i];
    const float f = b > a ? (t - a) / (b - a) : 0.0f;
    return (static_cast<float>(i - 1) + f) / static_cast<float>(kSteps - 1);
  }

 private:
  static constexpr std::size_t kSteps = 257;
  std::array<float, kSteps> cdf_{};
};

using Influences = std::vector<std::pair<int, float>>;

struct Prim {
  std::vector<glm::vec3> p, n;
  std::vector<glm::vec2> uv;
  std::vector<std::array<std::uint16_t, kMaxInfluences>> joints;
  std::vector<std::array<float, kMaxInfluences>> weights;
  std::vector<std::uint32_t> idx;
  int material = 0;
};

struct MeshDef {
  std::string name;
  std::vector<Prim> prims;
  std::vector<std::string> targetNames;
  std::vector<std::vector<glm::vec3>> targets;  // dense over prims[0]'s vertices
};

// Keeps the heaviest `keep` influences, normalised.
void set_influences(Prim& prim, Influences inf, int keep) {
  std::map<int, float> merged;
  for (auto [j, w] : inf)
    if (w > 0.0f) merged[j] += w;
  inf.assign(merged.begin(), merged.end());
  std::stable_sort(inf.begin(), inf.end(), [](auto& a, auto& b) { return a.second > b.second; });
  if (static_cast<int>(inf.size()) > keep) inf.resize(static_cast<std::size_t>(keep));
  float sum = 0.0f;
  for (auto& e : inf) sum += e.second;
  std::array<std::uint16_t, kMaxInfluences> j{};
  std::array<float, kMaxInfluences> w{};
  for (std::size_t k = 0; k < inf.size(); ++k) {
    j[k] = static_cast<std::uint16_t>(inf[k].first);
    w[k] = sum > 0.0f ? inf[k].second / sum : 0.0f;
  }
  prim.joints.push_back(j);
  prim.weights.push_back(w);
}

// Linear blend between anchors (joint, coordinate), ascending by coordinate, smoothed.
Influences chain(const std::vector<std::pair<int, float>>& anchors, float x) {
  if (x <= anchors.front().second) return {{anchors.front().first, 1.0f}};
  for (std::size_t k = 1; k < anchors.size(); ++k)
    if (x <= anchors[k].second) {
      const float t = ramp(x, anchors[k - 1].second, anchors[k].second);
      return {{anchors[k - 1].first, 1.0f - t}, {anchors[k].first, t}};
    }
  return {{anchors.back().first, 1.0f}};
}

struct GridSpec {
  int nu = 8, nv = 8;
  std::function<glm::vec3(float u, float v)> pos;
  std::function<glm::vec3(float u, float v)> inside;  // a point the outward normal faces away from
  std::function<glm::vec2(float u, float v)> uv;      // default (u, v)
  std::function<Influences(const glm::vec3& p)> weights;
};

// A (nu + 1) x (nv + 1) grid of vertices; triangles of zero area (at poles) are left out, the
// rest wound counter-clockwise seen from outside.
void add_grid(Prim& prim, const GridSpec& g, int keepInfluences) {
  const std::uint32_t base = static_cast<std::uint32_t>(prim.p.size());
  const float e = 1e-3f;
  for (int j = 0; j <= g.nv; ++j)
    for (int i = 0; i <= g.nu; ++i) {
      const float u = static_cast<float>(i) / static_cast<float>(g.nu);
      const float v = static_cast<float>(j) / static_cast<float>(g.nv);
      const glm::vec3 p = g.pos(u, v);
      const glm::vec3 du = g.pos(u + e, v) - g.pos(u - e, v);
      const glm::vec3 dv = g.pos(u, std::min(v + e, 1.0f)) - g.pos(u, std::max(v - e, 0.0f));
      glm::vec3 n = glm::cross(du, dv);
      const glm::vec3 out = p - g.inside(u, v);
      if (glm::length(n) < 1e-10f) n = out;
      if (glm::dot(n, out) < 0.0f) n = -n;
      const float len = glm::length(n);
      prim.p.push_back(p);
      prim.n.push_back(len > 0.0f ? n / len : glm::vec3(0, 0, 1));
      prim.uv.push_back(g.uv ? g.uv(u, v) : glm::vec2(u, v));
      set_influences(prim, g.weights(p), keepInfluences);
    }
  auto at = [&](int i, int j) { return base + static_cast<std::uint32_t>(j * (g.nu + 1) + i); };
  auto tri = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    const glm::vec3 fn = glm::cross(prim.p[b] - prim.p[a], prim.p[c] - prim.p[a]);
    if (glm::length(fn) < 1e-12f) return;
    if (glm::dot(fn, prim.n[a] + prim.n[b] + prim.n[c]) < 0.0f) std::swap(b, c);
    prim.idx.insert(prim.idx.end(), {a, b, c});
  };
  for (int j = 0; j < g.nv; ++j)
    for (int i = 0; i < g.nu; ++i) {
      tri(at(i, j), at(i, j + 1), at(i + 1, j + 1));
      tri(at(i, j), at(i + 1, j + 1), at(i + 1, j));
    }
}

// A closed rounded tube from a to b (the ends close to points), cross-section r1 along e1 and
// r2 along e2.
GridSpec tube(glm::vec3 a, glm::vec3 b, glm::vec3 e1, glm::vec3 e2, float r1, float r2, int around,
              int along) {
  GridSpec g;
  g.nu = around;
  g.nv = along;
  g.pos = [=](float u, float v) {
    const float vc = std::clamp(v, 0.0f, 1.0f);
    const float s = std::pow(std::max(std::sin(kPi * vc), 0.0f), 0.2f);
    const float phi = 2.0f * kPi * u;
    return a + (b - a) * vc + s * (r1 * std::cos(phi) * e1 + r2 * std::sin(phi) * e2);
  };
  g.inside = [=](float, float v) { return a + (b - a) * std::clamp(v, 0.0f, 1.0f); };
  return g;
}

// ------------------------------------------------------------------------------ Textures

glm::u8vec3 to_bytes(glm::vec3 c) {
  return glm::u8vec3(glm::round(glm::clamp(c, 0.0f, 1.0f) * 255.0f));
}

const glm::vec3 kSkinColour{0.85f, 0.66f, 0.55f};
const glm::vec3 kAtlasFiller{1.0f, 0.0f, 1.0f};  // outside the transformed skin's quadrant
const glm::vec3 kHairColour{0.23f, 0.14f, 0.08f};
const glm::vec3 kScleraColour{0.92f, 0.91f, 0.88f};
const glm::vec3 kIrisColour{0.24f, 0.40f, 0.60f};
const glm::vec3 kPupilColour{0.05f, 0.04f, 0.04f};
// The iris and pupil as angles from the eye's front pole (6 mm and 2.2 mm radius on 12 mm).
const float kIrisAngle = std::asin(0.5f);
const float kPupilAngle = std::asin(0.18f);

Image make_image(int w, int h, const std::function<glm::u8vec4(int x, int y)>& f) {
  Image img;
  img.width = w;
  img.height = h;
  img.rgba.resize(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 4u);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const glm::u8vec4 c = f(x, y);
      const std::size_t o = (static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x)) * 4u;
      img.rgba[o] = c.r;
      img.rgba[o + 1] = c.g;
      img.rgba[o + 2] = c.b;
      img.rgba[o + 3] = c.a;
    }
  return img;
}

// A small deterministic hash for texture grain.
int grain(int x, int y, int amplitude) {
  std::uint32_t h = static_cast<std::uint32_t>(x) * 73856093u ^ static_cast<std::uint32_t>(y) * 19349663u;
  h ^= h >> 13;
  h *= 0x5bd1e995u;
  h ^= h >> 15;
  return static_cast<int>(h % static_cast<std::uint32_t>(2 * amplitude + 1)) - amplitude;
}

// ------------------------------------------------------------------------------ Writer

struct Writer {
  tinygltf::Model m;
  Writer() { m.buffers.emplace_back(); }
  std::vector<unsigned char>& data() { return m.buffers[0].data; }
  int view(const void* bytes, std::size_t size, int target) {
    while (data().size() % 4) data().push_back(0);
    tinygltf::BufferView v;
    v.buffer = 0;
    v.byteOffset = data().size();
    v.byteLength = size;
    v.target = target;
    const auto* b = static_cast<const unsigned char*>(bytes);
    data().insert(data().end(), b, b + size);
    m.bufferViews.push_back(v);
    return static_cast<int>(m.bufferViews.size()) - 1;
  }
  int accessor(int bufferView, int componentType, int type, std::size_t count) {
    tinygltf::Accessor a;
    a.bufferView = bufferView;
    a.componentType = componentType;
    a.type = type;
    a.count = count;
    m.accessors.push_back(a);
    return static_cast<int>(m.accessors.size()) - 1;
  }
  int vec3s(const std::vector<glm::vec3>& v, bool minMax) {
    const int a = accessor(view(v.data(), v.size() * sizeof(glm::vec3), TINYGLTF_TARGET_ARRAY_BUFFER),
                           TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, v.size());
    if (minMax) {
      glm::vec3 lo(1e30f), hi(-1e30f);
      for (const auto& p : v) {
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
      }
      m.accessors.back().minValues = {lo.x, lo.y, lo.z};
      m.accessors.back().maxValues = {hi.x, hi.y, hi.z};
    }
    return a;
  }
  // A morph target over `count` vertices as a sparse accessor (no base view: zeros).
  int sparse_target(const std::vector<glm::vec3>& dense) {
    std::vector<std::uint32_t> idx;
    std::vector<glm::vec3> val;
    for (std::size_t i = 0; i < dense.size(); ++i)
      if (glm::length(dense[i]) >= kDeltaEpsilon) {
        idx.push_back(static_cast<std::uint32_t>(i));
        val.push_back(dense[i]);
      }
    if (idx.empty()) {  // glTF needs at least one sparse entry: one zero delta
      idx.push_back(0);
      val.emplace_back(0.0f);
    }
    const int a = accessor(-1, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, dense.size());
    glm::vec3 lo(0.0f), hi(0.0f);
    for (const auto& d : val) {
      lo = glm::min(lo, d);
      hi = glm::max(hi, d);
    }
    const int iv = view(idx.data(), idx.size() * 4u, 0);
    const int vv = view(val.data(), val.size() * sizeof(glm::vec3), 0);
    auto& acc = m.accessors[static_cast<std::size_t>(a)];
    acc.minValues = {lo.x, lo.y, lo.z};
    acc.maxValues = {hi.x, hi.y, hi.z};
    acc.sparse.isSparse = true;
    acc.sparse.count = static_cast<int>(idx.size());
    acc.sparse.indices.bufferView = iv;
    acc.sparse.indices.byteOffset = 0;
    acc.sparse.indices.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
    acc.sparse.values.bufferView = vv;
    acc.sparse.values.byteOffset = 0;
    return a;
  }
  int image(const std::vector<std::uint8_t>& bytes, const std::string& mime, const std::string& name) {
    tinygltf::Image img;
    img.name = name;
    img.mimeType = mime;
    img.bufferView = view(bytes.data(), bytes.size(), 0);
    m.images.push_back(img);
    tinygltf::Texture t;
    t.source = static_cast<int>(m.images.size()) - 1;
    t.name = name;
    m.textures.push_back(t);
    return static_cast<int>(m.textures.size()) - 1;
  }
};

tinygltf::Value str(const std::string& s) { return tinygltf::Value(s); }
tinygltf::Value num(int i) { return tinygltf::Value(i); }
tinygltf::Value real(double d) { return tinygltf::Value(d); }

std::vector<std::uint8_t> encode(const Image& img, bool jpeg) {
  std::string error;
  auto bytes = jpeg ? encode_jpeg(img, 95, &error) : encode_png(img, &error);
  if (bytes.empty()) throw std::runtime_error("avatar fixture: image encoding failed: " + error);
  return bytes;
}

// ------------------------------------------------------------------------------ The figure

struct Skeleton {
  std::vector<std::string> name;
  std::vector<int> parent;
  std::vector<glm::vec3> world;
  int add(const std::string& n, int p, glm::vec3 w) {
    name.push_back(n);
    parent.push_back(p);
    world.push_back(w);
    return static_cast<int>(name.size()) - 1;
  }
};

// Which parts of the skeleton a body part binds to.
struct Bones {
  int hips = -1, neck = -1, head = -1, headTop = -1;
  std::vector<int> spine;
  std::array<int, 2> eye{-1, -1}, shoulder{}, upperArm{}, lowerArm{}, hand{}, upperLeg{}, lowerLeg{},
      foot{}, toes{-1, -1};
};

}  // namespace

std::vector<unsigned char> make_avatar_glb(const AvatarOptions& options, AvatarTruth* truthOut) {
  const Names& nm = names_of(options.naming);
  const int detail = std::clamp(options.detail, 1, kMaxDetail);
  const float k = 1.0f + 0.875f * static_cast<float>(detail - 1);
  auto seg = [&](int base) { return std::max(3, static_cast<int>(std::lround(static_cast<float>(base) * k))); };
  const bool face = options.face;
  const bool eyeJoints = face && options.eyeJoints;
  const int keep = options.eightInfluences ? 8 : 4;
  const int visemeCount = face ? std::clamp(options.extraMorphTargets, 0, static_cast<int>(visemes().size())) : 0;
  AvatarTruth truth;

  // Skeleton: translations only, so every joint's frame is character space.
  Skeleton sk;
  Bones b;
  b.hips = sk.add(nm.hips, -1, {0.0f, 0.95f, 0.0f});
  {
    int parent = b.hips;
    const std::size_t n = nm.spine.size();
    for (std::size_t i = 0; i < n; ++i) {
      const float y = 1.03f + 0.28f * static_cast<float>(i) / static_cast<float>(n - 1);
      parent = sk.add(nm.spine[i], parent, {0.0f, y, 0.0f});
      b.spine.push_back(parent);
    }
  }
  b.neck = sk.add(nm.neck, b.spine.back(), {0.0f, 1.44f, -0.005f});
  b.head = sk.add(nm.head, b.neck, {0.0f, 1.535f, 0.0f});
  if (*nm.headTop) b.headTop = sk.add(nm.headTop, b.head, {0.0f, 1.75f, 0.0f});
  if (eyeJoints)
    for (int s = 0; s < 2; ++s) b.eye[static_cast<std::size_t>(s)] = sk.add(nm.eye[static_cast<std::size_t>(s)], b.head, eye_centre(s));
  for (std::size_t s = 0; s < 2; ++s) {
    const float x = s == 0 ? 1.0f : -1.0f;
    b.shoulder[s] = sk.add(nm.shoulder[s], b.spine.back(), {0.03f * x, 1.40f, 0.0f});
    b.upperArm[s] = sk.add(nm.upperArm[s], b.shoulder[s], {0.17f * x, 1.40f, 0.0f});
    b.lowerArm[s] = sk.add(nm.lowerArm[s], b.upperArm[s], {0.45f * x, 1.40f, 0.0f});
    b.hand[s] = sk.add(nm.hand[s], b.lowerArm[s], {0.71f * x, 1.40f, 0.0f});
  }
  for (std::size_t s = 0; s < 2; ++s) {
    const float x = s == 0 ? 0.09f : -0.09f;
    b.upperLeg[s] = sk.add(nm.upperLeg[s], b.hips, {x, 0.92f, 0.0f});
    b.lowerLeg[s] = sk.add(nm.lowerLeg[s], b.upperLeg[s], {x, 0.50f, 0.0f});
    b.foot[s] = sk.add(nm.foot[s], b.lowerLeg[s], {x, 0.08f, 0.0f});
    b.toes[s] = sk.add(nm.toes[s], b.foot[s], {x, 0.02f, 0.12f});
  }

  // eightInfluences: every vertex also takes small weights from the nearest further joints,
  // so that JOINTS_1/WEIGHTS_1 carry real influences 5..8.
  auto with_extra = [&](Influences inf, const glm::vec3& p) {
    if (keep <= 4) return inf;
    std::vector<std::pair<float, int>> byDistance;
    for (std::size_t j = 0; j < sk.world.size(); ++j) byDistance.emplace_back(glm::distance(p, sk.world[j]), static_cast<int>(j));
    std::sort(byDistance.begin(), byDistance.end());
    std::set<int> have;
    for (auto& e : inf) have.insert(e.first);
    int added = 0;
    for (auto& [d, j] : byDistance) {
      if (added == 8 || have.count(j)) continue;
      inf.emplace_back(j, 0.03f / (1.0f + 10.0f * d));
      ++added;
    }
    return inf;
  };

  std::vector<MeshDef> meshes;
  // Materials: 0 head skin, 1 body skin, 2 eye, 3 teeth, 4 hair mask, 5 hair blend.
  // ---- Head
  {
    MeshDef head;
    head.name = nm.meshes[0];
    Prim prim;
    prim.material = 0;
    GridSpec g;
    g.nu = seg(44);
    g.nv = seg(28);
    // Rows gather from the brows to the chin (polar 75..125 degrees), columns at the front.
    const Warp rows(0.56f, 0.14f, face ? 3.0f : 0.0f), columns(0.5f, 0.1f, face ? 2.0f : 0.0f);
    auto dir = [rows, columns](float u, float v) {
      const float uu = u < 0.0f || u > 1.0f ? u : columns(u);  // finite differences step outside
      const float theta = 2.0f * kPi * (uu - 0.5f), phi = kPi * rows(v);
      return glm::vec3(std::sin(phi) * std::sin(theta), std::cos(phi), std::sin(phi) * std::cos(theta));
    };
    g.pos = [&](float u, float v) { return head_surface(dir(u, v), face); };
    g.inside = [](float, float) { return kHeadCentre; };
    g.weights = [&](const glm::vec3& p) {
      return with_extra(chain({{b.neck, 1.54f}, {b.head, 1.58f}}, p.y), p);
    };
    add_grid(prim, g, keep);
    head.prims.push_back(std::move(prim));
    meshes.push_back(std::move(head));
  }
  // ---- Body: torso, neck, arms, hands, legs, feet
  {
    MeshDef body;
    body.name = nm.meshes[1];
    Prim prim;
    prim.material = 1;
    const glm::vec3 X(1, 0, 0), Y(0, 1, 0), Z(0, 0, 1);
    {
      GridSpec g = tube({0.0f, 0.84f, 0.0f}, {0.0f, 1.47f, 0.0f}, X, Z, 0.155f, 0.10f, seg(24), seg(16));
      std::vector<std::pair<int, float>> anchors{{b.hips, 0.95f}};
      for (int j : b.spine) anchors.emplace_back(j, sk.world[static_cast<std::size_t>(j)].y);
      anchors.emplace_back(b.neck, 1.46f);
      g.weights = [&, anchors](const glm::vec3& p) {
        Influences inf = chain(anchors, p.y);
        const float sh = ramp(std::abs(p.x), 0.08f, 0.15f) * ramp(p.y, 1.30f, 1.40f) * 0.5f;
        if (sh > 0.0f) {
          for (auto& e : inf) e.second *= 1.0f - sh;
          inf.emplace_back(b.shoulder[p.x > 0.0f ? 0 : 1], sh);
        }
        return with_extra(inf, p);
      };
      add_grid(prim, g, keep);
    }
    {
      GridSpec g = tube({0.0f, 1.39f, 0.0f}, {0.0f, 1.60f, -0.005f}, X, Z, 0.048f, 0.045f, seg(12), seg(6));
      g.weights = [&](const glm::vec3& p) {
        return with_extra(chain({{b.spine.back(), 1.40f}, {b.neck, 1.46f}, {b.neck, 1.50f}, {b.head, 1.56f}}, p.y), p);
      };
      add_grid(prim, g, keep);
    }
    for (std::size_t s = 0; s < 2; ++s) {
      const float x = s == 0 ? 1.0f : -1.0f;
      auto limb = [&](float from, float to, float r1, float r2, int around, int along,
                      std::vector<std::pair<int, float>> anchors) {
        GridSpec g = tube({from * x, 1.40f, 0.0f}, {to * x, 1.40f, 0.0f}, Y, Z, r1, r2, seg(around), seg(along));
        g.weights = [&, anchors](const glm::vec3& p) { return with_extra(chain(anchors, std::abs(p.x)), p); };
        add_grid(prim, g, keep);
      };
      limb(0.12f, 0.48f, 0.048f, 0.045f, 12, 10,
           {{b.shoulder[s], 0.10f}, {b.upperArm[s], 0.22f}, {b.upperArm[s], 0.40f}, {b.lowerArm[s], 0.50f}});
      limb(0.43f, 0.74f, 0.040f, 0.036f, 12, 10,
           {{b.upperArm[s], 0.40f}, {b.lowerArm[s], 0.50f}, {b.lowerArm[s], 0.66f}, {b.hand[s], 0.76f}});
      limb(0.69f, 0.89f, 0.018f, 0.045f, 10, 6, {{b.lowerArm[s], 0.66f}, {b.hand[s], 0.76f}});
    }
    for (std::size_t s = 0; s < 2; ++s) {
      const float x = s == 0 ? 0.09f : -0.09f;
      auto leg = [&](float top, float bottom, float r, int around, int along,
                     std::vector<std::pair<int, float>> anchors) {
        GridSpec g = tube({x, top, 0.0f}, {x, bottom, 0.0f}, X, Z, r, r, seg(around), seg(along));
        g.weights = [&, anchors](const glm::vec3& p) { return with_extra(chain(anchors, p.y), p); };
        add_grid(prim, g, keep);
      };
      leg(0.98f, 0.46f, 0.075f, 12, 10,
          {{b.lowerLeg[s], 0.46f}, {b.upperLeg[s], 0.58f}, {b.upperLeg[s], 0.85f}, {b.hips, 0.98f}});
      leg(0.54f, 0.06f, 0.055f, 12, 10,
          {{b.foot[s], 0.05f}, {b.lowerLeg[s], 0.14f}, {b.lowerLeg[s], 0.42f}, {b.upperLeg[s], 0.54f}});
      GridSpec g = tube({x, 0.045f, -0.06f}, {x, 0.045f, 0.18f}, X, Y, 0.045f, 0.045f, seg(10), seg(8));
      g.weights = [&, s](const glm::vec3& p) {
        return with_extra(chain({{b.foot[s], 0.06f}, {b.toes[s], 0.13f}}, p.z), p);
      };
      add_grid(prim, g, keep);
    }
    body.prims.push_back(std::move(prim));
    meshes.push_back(std::move(body));
  }
  // ---- Eyes: spheres with their poles on +Z, so that the texture's top row is the pupil
  if (face)
    for (int s = 0; s < 2; ++s) {
      MeshDef eye;
      eye.name = nm.meshes[2 + static_cast<std::size_t>(s)];
      Prim prim;
      prim.material = 2;
      const glm::vec3 c = eye_centre(s);
      GridSpec g;
      g.nu = seg(16);
      g.nv = seg(12);
      g.pos = [c](float u, float v) {
        const float a = kPi * std::clamp(v, 0.0f, 1.0f), bb = 2.0f * kPi * u;
        return c + kEyeRadius * glm::vec3(std::sin(a) * std::cos(bb), std::sin(a) * std::sin(bb), std::cos(a));
      };
      g.inside = [c](float, float) { return c; };
      const int joint = eyeJoints ? b.eye[static_cast<std::size_t>(s)] : b.head;
      g.weights = [joint](const glm::vec3&) { return Influences{{joint, 1.0f}}; };
      add_grid(prim, g, 4);  // 100 % to one joint, whatever eightInfluences says
      eye.prims.push_back(std::move(prim));
      meshes.push_back(std::move(eye));
    }
  // ---- Teeth: an upper and a lower arch behind the lips
  std::size_t teethMesh = 0;
  if (face) {
    teethMesh = meshes.size();
    MeshDef teeth;
    teeth.name = nm.meshes[4];
    Prim prim;
    prim.material = 3;
    for (int row = 0; row < 2; ++row) {
      const glm::vec3 c = kHeadCentre + glm::vec3(0.0f, kMouthY + (row == 0 ? 0.006f : -0.006f), 0.043f);
      GridSpec g;
      g.nu = seg(16);
      g.nv = 6;
      auto arch = [c](float u) {
        const float a = (u - 0.5f) * 140.0f * kPi / 180.0f;
        return std::pair{c + 0.028f * glm::vec3(std::sin(a), 0.0f, std::cos(a)), glm::vec3(std::sin(a), 0.0f, std::cos(a))};
      };
      g.pos = [arch](float u, float v) {
        const auto [base, radial] = arch(std::clamp(u, 0.0f, 1.0f));
        const float psi = 2.0f * kPi * v;
        return base + radial * (0.003f * std::cos(psi)) + glm::vec3(0.0f, 0.0045f * std::sin(psi), 0.0f);
      };
      g.inside = [arch](float u, float) { return arch(std::clamp(u, 0.0f, 1.0f)).first; };
      g.weights = [&](const glm::vec3&) { return Influences{{b.head, 1.0f}}; };
      add_grid(prim, g, 4);
    }
    teeth.prims.push_back(std::move(prim));
    meshes.push_back(std::move(teeth));
  }
  // ---- Hair cards around the back and sides of the skull, alternately masked and blended
  if (options.hairCards) {
    MeshDef hair;
    hair.name = nm.meshes[5];
    Prim mask, blend;
    mask.material = 4;
    blend.material = 5;
    const int cards = 8 + 4 * detail;
    for (int c = 0; c < cards; ++c) {
      const float theta = (60.0f + 240.0f * (static_cast<float>(c) + 0.5f) / static_cast<float>(cards)) * kPi / 180.0f;
      GridSpec g;
      g.nu = 1;
      g.nv = seg(6);
      g.pos = [theta](float u, float v) {
        const float t = theta + (u - 0.5f) * 0.35f;
        const float phi = (20.0f + 85.0f * std::clamp(v, 0.0f, 1.0f)) * kPi / 180.0f;
        const glm::vec3 d(std::sin(phi) * std::sin(t), std::cos(phi), std::sin(phi) * std::cos(t));
        const glm::vec3 n = glm::normalize(d / kHeadRadii);
        return kHeadCentre + kHeadRadii * d + n * (0.008f + 0.006f * v);
      };
      g.inside = [](float, float) { return kHeadCentre; };
      g.weights = [&](const glm::vec3&) { return Influences{{b.head, 1.0f}}; };
      add_grid(c % 2 == 0 ? mask : blend, g, 4);
    }
    hair.prims.push_back(std::move(mask));
    hair.prims.push_back(std::move(blend));
    meshes.push_back(std::move(hair));
  }

  // ---- Morph targets: localised displacements of the head (and the lower teeth)
  if (face) {
    MeshDef& head = meshes[0];
    const Prim& hp = head.prims[0];
    const std::size_t n = hp.p.size();
    auto side_x = [](int side, float x) { return side == 0 ? x : -x; };
    // A Gaussian bump at c (relative to the head centre), sigma s, moving by d.
    auto bump = [&](glm::vec3 c, glm::vec3 s, glm::vec3 d) {
      std::vector<glm::vec3> out(n, glm::vec3(0.0f));
      for (std::size_t i = 0; i < n; ++i) {
        const glm::vec3 r = hp.p[i] - kHeadCentre;
        if (r.z < 0.0f) continue;  // the face only
        const glm::vec3 q = (r - c) / s;
        const float w = std::exp(-0.5f * glm::dot(q, q));
        if (w > 0.01f) out[i] = d * w;
      }
      return out;
    };
    // The same confined to one side of the face (side 0 left, +X), as the ARKit shapes are.
    auto sided = [&](int side, std::vector<glm::vec3> d) {
      for (std::size_t i = 0; i < n; ++i) d[i] *= ramp(side_x(side, hp.p[i].x), 0.0f, 0.006f);
      return d;
    };
    auto surf = [](float x, float y) { return head_surface(front_dir(x, y), true) - kHeadCentre; };
    auto add = [](std::vector<glm::vec3> a, const std::vector<glm::vec3>& b2) {
      for (std::size_t i = 0; i < a.size(); ++i) a[i] += b2[i];
      return a;
    };
    // The lower face, below the mouth line and in front of the hinge.
    auto jaw_mask = [](const glm::vec3& r) {
      return ramp(r.y, kMouthY + 0.002f, kMouthY - 0.006f) * ramp(r.z, -0.03f, 0.03f);
    };
    auto jaw_rotation = [&](const std::vector<glm::vec3>& pts, float angle, std::function<float(const glm::vec3&)> mask) {
      std::vector<glm::vec3> out(pts.size(), glm::vec3(0.0f));
      const glm::mat4 rot = glm::rotate(glm::mat4(1.0f), angle, glm::vec3(1, 0, 0));
      for (std::size_t i = 0; i < pts.size(); ++i) {
        const glm::vec3 r = pts[i] - kHeadCentre;
        const float w = mask(r);
        if (w <= 0.0f) continue;
        const glm::vec3 turned = kJawHinge + glm::vec3(rot * glm::vec4(r - kJawHinge, 1.0f));
        out[i] = (turned - r) * w;
      }
      return out;
    };
    auto jaw_shift = [&](glm::vec3 d) {
      std::vector<glm::vec3> out(n, glm::vec3(0.0f));
      for (std::size_t i = 0; i < n; ++i) out[i] = d * jaw_mask(hp.p[i] - kHeadCentre);
      return out;
    };
    std::map<std::string, std::vector<glm::vec3>> shapes;
    for (int side = 0; side < 2; ++side) {
      const std::string S = side == 0 ? "Left" : "Right";
      const float sx = side_x(side, 1.0f);
      const glm::vec3 eye = eye_centre(side) - kHeadCentre;
      const glm::vec3 lid = eye + glm::vec3(0.0f, 0.008f, 0.008f);
      const glm::vec3 lowLid = eye + glm::vec3(0.0f, -0.010f, 0.008f);
      const glm::vec3 lidS(0.014f, 0.006f, 0.012f);
      shapes["eyeBlink" + S] = sided(side, bump(lid, lidS, {0.0f, -0.015f, 0.008f}));
      shapes["eyeLookDown" + S] = sided(side, bump(lid, lidS, {0.0f, -0.004f, 0.001f}));
      shapes["eyeLookUp" + S] = sided(side, bump(lid, lidS, {0.0f, 0.003f, 0.0f}));
      shapes["eyeLookIn" + S] = sided(side, bump(lid, lidS, {-0.003f * sx, 0.0f, 0.0f}));
      shapes["eyeLookOut" + S] = sided(side, bump(lid, lidS, {0.003f * sx, 0.0f, 0.0f}));
      shapes["eyeSquint" + S] = sided(side, bump(lowLid, lidS, {0.0f, 0.004f, 0.001f}));
      shapes["eyeWide" + S] = sided(side, bump(lid, lidS, {0.0f, 0.004f, 0.001f}));
      const glm::vec3 corner = surf(side_x(side, kMouthHalfWidth), kMouthY);
      const glm::vec3 cs(0.008f, 0.007f, 0.02f);
      shapes["mouthSmile" + S] = sided(side, bump(corner, cs, {0.006f * sx, 0.007f, -0.002f}));
      shapes["mouthFrown" + S] = sided(side, bump(corner, cs, {0.002f * sx, -0.006f, 0.0f}));
      shapes["mouthDimple" + S] = sided(side, bump(corner, cs, {0.002f * sx, 0.0f, -0.004f}));
      shapes["mouthStretch" + S] = sided(side, bump(corner, cs, {0.007f * sx, -0.002f, -0.001f}));
      const glm::vec3 upper = surf(side_x(side, 0.012f), kMouthY + 0.007f);
      const glm::vec3 lower = surf(side_x(side, 0.012f), kMouthY - 0.007f);
      const glm::vec3 ls(0.009f, 0.004f, 0.02f);
      shapes["mouthPress" + S] = sided(side, add(bump(upper, ls, {0.0f, -0.002f, -0.001f}), bump(lower, ls, {0.0f, 0.002f, -0.001f})));
      shapes["mouthLowerDown" + S] = sided(side, bump(lower, ls, {0.0f, -0.005f, 0.0f}));
      shapes["mouthUpperUp" + S] = sided(side, bump(upper, ls, {0.0f, 0.005f, 0.0f}));
      const glm::vec3 browS(0.012f, 0.006f, 0.03f);
      shapes["browDown" + S] = sided(side, bump(surf(side_x(side, 0.028f), 0.030f), browS, {0.0f, -0.006f, 0.001f}));
      shapes["browOuterUp" + S] = sided(side, bump(surf(side_x(side, 0.046f), 0.028f), browS, {0.0f, 0.007f, 0.0f}));
      shapes["cheekSquint" + S] = sided(side, bump(surf(side_x(side, 0.040f), -0.008f), {0.014f, 0.010f, 0.03f}, {0.0f, 0.004f, 0.002f}));
      shapes["noseSneer" + S] = sided(side, bump(surf(side_x(side, 0.010f), -0.012f), {0.006f, 0.006f, 0.03f}, {0.0f, 0.003f, 0.001f}));
    }
    shapes["browInnerUp"] = add(bump(surf(0.012f, 0.028f), {0.010f, 0.006f, 0.03f}, {0.0f, 0.007f, 0.0f}),
                                bump(surf(-0.012f, 0.028f), {0.010f, 0.006f, 0.03f}, {0.0f, 0.007f, 0.0f}));
    shapes["cheekPuff"] = add(bump(surf(0.045f, -0.050f), {0.015f, 0.015f, 0.04f}, {0.008f, 0.0f, 0.006f}),
                              bump(surf(-0.045f, -0.050f), {0.015f, 0.015f, 0.04f}, {-0.008f, 0.0f, 0.006f}));
    const glm::vec3 upperMid = surf(0.0f, kMouthY + 0.007f), lowerMid = surf(0.0f, kMouthY - 0.007f);
    const glm::vec3 midS(0.014f, 0.005f, 0.02f);
    shapes["mouthClose"] = bump(lowerMid, midS, {0.0f, 0.004f, 0.0f});
    shapes["mouthFunnel"] = add(bump(upperMid, midS, {0.0f, 0.002f, 0.006f}), bump(lowerMid, midS, {0.0f, -0.002f, 0.006f}));
    shapes["mouthPucker"] = add(add(bump(surf(0.0f, kMouthY), {0.018f, 0.010f, 0.02f}, {0.0f, 0.0f, 0.008f}),
                                    bump(surf(kMouthHalfWidth, kMouthY), {0.008f, 0.007f, 0.02f}, {-0.006f, 0.0f, 0.0f})),
                                bump(surf(-kMouthHalfWidth, kMouthY), {0.008f, 0.007f, 0.02f}, {0.006f, 0.0f, 0.0f}));
    shapes["mouthLeft"] = bump(surf(0.0f, kMouthY), {0.025f, 0.012f, 0.03f}, {0.006f, 0.0f, 0.0f});
    shapes["mouthRight"] = bump(surf(0.0f, kMouthY), {0.025f, 0.012f, 0.03f}, {-0.006f, 0.0f, 0.0f});
    shapes["mouthRollLower"] = bump(lowerMid, midS, {0.0f, 0.002f, -0.004f});
    shapes["mouthRollUpper"] = bump(upperMid, midS, {0.0f, -0.002f, -0.004f});
    shapes["mouthShrugLower"] = bump(surf(0.0f, kMouthY - 0.014f), {0.016f, 0.008f, 0.03f}, {0.0f, 0.004f, 0.002f});
    shapes["mouthShrugUpper"] = bump(upperMid, midS, {0.0f, 0.003f, 0.001f});
    shapes["tongueOut"] = bump(lowerMid, midS, {0.0f, -0.003f, 0.004f});
    shapes["jawOpen"] = jaw_rotation(hp.p, kJawOpenRadians, jaw_mask);
    shapes["jawForward"] = jaw_shift({0.0f, 0.0f, 0.006f});
    shapes["jawLeft"] = jaw_shift({0.006f, 0.0f, 0.0f});
    shapes["jawRight"] = jaw_shift({-0.006f, 0.0f, 0.0f});
    for (const char* name : kArkitNames) {
      auto it = shapes.find(name);
      if (it == shapes.end()) throw std::logic_error(std::string("avatar fixture: no shape ") + name);
      head.targetNames.emplace_back(name);
      head.targets.push_back(it->second);
    }
    for (int v = 0; v < visemeCount; ++v) {
      const Viseme& vis = visemes()[static_cast<std::size_t>(v)];
      std::vector<glm::vec3> d(n, glm::vec3(0.0f));
      for (const auto& t : vis.terms) {
        const auto& s = shapes.at(t.shape);
        for (std::size_t i = 0; i < n; ++i) d[i] += s[i] * t.weight;
      }
      head.targetNames.emplace_back(vis.name);
      head.targets.push_back(std::move(d));
    }
    // The lower teeth turn with the jaw.
    MeshDef& teeth = meshes[teethMesh];
    teeth.targetNames.emplace_back("jawOpen");
    teeth.targets.push_back(jaw_rotation(teeth.prims[0].p, kJawOpenRadians,
                                         [](const glm::vec3& r) { return r.y < kMouthY ? 1.0f : 0.0f; }));
  }

  // ---- Truth, in the +Z-facing frame
  glm::vec3 lo(1e30f), hi(-1e30f);
  for (const auto& mesh : meshes)
    for (const auto& prim : mesh.prims)
      for (const auto& p : prim.p) {
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
      }
  truth.bodyMin = lo;
  truth.bodyMax = hi;
  {
    glm::vec3 hlo(1e30f), hhi(-1e30f);
    for (const auto& p : meshes[0].prims[0].p) {
      hlo = glm::min(hlo, p);
      hhi = glm::max(hhi, p);
    }
    truth.headMin = hlo;
    truth.headMax = hhi;
  }
  for (const auto& mesh : meshes)
    for (const auto& prim : mesh.prims) truth.triangles += static_cast<int>(prim.idx.size() / 3);
  if (face) {
    truth.leftEyeCentre = eye_centre(0);
    truth.rightEyeCentre = eye_centre(1);
    truth.eyeRadius = kEyeRadius;
    truth.leftMouthCorner = head_surface(front_dir(kMouthHalfWidth, kMouthY), true);
    truth.rightMouthCorner = head_surface(front_dir(-kMouthHalfWidth, kMouthY), true);
    truth.noseTip = head_surface(front_dir(0.0f, kNoseY), true);
    truth.chin = head_surface(front_dir(0.0f, kChinY), true);
    truth.eyeMaterial = nm.materials[2];
    truth.teethMaterial = nm.materials[3];
    truth.scleraColour = kScleraColour;
    truth.irisColour = kIrisColour;
  }
  truth.skinColour = kSkinColour;
  truth.headJoint = nm.head;
  truth.neckJoint = nm.neck;
  if (eyeJoints) {
    truth.leftEyeJoint = nm.eye[0];
    truth.rightEyeJoint = nm.eye[1];
  }
  truth.leftUpperArmJoint = nm.upperArm[0];
  truth.rightUpperArmJoint = nm.upperArm[1];
  truth.headMesh = nm.meshes[0];
  truth.skinMaterial = nm.materials[0];
  if (options.hairCards) {
    truth.hairMaskMaterial = nm.materials[4];
    truth.hairBlendMaterial = nm.materials[5];
    truth.hairColour = kHairColour;
  }
  truth.morphTargets = face ? static_cast<int>(meshes[0].targetNames.size()) : 0;
  truth.joints = static_cast<int>(sk.name.size());

  // ---- VRM 0.x faces -Z: turned half a turn about Y (x and z negated)
  const bool turned = options.naming == AvatarNaming::Vrm0;
  auto turn = [turned](glm::vec3 v) { return turned ? glm::vec3(-v.x, v.y, -v.z) : v; };
  if (turned) {
    for (auto& mesh : meshes) {
      for (auto& prim : mesh.prims) {
        for (auto& p : prim.p) p = turn(p);
        for (auto& nn : prim.n) nn = turn(nn);
      }
      for (auto& t : mesh.targets)
        for (auto& d : t) d = turn(d);
    }
    for (auto& w : sk.world) w = turn(w);
  }

  // ---- glTF
  Writer w;
  tinygltf::Model& m = w.m;
  m.asset.version = "2.0";
  m.asset.generator = "Vagus test avatar";
  // Textures: 0 skin colour, 1 skin normal, 2 eye, 3 hair.
  {
    const int side = options.textureTransform ? 512 : 256;
    const Image skin = make_image(side, side, [&](int x, int y) {
      // With the transform the skin fills the top-left quadrant (scale 0.5), the rest is a
      // colour no face has, so that an importer ignoring KHR_texture_transform shows it.
      const bool inQuadrant = !options.textureTransform || (x < side / 2 && y < side / 2);
      const glm::u8vec3 c = to_bytes(inQuadrant ? kSkinColour : kAtlasFiller);
      const int g = inQuadrant ? grain(x, y, 2) : 0;
      auto ch = [&](int v) { return static_cast<std::uint8_t>(std::clamp(v + g, 0, 255)); };
      return glm::u8vec4(ch(c.r), ch(c.g), ch(c.b), 255);
    });
    w.image(encode(skin, options.jpegSkin), options.jpegSkin ? "image/jpeg" : "image/png", "skin_colour");
    const Image normal = make_image(128, 128, [](int x, int y) {
      return glm::u8vec4(static_cast<std::uint8_t>(128 + grain(x, y, 6)), static_cast<std::uint8_t>(128 + grain(y, x, 6)), 250, 255);
    });
    w.image(encode(normal, false), "image/png", "skin_normal");
  }
  if (face) {
    const int eh = 128;
    const Image eye = make_image(32, eh, [&](int, int y) {
      const float angle = kPi * (static_cast<float>(y) + 0.5f) / static_cast<float>(eh);
      const glm::vec3 c = angle < kPupilAngle ? kPupilColour : angle < kIrisAngle ? kIrisColour : kScleraColour;
      const glm::u8vec3 b8 = to_bytes(c);
      return glm::u8vec4(b8, 255);
    });
    w.image(encode(eye, false), "image/png", "eye");
  }
  int hairTexture = -1;
  if (options.hairCards) {
    const glm::u8vec3 hc = to_bytes(kHairColour);
    const Image hair = make_image(64, 256, [&](int x, int y) {
      // Strands 5 texels wide, 3 apart; their tips (the bottom eighth) thin out.
      const bool strand = x % 8 < 5 && (y < 224 || (x + y / 4) % 8 < 3);
      return glm::u8vec4(hc, strand ? 255 : 0);
    });
    hairTexture = w.image(encode(hair, false), "image/png", "hair");
  }
  truth.textures = static_cast<int>(m.textures.size());

  // Materials: 0 head skin, 1 body skin, 2 eye, 3 teeth, 4 hair mask, 5 hair blend.
  auto material = [&](const char* name, glm::vec4 factor, int texture) {
    tinygltf::Material g;
    g.name = name;
    g.pbrMetallicRoughness.baseColorFactor = {factor.r, factor.g, factor.b, factor.a};
    g.pbrMetallicRoughness.metallicFactor = 0.0;
    g.pbrMetallicRoughness.roughnessFactor = 0.6;
    g.pbrMetallicRoughness.baseColorTexture.index = texture;
    m.materials.push_back(g);
    return &m.materials.back();
  };
  for (int which = 0; which < 2; ++which) {
    tinygltf::Material* g = material(nm.materials[static_cast<std::size_t>(which)], glm::vec4(1.0f), 0);
    g->normalTexture.index = 1;
    if (options.textureTransform) {
      tinygltf::Value::Object t;
      t["offset"] = tinygltf::Value(tinygltf::Value::Array{real(0.0), real(0.0)});
      t["scale"] = tinygltf::Value(tinygltf::Value::Array{real(0.5), real(0.5)});
      g->pbrMetallicRoughness.baseColorTexture.extensions["KHR_texture_transform"] = tinygltf::Value(t);
    }
  }
  material(nm.materials[2], glm::vec4(1.0f), face ? 2 : -1);
  material(nm.materials[3], glm::vec4(0.95f, 0.93f, 0.88f, 1.0f), -1);
  if (options.hairCards) {
    tinygltf::Material* mk = material(nm.materials[4], glm::vec4(1.0f), hairTexture);
    mk->alphaMode = "MASK";
    mk->alphaCutoff = 0.5;
    mk->doubleSided = true;
    tinygltf::Material* bl = material(nm.materials[5], glm::vec4(1.0f), hairTexture);
    bl->alphaMode = "BLEND";
    bl->doubleSided = true;
  }
  if (options.textureTransform) m.extensionsUsed.push_back("KHR_texture_transform");
  truth.materials = static_cast<int>(m.materials.size());

  // Joint nodes first (node k is joint k), then one node per mesh.
  for (std::size_t j = 0; j < sk.name.size(); ++j) {
    tinygltf::Node node;
    node.name = sk.name[j];
    const glm::vec3 local = sk.parent[j] < 0 ? sk.world[j] : sk.world[j] - sk.world[static_cast<std::size_t>(sk.parent[j])];
    node.translation = {local.x, local.y, local.z};
    m.nodes.push_back(node);
  }
  for (std::size_t j = 0; j < sk.name.size(); ++j)
    if (sk.parent[j] >= 0) m.nodes[static_cast<std::size_t>(sk.parent[j])].children.push_back(static_cast<int>(j));
  {
    tinygltf::Skin skin;
    skin.name = "Armature";
    skin.skeleton = b.hips;
    std::vector<glm::mat4> ibm;
    for (std::size_t j = 0; j < sk.name.size(); ++j) {
      skin.joints.push_back(static_cast<int>(j));
      ibm.push_back(glm::translate(glm::mat4(1.0f), -sk.world[j]));
    }
    skin.inverseBindMatrices = w.accessor(w.view(ibm.data(), ibm.size() * sizeof(glm::mat4), 0),
                                          TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_MAT4, ibm.size());
    m.skins.push_back(skin);
  }
  tinygltf::Scene scene;
  scene.name = "Scene";
  scene.nodes.push_back(b.hips);
  std::vector<int> meshNode;  // per mesh, its node
  for (const auto& mesh : meshes) {
    tinygltf::Mesh gm;
    gm.name = mesh.name;
    for (const auto& prim : mesh.prims) {
      tinygltf::Primitive gp;
      gp.mode = TINYGLTF_MODE_TRIANGLES;
      gp.material = prim.material;
      gp.attributes["POSITION"] = w.vec3s(prim.p, true);
      gp.attributes["NORMAL"] = w.vec3s(prim.n, false);
      gp.attributes["TEXCOORD_0"] = w.accessor(w.view(prim.uv.data(), prim.uv.size() * sizeof(glm::vec2), TINYGLTF_TARGET_ARRAY_BUFFER),
                                               TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC2, prim.uv.size());
      for (int set = 0; set < keep / 4; ++set) {
        std::vector<glm::u16vec4> js;
        std::vector<glm::vec4> ws;
        for (std::size_t i = 0; i < prim.p.size(); ++i) {
          const std::size_t o = static_cast<std::size_t>(set) * 4u;
          js.emplace_back(prim.joints[i][o], prim.joints[i][o + 1], prim.joints[i][o + 2], prim.joints[i][o + 3]);
          ws.emplace_back(prim.weights[i][o], prim.weights[i][o + 1], prim.weights[i][o + 2], prim.weights[i][o + 3]);
        }
        const std::string suffix = std::to_string(set);
        gp.attributes["JOINTS_" + suffix] = w.accessor(w.view(js.data(), js.size() * sizeof(glm::u16vec4), TINYGLTF_TARGET_ARRAY_BUFFER),
                                                       TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_VEC4, js.size());
        gp.attributes["WEIGHTS_" + suffix] = w.accessor(w.view(ws.data(), ws.size() * sizeof(glm::vec4), TINYGLTF_TARGET_ARRAY_BUFFER),
                                                        TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC4, ws.size());
      }
      gp.indices = w.accessor(w.view(prim.idx.data(), prim.idx.size() * 4u, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER),
                              TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, prim.idx.size());
      if (&prim == &mesh.prims.front())
        for (const auto& t : mesh.targets) gp.targets.push_back({{"POSITION", w.sparse_target(t)}});
      gm.primitives.push_back(std::move(gp));
    }
    if (!mesh.targetNames.empty()) {
      tinygltf::Value::Array names;
      for (const auto& t : mesh.targetNames) names.push_back(str(t));
      tinygltf::Value::Object extras;
      extras["targetNames"] = tinygltf::Value(names);
      gm.extras = tinygltf::Value(extras);
      gm.weights.assign(mesh.targetNames.size(), 0.0);
    }
    m.meshes.push_back(std::move(gm));
    tinygltf::Node node;
    node.name = mesh.name;
    node.mesh = static_cast<int>(m.meshes.size()) - 1;
    node.skin = 0;
    m.nodes.push_back(node);
    meshNode.push_back(static_cast<int>(m.nodes.size()) - 1);
    scene.nodes.push_back(meshNode.back());
  }
  m.scenes.push_back(scene);
  m.defaultScene = 0;

  // ---- VRM: the humanoid map and the expression presets
  if (options.naming == AvatarNaming::Vrm0 || options.naming == AvatarNaming::Vrm1) {
    std::vector<std::pair<std::string, int>> bones{{"hips", b.hips}, {"neck", b.neck}, {"head", b.head}};
    const char* spineBones[] = {"spine", "chest", "upperChest"};
    for (std::size_t i = 0; i < b.spine.size() && i < 3; ++i) bones.emplace_back(spineBones[i], b.spine[i]);
    for (std::size_t s = 0; s < 2; ++s) {
      const std::string side = s == 0 ? "left" : "right";
      if (b.eye[s] >= 0) bones.emplace_back(side + "Eye", b.eye[s]);
      bones.emplace_back(side + "Shoulder", b.shoulder[s]);
      bones.emplace_back(side + "UpperArm", b.upperArm[s]);
      bones.emplace_back(side + "LowerArm", b.lowerArm[s]);
      bones.emplace_back(side + "Hand", b.hand[s]);
      bones.emplace_back(side + "UpperLeg", b.upperLeg[s]);
      bones.emplace_back(side + "LowerLeg", b.lowerLeg[s]);
      bones.emplace_back(side + "Foot", b.foot[s]);
      bones.emplace_back(side + "Toes", b.toes[s]);
    }
    // Expression presets as the ARKit shapes they bind (weight 0..1).
    struct Preset {
      const char* vrm0;
      const char* vrm1;
      std::vector<std::pair<const char*, float>> binds;
    };
    const std::vector<Preset> presets{
        {"blink_l", "blinkLeft", {{"eyeBlinkLeft", 1.0f}}},
        {"blink_r", "blinkRight", {{"eyeBlinkRight", 1.0f}}},
        {"blink", "blink", {{"eyeBlinkLeft", 1.0f}, {"eyeBlinkRight", 1.0f}}},
        {"a", "aa", {{"jawOpen", 0.8f}}},
        {"i", "ih", {{"mouthStretchLeft", 0.6f}, {"mouthStretchRight", 0.6f}, {"jawOpen", 0.2f}}},
        {"u", "ou", {{"mouthPucker", 1.0f}}},
        {"e", "ee", {{"mouthSmileLeft", 0.5f}, {"mouthSmileRight", 0.5f}, {"jawOpen", 0.3f}}},
        {"o", "oh", {{"mouthFunnel", 1.0f}, {"jawOpen", 0.4f}}},
        {"joy", "happy", {{"mouthSmileLeft", 1.0f}, {"mouthSmileRight", 1.0f}, {"cheekSquintLeft", 0.6f}, {"cheekSquintRight", 0.6f}}},
        {"angry", "angry", {{"browDownLeft", 1.0f}, {"browDownRight", 1.0f}}},
        {"sorrow", "sad", {{"browInnerUp", 1.0f}, {"mouthFrownLeft", 0.8f}, {"mouthFrownRight", 0.8f}}},
        {"fun", "relaxed", {{"mouthSmileLeft", 0.4f}, {"mouthSmileRight", 0.4f}}},
        {"surprised", "surprised", {{"eyeWideLeft", 1.0f}, {"eyeWideRight", 1.0f}, {"browOuterUpLeft", 1.0f}, {"browOuterUpRight", 1.0f}, {"jawOpen", 0.4f}}},
        {"lookup", "lookUp", {{"eyeLookUpLeft", 1.0f}, {"eyeLookUpRight", 1.0f}}},
        {"lookdown", "lookDown", {{"eyeLookDownLeft", 1.0f}, {"eyeLookDownRight", 1.0f}}},
        {"lookleft", "lookLeft", {{"eyeLookOutLeft", 1.0f}, {"eyeLookInRight", 1.0f}}},
        {"lookright", "lookRight", {{"eyeLookInLeft", 1.0f}, {"eyeLookOutRight", 1.0f}}},
    };
    auto target_index = [&](const char* name) {
      const auto& t = meshes[0].targetNames;
      return static_cast<int>(std::find(t.begin(), t.end(), name) - t.begin());
    };
    if (options.naming == AvatarNaming::Vrm0) {
      tinygltf::Value::Array humanBones;
      for (const auto& [bone, node] : bones) {
        tinygltf::Value::Object o;
        o["bone"] = str(bone);
        o["node"] = num(node);
        o["useDefaultValues"] = tinygltf::Value(true);
        humanBones.push_back(tinygltf::Value(o));
      }
      tinygltf::Value::Object humanoid;
      humanoid["humanBones"] = tinygltf::Value(humanBones);
      tinygltf::Value::Array groups;
      if (face)
        for (const auto& p : presets) {
          tinygltf::Value::Array binds;
          for (const auto& [shape, weight] : p.binds) {
            tinygltf::Value::Object bind;
            bind["mesh"] = num(0);  // the head is mesh 0
            bind["index"] = num(target_index(shape));
            bind["weight"] = real(100.0 * weight);
            binds.push_back(tinygltf::Value(bind));
          }
          tinygltf::Value::Object g;
          g["name"] = str(p.vrm0);
          g["presetName"] = str(p.vrm0);
          g["binds"] = tinygltf::Value(binds);
          g["isBinary"] = tinygltf::Value(std::string(p.vrm0).rfind("blink", 0) == 0);
          groups.push_back(tinygltf::Value(g));
        }
      tinygltf::Value::Object master;
      master["blendShapeGroups"] = tinygltf::Value(groups);
      tinygltf::Value::Object meta;
      meta["title"] = str("Vagus test avatar");
      meta["version"] = str("1");
      meta["author"] = str("Vagus");
      meta["licenseName"] = str("CC0");
      tinygltf::Value::Object vrm;
      vrm["specVersion"] = str("0.0");
      vrm["exporterVersion"] = str("Vagus test avatar");
      vrm["meta"] = tinygltf::Value(meta);
      vrm["humanoid"] = tinygltf::Value(humanoid);
      vrm["blendShapeMaster"] = tinygltf::Value(master);
      m.extensions["VRM"] = tinygltf::Value(vrm);
      m.extensionsUsed.push_back("VRM");
    } else {
      tinygltf::Value::Object humanBones;
      for (const auto& [bone, node] : bones) {
        tinygltf::Value::Object o;
        o["node"] = num(node);
        humanBones[bone] = tinygltf::Value(o);
      }
      tinygltf::Value::Object humanoid;
      humanoid["humanBones"] = tinygltf::Value(humanBones);
      tinygltf::Value::Object preset;
      if (face)
        for (const auto& p : presets) {
          tinygltf::Value::Array binds;
          for (const auto& [shape, weight] : p.binds) {
            tinygltf::Value::Object bind;
            bind["node"] = num(meshNode[0]);
            bind["index"] = num(target_index(shape));
            bind["weight"] = real(weight);
            binds.push_back(tinygltf::Value(bind));
          }
          tinygltf::Value::Object e;
          e["morphTargetBinds"] = tinygltf::Value(binds);
          e["isBinary"] = tinygltf::Value(std::string(p.vrm1).rfind("blink", 0) == 0);
          preset[p.vrm1] = tinygltf::Value(e);
        }
      tinygltf::Value::Object expressions;
      expressions["preset"] = tinygltf::Value(preset);
      tinygltf::Value::Object meta;
      meta["name"] = str("Vagus test avatar");
      meta["version"] = str("1");
      meta["authors"] = tinygltf::Value(tinygltf::Value::Array{str("Vagus")});
      meta["licenseUrl"] = str("https://vrm.dev/licenses/1.0/");
      tinygltf::Value::Object vrm;
      vrm["specVersion"] = str("1.0");
      vrm["meta"] = tinygltf::Value(meta);
      vrm["humanoid"] = tinygltf::Value(humanoid);
      vrm["expressions"] = tinygltf::Value(expressions);
      m.extensions["VRMC_vrm"] = tinygltf::Value(vrm);
      m.extensionsUsed.push_back("VRMC_vrm");
    }
  }

  tinygltf::TinyGLTF gltf;
  std::ostringstream out;
  if (!gltf.WriteGltfSceneToStream(&m, out, false, true))
    throw std::runtime_error("avatar fixture: tinygltf could not write the GLB");
  const std::string bytes = out.str();
  if (truthOut) *truthOut = std::move(truth);
  return std::vector<unsigned char>(bytes.begin(), bytes.end());
}

void write_avatar_glb(const std::filesystem::path& file, const AvatarOptions& options, AvatarTruth* truth) {
  const auto bytes = make_avatar_glb(options, truth);
  std::ofstream f(file, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!f) throw std::runtime_error("avatar fixture: cannot write " + file.string());
}

}  // namespace vagus::test
