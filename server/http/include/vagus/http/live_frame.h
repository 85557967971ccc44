// The live frame's way from the renderer to the HTTP side without a copy: the renderer's
// vagus::Image is moved once into a std::shared_ptr<const vagus::Image> (RenderSink does it
// right after the read-back), and an HttpFrame made from it shares that Image's pixels (an
// aliasing shared_ptr: the Image lives as long as any viewer queue, encoder or slot holds it).
//
//   vagus::http::LatestFrame latest;                         // GET /frame.* reads it
//   hooks.latest_frame = [&] { return latest.get(); };
//   sink->set_frame_listener([&](const std::shared_ptr<const vagus::Image>& f, double t) {
//     auto frame = vagus::http::share_frame(f, t);
//     http.publish(*frame);
//     latest.set(std::move(frame));
//   });
#pragma once

#include <memory>
#include <mutex>

#include "vagus/http/http_server.h"
#include "vagus/image.h"

namespace vagus::http {

// An HttpFrame on the Image's own pixels (no copy); null for a null frame.
inline std::shared_ptr<const HttpFrame> share_frame(
    const std::shared_ptr<const vagus::Image>& frame, double time) {
  if (!frame) return nullptr;
  auto out = std::make_shared<HttpFrame>();
  out->width = frame->width;
  out->height = frame->height;
  out->rgba = std::shared_ptr<const std::vector<std::uint8_t>>(frame, &frame->rgba);
  out->sequence = frame->sequence;
  out->time = time;
  return out;
}

// The newest frame, written by the render thread and read by the I/O thread (GET /frame.*):
// a pointer swap under a lock, never the pixels.
class LatestFrame {
 public:
  void set(std::shared_ptr<const HttpFrame> frame) {
    std::lock_guard lock(m_);
    frame_.swap(frame);
    // The frame replaced here is released after the lock, outside the I/O thread's way.
  }
  std::shared_ptr<const HttpFrame> get() const {
    std::lock_guard lock(m_);
    return frame_;
  }

 private:
  mutable std::mutex m_;
  std::shared_ptr<const HttpFrame> frame_;
};

}  // namespace vagus::http
