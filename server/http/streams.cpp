// Frames and audio out, on the I/O thread: stills (/frame.jpg, /frame.png), the MJPEG, raw
// frame and audio streams, and the viewers' queues, which drop rather than delay.
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "answer.h"
#include "connection.h"
#include "server_impl.h"
#include "vagus/asio.h"
#include "vagus/http/request.h"
#include "vagus/image_io.h"

namespace vagus::http {

using detail::blob;
using detail::Bytes;
using detail::error_response;
using detail::format_name;
using detail::format_time;
using detail::kBoundary;
using detail::parse_frame_format;
using detail::piece;
using detail::PublishedAudio;
using detail::PublishedFrame;
using detail::response_head;

// A published frame: queued in this viewer's format unless it already has its quota of
// frames waiting (then dropped and counted: drop, not delay).
void Connection::offer_frame(const PublishedFrame& f) {
  if (state_ == State::Closed || format_ == FrameFormat::None) return;
  const Blob& payload = format_ == FrameFormat::Jpeg ? f.jpeg : f.rgba;
  // Null when this viewer came after publish() looked at who watches: nothing to send yet.
  if (!payload || (carrier_ == Carrier::Mjpeg && !f.mjpeg_head)) return;
  if (frames_queued_ >= server_->options.viewer_queue_frames) {
    ++stats_.framesDropped;
  } else {
    Pending p;
    p.kind = Sends::Image;
    if (carrier_ == Carrier::Mjpeg)
      p.pieces = {piece(f.mjpeg_head), piece(payload), piece(crlf())};
    else  // raw frames back to back, or one binary WebSocket message each
      p.pieces = {piece(format_ == FrameFormat::Jpeg ? f.raw_jpeg_head : f.raw_rgba_head),
                  piece(payload)};
    ++frames_queued_;
    send(std::move(p));
  }
  server_->update_viewer(stats_);
}

void Connection::offer_audio(const PublishedAudio& a) {
  if (state_ == State::Closed || !stats_.audio) return;
  // Bytes, not chunks: a daemon may publish an utterance's chunks all at once, ahead of
  // their time. One chunk is always taken, however large.
  const std::size_t bytes = a.message->size();
  if (audio_queued_ > 0 && audio_queued_ + bytes > server_->options.audio_queue_bytes) {
    ++stats_.audioDropped;
  } else {
    Pending p;
    p.kind = Sends::Audio;
    p.bytes = bytes;
    p.pieces.push_back(piece(a.message));
    audio_queued_ += bytes;
    send(std::move(p));
  }
  server_->update_viewer(stats_);
}

Bytes Connection::crlf() {
  static const Bytes kCrlf = std::make_shared<const std::string>("\r\n");
  return kCrlf;
}

// Encoded at most once per frame, however many stills are asked for, straight from the
// shared pixels; the answer's body is the cached image itself, not a copy.
void Connection::serve_still(bool png) {
  auto frame = server_->hooks.latest_frame ? server_->hooks.latest_frame() : nullptr;
  if (!frame) return reply_and_close(error_response(503));
  Blob image;
  if (png) {
    if (!server_->png_still.of(*frame)) {
      auto data = vagus::encode_png(frame->pixels(), frame->width, frame->height, nullptr,
                                    server_->options.png_compression);
      if (data.empty()) return reply_and_close(error_response(500));
      server_->png_still = {frame->rgba, blob(std::move(data))};
    }
    image = server_->png_still.data;
  } else {
    image = server_->cached_jpeg(*frame);
    if (!image) {
      auto data = vagus::encode_jpeg(frame->pixels(), frame->width, frame->height,
                                     server_->options.jpeg_quality, nullptr);
      if (data.empty()) return reply_and_close(error_response(500));
      image = blob(std::move(data));
      server_->keep_jpeg(*frame, image);
    }
  }
  const std::string headers = "X-Vagus-Sequence: " + std::to_string(frame->sequence) +
                              "\r\nX-Vagus-Time: " + format_time(frame->time) + "\r\n";
  reply_and_close({piece(std::make_shared<const std::string>(response_head(
                       200, png ? "image/png" : "image/jpeg", image->size(), headers))),
                   piece(std::move(image))});
}

void Connection::start_raw_stream() {
  const auto query = parse_query(target_.query);
  if (!query) return reply_and_close(error_response(400));
  const auto it = query->find("format");
  const auto format = parse_frame_format(it == query->end() ? "jpeg" : it->second);
  if (!format || *format == FrameFormat::None) return reply_and_close(error_response(400));
  start_stream(Carrier::Raw, *format, false);
}

// An HTTP stream: MJPEG parts, raw frames or audio chunks, until the viewer hangs up.
void Connection::start_stream(Carrier carrier, FrameFormat format, bool audio) {
  state_ = State::Streaming;
  carrier_ = carrier;
  std::string type;
  if (carrier == Carrier::Mjpeg)
    type = "multipart/x-mixed-replace; boundary=" + std::string(kBoundary);
  else if (audio)
    type = "application/x-vagus-audio";
  else
    type = std::string("application/x-vagus-frames\r\nX-Vagus-Format: ") + format_name(format);
  send(Pending{{piece(std::make_shared<const std::string>(
                   "HTTP/1.1 200 OK\r\nContent-Type: " + type +
                   "\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n"))},
               Sends::Other});
  subscribe(carrier == Carrier::Mjpeg ? "mjpeg" : audio ? "audio" : "raw", format, audio);
  watch_for_close();
}

// Joins the viewers: publish() prepares what this connection takes from now on.
void Connection::subscribe(const char* kind, FrameFormat format, bool audio) {
  if (format == FrameFormat::None && !audio) return;
  format_ = format;
  stats_.id = id_;
  stats_.kind = kind;
  stats_.format = format_name(format);
  stats_.audio = audio;
  if (format != FrameFormat::None && server_->options.viewer_send_buffer_bytes > 0) {
    boost::system::error_code ignored;
    lowest().set_option(asio::socket_base::send_buffer_size(
                            static_cast<int>(server_->options.viewer_send_buffer_bytes)),
                        ignored);
  }
  if (carrier_ == Carrier::Mjpeg) server_->mjpeg_viewers.fetch_add(1);
  else if (format == FrameFormat::Jpeg) server_->jpeg_takers.fetch_add(1);
  else if (format == FrameFormat::Rgba) server_->rgba_takers.fetch_add(1);
  if (audio) server_->audio_listeners.fetch_add(1);
  server_->viewers[id_] = weak_from_this();
  subscribed_ = true;
  server_->update_viewer(stats_);
}

void Connection::unsubscribe() {
  if (!subscribed_) return;
  subscribed_ = false;
  server_->viewers.erase(id_);
  if (carrier_ == Carrier::Mjpeg) server_->mjpeg_viewers.fetch_sub(1);
  else if (format_ == FrameFormat::Jpeg) server_->jpeg_takers.fetch_sub(1);
  else if (format_ == FrameFormat::Rgba) server_->rgba_takers.fetch_sub(1);
  if (stats_.audio) server_->audio_listeners.fetch_sub(1);
  server_->remove_viewer(id_);
}

}  // namespace vagus::http
