#include "vagus/server/render_sink.h"

#include "instruction_text.h"

#include <pthread.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <system_error>
#include <utility>

#include "vagus/feedback.h"
#include "vagus/image_io.h"
#include "vagus/sidecar.h"

namespace vagus::server {
namespace {

using Clock = std::chrono::steady_clock;

// The render thread's nice value relative to the daemon: the clock and I/O threads, which
// carry feedback, win a contested core; llvmpipe's workers inherit it from their creator.
constexpr int kRenderThreadNiceness = 10;
// The window backend's events are polled at least this often while nothing is drawn.
constexpr auto kWindowPoll = std::chrono::milliseconds(50);
// An unchanged face is not redrawn; its last frame is sent again this often.
constexpr auto kUnchangedResend = std::chrono::milliseconds(500);

// Fixational drift turns the eyes (and the lids with them) by about 0.0003 rad every tick,
// which no frame can show: the iris moves about 0.08 px at 1280x720 for kUnseenEyeTurn. Drift adds up
// against the frame drawn last, so the eyes are redrawn once it would show.
constexpr float kUnseenEyeTurn = 0.003f;  // radians, and lid closure (0..1)

// Every field of a FaceState that the pixels depend on: not its clock, seed or blink count;
// the sweat/tear map by its size and revision (bumped whenever its content changes).
bool same_look(const FaceState& a, const FaceState& b) {
  auto near = [](float x, float y) { return std::fabs(x - y) < kUnseenEyeTurn; };
  auto eye = [&](const EyeState& x, const EyeState& y) {
    return near(x.yaw, y.yaw) && near(x.pitch, y.pitch) && near(x.lidClosure, y.lidClosure);
  };
  const Effectors& e = a.effectors;
  const Effectors& f = b.effectors;
  return a.actionUnits.left == b.actionUnits.left &&
         a.actionUnits.right == b.actionUnits.right && a.sympathetic == b.sympathetic &&
         a.parasympathetic == b.parasympathetic && e.skinTone == f.skinTone &&
         e.pupil == f.pupil && e.scleraRedness == f.scleraRedness && e.sweat == f.sweat &&
         e.tearLine == f.tearLine && a.pupilDiameterMm == b.pupilDiameterMm &&
         a.luminance == b.luminance && eye(a.leftEye, b.leftEye) &&
         eye(a.rightEye, b.rightEye) && a.gazeTarget.x == b.gazeTarget.x &&
         a.gazeTarget.y == b.gazeTarget.y && a.gazeTarget.z == b.gazeTarget.z &&
         a.head.yaw == b.head.yaw && a.head.pitch == b.head.pitch &&
         a.head.roll == b.head.roll && a.identity == b.identity &&
         a.sweatTear.width == b.sweatTear.width && a.sweatTear.height == b.sweatTear.height &&
         a.sweatTear.revision == b.sweatTear.revision && a.character == b.character;
}
// A field added to FaceState must be weighed in same_look() above and copied by
// without_map_pixels() (face_state.h).
#if defined(__x86_64__) && defined(__GLIBCXX__)
static_assert(sizeof(FaceState) == 1008, "compare the new FaceState field in same_look()");
#endif


void log(const std::string& line) { std::fprintf(stderr, "vagusd: %s\n", line.c_str()); }

using detail::warning;

bool has_png_extension(const std::filesystem::path& file) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".png";
}

std::string status_word(std::string text) {
  for (char& c : text)
    if (std::isspace(static_cast<unsigned char>(c)) || c == '?' || c == '>') c = '_';
  return text.empty() ? "none" : text;
}

}  // namespace

RenderSink::RenderSink(LiveRenderOptions options, std::shared_ptr<const Character> character)
    : options_(std::move(options)), character_(std::move(character)) {
  stats_.character = character_ ? character_->name : "";
}

RenderSink::~RenderSink() {
  if (thread_.joinable()) {
    {
      std::lock_guard lock(m_);
      quit_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
}

void RenderSink::attach(LineSender send) { send_ = std::move(send); }

void RenderSink::start() { static_cast<void>(open()); }  // open() logs a failure itself

Status RenderSink::open() {
  if (thread_.joinable()) {
    std::lock_guard lock(m_);
    return stats_.error.empty() ? Status() : Status::failure(stats_.error);
  }
  thread_ = std::thread([this] { render_main(); });
  std::unique_lock lock(m_);
  cv_.wait(lock, [this] { return started_; });
  if (stats_.ready) {
    log("rendering '" + stats_.character + "' at " + std::to_string(options_.width) + "x" +
        std::to_string(options_.height) + ", " + std::to_string(options_.fps) + " fps on " +
        stats_.device + " (" + std::to_string(stats_.startupSeconds) + " s to start)");
  } else {
    log("rendering is off: " + stats_.error);
  }
  return stats_.error.empty() ? Status() : Status::failure(stats_.error);
}

// A character pack's framing over the preset camera (as vagus-render applies it).
void RenderSink::apply_framing(Renderer& renderer) const {
  if (!options_.haveCameraTarget && options_.cameraDistance <= 0.0f) return;
  Camera camera = renderer.camera();
  glm::vec3 sight = camera.eye - camera.target;
  if (options_.haveCameraTarget)
    camera.target = glm::vec3(options_.cameraTarget[0], options_.cameraTarget[1], options_.cameraTarget[2]);
  if (options_.cameraDistance > 0.0f) sight = glm::normalize(sight) * options_.cameraDistance;
  camera.eye = camera.target + sight;
  camera.nearPlane = std::max(0.005f, glm::length(sight) * 0.3f);
  renderer.set_camera(camera);
}

void RenderSink::render_main() {
  ::pthread_setname_np(::pthread_self(), "vagus-renderer");
  // Per-thread on Linux: only this thread (and the GL threads it creates) is lowered.
  ::setpriority(PRIO_PROCESS, static_cast<id_t>(::syscall(SYS_gettid)), kRenderThreadNiceness);

  RendererDesc desc;
  desc.backend = options_.window ? Backend::Window : Backend::Offscreen;
  desc.width = options_.width;
  desc.height = options_.height;
  parse_hair_style(options_.hair, desc.hair.style);
  desc.hair.shells = options_.hairShells;
  parse_light_preset(options_.light, desc.light.preset);
  desc.windowTitle = "Vagus - " + (character_ ? character_->name : std::string("no character"));
  CreateResult made;
  if (character_) {
    try {
      made = create_renderer(desc, character_);
    } catch (const std::exception& e) {
      made.error = std::string("cannot create the renderer: ") + e.what();
    }
  } else {
    made.error = "no character";
  }
  {
    std::lock_guard lock(m_);
    started_ = true;
    stats_.ready = made.renderer != nullptr;
    stats_.error = made.error;
    if (made.renderer) {
      apply_framing(*made.renderer);
      RendererInfo info = made.renderer->info();
      stats_.device = info.device;
      stats_.startupSeconds = info.startupSeconds;
    }
  }
  cv_.notify_all();
  output_ = std::make_unique<OutputDir>(options_.outputDir);
  if (!output_->error().empty()) log("stills cannot be written: " + output_->error());
  while (true) {
    try {
      render_loop(made.renderer.get(), made.error);
      break;
    } catch (const std::exception& e) {
      // Stills and frames catch their own; this is the loop itself (out of memory).
      log(std::string("render thread: ") + e.what() + " (rendering goes on)");
    }
  }
  made.renderer.reset();  // the GL context goes with the thread that made it
}

void RenderSink::render_loop(Renderer* renderer, const std::string& renderError) {
  bool windowClosed = false;

  // Live frames are drawn when the face changes: tick() fills the mailbox only with a state
  // that looks different from the one last taken, and the render thread draws it at once,
  // unless the last frame began less than 1/fps ago (the cap: then at that moment). So a
  // change after a still spell is drawn without waiting for a frame slot, an unchanged face
  // costs no frames at all, and the pipeline is one frame deep: the newest state, drawn
  // next, never a queue behind the frame being drawn.
  const auto interval = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(1.0 / std::max(options_.fps, 1e-3)));
  Clock::time_point lastFrame{};  // when the last live frame began
  Clock::time_point lastSent{};   // ... or was last sent again (not a draw: not capped)
  std::unique_lock lock(m_);
  while (true) {
    const bool live = renderer && !windowClosed;
    auto due = [&] { return mailbox_.has_value() && Clock::now() >= lastFrame + interval; };
    auto resend = [&] {
      return live && latest_ && !mailbox_ && Clock::now() >= lastSent + kUnchangedResend;
    };
    auto work = [&] { return quit_ || !stills_.empty() || due() || resend(); };
    if (!work()) {
      Clock::time_point until = Clock::time_point::max();
      if (mailbox_) until = lastFrame + interval;
      else if (live && latest_) until = lastSent + kUnchangedResend;
      if (renderer && options_.window && !windowClosed)
        until = std::min(until, Clock::now() + kWindowPoll);
      if (until == Clock::time_point::max()) {
        cv_.wait(lock, work);
      } else {
        cv_.wait_until(lock, until, work);
      }
    }
    if (renderer && options_.window && !windowClosed) {
      lock.unlock();
      if (renderer->poll_close()) {
        windowClosed = true;
        log("window closed: live frames stop (stills are still drawn)");
      }
      lock.lock();
    }
    if (!stills_.empty()) {
      // Stills first: a client waits for them; a live frame can always be dropped.
      Still still = std::move(stills_.front());
      stills_.pop_front();
      lock.unlock();
      // Nothing a client asked for may end this thread: it is answered instead.
      try {
        if (renderer) {
          write_still(*renderer, still);
        } else {
          answer(still, warning("still " + still.asked + " not written: rendering is off (" +
                                renderError + ")"));
        }
      } catch (const std::exception& e) {
        log("still " + quote_output_path(still.asked) + ": " + e.what());
        {
          std::lock_guard g(m_);
          ++stats_.stillsFailed;
        }
        answer(still, warning("still " + quote_output_path(still.asked) + " not written: " +
                              e.what()));
      }
      lock.lock();
      continue;
    }
    if (due()) {
      FaceState state = std::move(*mailbox_);
      mailbox_.reset();
      if (!live) continue;
      const auto now = Clock::now();
      // A change that waited past its first allowed moment because the last frame was
      // still drawing missed frames: counted, never queued.
      const auto allowed = std::max(changedSince_, lastFrame + interval);
      if (lastFrame != Clock::time_point{} && now - allowed >= interval)
        stats_.framesDropped += static_cast<std::uint64_t>((now - allowed) / interval);
      lastFrame = lastSent = now;
      // Ticks during the draw compare with what it will show (same_look reads no pixels).
      shown_ = without_map_pixels(state);
      lock.unlock();
      auto t0 = Clock::now();
      std::shared_ptr<const vagus::Image> frame;
      try {
        // The read-back's buffer becomes the one shared frame: moved, never copied.
        frame = std::make_shared<const vagus::Image>(renderer->draw(state));
        if (listener_) listener_(frame, state.time);
      } catch (const std::exception& e) {
        log(std::string("live frame not drawn: ") + e.what());  // the next one may be
        lock.lock();
        shown_.reset();  // nothing shows it: the next tick is drawn
        continue;
      }
      auto t1 = Clock::now();
      lock.lock();
      latest_ = std::move(frame);
      ++stats_.framesDrawn;
      stats_.lastDrawMs = std::chrono::duration<double, std::milli>(t1 - t0).count();
      recent_.push_back(t1);
      while (t1 - recent_.front() > std::chrono::seconds(1)) recent_.pop_front();
      continue;
    }
    if (resend()) {
      // The unchanged face again, not redrawn: a viewer who just came gets a picture, and
      // a recording's time goes on.
      auto frame = latest_;
      const double time = latestTime_;
      lastSent = Clock::now();
      ++stats_.framesResent;
      lock.unlock();
      try {
        if (listener_) listener_(frame, time);
      } catch (const std::exception& e) {
        log(std::string("live frame not sent again: ") + e.what());
      }
      lock.lock();
      continue;
    }
    if (quit_) break;
  }
}

void RenderSink::between_ticks(double time, const FaceState& state) { offer(time, state, false); }

void RenderSink::tick(double time, const FaceState& state) { offer(time, state, true); }

void RenderSink::offer(double time, const FaceState& state, bool replace) {
  if (options_.fps <= 0) return;
  bool changed = false;
  {
    std::lock_guard lock(m_);
    if (!stats_.ready || quit_) return;
    if (!replace && mailbox_) return;
    latestTime_ = time;
    if (shown_ && same_look(state, *shown_)) {
      // Back to (or still at) the face drawn last: nothing new to show.
      mailbox_.reset();
      return;
    }
    // The newest state replaces an undrawn one: the render thread draws the latest and
    // never queues behind itself. About 0.05 ms with ICT-FaceKit's 512x512 sweat/tear map.
    if (!mailbox_) changedSince_ = Clock::now();
    mailbox_ = state;
    changed = true;
  }
  if (changed) cv_.notify_one();
}

std::filesystem::path RenderSink::resolve_still_path(std::string_view path) const {
  std::filesystem::path p(path);
  if (p.is_relative()) p = std::filesystem::path(options_.outputDir) / p;
  return p.lexically_normal();
}

bool RenderSink::instruction(ClientId client, std::string_view /*owner*/, std::string_view command, std::string_view argument,
                             double time, const FaceState& state) {
  if (command != "still") return false;
  auto refuse = [&](const std::string& why) {
    {
      std::lock_guard lock(m_);
      ++stats_.stillsFailed;
    }
    if (send_) send_(client, warning(why, bml::WarningType::ParsingFailure));
    return true;
  };
  while (!argument.empty() && std::isspace(static_cast<unsigned char>(argument.back())))
    argument.remove_suffix(1);
  if (argument.empty()) return refuse("<?vagus still PATH?> needs a path (a .png file)");
  if (Status rule = check_output_path(argument); !rule.ok())
    return refuse("still " + quote_output_path(argument) + " not written: " + rule.message());
  std::filesystem::path file = resolve_still_path(argument);
  if (!has_png_extension(file))
    return refuse("still " + std::string(argument) + " not written: the path must end in .png");
  Still still{client, true, file, std::string(argument), time, state};
  {
    std::lock_guard lock(m_);
    if (started_ && !stats_.ready) {
      ++stats_.stillsFailed;
      if (send_)
        send_(client, warning("still " + still.asked + " not written: rendering is off (" +
                              stats_.error + ")"));
      return true;
    }
    if (stills_.size() >= static_cast<std::size_t>(options_.maxPendingStills)) {
      ++stats_.stillsFailed;
      if (send_)
        send_(client, warning("still " + still.asked + " not written: " +
                              std::to_string(stills_.size()) +
                              " stills already queued (max-pending-stills)"));
      return true;
    }
    stills_.push_back(std::move(still));
  }
  cv_.notify_one();
  return true;
}

void RenderSink::shutting_down(double time, const FaceState& state) {
  if (options_.stillOnExit.empty()) return;
  if (Status rule = check_output_path(options_.stillOnExit); !rule.ok()) {
    log("--still-on-exit " + quote_output_path(options_.stillOnExit) + " not written: " +
        rule.message());
    return;
  }
  Still still{0, false, resolve_still_path(options_.stillOnExit), options_.stillOnExit, time, state};
  if (!has_png_extension(still.file)) {
    log("--still-on-exit " + options_.stillOnExit + " not written: the path must end in .png");
    return;
  }
  {
    std::lock_guard lock(m_);
    stills_.push_back(std::move(still));  // not bounded: one, from the command line
  }
  cv_.notify_one();
}

void RenderSink::stop() {
  if (!thread_.joinable()) return;
  {
    std::lock_guard lock(m_);
    quit_ = true;
    mailbox_.reset();
  }
  cv_.notify_all();
  thread_.join();  // every queued still is written and answered first
}

void RenderSink::answer(const Still& still, const std::string& line) {
  if (still.answer) {
    if (send_) send_(still.client, line);
  } else {
    log(line);
  }
}

namespace {
// The sidecar of a still: its path with .json for .png.
std::string sidecar_path(const std::string& asked) {
  return asked.substr(0, asked.size() - std::string_view(".png").size()) + ".json";
}
}  // namespace

void RenderSink::write_still(Renderer& renderer, const Still& still) {
  vagus::Image frame = renderer.draw(still.state);
  std::string error;
  const std::vector<std::uint8_t> png = encode_png(frame, &error);
  bool ok = !png.empty();
  if (ok) {
    const std::string_view bytes(reinterpret_cast<const char*>(png.data()), png.size());
    error = output_->write_file(still.asked, bytes).message();
    ok = error.empty();
  }
  if (ok) {
    SidecarInfo info;
    info.renderer = renderer.info();
    info.characterSource = renderer.character().source;
    info.width = frame.width;
    info.height = frame.height;
    info.imageFile = still.file.filename().string();
    info.frameRate = 0.0;
    info.frames = 1;
    info.source = still.answer ? "vagusd <?vagus still?> at t=" + std::to_string(still.time)
                               : "vagusd --still-on-exit at t=" + std::to_string(still.time);
    info.camera = renderer.camera();
    info.view = kCameraViewNames[0];
    HairDesc hair;
    parse_hair_style(options_.hair, hair.style);
    hair.shells = options_.hairShells;
    info.hair = hair;
    parse_light_preset(options_.light, info.light.preset);
    error = output_->write_file(sidecar_path(still.asked),
                                sidecar_text(make_sidecar(still.state, info)))
                .message();
    ok = error.empty();
  }
  {
    std::lock_guard lock(m_);
    ++(ok ? stats_.stillsWritten : stats_.stillsFailed);
  }
  if (ok) {
    answer(still, "<?vagus still " + still.file.string() + "?>");
  } else {
    answer(still, warning("still " + still.asked + " not written: " + error));
  }
}

RenderStats RenderSink::stats() const {
  std::lock_guard lock(m_);
  RenderStats s = stats_;
  const auto now = Clock::now();
  while (!recent_.empty() && now - recent_.front() > std::chrono::seconds(1)) recent_.pop_front();
  s.fps = static_cast<double>(recent_.size());
  return s;
}

std::string RenderSink::status() const {
  RenderStats s = stats();
  char fps[32];
  std::snprintf(fps, sizeof fps, "%.1f", s.fps);
  return std::string(" renderFps=") + fps + " framesDrawn=" + std::to_string(s.framesDrawn) +
         " framesDropped=" + std::to_string(s.framesDropped) +
         " stills=" + std::to_string(s.stillsWritten) +
         " renderSize=" + std::to_string(options_.width) + "x" + std::to_string(options_.height) +
         " character=" + status_word(s.character);
}

std::shared_ptr<const vagus::Image> RenderSink::latest_frame() const {
  std::lock_guard lock(m_);
  return latest_;
}

}  // namespace vagus::server
