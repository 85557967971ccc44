// RenderSink: vagusd's live renderer, a TickSink that draws the realizer's FaceState.
//
//   auto character = std::make_shared<const vagus::Character>(vagus::load_default_character(&log));
//   auto sink = std::make_shared<vagus::server::RenderSink>(options, character);
//   daemon.add_tick_sink(sink);      // start() creates the renderer and warms it
//   ...                              // <?vagus still out.png?> from any client
//   sink->stats().framesDrawn;
//
// Rendering never delays feedback. The renderer lives on its own thread (a GL context is
// bound to the thread that made it), started at a lower scheduling priority so that the
// clock and I/O threads win a busy core; its llvmpipe worker threads inherit it. The clock
// thread's tick() (and between_ticks(), at an event between two ticks: a block's start, an
// attack's peak) only compares the FaceState with the look of the frame drawn last and, when
// it differs, copies it into a one-slot mailbox, replacing an undrawn one (a tick does). The
// render thread draws it at once, unless the last frame began less than 1/fps ago (then at
// that moment): a change after a still spell is drawn without waiting for a frame slot, and
// a face that looks the same (fixational drift too small to show aside) is not redrawn but its
// last frame is sent again twice a second. A change that
// waits while the last frame is still being drawn replaces the undrawn state, never queues
// (the frame slots it missed are counted as dropped), and the latest frame always shows the
// latest state, also in virtual time. Stills are queued (bounded) ahead of live frames and
// draw the exact state of the moment they were asked for, so the same BML, seed and clock
// give the same still whatever the machine's load.
//
// Stills: `<?vagus still PATH?>` writes PATH (a .png, confined under outputDir by
// vagus/server/output_path.h, missing folders created) and its JSON sidecar (PATH with .json,
// vagus/sidecar.h), each atomically, then answers `<?vagus still PATH?>` with the path
// written, or a warningFeedback line saying why not (for a refused path, the rule it broke).
// Nothing a client sends ends the render thread: an exception is logged and answered.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>

#include "vagus/character.h"
#include "vagus/face_state.h"
#include "vagus/renderer.h"
#include "vagus/server/daemon.h"
#include "vagus/server/output_path.h"
#include "vagus/server/render_options.h"

namespace vagus::server {

// Readable from any thread.
struct RenderStats {
  bool ready = false;           // the renderer was created and warmed
  std::string error;            // why it was not, when it was not
  std::uint64_t framesDrawn = 0;   // live frames (stills not counted)
  std::uint64_t framesDropped = 0; // frame slots a change missed: the last was still drawing
  std::uint64_t framesResent = 0;  // an unchanged face's last frame sent again, not redrawn
  std::uint64_t stillsWritten = 0;
  std::uint64_t stillsFailed = 0;  // refused or failed to write
  double fps = 0.0;             // live frames per second over the last second or so
  double lastDrawMs = 0.0;      // draw and read-back of the latest live frame
  std::string character;        // Character::name
  std::string device;           // RendererInfo::device
  double startupSeconds = 0.0;  // create_renderer, warm-up included
};

class RenderSink : public TickSink {
 public:
  RenderSink(LiveRenderOptions options, std::shared_ptr<const Character> character);
  ~RenderSink() override;
  RenderSink(const RenderSink&) = delete;
  RenderSink& operator=(const RenderSink&) = delete;

  // Starts the render thread and waits until the renderer is created and warmed (or failed:
  // then the daemon runs on without pictures, stills are refused, and the error says why).
  // Ok, or that error. Called by start() if not called before; vagusd calls it before it
  // announces its port, so that a client never waits for the warm-up.
  Status open();

  // Called on the render thread with every live frame, right after it is drawn (a video or
  // MJPEG publisher, a recorder), and again with the last one while the face stays the same. Set before open(); it must be quick, as it holds up the
  // next frame, never the feedback. `time` is the realizer clock of the state drawn. The
  // frame is the renderer's own, moved (not copied) into one immutable shared buffer: keep
  // the pointer to hold on to it, everyone shares the same pixels.
  using FrameListener =
      std::function<void(const std::shared_ptr<const vagus::Image>& frame, double time)>;
  void set_frame_listener(FrameListener listener) { listener_ = std::move(listener); }

  void attach(LineSender send) override;
  void start() override;  // open()
  void tick(double time, const FaceState& state) override;
  // An event's state is offered like a tick's, unless a change is already waiting to be drawn
  // (the next tick replaces that one): at most one copy per frame, however many events.
  void between_ticks(double time, const FaceState& state) override;
  void shutting_down(double time, const FaceState& state) override;
  // Writes the still-on-exit, finishes every queued still (answering each), joins the thread.
  void stop() override;
  bool instruction(ClientId client, std::string_view owner, std::string_view command, std::string_view argument,
                   double time, const FaceState& state) override;
  // " renderFps=.. framesDrawn=.. framesDropped=.. stills=.. character=.."
  std::string status() const override;

  RenderStats stats() const;
  // The latest live frame, shared (null before the first one).
  std::shared_ptr<const vagus::Image> latest_frame() const;
  // Where a still path given by a client ends up: relative ones under outputDir.
  std::filesystem::path resolve_still_path(std::string_view path) const;
  const LiveRenderOptions& options() const { return options_; }

 private:
  struct Still {
    ClientId client = 0;
    bool answer = true;           // false: still-on-exit, logged instead
    std::filesystem::path file;
    std::string asked;            // the path as the client wrote it
    double time = 0.0;
    FaceState state;
  };

  // tick() and between_ticks(): a state that looks unlike the frame drawn last into the
  // mailbox; `replace`: also over one waiting there.
  void offer(double time, const FaceState& state, bool replace);
  void render_main();
  void apply_framing(Renderer& renderer) const;
  void render_loop(Renderer* renderer, const std::string& renderError);
  void write_still(Renderer& renderer, const Still& still);
  void answer(const Still& still, const std::string& line);

  LiveRenderOptions options_;
  std::shared_ptr<const Character> character_;
  LineSender send_;
  FrameListener listener_;
  std::thread thread_;
  std::unique_ptr<OutputDir> output_;  // render thread: opened once, before the first still

  mutable std::mutex m_;
  std::condition_variable cv_;
  bool started_ = false, quit_ = false;
  std::optional<FaceState> mailbox_;  // the newest state that looks unlike shown_
  std::optional<FaceState> shown_;    // the look of the frame drawn last (no map pixels)
  std::chrono::steady_clock::time_point changedSince_{};  // the mailbox filled
  double latestTime_ = 0.0;           // the clock of the latest tick, changed or not
  std::deque<Still> stills_;
  RenderStats stats_;
  std::shared_ptr<const vagus::Image> latest_;
  mutable std::deque<std::chrono::steady_clock::time_point> recent_;  // live frames of the last second

};

}  // namespace vagus::server
