// The built-in head: a small character generated in code so that Vagus always has a face,
// even without assets. Adult proportions in metres, character space (+X the character's left,
// +Y up, +Z toward the viewer). Parts: skin (head ellipsoid with eye and mouth openings, lids,
// neck), mouth socket, two eyeballs each split into sclera and iris. Morph targets carry
// ARKit names so the ARKit mapping drives it like any ARKit-named glTF face.
#include <algorithm>
#include <cmath>
#include <functional>

#include "vagus/character_io.h"
#include "vagus/rig.h"

namespace vagus {
namespace {

constexpr float kPi = 3.14159265358979f;

// Dimensions (metres).
constexpr glm::vec3 kHeadCentre{0.0f, 0.02f, 0.0f};
constexpr glm::vec3 kHeadRadii{0.075f, 0.11f, 0.095f};
constexpr float kEyeX = 0.032f, kEyeY = 0.036f, kEyeZ = 0.079f;
constexpr float kEyeRadius = 0.012f;
constexpr float kIrisAngle = 0.50f;   // polar half-angle of the iris cap (radians)
constexpr float kEyeHoleRadius = 0.0125f;  // skin opening around each eye (in x, y)
constexpr float kLidRadius = kEyeRadius * 1.10f;
constexpr float kMouthY = -0.045f, kMouthHalfWidth = 0.024f, kMouthHalfHeight = 0.0022f;
constexpr float kNeckTop = -0.06f, kNeckBottom = -0.19f, kNeckRadius = 0.05f, kNeckZ = -0.012f;
constexpr float kBrowY = 0.056f;

struct Builder {
  Character c;
  void add_vertex(glm::vec3 p, glm::vec2 uv) {
    c.positions.push_back(p);
    c.uvs.push_back(uv);
  }
  std::uint32_t count() const { return static_cast<std::uint32_t>(c.positions.size()); }
  // A grid of (rows + 1) x (cols + 1) vertices from f(s, t), s, t in 0..1; triangles for which
  // keep(a, b, c) holds.
  void grid(int rows, int cols, const std::function<glm::vec3(float, float)>& f,
            const std::function<bool(const glm::vec3&)>& keepVertex = nullptr) {
    const std::uint32_t base = count();
    for (int r = 0; r <= rows; ++r)
      for (int k = 0; k <= cols; ++k) {
        const float s = static_cast<float>(r) / static_cast<float>(rows);
        const float t = static_cast<float>(k) / static_cast<float>(cols);
        add_vertex(f(s, t), {t, s});
      }
    auto id = [&](int r, int k) {
      return base + static_cast<std::uint32_t>(r * (cols + 1) + k);
    };
    for (int r = 0; r < rows; ++r)
      for (int k = 0; k < cols; ++k) {
        const std::uint32_t a = id(r, k), b = id(r, k + 1), d = id(r + 1, k), e = id(r + 1, k + 1);
        auto keep = [&](std::uint32_t x, std::uint32_t y, std::uint32_t z) {
          if (!keepVertex) return true;
          return keepVertex(c.positions[x]) && keepVertex(c.positions[y]) &&
                 keepVertex(c.positions[z]);
        };
        if (keep(a, d, b)) c.indices.insert(c.indices.end(), {a, d, b});
        if (keep(b, d, e)) c.indices.insert(c.indices.end(), {b, d, e});
      }
  }
  void submesh(const std::string& name, int material, std::uint32_t firstIndex,
               std::uint32_t firstVertex) {
    Submesh s;
    s.name = name;
    s.material = material;
    s.firstIndex = firstIndex;
    s.indexCount = static_cast<std::uint32_t>(c.indices.size()) - firstIndex;
    s.firstVertex = firstVertex;
    s.vertexCount = count() - firstVertex;
    c.submeshes.push_back(s);
  }
  int material(const std::string& name, MaterialKind kind, glm::vec4 colour, float roughness) {
    Material m;
    m.name = name;
    m.kind = kind;
    m.baseColour = colour;
    m.roughness = roughness;
    c.materials.push_back(m);
    return static_cast<int>(c.materials.size()) - 1;
  }
};

// The ellipsoid head surface: s from crown (0) to below the chin (1), t around (0 at the back).
glm::vec3 head_surface(float s, float t) {
  const float polar = s * 0.86f * kPi;  // stop below the chin, where the neck takes over
  const float azimuth = t * 2.0f * kPi;
  glm::vec3 p{-std::sin(polar) * std::sin(azimuth) * kHeadRadii.x, std::cos(polar) * kHeadRadii.y,
              -std::sin(polar) * std::cos(azimuth) * kHeadRadii.z};
  // A slightly narrower jaw and a flatter face than an ellipsoid.
  const float below = std::max(0.0f, -p.y / kHeadRadii.y);
  p.x *= 1.0f - 0.25f * below;
  return kHeadCentre + p;
}

bool in_eye_hole(const glm::vec3& p) {
  if (p.z < 0.04f) return false;
  for (float sx : {1.0f, -1.0f}) {
    const float dx = p.x - sx * kEyeX, dy = (p.y - kEyeY) * 1.25f;
    if (dx * dx + dy * dy < kEyeHoleRadius * kEyeHoleRadius) return true;
  }
  return false;
}

bool in_mouth(const glm::vec3& p) {
  if (p.z < 0.04f) return false;
  const float dx = p.x / kMouthHalfWidth, dy = (p.y - kMouthY) / kMouthHalfHeight;
  return dx * dx + dy * dy < 1.0f;
}

// A point on an eyelid: elevation (radians, + up) and azimuth across the eye, on a sphere
// slightly larger than the eyeball.
glm::vec3 lid_point(float side, float elevation, float azimuth) {
  const glm::vec3 centre{side * kEyeX, kEyeY, kEyeZ};
  return centre + kLidRadius * glm::vec3(std::cos(elevation) * std::sin(azimuth),
                                         std::sin(elevation),
                                         std::cos(elevation) * std::cos(azimuth));
}

// Lid rows span elevations; the blink moves the upper lid's margin from +kUpperOpen to the
// closed line, the lower lid's margin slightly up.
constexpr float kLidTop = 1.15f, kUpperOpen = 0.30f, kClosedLine = -0.22f;
constexpr float kLowerOpen = -0.42f, kLidBottom = -1.05f, kLidAzimuth = 1.4f, kWideOpen = 0.52f;
constexpr int kLidRows = 8, kLidCols = 16;

float upper_elevation(float s, float margin) { return kLidTop + s * (margin - kLidTop); }
float lower_elevation(float s, float margin) { return kLidBottom + s * (margin - kLidBottom); }

struct LidRange {
  std::uint32_t upperFirst, lowerFirst;
};

MorphTarget make_target(const std::string& name, const std::vector<glm::vec3>& neutral,
                        const std::function<glm::vec3(std::uint32_t, const glm::vec3&)>& delta,
                        std::uint32_t first, std::uint32_t last) {
  MorphTarget t;
  t.name = name;
  for (std::uint32_t i = first; i < last; ++i) {
    const glm::vec3 d = delta(i, neutral[i]);
    if (glm::dot(d, d) > 1e-14f) {
      t.vertices.push_back(i);
      t.deltas.push_back(d);
    }
  }
  return t;
}

float gauss(const glm::vec3& p, glm::vec2 centre, float sigma) {
  const float dx = p.x - centre.x, dy = p.y - centre.y;
  return std::exp(-(dx * dx + dy * dy) / (2.0f * sigma * sigma));
}

}  // namespace

Character make_builtin_head() {
  Builder b;
  Character& c = b.c;
  c.name = "builtin-head";
  c.source = "generated";
  const int skin = b.material("Skin", MaterialKind::Skin, {0.80f, 0.57f, 0.47f, 1.0f}, 0.55f);
  const int mouth = b.material("Mouth socket", MaterialKind::MouthSocket,
                               {0.25f, 0.05f, 0.06f, 1.0f}, 0.6f);
  const int sclera = b.material("Sclera", MaterialKind::Sclera, {0.92f, 0.90f, 0.87f, 1.0f}, 0.2f);
  const int iris = b.material("Iris", MaterialKind::Iris, {0.22f, 0.14f, 0.08f, 1.0f}, 0.3f);

  // Skin: head, lids, neck.
  b.grid(72, 96, head_surface, [](const glm::vec3& p) { return !in_eye_hole(p) && !in_mouth(p); });
  LidRange lids[2];
  for (int e = 0; e < 2; ++e) {
    const float side = e == 0 ? 1.0f : -1.0f;
    lids[e].upperFirst = b.count();
    b.grid(kLidRows, kLidCols, [side](float s, float t) {
      return lid_point(side, upper_elevation(s, kUpperOpen), (2.0f * t - 1.0f) * kLidAzimuth);
    });
    lids[e].lowerFirst = b.count();
    // Rows from the margin (s = 1 at the margin, as for the upper lid).
    b.grid(kLidRows, kLidCols, [side](float s, float t) {
      return lid_point(side, lower_elevation(s, kLowerOpen), (2.0f * t - 1.0f) * kLidAzimuth);
    });
  }
  // Neck, from under the chin down; open at both ends (the head covers its top).
  b.grid(16, 48, [](float s, float t) {
    const float a = t * 2.0f * kPi;
    const float y = kNeckTop + s * (kNeckBottom - kNeckTop);
    return glm::vec3(-std::sin(a) * kNeckRadius, y, kNeckZ - std::cos(a) * kNeckRadius * 1.05f);
  });
  c.skinVertexCount = b.count();
  b.submesh("Face", skin, 0, 0);

  // Mouth socket: a dark half-sphere behind the lips.
  {
    const std::uint32_t fi = static_cast<std::uint32_t>(c.indices.size()), fv = b.count();
    b.grid(12, 24, [](float s, float t) {
      // A cup open toward +Z: elevation from top to bottom, azimuth from right to left.
      const float el = (0.5f - s) * kPi, az = (t - 0.5f) * kPi;
      return glm::vec3(0.0f, kMouthY, 0.072f) +
             glm::vec3(0.028f * std::sin(az) * std::cos(el), 0.020f * std::sin(el),
                       -0.035f * std::cos(az) * std::cos(el));
    });
    b.submesh("Mouth socket", mouth, fi, fv);
  }

  // Eyeballs: sclera (the sphere beyond the iris) and iris (a cap), looking along +Z.
  for (int e = 0; e < 2; ++e) {
    const float side = e == 0 ? 1.0f : -1.0f;
    const glm::vec3 centre{side * kEyeX, kEyeY, kEyeZ};
    auto sphere = [&](float polar, float azimuth) {
      return centre + kEyeRadius * glm::vec3(std::sin(polar) * std::cos(azimuth),
                                             std::sin(polar) * std::sin(azimuth), std::cos(polar));
    };
    const std::uint32_t eyeFirst = b.count();
    std::uint32_t fi = static_cast<std::uint32_t>(c.indices.size()), fv = b.count();
    b.grid(20, 32, [&](float s, float t) {
      return sphere(kIrisAngle + s * (kPi - kIrisAngle), t * 2.0f * kPi);
    });
    b.submesh(e == 0 ? "Sclera left" : "Sclera right", sclera, fi, fv);
    fi = static_cast<std::uint32_t>(c.indices.size());
    fv = b.count();
    b.grid(8, 32, [&](float s, float t) {
      // Slightly flattened toward the front, as the iris lies behind the cornea.
      glm::vec3 p = sphere((1.0f - s) * kIrisAngle, t * 2.0f * kPi);
      p.z -= 0.0006f * (1.0f - s);
      return p;
    });
    b.submesh(e == 0 ? "Iris left" : "Iris right", iris, fi, fv);
    Eye& eye = e == 0 ? c.leftEye : c.rightEye;
    eye.firstVertex = eyeFirst;
    eye.vertexCount = b.count() - eyeFirst;
    // Fit, as for imported characters, to the sclera vertices.
    const auto& sm = c.submeshes[c.submeshes.size() - 2];
    if (!fit_sphere(c.positions.data() + sm.firstVertex, sm.vertexCount, eye.centre, eye.radius)) {
      eye.centre = centre;
      eye.radius = kEyeRadius;
    }
  }

  // Morph targets (ARKit names).
  const auto& neutral = c.positions;
  const std::uint32_t skinEnd = c.skinVertexCount;
  for (int e = 0; e < 2; ++e) {
    const float side = e == 0 ? 1.0f : -1.0f;
    const std::string sfx = e == 0 ? "_L" : "_R";
    const LidRange lr = lids[e];
    const std::uint32_t lidEnd = lr.lowerFirst + (kLidRows + 1) * (kLidCols + 1);
    // The lid rows keep their spacing between the fixed outer row and the moving margin.
    auto lid_delta = [lr, side](float upperMargin, float lowerMargin) {
      return [=](std::uint32_t i, const glm::vec3& p) {
        const bool upper = i < lr.lowerFirst;
        const std::uint32_t local = i - (upper ? lr.upperFirst : lr.lowerFirst);
        const int row = static_cast<int>(local) / (kLidCols + 1);
        const int col = static_cast<int>(local) % (kLidCols + 1);
        const float s = static_cast<float>(row) / kLidRows;
        const float az = (2.0f * static_cast<float>(col) / kLidCols - 1.0f) * kLidAzimuth;
        const float el = upper ? upper_elevation(s, upperMargin) : lower_elevation(s, lowerMargin);
        return lid_point(side, el, az) - p;
      };
    };
    c.expressions.push_back(make_target("eyeBlink" + sfx, neutral,
                                        lid_delta(kClosedLine, kClosedLine - 0.02f),
                                        lr.upperFirst, lidEnd));
    c.expressions.push_back(make_target("eyeWide" + sfx, neutral, lid_delta(kWideOpen, kLowerOpen),
                                        lr.upperFirst, lidEnd));
    c.expressions.push_back(make_target("eyeSquint" + sfx, neutral,
                                        lid_delta(kUpperOpen - 0.12f, kLowerOpen + 0.14f),
                                        lr.upperFirst, lidEnd));
    // Lids follow the gaze a little.
    c.expressions.push_back(make_target("eyeLookUp" + sfx, neutral,
                                        lid_delta(kUpperOpen + 0.15f, kLowerOpen + 0.05f),
                                        lr.upperFirst, lidEnd));
    c.expressions.push_back(make_target("eyeLookDown" + sfx, neutral,
                                        lid_delta(kUpperOpen - 0.18f, kLowerOpen - 0.05f),
                                        lr.upperFirst, lidEnd));

    // Lids following the gaze sideways: the lid patches turn with the eyeball a little
    // ("out" is toward this eye's own side: +X for the left eye).
    auto lid_turn = [lr, side](float azimuthShift) {
      return [=](std::uint32_t i, const glm::vec3& p) {
        const bool upper = i < lr.lowerFirst;
        const std::uint32_t local = i - (upper ? lr.upperFirst : lr.lowerFirst);
        const int row = static_cast<int>(local) / (kLidCols + 1);
        const int col = static_cast<int>(local) % (kLidCols + 1);
        const float s = static_cast<float>(row) / kLidRows;
        const float az = (2.0f * static_cast<float>(col) / kLidCols - 1.0f) * kLidAzimuth;
        const float el = upper ? upper_elevation(s, kUpperOpen) : lower_elevation(s, kLowerOpen);
        // The margin turns fully, the outer row stays.
        return lid_point(side, el, az + side * azimuthShift * s) - p;
      };
    };
    c.expressions.push_back(make_target("eyeLookOut" + sfx, neutral, lid_turn(0.12f),
                                        lr.upperFirst, lidEnd));
    c.expressions.push_back(make_target("eyeLookIn" + sfx, neutral, lid_turn(-0.12f),
                                        lr.upperFirst, lidEnd));

    // Skin shapes as smooth bumps: centre (x mirrored for the right side), sigma, the delta
    // for the left side, and which lip they belong to (+1 upper, -1 lower, 0 either).
    struct Bump {
      const char* name;
      float x, y, sigma;
      glm::vec3 delta;
      int lip;
    };
    const Bump bumps[] = {
        {"browInnerUp", 0.013f, kBrowY, 0.011f, {0.0f, 0.007f, 0.0f}, 0},
        {"browOuterUp", 0.042f, kBrowY - 0.002f, 0.011f, {0.0f, 0.006f, 0.0f}, 0},
        {"browDown", 0.022f, kBrowY, 0.013f, {-0.002f, -0.005f, -0.001f}, 0},
        {"cheekSquint", 0.036f, 0.0f, 0.013f, {0.0f, 0.004f, 0.002f}, 0},
        {"noseSneer", 0.011f, -0.008f, 0.008f, {0.0f, 0.004f, 0.001f}, 0},
        {"mouthSmile", kMouthHalfWidth, kMouthY, 0.011f, {0.004f, 0.006f, -0.002f}, 0},
        {"mouthFrown", kMouthHalfWidth, kMouthY, 0.011f, {0.001f, -0.005f, 0.0f}, 0},
        {"mouthStretch", kMouthHalfWidth, kMouthY, 0.011f, {0.006f, -0.001f, -0.001f}, 0},
        {"mouthDimple", kMouthHalfWidth + 0.004f, kMouthY, 0.008f, {0.001f, 0.0f, -0.003f}, 0},
        {"mouthPress", 0.012f, kMouthY, 0.009f, {0.0f, 0.0f, -0.002f}, 0},
        {"mouthUpperUp", 0.011f, kMouthY + 0.004f, 0.009f, {0.0f, 0.004f, 0.001f}, 1},
        {"mouthLowerDown", 0.011f, kMouthY - 0.004f, 0.009f, {0.0f, -0.004f, 0.0f}, -1},
        {"cheekPuff", 0.038f, -0.030f, 0.016f, {0.004f, 0.0f, 0.006f}, 0},
    };
    for (const Bump& bump : bumps) {
      c.expressions.push_back(make_target(
          bump.name + sfx, neutral,
          [&, side](std::uint32_t, const glm::vec3& p) {
            if (p.z < 0.02f) return glm::vec3(0.0f);
            if (bump.lip * (p.y - kMouthY) < 0.0f) return glm::vec3(0.0f);
            // Only this side of the face (a soft cut at the midline keeps the shapes separate).
            const float sideWeight = std::clamp(0.5f + side * p.x / 0.006f, 0.0f, 1.0f);
            const float w = gauss(p, {side * bump.x, bump.y}, bump.sigma) * sideWeight;
            return w * glm::vec3(side * bump.delta.x, bump.delta.y, bump.delta.z);
          },
          0, skinEnd));
    }
  }
  // Midline shapes of the lips and chin.
  {
    struct Midline {
      const char* name;
      float y, sigma;
      glm::vec3 delta;
      float pullIn;  // fraction of x drawn toward the midline
      int lip;
    };
    const Midline shapes[] = {
        {"mouthShrugUpper", kMouthY + 0.005f, 0.010f, {0.0f, 0.003f, 0.001f}, 0.0f, 1},
        {"mouthShrugLower", kMouthY - 0.018f, 0.012f, {0.0f, 0.003f, 0.002f}, 0.0f, -1},
        {"mouthFunnel", kMouthY, 0.013f, {0.0f, 0.0f, 0.005f}, 0.2f, 0},
        {"mouthRollUpper", kMouthY + 0.003f, 0.008f, {0.0f, -0.001f, -0.003f}, 0.0f, 1},
        {"mouthRollLower", kMouthY - 0.003f, 0.008f, {0.0f, 0.001f, -0.003f}, 0.0f, -1},
    };
    for (const Midline& m : shapes)
      c.expressions.push_back(make_target(
          m.name, neutral,
          [&](std::uint32_t, const glm::vec3& p) {
            if (p.z < 0.02f) return glm::vec3(0.0f);
            if (m.lip * (p.y - kMouthY) < 0.0f) return glm::vec3(0.0f);
            const float w = gauss(p, {0.0f, m.y}, m.sigma);
            return w * (m.delta + glm::vec3(-m.pullIn * p.x, 0.0f, 0.0f));
          },
          0, skinEnd));
  }
  // Jaw: the skin below the mouth line turns about an axis in front of the ears.
  {
    const glm::vec3 jawAxisPoint{0.0f, -0.015f, 0.005f};
    const float angle = 0.30f;  // radians at jawOpen = 1
    const glm::mat3 r = glm::mat3_cast(glm::angleAxis(angle, glm::vec3(1.0f, 0.0f, 0.0f)));
    auto jaw_weight = [](const glm::vec3& p) {
      if (p.z < -0.02f) return 0.0f;
      // Full weight below the lower lip, fading toward the mouth line and behind the jaw.
      const float below = std::clamp((kMouthY - 0.0015f - p.y) / 0.006f, 0.0f, 1.0f);
      const float neckFade = std::clamp((p.y + 0.10f) / 0.03f, 0.0f, 1.0f);  // the neck stays
      const float front = std::clamp((p.z + 0.02f) / 0.05f, 0.0f, 1.0f);
      return below * neckFade * front;
    };
    auto jaw = [&](std::uint32_t, const glm::vec3& p) {
      return jaw_weight(p) * (jawAxisPoint + r * (p - jawAxisPoint) - p);
    };
    for (auto [name, shift] : {std::pair<const char*, glm::vec3>{"jawForward", {0.0f, 0.0f, 0.006f}},
                               {"jawLeft", {0.006f, 0.0f, 0.0f}},
                               {"jawRight", {-0.006f, 0.0f, 0.0f}}})
      c.expressions.push_back(make_target(
          name, neutral, [&, d = shift](std::uint32_t, const glm::vec3& p) { return jaw_weight(p) * d; },
          0, skinEnd));
    MorphTarget t = make_target("jawOpen", neutral, jaw, 0, skinEnd);
    // The lower half of the mouth socket goes with the jaw.
    const Submesh& ms = c.submeshes[1];
    for (std::uint32_t i = ms.firstVertex; i < ms.firstVertex + ms.vertexCount; ++i) {
      const glm::vec3 p = neutral[i];
      if (p.y >= kMouthY) continue;
      t.vertices.push_back(i);
      t.deltas.push_back(jawAxisPoint + r * (p - jawAxisPoint) - p);
    }
    c.expressions.push_back(std::move(t));
    c.expressions.push_back(make_target(
        "mouthPucker", neutral,
        [&](std::uint32_t, const glm::vec3& p) {
          if (p.z < 0.02f) return glm::vec3(0.0f);
          const float w = gauss(p, {0.0f, kMouthY}, 0.014f);
          return w * glm::vec3(-p.x * 0.35f, 0.0f, 0.006f);
        },
        0, skinEnd));
  }
  compute_smooth_normals(c.positions, c.indices, c.seamSources, c.normals);
  c.anatomy = find_anatomy(c);
  return c;
}

}  // namespace vagus
