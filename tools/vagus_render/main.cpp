// vagus-render: offline rendering of BML (see docs/RENDERING.md).
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <new>
#include <string>
#include <utility>
#include <vector>

#include "grid.h"
#include "render_job.h"
#include "vagus/cli.h"

namespace {

// A CLI11 check built from one of the tool's own parsers: `ok(text)` says whether it reads.
template <typename Ok>
CLI::Validator reads_as(Ok ok, std::string want) {
  return CLI::Validator(
      [ok, want](std::string& v) -> std::string {
        return ok(v) ? "" : "wants " + want + ", got '" + v + "'";
      },
      "");
}

}  // namespace

// The whole tool; main() below only catches what escapes it.
static int render_main(int argc, char** argv) {
  using namespace vagus::render_tool;
  Job job;
  std::string gridFile, mergeDir, shardText, size, view, debugView, target, hair = "short",
              light = "studio", quality = "still";
  std::vector<std::string> aus, effectors;
  bool dryRun = false, noFxaa = false, software = false, noSidecar = false;
  float melanin = job.renderer.skin.melanin;
  float wrinkles = job.renderer.skin.wrinkleStrength;
  float fineLines = job.renderer.skin.fineLines;
  int samples = 0;
  job.renderer.width = 1280;
  job.renderer.height = 720;
  job.renderer.fxaa = true;  // offline: quality over speed

  CLI::App app("Plays the BML file in virtual time through the realizer and renders it "
               "(docs/RENDERING.md).",
               "vagus-render");
  vagus::cli::configure(app);
  app.footer(
      "Stimulus sets (docs/STIMULI.md):\n"
      "  vagus-render --grid FILE --out DIR [--shard i/N] [--dry-run] [--software]\n"
      "      renders every item of a grid (or of shard i of N: item index mod N = i-1) into DIR\n"
      "      with DIR/manifest.csv (a shard writes manifest-i-of-N.csv); complete items are\n"
      "      skipped; --dry-run prints the manifest it would write and writes nothing; the grid\n"
      "      file holds every other setting\n"
      "  vagus-render --merge-manifests DIR\n"
      "      joins DIR/manifest-*-of-N.csv into DIR/manifest.csv");
  const std::string single = "One job (a grid file holds its own)";
  // Every option of a single job, so that one given with --grid is refused by name.
  std::vector<CLI::Option*> jobOptions;
  auto jobOption = [&](CLI::Option* o) {
    jobOptions.push_back(o->group(single));
    return o;
  };
  app.add_option("file", job.bmlFile, "the BML file")->type_name("FILE.bml");
  app.add_option("-o,--out", job.output, "still.png | frames_%05d.png | video.mp4 | still.jpg")
      ->type_name("PATH");
  jobOption(app.add_option("--still", job.stillTime,
                           "one still at time T seconds (default: a sequence/video)"))
      ->check(vagus::cli::finite_range(0.0, kMaxDuration))->type_name("T")->default_str("");
  jobOption(app.add_option("--duration", job.duration,
                           "seconds to render (default: until nothing is scheduled + 0.5)"))
      ->check(vagus::cli::finite_range(0.0, kMaxDuration))->type_name("S")->default_str("");
  jobOption(app.add_option("--fps", job.frameRate, "frame rate"))
      ->check(vagus::cli::finite_range(1.0, kMaxFrameRate))->type_name("N");
  jobOption(app.add_option("--size", size, "frame size, at most " +
                                               std::to_string(vagus::kMaxFrameWidth) + "x" +
                                               std::to_string(vagus::kMaxFrameHeight)))
      ->check(reads_as([](const std::string& v) { int w, h; return parse_size(v, w, h); },
                       "WxH within 1x1 .. " + std::to_string(vagus::kMaxFrameWidth) + "x" +
                           std::to_string(vagus::kMaxFrameHeight)))
      ->type_name("WxH")->default_str("1280x720");
  jobOption(app.add_option("--seed", job.seed, "seed of every stochastic process"))
      ->type_name("N");
  jobOption(vagus::cli::repeatable(
                app.add_option("--clips", job.clipDirectories,
                               "key-frame clips for vg:animation (e.g. a recorded session); "
                               "repeatable, a later directory wins a name")))
      ->type_name("DIR");
  jobOption(vagus::cli::repeatable(app.add_option(
                "--expressions", job.expressionDirectories,
                "expression bundles for vg:emotion; repeatable")))
      ->type_name("DIR");
  jobOption(app.add_option("--view", view, "front | three-quarter | profile"))
      ->check(reads_as(
          [](const std::string& v) {
            vagus::CameraView c;
            return vagus::parse_camera_view(v, c);
          },
          "front, three-quarter or profile"))
      ->type_name("V")
      ->default_str("front");
  jobOption(app.add_option("--character", job.character,
                           "ict | builtin | file.gltf/.glb/.vrm | a character pack folder "
                           "(default: ICT-FaceKit if found, else the built-in head)"))
      ->type_name("C")->default_str("");
  bool explainCharacter = false;
  jobOption(app.add_flag("--explain", explainCharacter,
                         "print how the AU rig drives the character (AUs to morph targets and "
                         "joints, missing terms, eyes, parts and material kinds); without -o, "
                         "render nothing"));
  jobOption(vagus::cli::repeatable(app.add_option("--au", aus,
                           "hold an Action Unit at V (0..1) on top of the BML; AU may carry a "
                           "side: 12L=0.5, 12R=0.5; repeatable")))
      ->check(reads_as([](const std::string& v) { AuOverride o; return parse_au_override(v, o); },
                       "e.g. 12=1 or 12L=0.5"))
      ->type_name("AU=V");
  jobOption(vagus::cli::repeatable(app.add_option("--effector", effectors,
                           "hold an effector (skinTone, pupil, scleraRedness, sweat, tearLine) "
                           "at V; repeatable")))
      ->check(reads_as(
          [](const std::string& v) {
            std::pair<vagus::Effector, float> o;
            return parse_effector_override(v, o);
          },
          "e.g. pupil=0.8"))
      ->type_name("E=V");
  jobOption(app.add_option("--melanin", melanin, "skin melanin 0 (light) .. 1 (dark)"))
      ->check(vagus::cli::finite_range(0.0, 1.0))->type_name("V");
  jobOption(app.add_option("--wrinkles", wrinkles,
                           "strength of the wrinkles shaded from the TensionMap, 0 (none) .. 1"))
      ->check(vagus::cli::finite_range(0.0, 1.0))->type_name("V")->default_str("1");
  jobOption(app.add_option("--fine-lines", fineLines,
                           "depth of the fine lines where the face habitually folds, 0 (none), "
                           "1 (an adult's) .. 4"))
      ->check(vagus::cli::finite_range(0.0, 4.0))->type_name("V")->default_str("1");
  jobOption(app.add_option("--samples", samples, "MSAA samples (default: by size)"))
      ->check(CLI::Range(1, 16))->type_name("N")->default_str("");
  jobOption(app.add_option("--zoom", job.zoom, "move the camera F times closer"))
      ->check(vagus::cli::finite_range(0.1, 100.0))->type_name("F");
  jobOption(
      app.add_option("--target", target, "aim the camera at a point (character space, metres)"))
      ->check(reads_as(
          [](const std::string& v) {
            float x, y, z;
            char end;
            return std::sscanf(v.c_str(), "%f,%f,%f%c", &x, &y, &z, &end) == 3;
          },
          "x,y,z in metres"))
      ->type_name("X,Y,Z");
  jobOption(app.add_flag("--no-fxaa", noFxaa, "leave out the FXAA pass (on by default here)"));
  jobOption(app.add_option("--hair", hair, "scalp hair: short | none (the bald head)"))
      ->check(CLI::IsMember({"none", "short"}))->type_name("STYLE")->default_str(hair);
  jobOption(app.add_option("--quality", quality,
                           "still: supersampled, subsurface scattering, soft shadows (the "
                           "default here); live: what vagusd streams"))
      ->check(CLI::IsMember({"live", "still"}))->type_name("TIER")->default_str(quality);
  jobOption(app.add_option("--light", light, "light preset: studio | even"))
      ->check(CLI::IsMember({"studio", "even"}))->type_name("PRESET")->default_str(light);
  jobOption(app.add_option("--debug-view", debugView, "shaded | material-id | normals"))
      ->check(CLI::IsMember({"shaded", "material-id", "normals"}))->type_name("V")
      ->default_str("shaded");
  jobOption(app.add_option("--crf", job.crf, "libx264 quality for MP4"))
      ->check(CLI::Range(0, 51))->type_name("N");
  jobOption(app.add_flag("--no-sidecar", noSidecar, "do not write the .json sidecar"));
  jobOption(app.add_option("--channels", job.channels,
                           "also write every frame's face channels (ARKit-52, head, eyes, Vagus) "
                           "as CSV (docs/OUTPUTS.md)"))
      ->type_name("FILE.csv");
  app.add_flag("--software", software, "force the software rasteriser (llvmpipe)");
  app.add_flag("-q,--quiet", job.quiet, "print nothing but errors");
  const std::string sets = "Stimulus sets";
  app.add_option("--grid", gridFile, "render every item of this grid file into --out DIR")
      ->group(sets)->type_name("FILE");
  app.add_option("--shard", shardText, "only shard i of N of the grid's items")
      ->check(reads_as([](const std::string& v) { return vagus::grid::parse_shard(v).has_value(); },
                       "i/N with 1 <= i <= N <= " + std::to_string(vagus::grid::kMaxShards)))
      ->group(sets)->type_name("i/N");
  app.add_flag("--dry-run", dryRun, "print the manifest the grid would write, write nothing")
      ->group(sets);
  app.add_option("--merge-manifests", mergeDir,
                 "join DIR/manifest-*-of-N.csv into DIR/manifest.csv")
      ->group(sets)
      ->type_name("DIR");

  std::string message;
  switch (vagus::cli::parse(app, argc, argv, message)) {
    case vagus::cli::Parsed::Help:
    case vagus::cli::Parsed::Version:
      std::fputs(message.c_str(), stdout);
      return 0;
    case vagus::cli::Parsed::Error:
      std::fprintf(stderr, "vagus-render: %s\n", message.c_str());
      return 2;
    case vagus::cli::Parsed::Run: break;
  }
  // The values the checks above have read already.
  if (!size.empty()) parse_size(size, job.renderer.width, job.renderer.height);
  if (!view.empty()) vagus::parse_camera_view(view, job.renderer.view);
  for (const auto& v : aus) parse_au_override(v, job.actionUnits.emplace_back());
  for (const auto& v : effectors) parse_effector_override(v, job.effectors.emplace_back());
  if (!target.empty()) {
    std::sscanf(target.c_str(), "%f,%f,%f", &job.target[0], &job.target[1], &job.target[2]);
    job.haveTarget = true;
  }
  if (debugView == "material-id") job.renderer.debugView = vagus::DebugView::MaterialId;
  else if (debugView == "normals") job.renderer.debugView = vagus::DebugView::Normals;
  job.renderer.skin.melanin = melanin;
  vagus::parse_hair_style(hair, job.renderer.hair.style);
  vagus::parse_light_preset(light, job.renderer.light.preset);
  vagus::parse_quality(quality, job.renderer.quality);
  job.renderer.skin.wrinkleStrength = wrinkles;
  job.renderer.skin.fineLines = fineLines;
  if (samples > 0) job.renderer.samples = samples;
  if (noFxaa) job.renderer.fxaa = false;
  if (noSidecar) job.sidecar = false;
  if (software) job.renderer.device = vagus::DevicePreference::Software;
  vagus::grid::Shard shard;
  const bool shardGiven = !shardText.empty();
  if (shardGiven) shard = *vagus::grid::parse_shard(shardText);
  std::string givenJobOptions;
  for (const CLI::Option* o : jobOptions)
    if (o->count() > 0) givenJobOptions += (givenJobOptions.empty() ? "" : " ") + o->get_name();
  if (!mergeDir.empty()) {
    if (!gridFile.empty() || !job.bmlFile.empty()) {
      std::fprintf(stderr, "vagus-render: --merge-manifests takes no grid or BML file\n");
      return 2;
    }
    std::string error;
    const auto rows = vagus::grid::merge_manifests(mergeDir, error);
    if (!rows) {
      std::fprintf(stderr, "vagus-render: merge: %s\n", error.c_str());
      return 1;
    }
    if (!job.quiet)
      std::fprintf(stderr, "vagus-render: %zu items merged into %s/manifest.csv\n", *rows,
                   mergeDir.c_str());
    return 0;
  }
  if ((shardGiven || dryRun) && gridFile.empty()) {
    std::fprintf(stderr, "vagus-render: --shard and --dry-run go with --grid\n");
    return 2;
  }
  if (!gridFile.empty()) {
    if (!job.bmlFile.empty()) {
      std::fprintf(stderr, "vagus-render: a grid generates its own BML: give --grid or a file\n");
      return 2;
    }
    if (job.output.empty()) {
      std::fprintf(stderr, "vagus-render: --grid needs --out DIR\n");
      return 2;
    }
    if (!givenJobOptions.empty()) {
      std::fprintf(stderr, "vagus-render: %s: set in the grid file with --grid (docs/STIMULI.md)\n",
                   givenJobOptions.c_str());
      return 2;
    }
    const auto read = vagus::grid::load_grid(gridFile);
    if (!read.grid) {
      for (const auto& e : read.errors) std::fprintf(stderr, "%s\n", e.c_str());
      return 2;
    }
    vagus::grid::RunOptions run;
    run.out = job.output;
    run.shard = shard;
    run.dryRun = dryRun;
    run.device = job.renderer.device;
    run.quiet = job.quiet;
    return vagus::grid::run_grid(*read.grid, run);
  }
  if (explainCharacter) {
    if (const int status = explain(job); status != 0 || job.output.empty()) return status;
  }
  if (job.output.empty()) {
    std::fprintf(stderr, "vagus-render: --out is required (see --help)\n");
    return 2;
  }
  return run(job);
}

// Input files (BML, grids, characters, clips) are untrusted: whatever a loader did not turn
// into a message ends here, as a clear error and status 2, never as an abort.
int main(int argc, char** argv) {
  try {
    return render_main(argc, argv);
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "vagus-render: out of memory (an input file asks for more than this machine has)\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vagus-render: error: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "vagus-render: error: unknown exception\n");
  }
  return 2;
}
