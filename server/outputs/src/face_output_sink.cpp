#include "vagus/outputs/face_output_sink.h"

#include <cstdio>
#include <exception>
#include <utility>

namespace vagus::outputs {

FaceOutputSink::FaceOutputSink(std::vector<std::unique_ptr<FaceOutput>> outputs,
                               std::size_t queueFrames)
    : outputs_(std::move(outputs)), queueFrames_(queueFrames > 0 ? queueFrames : 1) {
  for (std::size_t i = 0; i < outputs_.size(); ++i)
    counters_.push_back(std::make_unique<Counters>());
}

FaceOutputSink::~FaceOutputSink() { stop(); }

void FaceOutputSink::start() {
  if (thread_.joinable()) return;
  {
    std::lock_guard lock(m_);
    stopping_ = false;
  }
  thread_ = std::thread([this] { worker(); });
}

void FaceOutputSink::tick(double time, const FaceState& state) {
  // Not the sweat/tear map: it is no channel (docs/OUTPUTS.md), and copying it would cost
  // the clock thread a whole texture per tick.
  Frame f{time, without_map_pixels(state)};
  std::lock_guard lock(m_);
  if (queue_.size() >= queueFrames_) {
    queue_.pop_front();
    ++dropped_;
  }
  queue_.push_back(std::move(f));
  ++frames_;
  cv_.notify_one();
}

void FaceOutputSink::stop() {
  {
    std::lock_guard lock(m_);
    stopping_ = true;
  }
  cv_.notify_one();
  if (thread_.joinable()) thread_.join();
}

void FaceOutputSink::worker() {
  for (;;) {
    Frame f;
    {
      std::unique_lock lock(m_);
      cv_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping, and everything queued has gone out
      f = std::move(queue_.front());
      queue_.pop_front();
    }
    // No thread may die on a frame: a failure is counted and the next frame is tried.
    try {
      send_all(f);
    } catch (const std::exception& e) {
      if (errors_++ == 0) std::fprintf(stderr, "vagusd: face output failed: %s\n", e.what());
    } catch (...) {
      ++errors_;
    }
  }
}

void FaceOutputSink::send_all(const Frame& frame) {
  const FaceChannels channels = mapper_.map(frame.state);
  for (std::size_t i = 0; i < outputs_.size(); ++i) {
    FaceOutput& out = *outputs_[i];
    Counters& c = *counters_[i];
    const double fps = out.fps();
    if (fps > 0 && frame.time >= c.last && frame.time - c.last < 1.0 / fps - kFaceOutputRateSlack)
      continue;
    c.last = frame.time;
    bool ok = false;
    try {
      ok = out.send(frame.time, channels);
    } catch (const std::exception& e) {
      if (c.sendErrors == 0)
        std::fprintf(stderr, "vagusd: %s output failed: %s\n", out.name().c_str(), e.what());
    } catch (...) {
    }
    ++(ok ? c.sent : c.sendErrors);
  }
}

FaceOutputSinkStats FaceOutputSink::stats() const {
  FaceOutputSinkStats s;
  s.frames = frames_;
  s.dropped = dropped_;
  s.errors = errors_;
  for (std::size_t i = 0; i < outputs_.size(); ++i)
    s.outputs.push_back({outputs_[i]->name(), outputs_[i]->destination(), counters_[i]->sent,
                         counters_[i]->sendErrors});
  return s;
}

std::string FaceOutputSink::status() const {
  const FaceOutputSinkStats s = stats();
  std::string out = " faceFrames=" + std::to_string(s.frames) +
                    " faceFramesDropped=" + std::to_string(s.dropped);
  for (const auto& o : s.outputs)
    out += " " + o.name + "Sent=" + std::to_string(o.sent) + " " + o.name +
           "SendErrors=" + std::to_string(o.sendErrors);
  return out;
}

}  // namespace vagus::outputs
