// vagus-render: offline rendering of BML (see docs/RENDERING.md).
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <new>
#include <string>

#include "grid.h"
#include "render_job.h"

namespace {

void usage() {
  std::puts(
      "usage: vagus-render [options] [file.bml]\n"
      "Plays the BML file in virtual time through the realizer and renders it.\n"
      "  -o, --out PATH        still.png | frames_%05d.png | video.mp4 | still.jpg\n"
      "      --still T         one still at time T seconds (default: a sequence/video)\n"
      "      --duration S      seconds to render (default: until nothing is scheduled + 0.5)\n"
      "      --fps N           frame rate (default 30)\n"
      "      --size WxH        frame size (default 1280x720; at most 3840x2160)\n"
      "      --seed N          seed of every stochastic process (default 1)\n"
      "      --clips DIR       key-frame clips for vg:animation (e.g. a recorded session);\n"
      "                        repeatable, a later directory wins a name\n"
      "      --expressions DIR expression bundles for vg:emotion; repeatable\n"
      "      --view V          front | three-quarter | profile (default front)\n"
      "      --character C     ict | builtin | file.gltf/.glb (default: ICT-FaceKit\n"
      "                        if found, else the built-in head)\n"
      "      --au AU=V         hold an Action Unit at V (0..1) on top of the BML; AU may\n"
      "                        carry a side: 12L=0.5, 12R=0.5\n"
      "      --effector E=V    hold an effector (skinTone, pupil, scleraRedness, sweat,\n"
      "                        tearLine) at V\n"
      "      --melanin V       skin melanin 0 (light) .. 1 (dark), default 0.3\n"
      "      --samples N       MSAA samples (default: by size)\n"
      "      --zoom F          move the camera F times closer (default 1)\n"
      "      --target X,Y,Z    aim the camera at a point (character space, metres)\n"
      "      --no-fxaa         leave out the FXAA pass (on by default here)\n"
      "      --debug-view V    shaded | material-id | normals\n"
      "      --software        force the software rasteriser (llvmpipe)\n"
      "      --crf N           libx264 quality for MP4 (default 18)\n"
      "      --no-sidecar      do not write the .json sidecar\n"
      "  -q, --quiet\n"
      "Stimulus sets (docs/STIMULI.md):\n"
      "  vagus-render --grid FILE --out DIR [--shard i/N] [--dry-run] [--software]\n"
      "                        render every item of a grid (or of shard i of N: item index\n"
      "                        mod N = i-1) into DIR with DIR/manifest.csv (a shard writes\n"
      "                        manifest-i-of-N.csv); complete items are skipped; --dry-run\n"
      "                        prints the manifest it would write and writes nothing;\n"
      "                        the grid file holds every other setting\n"
      "  vagus-render --merge-manifests DIR\n"
      "                        join DIR/manifest-*-of-N.csv into DIR/manifest.csv\n");
}

}  // namespace

// The whole tool; main() below only catches what escapes it.
static int render_main(int argc, char** argv) {
  using namespace vagus::render_tool;
  Job job;
  std::string gridFile, mergeDir, jobOptions;
  vagus::grid::Shard shard;
  bool shardGiven = false, dryRun = false;
  job.renderer.width = 1280;
  job.renderer.height = 720;
  job.renderer.fxaa = true;  // offline: quality over speed
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* name) -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "vagus-render: %s needs a value\n", name);
        std::exit(2);
      }
      return argv[++i];
    };
    auto number = [&](const char* name, double lo, double hi) {
      const char* v = value(name);
      char* end = nullptr;
      const double d = std::strtod(v, &end);
      if (end == v || *end != '\0' || !(d >= lo && d <= hi)) {
        std::fprintf(stderr, "vagus-render: %s wants a number in [%g, %g], got '%s'\n", name,
                     lo, hi, v);
        std::exit(2);
      }
      return d;
    };
    // Settings of a single job; a grid file holds its own.
    for (const char* o : {"--still", "--duration", "--fps", "--size", "--seed", "--clips", "--expressions", "--view", "--character",
                          "--au", "--effector", "--melanin", "--samples", "--zoom", "--target",
                          "--no-fxaa", "--debug-view", "--crf", "--no-sidecar"})
      if (a == o) jobOptions += (jobOptions.empty() ? "" : " ") + a;
    if (a == "-h" || a == "--help") {
      usage();
      return 0;
    } else if (a == "--grid") {
      gridFile = value("--grid");
    } else if (a == "--shard") {
      const char* v = value("--shard");
      const auto parsed = vagus::grid::parse_shard(v);
      if (!parsed) {
        std::fprintf(stderr, "vagus-render: --shard wants i/N with 1 <= i <= N <= %d, got '%s'\n",
                     vagus::grid::kMaxShards, v);
        return 2;
      }
      shard = *parsed;
      shardGiven = true;
    } else if (a == "--dry-run") {
      dryRun = true;
    } else if (a == "--merge-manifests") {
      mergeDir = value("--merge-manifests");
    } else if (a == "-o" || a == "--out") {
      job.output = value("--out");
    } else if (a == "--still") {
      job.stillTime = number("--still", 0.0, kMaxDuration);
    } else if (a == "--duration") {
      job.duration = number("--duration", 0.0, kMaxDuration);
    } else if (a == "--fps") {
      job.frameRate = number("--fps", 1.0, kMaxFrameRate);
    } else if (a == "--size") {
      if (!parse_size(value("--size"), job.renderer.width, job.renderer.height)) {
        std::fprintf(stderr, "vagus-render: --size wants WxH within 1x1 .. %dx%d\n",
                     vagus::kMaxFrameWidth, vagus::kMaxFrameHeight);
        return 2;
      }
    } else if (a == "--seed") {
      job.seed = static_cast<std::uint64_t>(number("--seed", 0.0, 1.8e19));
    } else if (a == "--clips") {
      job.clipDirectories.emplace_back(value("--clips"));
    } else if (a == "--expressions") {
      job.expressionDirectories.emplace_back(value("--expressions"));
    } else if (a == "--view") {
      if (!vagus::parse_camera_view(value("--view"), job.renderer.view)) {
        std::fprintf(stderr, "vagus-render: --view is front, three-quarter or profile\n");
        return 2;
      }
    } else if (a == "--character") {
      job.character = value("--character");
    } else if (a == "--au") {
      AuOverride o;
      const char* v = value("--au");
      if (!parse_au_override(v, o)) {
        std::fprintf(stderr, "vagus-render: bad --au '%s' (want e.g. 12=1 or 12L=0.5)\n", v);
        return 2;
      }
      job.actionUnits.push_back(o);
    } else if (a == "--effector") {
      std::pair<vagus::Effector, float> o;
      const char* v = value("--effector");
      if (!parse_effector_override(v, o)) {
        std::fprintf(stderr, "vagus-render: bad --effector '%s' (want e.g. pupil=0.8)\n", v);
        return 2;
      }
      job.effectors.push_back(o);
    } else if (a == "--melanin") {
      job.renderer.skin.melanin = static_cast<float>(number("--melanin", 0.0, 1.0));
    } else if (a == "--samples") {
      job.renderer.samples = static_cast<int>(number("--samples", 1, 16));
    } else if (a == "--debug-view") {
      const std::string v = value("--debug-view");
      if (v == "material-id") job.renderer.debugView = vagus::DebugView::MaterialId;
      else if (v == "normals") job.renderer.debugView = vagus::DebugView::Normals;
      else if (v == "shaded") job.renderer.debugView = vagus::DebugView::Shaded;
      else {
        std::fprintf(stderr, "vagus-render: --debug-view is shaded, material-id or normals\n");
        return 2;
      }
    } else if (a == "--zoom") {
      job.zoom = static_cast<float>(number("--zoom", 0.1, 100.0));
    } else if (a == "--target") {
      const char* v = value("--target");
      if (std::sscanf(v, "%f,%f,%f", &job.target[0], &job.target[1], &job.target[2]) != 3) {
        std::fprintf(stderr, "vagus-render: --target wants x,y,z in metres\n");
        return 2;
      }
      job.haveTarget = true;
    } else if (a == "--no-fxaa") {
      job.renderer.fxaa = false;
    } else if (a == "--software") {
      job.renderer.device = vagus::DevicePreference::Software;
    } else if (a == "--crf") {
      job.crf = static_cast<int>(number("--crf", 0, 51));
    } else if (a == "--no-sidecar") {
      job.sidecar = false;
    } else if (a == "-q" || a == "--quiet") {
      job.quiet = true;
    } else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "vagus-render: unknown option %s (see --help)\n", a.c_str());
      return 2;
    } else if (job.bmlFile.empty()) {
      job.bmlFile = a;
    } else {
      std::fprintf(stderr, "vagus-render: one BML file only\n");
      return 2;
    }
  }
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
    if (!jobOptions.empty()) {
      std::fprintf(stderr, "vagus-render: %s: set in the grid file with --grid (docs/STIMULI.md)\n",
                   jobOptions.c_str());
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
