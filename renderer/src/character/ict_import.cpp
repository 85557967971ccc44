// ICT-FaceKit Light import: the neutral OBJ, the expression and identity OBJs (same vertex
// order, so each shape becomes a sparse delta from the neutral), the part table of the
// FaceKit README as submeshes with materials, and fitted eyeballs.
//
// Found in the shipped data: coordinates are centimetres, +Y up, +Z out of the face, and the
// README's "left" parts (eyeball left, eyeBlink_L) lie at +X, which is already Vagus character
// space (+X the character's left). The only conversion is centimetres -> metres.
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <thread>
#include <unordered_map>

#include "vagus/character_io.h"
#include "vagus/rig.h"

namespace vagus {
namespace fs = std::filesystem;
namespace {

constexpr float kCentimetre = 0.01f;
constexpr std::uint32_t kIctVertexCount = 26719;
constexpr std::uint32_t kIctPolygonCount = 26384;

// A part of the mesh by the README's tables: polygon range [first, last], vertex range
// [first, last] (the vertices that belong to the part; its polygons may share a border with
// the neighbouring part's vertices).
struct IctPart {
  const char* name;
  int material;  // index into kIctMaterials
  std::uint32_t firstPolygon, lastPolygon;
  std::uint32_t firstVertex, lastVertex;
};

struct IctMaterial {
  const char* name;
  MaterialKind kind;
  glm::vec4 colour;  // linear RGBA; the MTL's diffuse greys carry no colour, these do
  float roughness;
  bool alphaBlend;
};

constexpr std::array<IctMaterial, 11> kIctMaterials{{
    {"Skin", MaterialKind::Skin, {0.80f, 0.57f, 0.47f, 1.0f}, 0.55f, false},
    {"Eye socket", MaterialKind::Skin, {0.55f, 0.30f, 0.28f, 1.0f}, 0.6f, false},
    {"Mouth socket", MaterialKind::MouthSocket, {0.30f, 0.06f, 0.07f, 1.0f}, 0.6f, false},
    {"Gums and tongue", MaterialKind::GumsTongue, {0.60f, 0.18f, 0.20f, 1.0f}, 0.35f, false},
    {"Teeth", MaterialKind::Teeth, {0.88f, 0.85f, 0.78f, 1.0f}, 0.3f, false},
    {"Sclera", MaterialKind::Sclera, {0.92f, 0.90f, 0.87f, 1.0f}, 0.15f, false},
    {"Iris", MaterialKind::Iris, {0.22f, 0.14f, 0.08f, 1.0f}, 0.3f, false},
    {"Lacrimal fluid", MaterialKind::LacrimalFluid, {0.8f, 0.8f, 0.85f, 0.15f}, 0.05f, true},
    {"Eye blend", MaterialKind::EyeBlend, {0.75f, 0.55f, 0.50f, 0.5f}, 0.5f, true},
    {"Eye occlusion", MaterialKind::EyeOcclusion, {0.0f, 0.0f, 0.0f, 0.35f}, 1.0f, true},
    {"Eyelashes", MaterialKind::Eyelashes, {0.03f, 0.02f, 0.02f, 1.0f}, 0.7f, true},
}};

constexpr std::array<IctPart, 19> kIctParts{{
    {"Face", 0, 0, 9229, 0, 9408},
    {"Head and neck", 0, 9230, 11143, 9409, 11247},
    {"Mouth socket", 2, 11144, 13225, 11248, 13293},
    {"Eye socket left", 1, 13226, 13629, 13294, 13677},
    {"Eye socket right", 1, 13630, 14033, 13678, 14061},
    {"Gums and tongue", 3, 14034, 17005, 14062, 17038},
    {"Teeth", 4, 17006, 21495, 17039, 21450},
    {"Sclera left", 5, 21496, 22295, 21451, 22220},
    {"Iris left", 6, 22296, 23093, 22221, 23020},
    {"Sclera right", 5, 23094, 23893, 23021, 23790},
    {"Iris right", 6, 23894, 24691, 23791, 24590},
    {"Lacrimal fluid left", 7, 24692, 24854, 24591, 24794},
    {"Lacrimal fluid right", 7, 24855, 25017, 24795, 24998},
    {"Eye blend left", 8, 25018, 25032, 24999, 25022},
    {"Eye blend right", 8, 25033, 25047, 25023, 25046},
    {"Eye occlusion left", 9, 25048, 25175, 25047, 25198},
    {"Eye occlusion right", 9, 25176, 25303, 25199, 25350},
    {"Eyelashes left", 10, 25304, 25843, 25351, 26034},
    {"Eyelashes right", 10, 25844, 26383, 26035, 26718},
}};
// Eyeball vertex ranges (sclera + iris) and sclera ranges, for the eye fit.
constexpr std::uint32_t kEyeLeftFirst = 21451, kEyeLeftCount = 1570, kScleraLeftCount = 770;
constexpr std::uint32_t kEyeRightFirst = 23021, kEyeRightCount = 1570, kScleraRightCount = 770;
constexpr std::uint32_t kSkinVertexCount = 11248;  // face + head and neck

bool read_file(const fs::path& p, std::string& out) {
  std::FILE* f = std::fopen(p.c_str(), "rb");
  if (!f) return false;
  std::fseek(f, 0, SEEK_END);
  const long size = std::ftell(f);
  std::fseek(f, 0, SEEK_SET);
  if (size < 0) {
    std::fclose(f);
    return false;
  }
  out.resize(static_cast<std::size_t>(size));
  const std::size_t got = size ? std::fread(out.data(), 1, out.size(), f) : 0;
  std::fclose(f);
  return got == out.size();
}

// A cursor over one line of OBJ text.
struct Cursor {
  const char* p;
  const char* end;
  void skip_space() {
    while (p < end && (*p == ' ' || *p == '\t' || *p == '\r')) ++p;
  }
  bool read_float(float& v) {
    skip_space();
    auto r = std::from_chars(p, end, v);
    if (r.ec != std::errc()) return false;
    p = r.ptr;
    return true;
  }
  bool read_int(long& v) {
    auto r = std::from_chars(p, end, v);
    if (r.ec != std::errc()) return false;
    p = r.ptr;
    return true;
  }
};

// Reads the "v x y z" lines of an OBJ (the block before texture coordinates and faces).
bool read_obj_positions(const std::string& text, std::vector<glm::vec3>& out, std::size_t expected,
                        std::string* error) {
  out.clear();
  out.reserve(expected);
  const char* p = text.data();
  const char* end = p + text.size();
  bool seenVertices = false;
  while (p < end) {
    const char* eol = static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)));
    if (!eol) eol = end;
    if (eol - p > 2 && p[0] == 'v' && p[1] == ' ') {
      seenVertices = true;
      Cursor c{p + 2, eol};
      glm::vec3 v;
      if (!c.read_float(v.x) || !c.read_float(v.y) || !c.read_float(v.z)) {
        if (error) *error = "malformed vertex line";
        return false;
      }
      out.push_back(v);
    } else if (seenVertices && eol - p > 1 && (p[0] == 'f' || (p[0] == 'v' && p[1] == 't'))) {
      break;  // the shape files repeat the neutral's UVs and faces: nothing more to read
    }
    p = eol + 1;
  }
  return true;
}

struct ObjMesh {
  std::vector<glm::vec3> v;
  std::vector<glm::vec2> vt;
  std::vector<glm::vec3> vn;
  // Per polygon: corners (v, vt, vn), 0-based, -1 where absent.
  std::vector<std::array<int, 3>> corners;
  std::vector<std::uint32_t> polygonStart;  // into corners; one extra at the end
};

bool parse_obj(const std::string& text, ObjMesh& m, std::string* error) {
  const char* p = text.data();
  const char* end = p + text.size();
  long lineNo = 0;
  auto bad = [&](const char* what) {
    if (error) *error = std::string(what) + " on line " + std::to_string(lineNo);
    return false;
  };
  while (p < end) {
    ++lineNo;
    const char* eol = static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)));
    if (!eol) eol = end;
    const std::size_t len = static_cast<std::size_t>(eol - p);
    if (len > 2 && p[0] == 'v' && p[1] == ' ') {
      Cursor c{p + 2, eol};
      glm::vec3 v;
      if (!c.read_float(v.x) || !c.read_float(v.y) || !c.read_float(v.z)) return bad("bad vertex");
      m.v.push_back(v);
    } else if (len > 3 && p[0] == 'v' && p[1] == 't' && p[2] == ' ') {
      Cursor c{p + 3, eol};
      glm::vec2 t;
      if (!c.read_float(t.x) || !c.read_float(t.y)) return bad("bad texture coordinate");
      m.vt.push_back(t);
    } else if (len > 3 && p[0] == 'v' && p[1] == 'n' && p[2] == ' ') {
      Cursor c{p + 3, eol};
      glm::vec3 n;
      if (!c.read_float(n.x) || !c.read_float(n.y) || !c.read_float(n.z)) return bad("bad normal");
      m.vn.push_back(n);
    } else if (len > 2 && p[0] == 'f' && p[1] == ' ') {
      Cursor c{p + 2, eol};
      m.polygonStart.push_back(static_cast<std::uint32_t>(m.corners.size()));
      int count = 0;
      for (;;) {
        c.skip_space();
        if (c.p >= c.end) break;
        std::array<long, 3> idx{0, 0, 0};
        if (!c.read_int(idx[0])) return bad("bad face index");
        for (int k = 1; k < 3 && c.p < c.end && *c.p == '/'; ++k) {
          ++c.p;
          if (c.p < c.end && *c.p != '/' && *c.p != ' ' && *c.p != '\r' && !c.read_int(idx[k]))
            return bad("bad face index");
        }
        // OBJ indices are 1-based; negative ones count back from the latest element.
        const std::array<std::size_t, 3> sizes{m.v.size(), m.vt.size(), m.vn.size()};
        std::array<int, 3> corner{-1, -1, -1};
        for (int k = 0; k < 3; ++k) {
          if (idx[k] == 0) continue;
          const long resolved = idx[k] > 0 ? idx[k] - 1 : static_cast<long>(sizes[k]) + idx[k];
          if (resolved < 0 || static_cast<std::size_t>(resolved) >= sizes[k])
            return bad("face index out of range");
          corner[k] = static_cast<int>(resolved);
        }
        if (corner[0] < 0) return bad("face corner without a vertex");
        m.corners.push_back(corner);
        ++count;
      }
      if (count < 3) return bad("face with fewer than 3 corners");
    }
    p = eol + 1;
  }
  m.polygonStart.push_back(static_cast<std::uint32_t>(m.corners.size()));
  return true;
}

MorphTarget sparse_delta(const std::string& name, const std::vector<glm::vec3>& shape,
                         const std::vector<glm::vec3>& neutral, float threshold) {
  MorphTarget t;
  t.name = name;
  for (std::uint32_t i = 0; i < neutral.size(); ++i) {
    const glm::vec3 d = shape[i] - neutral[i];
    if (std::fabs(d.x) > threshold || std::fabs(d.y) > threshold || std::fabs(d.z) > threshold) {
      t.vertices.push_back(i);
      t.deltas.push_back(d * kCentimetre);
    }
  }
  return t;
}

}  // namespace

std::optional<Character> import_ict_facekit(const fs::path& dir, std::string* error,
                                            const IctImportOptions& options) {
  auto fail = [&](const std::string& msg) -> std::optional<Character> {
    if (error) *error = "ICT-FaceKit import: " + msg;
    return std::nullopt;
  };
  const fs::path neutralPath = dir / "generic_neutral_mesh.obj";
  std::string text;
  if (!read_file(neutralPath, text)) return fail("cannot read " + neutralPath.string());
  ObjMesh obj;
  std::string err;
  if (!parse_obj(text, obj, &err)) return fail(neutralPath.string() + ": " + err);
  const std::uint32_t n = static_cast<std::uint32_t>(obj.v.size());
  const std::size_t polygons = obj.polygonStart.size() - 1;
  if (n != kIctVertexCount || polygons != kIctPolygonCount)
    return fail("expected " + std::to_string(kIctVertexCount) + " vertices and " +
                std::to_string(kIctPolygonCount) + " polygons (ICT-FaceKit Light), found " +
                std::to_string(n) + " and " + std::to_string(polygons));

  Character c;
  c.name = "ict-facekit";
  c.source = dir.string();
  c.positions.resize(n);
  for (std::uint32_t i = 0; i < n; ++i) c.positions[i] = obj.v[i] * kCentimetre;
  c.uvs.assign(n, glm::vec2(0.0f));

  // One vertex per (v, vt) pair: vertex i keeps ICT index i with the first UV it is used with;
  // any other UV of the same ICT vertex (a UV seam) becomes a copy after the originals.
  std::vector<int> firstUv(n, -1);
  std::map<std::pair<int, int>, std::uint32_t> copies;
  auto vertex_for = [&](const std::array<int, 3>& corner) -> std::uint32_t {
    const int v = corner[0], t = corner[1];
    if (t < 0) return static_cast<std::uint32_t>(v);
    if (firstUv[v] < 0) {
      firstUv[v] = t;
      c.uvs[v] = obj.vt[static_cast<std::size_t>(t)];
      return static_cast<std::uint32_t>(v);
    }
    if (firstUv[v] == t) return static_cast<std::uint32_t>(v);
    auto [it, inserted] = copies.try_emplace({v, t}, 0u);
    if (inserted) {
      it->second = static_cast<std::uint32_t>(c.positions.size());
      c.positions.push_back(c.positions[v]);
      c.uvs.push_back(obj.vt[static_cast<std::size_t>(t)]);
      c.seamSources.push_back(static_cast<std::uint32_t>(v));
    }
    return it->second;
  };
  // Triangles, keeping the polygon order so that the README's polygon ranges stay valid.
  std::vector<std::uint32_t> polygonFirstIndex(polygons + 1);
  for (std::size_t f = 0; f < polygons; ++f) {
    polygonFirstIndex[f] = static_cast<std::uint32_t>(c.indices.size());
    const std::uint32_t b = obj.polygonStart[f], e = obj.polygonStart[f + 1];
    std::vector<std::uint32_t> ids;
    for (std::uint32_t k = b; k < e; ++k) ids.push_back(vertex_for(obj.corners[k]));
    if (ids.size() == 4) {
      // Split a quad along its shorter diagonal (the flatter, better-shaped pair).
      const float d02 = glm::distance(c.positions[ids[0]], c.positions[ids[2]]);
      const float d13 = glm::distance(c.positions[ids[1]], c.positions[ids[3]]);
      if (d02 <= d13)
        c.indices.insert(c.indices.end(), {ids[0], ids[1], ids[2], ids[0], ids[2], ids[3]});
      else
        c.indices.insert(c.indices.end(), {ids[0], ids[1], ids[3], ids[1], ids[2], ids[3]});
    } else {
      for (std::size_t k = 1; k + 1 < ids.size(); ++k)
        c.indices.insert(c.indices.end(), {ids[0], ids[k], ids[k + 1]});
    }
  }
  polygonFirstIndex[polygons] = static_cast<std::uint32_t>(c.indices.size());

  for (const auto& m : kIctMaterials) {
    Material mat;
    mat.name = m.name;
    mat.kind = m.kind;
    mat.baseColour = m.colour;
    mat.roughness = m.roughness;
    mat.alphaMode = m.alphaBlend ? AlphaMode::Blend : AlphaMode::Opaque;
    c.materials.push_back(mat);
  }
  for (const auto& part : kIctParts) {
    Submesh s;
    s.name = part.name;
    s.material = part.material;
    s.firstIndex = polygonFirstIndex[part.firstPolygon];
    s.indexCount = polygonFirstIndex[part.lastPolygon + 1] - s.firstIndex;
    // The span of the vertices its triangles use (seam copies included).
    std::uint32_t lo = UINT32_MAX, hi = 0;
    for (std::uint32_t i = s.firstIndex; i < s.firstIndex + s.indexCount; ++i) {
      lo = std::min(lo, c.indices[i]);
      hi = std::max(hi, c.indices[i]);
    }
    s.firstVertex = lo;
    s.vertexCount = s.indexCount ? hi - lo + 1 : 0;
    c.submeshes.push_back(s);
  }
  c.skinVertexCount = kSkinVertexCount;

  // Eyes: rotation centre and radius fitted to the sclera.
  auto fit_eye = [&](Eye& eye, std::uint32_t first, std::uint32_t count, std::uint32_t sclera) {
    eye.firstVertex = first;
    eye.vertexCount = count;
    if (!fit_sphere(c.positions.data() + first, sclera, eye.centre, eye.radius)) return false;
    return true;
  };
  if (!fit_eye(c.leftEye, kEyeLeftFirst, kEyeLeftCount, kScleraLeftCount) ||
      !fit_eye(c.rightEye, kEyeRightFirst, kEyeRightCount, kScleraRightCount))
    return fail("the sclera vertices do not define a sphere");

  // Shapes: every other OBJ in the folder. Expressions in name order; identityNNN in order.
  std::vector<fs::path> expressionFiles, identityFiles;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const fs::path& p = entry.path();
    if (p.extension() != ".obj" || p.filename() == "generic_neutral_mesh.obj") continue;
    const std::string stem = p.stem().string();
    if (stem.rfind("identity", 0) == 0) identityFiles.push_back(p);
    else expressionFiles.push_back(p);
  }
  std::sort(expressionFiles.begin(), expressionFiles.end());
  std::sort(identityFiles.begin(), identityFiles.end());
  if (!options.identities) identityFiles.clear();
  if (identityFiles.size() > static_cast<std::size_t>(std::max(0, options.maxIdentityModes)))
    identityFiles.resize(static_cast<std::size_t>(std::max(0, options.maxIdentityModes)));

  std::vector<fs::path> all = expressionFiles;
  all.insert(all.end(), identityFiles.begin(), identityFiles.end());
  std::vector<MorphTarget> targets(all.size());
  std::vector<std::string> errors(all.size());
  // Two workers: reading and parsing ~200 MB of text is the cold-load cost.
  const unsigned workers = std::max(1u, std::min(2u, std::thread::hardware_concurrency()));
  auto work = [&](unsigned w) {
    std::string buf;
    std::vector<glm::vec3> shape;
    for (std::size_t i = w; i < all.size(); i += workers) {
      std::string e;
      if (!read_file(all[i], buf)) {
        errors[i] = "cannot read " + all[i].string();
        continue;
      }
      if (!read_obj_positions(buf, shape, n, &e)) {
        errors[i] = all[i].string() + ": " + e;
        continue;
      }
      if (shape.size() != n) {
        errors[i] = all[i].string() + ": " + std::to_string(shape.size()) +
                    " vertices, the neutral has " + std::to_string(n);
        continue;
      }
      targets[i] = sparse_delta(all[i].stem().string(), shape, obj.v, options.deltaThreshold);
    }
  };
  std::vector<std::thread> threads;
  for (unsigned w = 1; w < workers; ++w) threads.emplace_back(work, w);
  work(0);
  for (auto& t : threads) t.join();
  for (const auto& e : errors)
    if (!e.empty()) return fail(e);
  for (std::size_t i = 0; i < all.size(); ++i)
    (i < expressionFiles.size() ? c.expressions : c.identities).push_back(std::move(targets[i]));
  if (c.expressions.empty()) return fail("no expression shapes in " + dir.string());

  compute_smooth_normals(c.positions, c.indices, c.seamSources, c.normals);
  c.anatomy = find_anatomy(c);
  return c;
}

}  // namespace vagus
