// vagus-character: what a character holds and how the AU rig drives it, and the export of a
// character to glTF (docs/CHARACTERS.md). The default head in data/characters is written by
// `vagus-character export ict --out data/characters/default.glb --quantise`.
// `vagus-character tension` draws the TensionMap of a face held in Action Units as the paper
// visualises it (Figure 4, right): stretch red, compression blue, on a grey face.
// `vagus-character import FILE.glb --out DIR` makes a character pack (vagus/character_pack.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <memory>
#include <optional>
#include <new>
#include <string>
#include <vector>

#include "vagus/character_io.h"
#include "vagus/character_pack.h"
#include "vagus/cli.h"
#include "vagus/image_io.h"
#include "vagus/renderer.h"
#include "vagus/rig.h"
#include "vagus/tension_map.h"

namespace {

using vagus::Character;

std::size_t moved_vertices(const std::vector<vagus::MorphTarget>& targets) {
  std::size_t n = 0;
  for (const auto& t : targets) n += t.vertices.size();
  return n;
}

// The counts, then how the rig drives it (explain_character, as vagus-render --explain).
int print_info(const Character& c, bool withRig) {
  std::printf("vertices: %zu (%u skin, %zu UV-seam copies), triangles: %zu\n", c.positions.size(),
              c.skinVertexCount, c.seamSources.size(), c.indices.size() / 3);
  std::printf("textures: %zu\n", c.textures.size());
  std::printf("expressions: %zu (%zu moved vertices)\n", c.expressions.size(),
              moved_vertices(c.expressions));
  std::printf("identity modes: %zu (%zu moved vertices)\n", c.identities.size(),
              moved_vertices(c.identities));
  std::string log;
  auto mapping = vagus::default_au_mapping(c, &log);
  if (!mapping) {
    std::printf("rig: no AU mapping (%s)\n", log.c_str());
    return 1;
  }
  std::string text = vagus::explain_character(c, *mapping);
  if (!withRig) text = text.substr(0, text.find("rig: "));
  std::fputs(text.c_str(), stdout);
  return 0;
}

// The pack's front still, drawn with the GL renderer; no GL context: a warning and no preview.
void write_preview(const Character& c, const std::filesystem::path& folder) {
  vagus::RendererDesc desc;
  desc.width = desc.height = 512;
  desc.view = vagus::CameraView::Front;
  auto made = vagus::create_renderer(desc, std::make_shared<const Character>(c));
  if (!made.renderer) {
    std::fprintf(stderr, "vagus-character: warning: no preview (no GL context: %s)\n",
                 made.error.c_str());
    return;
  }
  const vagus::Image image = made.renderer->draw(vagus::FaceState{});
  std::string error;
  const auto file = folder / vagus::kPackPreview;
  if (!vagus::write_png(file.string(), image, &error))
    std::fprintf(stderr, "vagus-character: warning: no preview: %s\n", error.c_str());
  else
    std::fprintf(stderr, "wrote %s (%s)\n", file.c_str(), made.renderer->info().device.c_str());
}

// "12=1", "12L=0.5", "12R=0.5" -> the AU, its side and its value; false when it is not one.
bool parse_au(const std::string& text, int& au, vagus::Side& side, float& value) {
  char sideChar = 0;
  char end = 0;
  if (std::sscanf(text.c_str(), "%d%c=%f%c", &au, &sideChar, &value, &end) == 3 &&
      (sideChar == 'L' || sideChar == 'R')) {
    side = sideChar == 'L' ? vagus::Side::Left : vagus::Side::Right;
  } else if (std::sscanf(text.c_str(), "%d=%f%c", &au, &value, &end) == 2) {
    side = vagus::Side::Both;
  } else {
    return false;
  }
  return au >= 1 && au <= vagus::kMaxActionUnit && std::isfinite(value) && value >= 0.0f &&
         value <= 1.0f;
}

struct TensionView {
  std::vector<std::string> aus;
  std::string out, size = "640x640", view = "front", target;
  float zoom = 1.0f;
};

// The TensionMap of the posed face against the rest mesh (the renderer's own computation,
// MeshUpload), drawn with a z-buffer: skin grey with stretch in red and compression in blue
// (the paper's vertex colours), lit by one light from the camera; the eyes and the mouth's
// parts dark grey; the translucent overlays (tear line, eye blend and occlusion, lashes) left
// out. The camera is vagus-render's for the same --view, --zoom and --target.
int draw_tension(const Character& c, const TensionView& t) {
  int width = 0, height = 0;
  char end = 0;
  if (std::sscanf(t.size.c_str(), "%dx%d%c", &width, &height, &end) != 2 || width < 1 ||
      height < 1 || width > 8192 || height > 8192) {
    std::fprintf(stderr, "vagus-character: --size wants WxH (1..8192), not '%s'\n", t.size.c_str());
    return 2;
  }
  vagus::CameraView view;
  if (!vagus::parse_camera_view(t.view, view)) {
    std::fprintf(stderr, "vagus-character: --view is front, three-quarter or profile\n");
    return 2;
  }
  vagus::FaceState state;
  for (const auto& a : t.aus) {
    int au = 0;
    vagus::Side side = vagus::Side::Both;
    float value = 0.0f;
    if (!parse_au(a, au, side, value)) {
      std::fprintf(stderr, "vagus-character: --au wants e.g. 12=1 or 12L=0.5, not '%s'\n",
                   a.c_str());
      return 2;
    }
    state.actionUnits.set(au, side, value);
  }
  std::string log;
  auto rig = vagus::CharacterRig::create(c, &log);
  if (!rig) {
    std::fprintf(stderr, "vagus-character: %s\n", log.c_str());
    return 1;
  }
  const vagus::DeformedMesh& mesh = rig->update(state);
  const vagus::TensionMap map(c.positions, c.indices);
  std::vector<glm::vec2> tension(c.positions.size(), glm::vec2(0.0f));
  map.compute(mesh.positions, tension);

  // The camera vagus-render uses for the same --view, --zoom and --target.
  const float aspect = static_cast<float>(width) / static_cast<float>(height);
  vagus::Camera camera = vagus::camera_preset(view, c, aspect);
  if (t.zoom != 1.0f || !t.target.empty()) {
    const glm::vec3 offset = (camera.eye - camera.target) / t.zoom;
    if (!t.target.empty()) {
      float x, y, z;
      if (std::sscanf(t.target.c_str(), "%f,%f,%f%c", &x, &y, &z, &end) != 3) {
        std::fprintf(stderr, "vagus-character: --target wants x,y,z in metres\n");
        return 2;
      }
      camera.target = glm::vec3(x, y, z);
    }
    camera.eye = camera.target + offset;
    camera.nearPlane = std::max(0.005f, glm::length(offset) * 0.3f);
  }
  const glm::mat4 clip = vagus::view_projection(camera, aspect);
  const glm::vec3 light = glm::normalize(camera.eye - camera.target);

  struct Screen { float x, y, z; bool ok; };
  std::vector<Screen> screen(mesh.positions.size());
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const glm::vec4 p = clip * glm::vec4(mesh.positions[i], 1.0f);
    screen[i].ok = p.w > 1e-6f;
    if (!screen[i].ok) continue;
    screen[i].x = (p.x / p.w * 0.5f + 0.5f) * static_cast<float>(width);
    screen[i].y = (0.5f - p.y / p.w * 0.5f) * static_cast<float>(height);
    screen[i].z = p.z / p.w;
  }
  std::vector<float> depth(static_cast<std::size_t>(width) * height, 2.0f);
  // vagus-render's background (sRGB 41, 43, 48), so the image sits beside its stills.
  std::vector<glm::vec3> colour(depth.size(), glm::vec3(0.02217f, 0.02416f, 0.02956f));
  for (const auto& sub : c.submeshes) {
    if (sub.material < 0 || static_cast<std::size_t>(sub.material) >= c.materials.size()) continue;
    const auto kind = c.materials[static_cast<std::size_t>(sub.material)].kind;
    using K = vagus::MaterialKind;
    if (kind == K::LacrimalFluid || kind == K::EyeBlend || kind == K::EyeOcclusion ||
        kind == K::Eyelashes)
      continue;
    const bool skin = kind == K::Skin;
    for (std::uint32_t k = sub.firstIndex; k + 2 < sub.firstIndex + sub.indexCount; k += 3) {
      const std::uint32_t v[3] = {c.indices[k], c.indices[k + 1], c.indices[k + 2]};
      if (!screen[v[0]].ok || !screen[v[1]].ok || !screen[v[2]].ok) continue;
      const Screen &a = screen[v[0]], &b = screen[v[1]], &d = screen[v[2]];
      const float area = (b.x - a.x) * (d.y - a.y) - (b.y - a.y) * (d.x - a.x);
      if (std::abs(area) < 1e-12f) continue;
      const int x0 = std::max(0, static_cast<int>(std::floor(std::min({a.x, b.x, d.x}))));
      const int x1 = std::min(width - 1, static_cast<int>(std::ceil(std::max({a.x, b.x, d.x}))));
      const int y0 = std::max(0, static_cast<int>(std::floor(std::min({a.y, b.y, d.y}))));
      const int y1 = std::min(height - 1, static_cast<int>(std::ceil(std::max({a.y, b.y, d.y}))));
      for (int y = y0; y <= y1; ++y) {
        for (int x = x0; x <= x1; ++x) {
          const float px = static_cast<float>(x) + 0.5f, py = static_cast<float>(y) + 0.5f;
          const float w0 = ((b.x - px) * (d.y - py) - (b.y - py) * (d.x - px)) / area;
          const float w1 = ((d.x - px) * (a.y - py) - (d.y - py) * (a.x - px)) / area;
          const float w2 = 1.0f - w0 - w1;
          if (w0 < 0.0f || w1 < 0.0f || w2 < 0.0f) continue;
          const float z = w0 * a.z + w1 * b.z + w2 * d.z;
          const std::size_t at = static_cast<std::size_t>(y) * width + x;
          if (z < -1.0f || z >= depth[at]) continue;
          depth[at] = z;
          const glm::vec3 n = glm::normalize(w0 * mesh.normals[v[0]] + w1 * mesh.normals[v[1]] +
                                             w2 * mesh.normals[v[2]]);
          const float lit = 0.35f + 0.65f * std::max(glm::dot(n, light), 0.0f);
          if (!skin) {
            colour[at] = glm::vec3(0.25f * lit);
            continue;
          }
          const glm::vec2 s = w0 * tension[v[0]] + w1 * tension[v[1]] + w2 * tension[v[2]];
          const float stretch = std::clamp(s.x, 0.0f, 1.0f);
          const float compression = std::clamp(s.y, 0.0f, 1.0f);
          glm::vec3 base(0.78f);
          base = glm::mix(base, glm::vec3(0.95f, 0.08f, 0.05f), stretch);
          base = glm::mix(base, glm::vec3(0.08f, 0.20f, 0.95f), compression);
          colour[at] = base * lit;
        }
      }
    }
  }
  vagus::Image image;
  image.width = width;
  image.height = height;
  image.rgba.resize(depth.size() * 4);
  for (std::size_t i = 0; i < depth.size(); ++i) {
    for (int ch = 0; ch < 3; ++ch) {
      const float linear = std::clamp(colour[i][ch], 0.0f, 1.0f);
      const float srgb = linear <= 0.0031308f ? 12.92f * linear
                                              : 1.055f * std::pow(linear, 1.0f / 2.4f) - 0.055f;
      image.rgba[i * 4 + ch] = static_cast<std::uint8_t>(std::lround(srgb * 255.0f));
    }
    image.rgba[i * 4 + 3] = 255;
  }
  std::string error;
  if (!vagus::write_png(t.out, image, &error)) {
    std::fprintf(stderr, "vagus-character: %s\n", error.c_str());
    return 1;
  }
  return 0;
}

int character_main(int argc, char** argv) {
  CLI::App app("Shows what a character holds and how the AU rig drives it, and exports "
               "characters to glTF (docs/CHARACTERS.md).",
               "vagus-character");
  vagus::cli::configure(app);
  app.require_subcommand(0, 1);  // none is reported below, after unknown options are

  std::string which;
  bool noRig = false;
  auto* info = app.add_subcommand("info", "print a character's parts, targets and AU rig");
  info->add_option("character", which, "ict | builtin | FILE.glb | FILE.gltf | PACK-DIR (default: the "
                                       "default character)")
      ->type_name("CHARACTER");
  info->add_flag("--no-rig", noRig, "leave out the AU mapping");

  std::string out;
  int identityModes = -1;
  bool quantise = false;
  auto* exp = app.add_subcommand("export", "write a character as glTF 2.0 (.glb or .gltf)");
  exp->add_option("character", which, "ict | builtin | FILE.glb | FILE.gltf | PACK-DIR")
      ->required()->type_name("CHARACTER");
  exp->add_option("-o,--out", out, "the file to write")->required()->type_name("FILE.glb");
  exp->add_option("--identity-modes", identityModes,
                  "keep the first N identity modes (default: all)")
      ->check(CLI::Range(0, 1000))->type_name("N")->default_str("all");
  exp->add_flag("--quantise", quantise,
                "store morph deltas as 16-bit integers (KHR_mesh_quantization)");

  TensionView tv;
  auto* ten = app.add_subcommand(
      "tension", "draw the TensionMap of the face held in Action Units as a PNG: stretch red, "
                 "compression blue (the paper's Figure 4, right)");
  ten->add_option("character", which, "ict | builtin | FILE.glb | FILE.gltf | PACK-DIR (default: the "
                                      "default character)")
      ->type_name("CHARACTER");
  vagus::cli::repeatable(ten->add_option("--au", tv.aus,
                                         "hold an Action Unit at V (0..1): 12=1, 12L=0.5; repeatable"))
      ->type_name("AU=V");
  ten->add_option("-o,--out", tv.out, "the PNG to write")->required()->type_name("FILE.png");
  ten->add_option("--size", tv.size, "image size")->type_name("WxH")->default_str("640x640");
  ten->add_option("--view", tv.view, "front | three-quarter | profile (vagus-render's cameras)")
      ->type_name("V")->default_str("front");
  ten->add_option("--zoom", tv.zoom, "move the camera F times closer (as vagus-render)")
      ->check(CLI::Range(0.1f, 100.0f))->type_name("F");
  ten->add_option("--target", tv.target, "aim the camera at a point (as vagus-render)")
      ->type_name("X,Y,Z");

  std::string gltfFile, packDir;
  bool noPreview = false;
  auto* imp = app.add_subcommand(
      "import", "import a glTF avatar (.glb, .gltf, .vrm) into a character pack folder: "
                "character.vgc, an editable character.json and a preview.png");
  imp->add_option("file", gltfFile, "the avatar")->required()->type_name("FILE.glb");
  imp->add_option("-o,--out", packDir, "the pack folder (created if absent)")
      ->required()->type_name("DIR");
  imp->add_flag("--no-preview", noPreview, "do not render preview.png");

  std::string message;
  switch (vagus::cli::parse(app, argc, argv, message)) {
    case vagus::cli::Parsed::Run: break;
    case vagus::cli::Parsed::Help:
    case vagus::cli::Parsed::Version: std::fputs(message.c_str(), stdout); return 0;
    case vagus::cli::Parsed::Error:
      std::fprintf(stderr, "vagus-character: %s\n", message.c_str());
      return 2;
  }
  if (!*info && !*exp && !*ten && !*imp) {
    std::fprintf(stderr,
                 "vagus-character: say what to do: info, export, tension or import (see --help)\n");
    return 2;
  }
  if (*imp) {
    const auto r = vagus::import_character_pack(gltfFile, packDir);
    std::fputs(r.log.c_str(), stderr);
    if (!r.ok) {
      std::fprintf(stderr, "vagus-character: import: %s\n", r.error.c_str());
      return 1;
    }
    std::string log;
    auto pack = vagus::load_character_pack(packDir, &log);  // what every user of the pack reads
    if (!pack) {
      std::fprintf(stderr, "vagus-character: import: %s", log.c_str());
      return 1;
    }
    if (!noPreview) write_preview(pack->character, packDir);
    std::printf("%s: %s, %zu parts, %zu morph targets; edit %s/%s, then vagus-render "
                "--character %s --explain\n",
                packDir.c_str(), pack->character.name.c_str(), pack->character.submeshes.size(),
                pack->character.expressions.size(), packDir.c_str(), vagus::kPackManifest,
                packDir.c_str());
    return 0;
  }

  std::string log;
  auto c = vagus::load_character(which, &log);
  if (!c) {
    std::fprintf(stderr, "vagus-character: cannot load '%s': %s\n", which.c_str(), log.c_str());
    return 1;
  }
  if (*info) {
    std::fputs(log.c_str(), stderr);
    return print_info(*c, !noRig);
  }
  if (*ten) return draw_tension(*c, tv);
  if (identityModes >= 0 && static_cast<std::size_t>(identityModes) < c->identities.size())
    c->identities.resize(static_cast<std::size_t>(identityModes));
  vagus::GltfWriteOptions options;
  options.quantiseMorphs = quantise;
  std::string error;
  if (!vagus::save_gltf(*c, out, &error, options)) {
    std::fprintf(stderr, "vagus-character: %s\n", error.c_str());
    return 1;
  }
  std::printf("%s: %zu expressions, %zu identity modes%s\n", out.c_str(), c->expressions.size(),
              c->identities.size(), quantise ? ", 16-bit deltas" : "");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return character_main(argc, argv);
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "vagus-character: out of memory\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vagus-character: error: %s\n", e.what());
  }
  return 2;
}
