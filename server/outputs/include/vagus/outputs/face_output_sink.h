// FaceOutputSink: every realized state to other engines' faces (LiveLink Face, VMC), off the
// clock thread. docs/OUTPUTS.md has the packets, the queue and the counters.
//
//   std::vector<std::unique_ptr<vagus::outputs::FaceOutput>> outs;
//   outs.push_back(std::make_unique<vagus::outputs::LiveLinkOutput>(...));
//   auto sink = std::make_shared<vagus::outputs::FaceOutputSink>(std::move(outs));
//   daemon.add_tick_sink(sink);          // tick() copies the state into a bounded queue
//   auto s = sink->stats();              // any thread: sent, dropped, send errors
//
// The clock thread only copies: a worker thread maps each state through FaceChannelMapper,
// encodes and sends, so a slow or absent receiver never delays feedback. When the worker
// falls behind by kFaceOutputQueueFrames, the oldest frame goes and is counted.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "vagus/face_channels.h"
#include "vagus/server/daemon.h"

namespace vagus::outputs {

// Frames waiting for the worker: half a second at 60 Hz. A receiver that stalls the worker
// longer than that loses the oldest frames, which are stale anyway for a live face.
inline constexpr std::size_t kFaceOutputQueueFrames = 32;
// Slack when an output sends below the tick rate, so that 2/60 s after 0 counts as 1/30 s.
inline constexpr double kFaceOutputRateSlack = 1e-6;  // seconds

// One destination: an encoder and its socket. Called on the worker thread only.
class FaceOutput {
 public:
  virtual ~FaceOutput() = default;
  virtual std::string name() const = 0;         // "livelink", "vmc": its key in /status
  virtual std::string destination() const = 0;  // "HOST:PORT"
  // At most this many frames a second; 0: every tick.
  virtual double fps() const { return 0.0; }
  // Encodes and sends one frame. false: the send failed (counted, the next frame is tried).
  virtual bool send(double time, const FaceChannels& channels) = 0;
};

struct FaceOutputStats {
  std::string name, destination;
  std::uint64_t sent = 0;        // packets handed to the socket
  std::uint64_t sendErrors = 0;  // sends that failed or threw
};

struct FaceOutputSinkStats {
  std::uint64_t frames = 0;   // states taken from the clock thread
  std::uint64_t dropped = 0;  // the oldest, when the queue was full
  std::uint64_t errors = 0;   // mapping failures (exceptions) on the worker
  std::vector<FaceOutputStats> outputs;
};

class FaceOutputSink : public server::TickSink {
 public:
  explicit FaceOutputSink(std::vector<std::unique_ptr<FaceOutput>> outputs,
                          std::size_t queueFrames = kFaceOutputQueueFrames);
  ~FaceOutputSink() override;
  FaceOutputSink(const FaceOutputSink&) = delete;
  FaceOutputSink& operator=(const FaceOutputSink&) = delete;

  void start() override;
  void tick(double time, const FaceState& state) override;
  // Sends what is queued (at most queueFrames), then ends the worker.
  void stop() override;
  std::string status() const override;

  FaceOutputSinkStats stats() const;
  // The mapper's complaint when the ARKit mapping could not be read, else "".
  const std::string& mapping_error() const { return mapper_.error(); }

 private:
  struct Frame {
    double time = 0.0;
    FaceState state;
  };
  struct Counters {
    std::atomic<std::uint64_t> sent{0}, sendErrors{0};
    double last = -1e300;  // worker only
  };
  void worker();
  void send_all(const Frame& frame);

  FaceChannelMapper mapper_;
  std::vector<std::unique_ptr<FaceOutput>> outputs_;
  std::vector<std::unique_ptr<Counters>> counters_;
  std::size_t queueFrames_;

  mutable std::mutex m_;
  std::condition_variable cv_;
  std::deque<Frame> queue_;
  bool stopping_ = false;
  std::thread thread_;
  std::atomic<std::uint64_t> frames_{0}, dropped_{0}, errors_{0};
};

}  // namespace vagus::outputs
