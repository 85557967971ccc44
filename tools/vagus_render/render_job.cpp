#include "render_job.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <variant>

#include "vagus/assets.h"
#include "vagus/character_io.h"
#include "vagus/character_pack.h"
#include "vagus/face_channels.h"
#include "vagus/image_io.h"
#include "vagus/media/audio_track.h"
#include "vagus/media/video_writer.h"
#include "vagus/realizer.h"
#include "vagus/sidecar.h"

namespace vagus::render_tool {
namespace {

namespace fs = std::filesystem;

bool ends_with(const std::string& s, const std::string& suffix) {
  if (s.size() < suffix.size()) return false;
  for (std::size_t i = 0; i < suffix.size(); ++i) {
    const char a = static_cast<char>(std::tolower(static_cast<unsigned char>(s[s.size() - suffix.size() + i])));
    if (a != suffix[i]) return false;
  }
  return true;
}

// The character, and for a pack its camera framing.
struct LoadedCharacter {
  std::shared_ptr<const Character> character;
  std::optional<glm::vec3> cameraTarget;
  std::optional<float> cameraDistance;
};
LoadedCharacter load_character(const std::string& which, std::string& log) {
  LoadedCharacter l;
  if (character_source_kind(which) == CharacterSourceKind::Pack) {
    if (auto pack = load_character_pack(which, &log)) {
      l.character = std::make_shared<const Character>(std::move(pack->character));
      l.cameraTarget = pack->cameraTarget;
      l.cameraDistance = pack->cameraDistance;
    }
    return l;
  }
  auto c = vagus::load_character(which, &log);
  if (c) l.character = std::make_shared<const Character>(std::move(*c));
  return l;
}

// The face channels of each frame, one CSV row per frame: time, then face_channel_names().
class ChannelWriter {
 public:
  bool open(const std::string& file, std::string* error) {
    out_.open(file, std::ios::trunc);
    if (!out_) {
      *error = "cannot write the channels to " + file;
      return false;
    }
    if (!mapper_.ok()) {
      *error = "face channels: " + mapper_.error();
      return false;
    }
    out_ << "# vagus face channels, table version " << kFaceChannelTableVersion << "\ntime";
    for (const auto& n : face_channel_names()) out_ << ',' << n;
    out_ << '\n';
    return true;
  }
  void add(const FaceState& s) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6f", s.time);
    out_ << buf;
    for (float v : face_channel_values(mapper_.map(s))) {
      std::snprintf(buf, sizeof buf, ",%.6g", static_cast<double>(v));
      out_ << buf;
    }
    out_ << '\n';
  }
  bool close(std::string* error) {
    out_.close();
    if (out_.fail()) *error = "writing the channels failed";
    return !out_.fail();
  }

 private:
  std::ofstream out_;
  FaceChannelMapper mapper_;
};

void apply_overrides(const Job& job, FaceState& state) {
  for (const auto& o : job.actionUnits) state.actionUnits.set(o.au, o.side, o.intensity);
  for (const auto& [e, v] : job.effectors) state.effectors[e] = v;
}

nlohmann::json timeline_entry(std::uint64_t frame, const FaceState& s) {
  nlohmann::json j = make_sidecar(s, {});
  nlohmann::json out;
  out["frame"] = frame;
  for (const char* key : {"time", "actionUnits", "autonomic", "effectors", "pupilDiameterMm",
                          "luminance", "gaze", "head"})
    out[key] = j[key];
  return out;
}

}  // namespace

bool parse_au_override(const std::string& text, AuOverride& out) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) return false;
  std::string key = text.substr(0, eq);
  Side side = Side::Both;
  if (key.front() == 'L' || key.front() == 'R') {
    side = key.front() == 'L' ? Side::Left : Side::Right;
    key.erase(0, 1);
  } else if (key.back() == 'L' || key.back() == 'R') {
    side = key.back() == 'L' ? Side::Left : Side::Right;
    key.pop_back();
  }
  if (key.size() > 2 && (key[0] == 'A' || key[0] == 'a') && (key[1] == 'U' || key[1] == 'u'))
    key.erase(0, 2);
  char* end = nullptr;
  const long au = std::strtol(key.c_str(), &end, 10);
  if (key.empty() || *end != '\0' || au <= 0 || au > kMaxActionUnit) return false;
  const std::string v = text.substr(eq + 1);
  const double value = std::strtod(v.c_str(), &end);
  if (v.empty() || *end != '\0' || !(value >= 0.0 && value <= 1.0)) return false;
  out = {static_cast<int>(au), side, static_cast<float>(value)};
  return true;
}

bool parse_effector_override(const std::string& text, std::pair<Effector, float>& out) {
  const auto eq = text.find('=');
  if (eq == std::string::npos) return false;
  const std::string name = text.substr(0, eq), v = text.substr(eq + 1);
  char* end = nullptr;
  const double value = std::strtod(v.c_str(), &end);
  if (v.empty() || *end != '\0' || !(value >= 0.0 && value <= 1.0)) return false;
  for (int e = 0; e < kEffectorCount; ++e)
    if (name == kEffectorNames[static_cast<std::size_t>(e)]) {
      out = {static_cast<Effector>(e), static_cast<float>(value)};
      return true;
    }
  return false;
}

bool parse_size(const std::string& text, int& width, int& height) {
  const auto x = text.find('x');
  if (x == std::string::npos) return false;
  char* end = nullptr;
  const long w = std::strtol(text.substr(0, x).c_str(), &end, 10);
  if (*end != '\0') return false;
  const long h = std::strtol(text.substr(x + 1).c_str(), &end, 10);
  if (*end != '\0') return false;
  if (w < 1 || h < 1 || w > kMaxFrameWidth || h > kMaxFrameHeight) return false;
  width = static_cast<int>(w);
  height = static_cast<int>(h);
  return true;
}

std::string frame_path(const std::string& pattern, std::uint64_t frame) {
  const auto pct = pattern.find('%');
  if (pct == std::string::npos) return pattern;
  std::size_t i = pct + 1;
  int widthDigits = 0;
  while (i < pattern.size() && std::isdigit(static_cast<unsigned char>(pattern[i])))
    widthDigits = widthDigits * 10 + (pattern[i++] - '0');
  if (i >= pattern.size() || pattern[i] != 'd') return pattern;
  std::string number = std::to_string(frame);
  if (static_cast<int>(number.size()) < widthDigits)
    number.insert(0, static_cast<std::size_t>(widthDigits) - number.size(), '0');
  return pattern.substr(0, pct) + number + pattern.substr(i + 1);
}

int explain(const Job& job) {
  std::string log;
  const LoadedCharacter loaded = load_character(job.character, log);
  if (!loaded.character) {
    std::fprintf(stderr, "vagus-render: %s\n", log.c_str());
    return 2;
  }
  auto mapping = default_au_mapping(*loaded.character, &log);
  if (!mapping) {
    std::fprintf(stderr, "vagus-render: %s\n", log.c_str());
    return 1;
  }
  std::fputs(explain_character(*loaded.character, *mapping).c_str(), stdout);
  if (loaded.cameraTarget || loaded.cameraDistance) std::printf("camera: the pack's framing\n");
  return 0;
}

int run(const Job& job) {
  std::string log;
  const LoadedCharacter loaded = load_character(job.character, log);
  const std::shared_ptr<const Character>& character = loaded.character;
  if (!character) {  // a missing or malformed character file: bad input, as for the BML
    std::fprintf(stderr, "vagus-render: %s\n", log.c_str());
    return 2;
  }
  if (!job.quiet && !log.empty()) std::fprintf(stderr, "vagus-render: %s\n", log.c_str());

  std::string bml;
  if (!job.bmlFile.empty()) {
    std::ifstream in(job.bmlFile, std::ios::binary);
    if (!in) {
      std::fprintf(stderr, "vagus-render: cannot read %s\n", job.bmlFile.c_str());
      return 1;
    }
    std::ostringstream ss;
    ss << in.rdbuf();
    bml = ss.str();
  }

  const bool video = ends_with(job.output, ".mp4");
  const bool jpeg = ends_with(job.output, ".jpg") || ends_with(job.output, ".jpeg");
  const bool still = job.stillTime >= 0.0 || (!video && job.output.find('%') == std::string::npos);
  if (video && (job.renderer.width % 2 || job.renderer.height % 2)) {
    std::fprintf(stderr, "vagus-render: MP4 (yuv420p) needs an even width and height\n");
    return 2;
  }

  RendererDesc desc = job.renderer;
  auto made = create_renderer(desc, character);
  if (!made.renderer) {
    std::fprintf(stderr, "vagus-render: renderer: %s\n", made.error.c_str());
    return 1;
  }
  Renderer& renderer = *made.renderer;
  if (!job.quiet)
    std::fprintf(stderr, "vagus-render: %s on %s, %dx%d, %d samples, ready in %.2f s\n",
                 character->name.c_str(), renderer.info().device.c_str(), renderer.width(),
                 renderer.height(), renderer.info().samples, renderer.info().startupSeconds);

  // A pack's framing first (target, then distance along the preset's line of sight); the
  // command line's --zoom and --target then move that camera.
  if (loaded.cameraTarget || loaded.cameraDistance) {
    Camera camera = renderer.camera();
    glm::vec3 sight = camera.eye - camera.target;
    if (loaded.cameraTarget) camera.target = *loaded.cameraTarget;
    if (loaded.cameraDistance) sight = glm::normalize(sight) * *loaded.cameraDistance;
    camera.eye = camera.target + sight;
    camera.nearPlane = std::max(0.005f, glm::length(sight) * 0.3f);
    renderer.set_camera(camera);
  }
  if (job.zoom != 1.0f || job.haveTarget) {
    Camera camera = renderer.camera();
    const glm::vec3 offset = (camera.eye - camera.target) / job.zoom;
    if (job.haveTarget) camera.target = glm::vec3(job.target[0], job.target[1], job.target[2]);
    camera.eye = camera.target + offset;
    camera.nearPlane = std::max(0.005f, glm::length(offset) * 0.3f);
    renderer.set_camera(camera);
  }

  RealizerOptions options;
  options.characterId = character->name;
  options.seed = job.seed;
  options.clipDirectories = job.clipDirectories;
  options.expressionDirectories = job.expressionDirectories;
  // What the character cannot show is named once per block (warningFeedback).
  if (auto mapping = default_au_mapping(*character, nullptr))
    options.capabilities = character_capabilities(*character, *mapping);
  Realizer realizer(options);
  if (!bml.empty()) realizer.perform(bml, 1, 0.0);
  auto report_feedback = [&] {
    // Warnings matter to whoever wrote the BML; progress feedback does not here.
    for (const auto& ev : realizer.take_feedback())
      if (!job.quiet && std::holds_alternative<bml::Warning>(ev.feedback))
        std::fprintf(stderr, "vagus-render: %s\n", to_xml(ev.feedback).c_str());
  };
  report_feedback();

  SidecarInfo info;
  info.renderer = renderer.info();
  info.width = renderer.width();
  info.height = renderer.height();
  info.source = job.bmlFile;
  info.characterSource = renderer.character().source;
  info.camera = renderer.camera();
  info.view = job.zoom != 1.0f || job.haveTarget
                  ? std::string("custom")
                  : std::string(kCameraViewNames[static_cast<std::size_t>(desc.view)]);
  info.light = desc.light;
  info.skin = desc.skin;
  info.hair = desc.hair;
  const double dt = 1.0 / job.frameRate;

  auto state_at = [&](double t) {
    realizer.step(t);
    report_feedback();
    FaceState s = realizer.state();
    s.seed = job.seed;
    if (s.character.empty()) s.character = character->name;
    apply_overrides(job, s);
    return s;
  };

  std::string error;
  std::unique_ptr<ChannelWriter> channels;
  if (!job.channels.empty()) {
    channels = std::make_unique<ChannelWriter>();
    if (!channels->open(job.channels, &error)) {
      std::fprintf(stderr, "vagus-render: %s\n", error.c_str());
      return 1;
    }
  }
  auto finish_channels = [&] {
    if (channels && !channels->close(&error)) {
      std::fprintf(stderr, "vagus-render: %s\n", error.c_str());
      return false;
    }
    return true;
  };
  if (still) {
    // Step at the frame rate up to t so the still equals that frame of the sequence.
    const double t = std::max(job.stillTime, 0.0);
    const auto frames = static_cast<std::uint64_t>(std::floor(t / dt + 1e-9));
    for (std::uint64_t k = 0; k < frames; ++k) realizer.step(static_cast<double>(k) * dt);
    const FaceState s = state_at(t);
    if (channels) channels->add(s);
    const Image frame = renderer.draw(s);
    const bool ok = jpeg ? write_jpeg(job.output, frame, kDefaultJpegQuality, &error)
                         : write_png(job.output, frame, &error);
    if (!ok) {
      std::fprintf(stderr, "vagus-render: %s\n", error.c_str());
      return 1;
    }
    if (job.sidecar) {
      info.imageFile = fs::path(job.output).filename().string();
      if (!write_sidecar(fs::path(job.output).replace_extension(".json"), make_sidecar(s, info),
                         &error)) {
        std::fprintf(stderr, "vagus-render: %s\n", error.c_str());
        return 1;
      }
    }
    if (!finish_channels()) return 1;
    if (!job.quiet) std::fprintf(stderr, "vagus-render: wrote %s (t = %.3f s)\n", job.output.c_str(), t);
    return 0;
  }

  // MP4: frame k shows time k / fps; the speech the realizer lists at each step becomes the
  // audio track (cut where speech was interrupted), muxed when the video is complete.
  media::VideoWriter videoOut;
  media::AudioTrack audioTrack;
  if (video) {
    media::VideoOptions vo;
    vo.width = renderer.width();
    vo.height = renderer.height();
    vo.fps = job.frameRate;
    vo.crf = job.crf;
    vo.timeOrigin = 0.0;
    if (Status opened = videoOut.open(job.output, vo); !opened.ok()) {
      std::fprintf(stderr, "vagus-render: %s\n", opened.message().c_str());
      return 1;
    }
  }
  nlohmann::json timeline = nlohmann::json::array();
  FaceState last;
  std::uint64_t frameIndex = 0;
  double idleSince = -1.0;
  for (;; ++frameIndex) {
    const double t = static_cast<double>(frameIndex) * dt;
    // Frames at 0, 1/fps, ... before the duration: S seconds give S * fps frames.
    if (job.duration > 0.0 && t > job.duration - 1e-9) break;
    if (t > kMaxDuration) break;
    last = state_at(t);
    if (video && job.audio) audioTrack.observe(t, realizer.speech_audio());
    if (job.duration <= 0.0) {
      const bool idle = realizer.active_blocks() == 0 &&
                        realizer.next_event_time() == std::numeric_limits<double>::infinity();
      if (idle && idleSince < 0.0) idleSince = t;
      if (!idle) idleSince = -1.0;
      if (idleSince >= 0.0 && t - idleSince > kDefaultTail) break;
    }
    if (channels) channels->add(last);
    const Image frame = renderer.draw(last);
    if (video) {
      if (!videoOut.add_frame(frame.rgba.data(), frame.rgba.size(), t)) {
        const media::VideoResult failed = videoOut.finish();
        std::fprintf(stderr, "vagus-render: writing to ffmpeg failed: %s\n", failed.error.c_str());
        return 1;
      }
    } else {
      const std::string file = frame_path(job.output, frameIndex);
      if (!write_png(file, frame, &error, 3)) {
        std::fprintf(stderr, "vagus-render: %s\n", error.c_str());
        return 1;
      }
    }
    if (job.sidecar) timeline.push_back(timeline_entry(frameIndex, last));
  }
  if (video) {
    const double end = static_cast<double>(frameIndex) * dt;
    if (job.audio && !audioTrack.empty()) {
      const int rate = audioTrack.sample_rate();
      videoOut.set_audio(audioTrack.mix(0.0, end, rate), rate);
    }
    const media::VideoResult written = videoOut.finish(end);
    if (!written.ok) {
      std::fprintf(stderr, "vagus-render: %s\n", written.error.c_str());
      return 1;
    }
  }
  if (job.sidecar) {
    info.imageFile = fs::path(job.output).filename().string();
    info.frameRate = job.frameRate;
    info.frames = frameIndex;
    nlohmann::json j = make_sidecar(last, info);
    j["timeline"] = std::move(timeline);
    // video.mp4 -> video.json; frames_%05d.png -> frames_00000.sequence.json
    const fs::path file =
        video ? fs::path(job.output).replace_extension(".json")
              : fs::path(fs::path(frame_path(job.output, 0)).replace_extension("").string() +
                         ".sequence.json");
    if (!write_sidecar(file, j, &error)) {
      std::fprintf(stderr, "vagus-render: %s\n", error.c_str());
      return 1;
    }
  }
  if (!finish_channels()) return 1;
  if (!job.quiet)
    std::fprintf(stderr, "vagus-render: wrote %llu frames to %s\n",
                 static_cast<unsigned long long>(frameIndex), job.output.c_str());
  return 0;
}

}  // namespace vagus::render_tool
