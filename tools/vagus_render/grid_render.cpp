// vagus_grid, rendering: a grid's items rendered to stills or video, with their records.
#include "grid.h"
#include "grid_detail.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <variant>

#include <nlohmann/json.hpp>

#include "vagus/assets.h"
#include "vagus/character_io.h"
#include "vagus/expressions.h"
#include "vagus/image_io.h"
#include "vagus/media/video_writer.h"
#include "vagus/realizer.h"
#include "vagus/rig.h"
#include "vagus/sidecar.h"

namespace vagus::grid {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using detail::write_text_atomic;

}  // namespace

// ---- rendering ----

namespace {

std::shared_ptr<const Character> load_character(const std::string& which, std::string& log) {
  auto c = vagus::load_character(which, &log);
  return c ? std::make_shared<const Character>(std::move(*c)) : nullptr;
}

json timeline_entry(std::uint64_t frame, const FaceState& s) {
  json j = make_sidecar(s, {});
  json out;
  out["frame"] = frame;
  for (const char* key : {"time", "actionUnits", "autonomic", "effectors", "pupilDiameterMm",
                          "luminance", "gaze", "head"})
    out[key] = j[key];
  return out;
}

std::optional<FileRecord> record_file(const fs::path& dir, const std::string& name, std::string& error) {
  std::error_code ec;
  const auto bytes = fs::file_size(dir / name, ec);
  auto sum = ec ? std::nullopt : sha256_file(dir / name);
  if (!sum) {
    error = "cannot read back " + (dir / name).string();
    return std::nullopt;
  }
  return FileRecord{name, static_cast<std::uint64_t>(bytes), *sum};
}

}  // namespace

struct StimulusRenderer::Impl {
  Grid grid;
  std::shared_ptr<const Character> character;
  std::unique_ptr<Renderer> renderer;
  RendererInfo info;
  RendererDesc desc;

  // Plays the item's BML in virtual time; `visit(frame or -1 for the still, state)`.
  Realizer make_realizer(const Item& item, const std::string& bml) const {
    RealizerOptions options;
    options.characterId = character->name;
    options.seed = item.seed;
    options.synthesizeSpeech = false;  // stimuli hold no speech
    options.expressionDirectories = grid.expressionDirectories;
    Realizer realizer(options);
    realizer.perform(bml, 1, 0.0);
    return realizer;
  }

  FaceState finish_state(const Realizer& realizer, const Item& item) const {
    FaceState s = realizer.state();
    s.seed = item.seed;
    if (s.character.empty()) s.character = character->name;
    s.identity = identity_weights(item.identity, character->identities.size());
    return s;
  }

  // Warnings of the generated BML are bugs of this file, never the user's: make them errors.
  static std::string warnings(Realizer& realizer) {
    std::string out;
    for (const auto& ev : realizer.take_feedback())
      if (std::holds_alternative<bml::Warning>(ev.feedback)) out += to_xml(ev.feedback) + "\n";
    return out;
  }

  void setup(const Item& item) {
    const float aspect = static_cast<float>(renderer->width()) / static_cast<float>(renderer->height());
    renderer->set_camera(view_camera(item.view, *character, aspect));
    LightRig light = desc.light;
    light.exposure = item.light.exposure;
    light.keyIntensity = item.light.keyIntensity;
    light.useSceneLuminance = item.light.sceneExposure;
    light.preset = item.light.preset;
    renderer->set_light(light);
    SkinDesc skin = desc.skin;
    if (item.identity.melanin >= 0) skin.melanin = item.identity.melanin;
    // A random identity also draws its own skin detail (pores, albedo variation).
    skin.mapSeed = item.identity.kind == Identity::Kind::Random
                       ? static_cast<std::uint32_t>(item.identity.seed % 0xffffffffu) + 1u
                       : 0u;
    renderer->set_skin(skin);
    HairDesc hair = desc.hair;
    hair.style = item.hair;
    renderer->set_hair(hair);
  }

  SidecarInfo sidecar_info(const Item& item, const ItemFiles& files) const {
    SidecarInfo si;
    si.renderer = info;
    si.width = renderer->width();
    si.height = renderer->height();
    si.source = files.bml;
    si.characterSource = renderer->character().source;
    si.camera = renderer->camera();
    si.view = item.view.name;
    LightRig light = desc.light;
    light.exposure = item.light.exposure;
    light.keyIntensity = item.light.keyIntensity;
    light.useSceneLuminance = item.light.sceneExposure;
    light.preset = item.light.preset;
    si.light = light;
    si.skin = desc.skin;
    if (item.identity.melanin >= 0) si.skin.melanin = item.identity.melanin;
    si.hair = desc.hair;
    si.hair.style = item.hair;
    return si;
  }

  json stimulus_json(const Item& item) const {
    json j;
    j["grid"] = grid.name;
    j["index"] = item.index;
    j["id"] = item.id;
    j["parameters"] = json::parse(item_parameters(grid, item));
    return j;
  }
};

StimulusRenderer::StimulusRenderer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
StimulusRenderer::~StimulusRenderer() = default;
Renderer& StimulusRenderer::renderer() { return *impl_->renderer; }
const RendererInfo& StimulusRenderer::info() const { return impl_->info; }

std::unique_ptr<StimulusRenderer> StimulusRenderer::create(const Grid& grid, DevicePreference device,
                                                           std::string& error) {
  auto impl = std::make_unique<Impl>();
  impl->grid = grid;
  std::string log;
  impl->character = load_character(grid.character, log);
  if (!impl->character) {
    error = log;
    return nullptr;
  }
  impl->desc.width = grid.width;
  impl->desc.height = grid.height;
  impl->desc.samples = grid.samples;
  impl->desc.fxaa = grid.fxaa;
  impl->desc.quality = grid.quality;
  impl->desc.device = device;
  // The shadow map is redrawn whenever anything moved: reusing it within a tolerance would
  // make an item's pixels depend on the item drawn before it, and so on the shard.
  impl->desc.shadowReuseTexels = -1.0f;
  auto made = create_renderer(impl->desc, impl->character);
  if (!made.renderer) {
    error = "renderer: " + made.error;
    return nullptr;
  }
  impl->renderer = std::move(made.renderer);
  impl->info = impl->renderer->info();
  return std::unique_ptr<StimulusRenderer>(new StimulusRenderer(std::move(impl)));
}

ItemResult StimulusRenderer::render(const Item& item, const std::filesystem::path& dir) {
  Impl& m = *impl_;
  const Grid& g = m.grid;
  ItemResult result;
  result.status = ItemResult::Status::Failed;
  const ItemFiles files = item_files(g, item);
  const std::string bml = item_bml(g, item);
  std::string error;
  std::vector<FileRecord> written;
  auto keep = [&](const std::string& name) {
    auto r = record_file(dir, name, error);
    if (r) written.push_back(*r);
    return r;
  };
  if (!write_text_atomic(dir / files.bml, bml, error) || !keep(files.bml)) {
    result.error = error;
    return result;
  }
  m.setup(item);
  const double dt = 1.0 / g.frameRate;
  const SidecarInfo base = m.sidecar_info(item, files);

  if (g.still) {
    // Step at the frame rate up to the still's time, as vagus-render does, so the still is
    // that frame of the item's video.
    Realizer realizer = m.make_realizer(item, bml);
    std::string problems = Impl::warnings(realizer);
    const double t = g.stillTime;
    const auto frames = static_cast<std::uint64_t>(std::floor(t / dt + 1e-9));
    for (std::uint64_t k = 0; k < frames; ++k) realizer.step(static_cast<double>(k) * dt);
    realizer.step(t);
    problems += Impl::warnings(realizer);
    if (!problems.empty()) {
      result.error = "the generated BML was not realized cleanly: " + problems;
      return result;
    }
    const FaceState s = m.finish_state(realizer, item);
    const Image frame = m.renderer->draw(s);
    if (!write_png(dir / files.png, frame, &error)) {
      result.error = error;
      return result;
    }
    result.png = keep(files.png);
    if (!result.png) {
      result.error = error;
      return result;
    }
    SidecarInfo si = base;
    si.imageFile = files.png;
    json j = make_sidecar(s, si);
    j["stimulus"] = m.stimulus_json(item);
    if (!write_sidecar(dir / files.stillSidecar, j, &error) || !keep(files.stillSidecar)) {
      result.error = error;
      return result;
    }
  }

  if (g.video) {
    Realizer realizer = m.make_realizer(item, bml);
    media::VideoWriter videoOut;
    media::VideoOptions vo;
    vo.width = m.renderer->width();
    vo.height = m.renderer->height();
    vo.fps = g.frameRate;
    vo.crf = g.crf;
    vo.threads = 1;  // the same frames always give the same bytes
    if (vagus::Status opened = videoOut.open(dir / files.mp4, vo); !opened.ok()) {
      result.error = opened.message();
      return result;
    }
    json timeline = json::array();
    FaceState last;
    std::uint64_t frame = 0;
    for (;; ++frame) {
      const double t = static_cast<double>(frame) * dt;
      if (t > g.videoDuration - 1e-9) break;  // S seconds give S * fps frames
      realizer.step(t);
      last = m.finish_state(realizer, item);
      const Image drawn = m.renderer->draw(last);
      if (!videoOut.add_frame(drawn.rgba.data(), drawn.rgba.size(), t)) {
        result.error = "writing to ffmpeg failed: " + videoOut.finish().error;
        return result;
      }
      timeline.push_back(timeline_entry(frame, last));
    }
    const std::string problems = Impl::warnings(realizer);
    if (!problems.empty()) {
      videoOut.abort();
      result.error = "the generated BML was not realized cleanly: " + problems;
      return result;
    }
    // The file is renamed into place only once ffmpeg has finished it.
    if (const media::VideoResult done = videoOut.finish(); !done.ok) {
      result.error = done.error;
      return result;
    }
    result.mp4 = keep(files.mp4);
    if (!result.mp4) {
      result.error = error;
      return result;
    }
    SidecarInfo si = base;
    si.imageFile = files.mp4;
    si.frameRate = g.frameRate;
    si.frames = frame;
    json j = make_sidecar(last, si);
    j["timeline"] = std::move(timeline);
    j["stimulus"] = m.stimulus_json(item);
    if (!write_sidecar(dir / files.videoSidecar, j, &error) || !keep(files.videoSidecar)) {
      result.error = error;
      return result;
    }
  }

  // The record comes last: its presence says every file above is complete.
  json rec;
  rec["format"] = kItemRecordFormat;
  rec["version"] = 1;
  rec["id"] = item.id;
  rec["index"] = item.index;
  rec["grid"] = g.name;
  rec["parameters"] = json::parse(item_parameters(g, item));
  rec["files"] = json::array();
  for (const auto& f : written) rec["files"].push_back({{"name", f.name}, {"bytes", f.bytes}, {"sha256", f.sha256}});
  if (!write_text_atomic(dir / files.record, rec.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n", error)) {
    result.error = error;
    return result;
  }
  result.status = ItemResult::Status::Rendered;
  return result;
}

int run_grid(const Grid& grid, const RunOptions& options) {
  const std::vector<Item> items = expand(grid);
  std::vector<const Item*> mine;
  for (const auto& it : items)
    if (in_shard(it.index, options.shard)) mine.push_back(&it);
  std::vector<ManifestRow> rows;
  std::error_code ec;

  if (options.dryRun) {
    for (const Item* it : mine) {
      ItemResult r;
      if (!item_complete(options.out, grid, *it, r)) r.status = ItemResult::Status::Planned;
      rows.push_back(manifest_row(grid, items.size(), *it, r));
    }
    std::fputs(format_csv(manifest_columns(), rows).c_str(), stdout);
    if (!options.quiet)
      std::fprintf(stderr, "vagus-render: grid '%s': %zu items, %zu in shard %d/%d (dry run, nothing written)\n",
                   grid.name.c_str(), items.size(), mine.size(), options.shard.index, options.shard.count);
    return 0;
  }

  fs::create_directories(options.out, ec);
  if (ec) {
    std::fprintf(stderr, "vagus-render: cannot create %s: %s\n", options.out.string().c_str(), ec.message().c_str());
    return 2;
  }
  std::unique_ptr<StimulusRenderer> stim;
  int failed = 0;
  std::size_t rendered = 0, existing = 0;
  const auto start = std::chrono::steady_clock::now();
  for (const Item* it : mine) {
    ItemResult r;
    if (item_complete(options.out, grid, *it, r)) {
      ++existing;
    } else {
      if (!stim) {  // start-up only when something is left to render
        std::string error;
        stim = StimulusRenderer::create(grid, options.device, error);
        if (!stim) {
          std::fprintf(stderr, "vagus-render: %s\n", error.c_str());
          return 1;
        }
        if (!options.quiet)
          std::fprintf(stderr, "vagus-render: %s on %s, %dx%d, ready in %.2f s\n",
                       stim->renderer().character().name.c_str(), stim->info().device.c_str(),
                       grid.width, grid.height, stim->info().startupSeconds);
      }
      r = stim->render(*it, options.out);
      if (r.status == ItemResult::Status::Failed) {
        ++failed;
        std::fprintf(stderr, "vagus-render: item %zu (%s) failed: %s\n", it->index, it->id.c_str(), r.error.c_str());
      } else {
        ++rendered;
        if (!options.quiet) std::fprintf(stderr, "vagus-render: [%zu] %s\n", it->index, it->id.c_str());
      }
    }
    rows.push_back(manifest_row(grid, items.size(), *it, r));
  }
  std::string error;
  const fs::path manifest = options.out / manifest_name(options.shard);
  if (!write_text_atomic(manifest, format_csv(manifest_columns(), rows), error)) {
    std::fprintf(stderr, "vagus-render: %s\n", error.c_str());
    return 1;
  }
  if (!options.quiet) {
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::fprintf(stderr,
                 "vagus-render: grid '%s' shard %d/%d: %zu rendered, %zu existing, %d failed in %.1f s; %s\n",
                 grid.name.c_str(), options.shard.index, options.shard.count, rendered, existing, failed,
                 s, manifest.string().c_str());
  }
  return failed ? 1 : 0;
}

}  // namespace vagus::grid
