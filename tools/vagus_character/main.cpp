// vagus-character: what a character holds and how the AU rig drives it, and the export of a
// character to glTF (docs/CHARACTERS.md). The default head in data/characters is written by
// `vagus-character export ict --out data/characters/default.glb --quantise`.
#include <cstdio>
#include <exception>
#include <map>
#include <new>
#include <set>
#include <string>
#include <vector>

#include "vagus/character_io.h"
#include "vagus/cli.h"
#include "vagus/rig.h"

namespace {

using vagus::Character;

const char* kind_text(vagus::MaterialKind k) {
  using K = vagus::MaterialKind;
  switch (k) {
    case K::Skin: return "skin";
    case K::MouthSocket: return "mouth socket";
    case K::GumsTongue: return "gums and tongue";
    case K::Teeth: return "teeth";
    case K::Sclera: return "sclera";
    case K::Iris: return "iris";
    case K::LacrimalFluid: return "lacrimal fluid";
    case K::EyeBlend: return "eye blend";
    case K::EyeOcclusion: return "eye occlusion";
    case K::Eyelashes: return "eyelashes";
    case K::Generic: return "generic";
  }
  return "?";
}

std::size_t moved_vertices(const std::vector<vagus::MorphTarget>& targets) {
  std::size_t n = 0;
  for (const auto& t : targets) n += t.vertices.size();
  return n;
}

// Which Action Units the rig drives on this character, through which targets, and which of the
// character's targets no AU reaches.
void print_rig(const Character& c) {
  std::string log;
  auto mapping = vagus::default_au_mapping(c, &log);
  if (!mapping) {
    std::printf("rig: no AU mapping (%s)\n", log.c_str());
    return;
  }
  const vagus::Rig rig(c, *mapping);
  std::printf("rig: %s (%s), %d action units\n", mapping->name.c_str(), mapping->source.c_str(),
              mapping->covered_action_units());
  std::set<std::string> reached;
  auto note = [&](const std::vector<vagus::RigTerm>& terms, std::string& line) {
    for (const auto& t : terms) {
      if (t.channel != vagus::RigChannel::Morph) {
        line += " [rotation]";
        continue;
      }
      const bool present = c.find_expression(t.target) >= 0;
      if (present) reached.insert(t.target);
      line += " " + t.target + (present ? "" : "(missing)");
    }
  };
  for (const auto& au : mapping->actionUnits) {
    std::string line;
    note(au.left, line);
    note(au.right, line);
    note(au.both, line);
    std::printf("  AU%-3d %-26s%s\n", au.actionUnit, au.name.c_str(), line.c_str());
  }
  std::string lids;
  note(mapping->lidClosureLeft, lids);
  note(mapping->lidClosureRight, lids);
  std::printf("  lid closure%s\n", lids.c_str());
  for (const auto* g : {&mapping->gazeLidsLeft, &mapping->gazeLidsRight})
    for (const auto* name : {&g->up, &g->down, &g->in, &g->out})
      if (!name->empty() && c.find_expression(*name) >= 0) reached.insert(*name);
  std::string unreached;
  for (const auto& e : c.expressions)
    if (!reached.count(e.name)) unreached += " " + e.name;
  std::printf("targets no AU drives:%s\n", unreached.empty() ? " none" : unreached.c_str());
  for (const auto& w : rig.warnings()) std::printf("rig warning: %s\n", w.c_str());
}

void print_info(const Character& c, bool withRig) {
  std::printf("name: %s\nsource: %s\n", c.name.c_str(), c.source.c_str());
  std::printf("vertices: %zu (%u skin, %zu UV-seam copies), triangles: %zu\n", c.positions.size(),
              c.skinVertexCount, c.seamSources.size(), c.indices.size() / 3);
  std::printf("submeshes: %zu\n", c.submeshes.size());
  for (const auto& s : c.submeshes) {
    const auto& m = c.materials.at(static_cast<std::size_t>(s.material));
    std::printf("  %-24s %-16s %6u triangles, material %s%s\n", s.name.c_str(), kind_text(m.kind),
                s.indexCount / 3, m.name.c_str(), m.baseColourTexture >= 0 ? " (textured)" : "");
  }
  std::printf("textures: %zu\n", c.textures.size());
  std::printf("expressions: %zu (%zu moved vertices)\n", c.expressions.size(),
              moved_vertices(c.expressions));
  std::printf("identity modes: %zu (%zu moved vertices)\n", c.identities.size(),
              moved_vertices(c.identities));
  std::printf("joints: %zu\n", c.joints.size());
  std::printf("eyes: left centre (%.4f, %.4f, %.4f) r %.4f, right centre (%.4f, %.4f, %.4f) r %.4f\n",
              c.leftEye.centre.x, c.leftEye.centre.y, c.leftEye.centre.z, c.leftEye.radius,
              c.rightEye.centre.x, c.rightEye.centre.y, c.rightEye.centre.z, c.rightEye.radius);
  if (withRig) print_rig(c);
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
  info->add_option("character", which, "ict | builtin | FILE.glb | FILE.gltf (default: the "
                                       "default character)")
      ->type_name("CHARACTER");
  info->add_flag("--no-rig", noRig, "leave out the AU mapping");

  std::string out;
  int identityModes = -1;
  bool quantise = false;
  auto* exp = app.add_subcommand("export", "write a character as glTF 2.0 (.glb or .gltf)");
  exp->add_option("character", which, "ict | builtin | FILE.glb | FILE.gltf")
      ->required()->type_name("CHARACTER");
  exp->add_option("-o,--out", out, "the file to write")->required()->type_name("FILE.glb");
  exp->add_option("--identity-modes", identityModes,
                  "keep the first N identity modes (default: all)")
      ->check(CLI::Range(0, 1000))->type_name("N")->default_str("all");
  exp->add_flag("--quantise", quantise,
                "store morph deltas as 16-bit integers (KHR_mesh_quantization)");

  std::string message;
  switch (vagus::cli::parse(app, argc, argv, message)) {
    case vagus::cli::Parsed::Run: break;
    case vagus::cli::Parsed::Help:
    case vagus::cli::Parsed::Version: std::fputs(message.c_str(), stdout); return 0;
    case vagus::cli::Parsed::Error:
      std::fprintf(stderr, "vagus-character: %s\n", message.c_str());
      return 2;
  }
  if (!*info && !*exp) {
    std::fprintf(stderr, "vagus-character: say what to do: info or export (see --help)\n");
    return 2;
  }

  std::string log;
  auto c = vagus::load_character(which, &log);
  if (!c) {
    std::fprintf(stderr, "vagus-character: cannot load '%s': %s\n", which.c_str(), log.c_str());
    return 1;
  }
  if (*info) {
    std::fputs(log.c_str(), stderr);
    print_info(*c, !noRig);
    return 0;
  }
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
