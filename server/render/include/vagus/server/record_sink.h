// RecordSink: vagusd's recorder, a TickSink that writes the live frames and the speech audio
// into an MP4 (vagus/media/video_writer.h).
//
//   vagus::server::RecordOptions ro;                       // out/, 30 fps, audio on
//   auto recorder = std::make_shared<vagus::server::RecordSink>(ro);
//   render->set_frame_listener([recorder](const std::shared_ptr<const vagus::Image>& f,
//                                         double t) {
//     recorder->on_frame(f, t);                            // render thread, no copy
//   });
//   daemon.add_tick_sink(recorder);
//   ...   <?vagus record start take.mp4?>  ...  <?vagus record stop?>
//
// Instructions:
//   <?vagus record start PATH?>  begins a recording at the clock time it is read; answered
//       `<?vagus record start WRITTEN?>` (paths confined under outputDir by
//       vagus/server/output_path.h, missing folders created, the path must end in .mp4)
//       once ffmpeg runs, or one warningFeedback naming the rule the path broke.
//   <?vagus record stop?>  ends it at the clock time it is read, when asked by the client
//       that started it (vagus/server/take_owner.h); answered once the file is
//       final with `<?vagus record stop frames=N duration=S dropped=D WRITTEN?>` (D: frames
//       lost because the encoder queue was full), or one warningFeedback.
// One recording at a time. stop() (shutdown, SIGTERM) ends an open recording at the time
// shutdown began and waits until the file is final, so it plays.
//
// Frames come from the renderer with the realizer time of the state drawn and are placed by
// that time at a constant frame rate (VideoWriter); the audio is the speech the realizer
// listed while the recording ran (AudioTrack), cut where it was interrupted, and ends with the
// video. Nothing here blocks the clock thread or the render thread: on_frame() puts the shared
// frame (a pointer, not the pixels) into a bounded queue (full: the frame is dropped and
// counted, its slot repeats the frame before), and an encoder thread feeds ffmpeg from it,
// finishes files and sends the answers.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "vagus/media/audio_track.h"
#include "vagus/media/video_writer.h"
#include "vagus/renderer.h"
#include "vagus/server/daemon.h"
#include "vagus/server/output_path.h"
#include "vagus/server/render_options.h"

namespace vagus::server {

inline constexpr double kDefaultRecordFps = 30.0;
inline constexpr int kDefaultRecordCrf = 20;
// Live encoding shares the machine with rendering: the fastest preset that still compresses
// a face well keeps ffmpeg from falling behind.
inline constexpr const char* kDefaultRecordPreset = "veryfast";
// Frames waiting for the encoder (each width * height * 4 bytes: 1.2 MB at 640x480, held
// until written; the renderer's buffers, shared with the HTTP side, not copies).
inline constexpr std::size_t kDefaultMaxQueuedFrames = 32;
inline constexpr int kRecordEncoderNiceness = 10;  // ffmpeg, relative to vagusd
// A hung live encoder is killed after these (media::VideoOptions): a live-size tail takes
// well under a second, and shutdown must not wait for ever.
inline constexpr double kRecordStallTimeout = 10.0;   // s without ffmpeg reading a frame
inline constexpr double kRecordFinishTimeout = 60.0;  // s for ffmpeg to finish the file

struct RecordOptions {
  std::string outputDir = kDefaultOutputDir;  // where relative recording paths go
  int width = kDefaultRenderWidth, height = kDefaultRenderHeight;  // the renderer's frame size
  double fps = kDefaultRecordFps;    // the file's constant frame rate
  int crf = kDefaultRecordCrf;
  std::string preset = kDefaultRecordPreset;
  bool audio = true;                 // mux the speech audio (AAC); a silent track when none
  std::string recordPath;            // vagusd --record PATH: record from the first tick
  std::size_t maxQueuedFrames = kDefaultMaxQueuedFrames;
  std::string ffmpeg = "ffmpeg";
  // vagusd --allow-foreign-stop: any client may stop a recording, not only the one that
  // started it (vagus/server/take_owner.h).
  bool allowForeignStop = false;
};

// Readable from any thread.
struct RecordStats {
  bool recording = false;
  std::string path;                   // the current or last recording
  std::uint64_t frames = 0;           // in the current (or last) file so far
  std::uint64_t framesDropped = 0;    // queue full, since start
  std::uint64_t recordings = 0;       // files finished
  std::uint64_t failed = 0;           // recordings that could not start or finish
  std::string lastError;
};

class RecordSink : public TickSink {
 public:
  explicit RecordSink(RecordOptions options);
  ~RecordSink() override;
  RecordSink(const RecordSink&) = delete;
  RecordSink& operator=(const RecordSink&) = delete;

  void attach(LineSender send) override;
  void start() override;  // starts the encoder thread (also done by the first instruction)
  void tick(double time, const FaceState& state) override;
  void shutting_down(double time, const FaceState& state) override;
  // Finishes an open recording (at the time shutdown began), waits for the file, joins.
  void stop() override;
  bool instruction(ClientId client, std::string_view owner, std::string_view command, std::string_view argument,
                   double time, const FaceState& state) override;
  // The current recording's owner has disconnected: any client may stop it now.
  void owner_gone(std::string_view owner) override;
  // " recording=0|1 recordFrames=N recordDropped=N"
  std::string status() const override;
  bool wants_speech() const override { return options_.audio; }
  void speech(double time, const std::vector<SpeechAudio>& utterances) override;

  // A rendered frame and the realizer time of the state it shows. Thread-safe (the render
  // thread calls it); returns at once: the shared frame joins the queue (no copy), or is
  // dropped. The frame must not change afterwards (it is const for everyone who holds it).
  void on_frame(std::shared_ptr<const vagus::Image> frame, double time);
  // The same for a frame the caller keeps: copied, only while recording and not dropped.
  void on_frame(const vagus::Image& frame, double time);

  RecordStats stats() const;
  std::filesystem::path resolve_path(std::string_view path) const;
  const RecordOptions& options() const { return options_; }

 private:
  struct Command {
    enum class Kind { Start, Image, Stop } kind = Kind::Image;
    ClientId client = 0;
    bool answer = true;             // false: from the command line or shutdown, logged
    std::uint64_t generation = 0;   // which recording
    std::filesystem::path file;
    std::string asked;
    double time = 0.0;
    std::shared_ptr<const vagus::Image> frame;
    std::shared_ptr<const media::AudioTrack> audio;  // Stop
    std::uint64_t droppedBefore = 0;  // RecordStats::framesDropped when it was queued
  };

  bool ensure_thread();
  // Takes a queue slot for a frame: false (counted when the queue is full) if it is refused.
  bool admit_frame(std::uint64_t& generation);
  void encoder_main();
  // One run of the encoder until quit (true); throws what escapes, with the client waiting.
  bool encoder_loop(std::unique_ptr<OutputDir>& output, ClientId& waiting, bool& answer);
  void begin(ClientId client, std::string_view owner, bool answer, std::string_view asked,
             double time);
  void end(ClientId client, std::string_view asker, bool answer, double time);
  void sync_failure();
  void reply(ClientId client, bool answer, const std::string& line);
  void enqueue(Command command);

  RecordOptions options_;
  LineSender send_;
  std::thread thread_;

  mutable std::mutex m_;
  std::condition_variable cv_;
  std::deque<Command> queue_;
  std::size_t queuedFrames_ = 0;
  bool quit_ = false;
  RecordStats stats_;

  // Render thread reads, clock thread writes: frames are queued only while recording.
  std::atomic<bool> accepting_{false};
  std::atomic<std::uint64_t> acceptGeneration_{0};
  // The encoder marks a recording that could not start.
  std::atomic<std::uint64_t> failedGeneration_{0};
  // The encoder's current Start or Stop: a recording lost to an exception is marked failed.
  std::atomic<std::uint64_t> generation_seen_{0};

  // Clock thread only.
  bool active_ = false;
  std::uint64_t generation_ = 0;
  bool pendingCommandLine_ = false;
  std::string owner_;  // who started the current recording ("" for --record)
  bool shutdownSeen_ = false;
  double shutdownTime_ = 0.0;
  double lastTime_ = 0.0;
  media::AudioTrack track_;
};

}  // namespace vagus::server
