// HttpServer: the API, accepting (max_connections), publish() and publish_audio() from any
// thread to the viewers on the I/O thread, the viewers' stats, and stop(). The connections'
// jobs are in the files server_impl.h lists.
#include "vagus/http/http_server.h"

#include <algorithm>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "answer.h"
#include "connection.h"
#include "server_impl.h"
#include "vagus/asio.h"
#include "vagus/http/audio_chunk.h"
#include "vagus/http/raw_frame.h"
#include "vagus/image_io.h"

namespace vagus::http {

using detail::blob;
using detail::Bytes;
using detail::error_response;
using detail::format_time;
using detail::kBoundary;
using detail::PublishedAudio;
using detail::PublishedFrame;

void HttpServer::Impl::start_accept() {
  auto self = shared_from_this();
  acceptor.async_accept([self](boost::system::error_code ec, asio::ip::tcp::socket socket) {
    if (self->stopped) return;
    if (!ec) {
      bool refuse = false;
      {
        std::lock_guard lock(self->stats_mutex);
        refuse = self->stats_.connections >= self->options.max_connections;
        if (refuse) ++self->stats_.refused;
        else ++self->stats_.connections;
      }
      if (refuse) {
        // Answered with a blocking write: the 503 is small and the socket is fresh.
        boost::system::error_code ignored;
        const Bytes busy = error_response(503);
        asio::write(socket, asio::buffer(*busy), ignored);
        socket.close(ignored);
      } else {
        const std::uint64_t id = self->next_id++;
        auto c = std::make_shared<Connection>(self, std::move(socket), id);
        self->connections[id] = c;
        c->start();
      }
    }
    self->start_accept();
  });
}

void HttpServer::Impl::on_publish(const PublishedFrame& frame) {
  for (auto it = viewers.begin(); it != viewers.end();) {
    auto c = it->second.lock();
    ++it;  // offer_frame may close the viewer, which erases its entry
    if (c) c->offer_frame(frame);
  }
}

void HttpServer::Impl::on_audio(const PublishedAudio& audio) {
  for (auto it = viewers.begin(); it != viewers.end();) {
    auto c = it->second.lock();
    ++it;
    if (c) c->offer_audio(audio);
  }
}

void HttpServer::Impl::update_viewer(const ViewerStats& viewer) {
  std::lock_guard lock(stats_mutex);
  auto& v = stats_.viewers;
  auto it = std::find_if(v.begin(), v.end(),
                         [&](const ViewerStats& s) { return s.id == viewer.id; });
  if (it == v.end()) v.push_back(viewer);
  else *it = viewer;
}

void HttpServer::Impl::remove_viewer(std::uint64_t id) {
  std::lock_guard lock(stats_mutex);
  auto& v = stats_.viewers;
  v.erase(std::remove_if(v.begin(), v.end(), [&](const ViewerStats& s) { return s.id == id; }),
          v.end());
}

HttpServer::HttpServer(asio::io_context& io, HttpHooks hooks, HttpOptions options)
    : impl_(std::make_shared<Impl>(io, std::move(hooks), std::move(options))) {
  auto& o = impl_->options;
  o.jpeg_quality = std::clamp(o.jpeg_quality, 1, 100);
  o.png_compression = std::clamp(o.png_compression, 0, 9);
  o.viewer_queue_frames = std::max<std::size_t>(1, o.viewer_queue_frames);
  o.max_header_bytes = std::max<std::size_t>(256, o.max_header_bytes);
  if (!(o.ws_max_state_rate > 0.0)) o.ws_max_state_rate = kDefaultWsMaxStateRate;
  const asio::ip::tcp::endpoint endpoint(asio::ip::make_address(o.bind), o.port);
  impl_->acceptor.open(endpoint.protocol());
  impl_->acceptor.set_option(asio::ip::tcp::acceptor::reuse_address(true));
  impl_->acceptor.bind(endpoint);
  impl_->acceptor.listen();
  impl_->bound_port = impl_->acceptor.local_endpoint().port();
  impl_->start_accept();
}

HttpServer::~HttpServer() { stop(); }

std::uint16_t HttpServer::port() const { return impl_->bound_port; }

void HttpServer::publish(const HttpFrame& frame) {
  Impl& impl = *impl_;
  {
    std::lock_guard lock(impl.stats_mutex);
    ++impl.stats_.framesPublished;
  }
  const bool mjpeg = impl.mjpeg_viewers.load() > 0;
  const bool jpeg = mjpeg || impl.jpeg_takers.load() > 0;
  const bool rgba = impl.rgba_takers.load() > 0;
  if (!jpeg && !rgba) return;
  if (!vagus::valid_rgba(frame.pixels(), frame.width, frame.height, nullptr)) return;
  if (impl.publish_backlog.load() >= kPublishBacklogFrames) {
    std::lock_guard lock(impl.stats_mutex);
    ++impl.stats_.framesSkipped;
    return;
  }
  const auto w = static_cast<std::uint32_t>(frame.width);
  const auto h = static_cast<std::uint32_t>(frame.height);
  auto head = [&](RawFrameFormat format, std::size_t payload) {
    const auto header = encode_raw_frame_header(format, w, h, frame.time, frame.sequence, payload);
    return blob({header.begin(), header.end()});
  };
  auto out = std::make_shared<PublishedFrame>();
  if (jpeg) {
    // A /frame.jpg of this very frame may have been asked for already.
    out->jpeg = impl.cached_jpeg(frame);
    if (!out->jpeg) {
      auto data = vagus::encode_jpeg(frame.pixels(), frame.width, frame.height,
                                     impl.options.jpeg_quality, nullptr);
      if (!data.empty()) {
        out->jpeg = blob(std::move(data));
        impl.keep_jpeg(frame, out->jpeg);
        std::lock_guard lock(impl.stats_mutex);
        ++impl.stats_.framesEncoded;
      }
    }
    if (out->jpeg) {
      const std::size_t size = out->jpeg->size();
      if (mjpeg)
        out->mjpeg_head = std::make_shared<const std::string>(
            "--" + std::string(kBoundary) + "\r\nContent-Type: image/jpeg\r\nContent-Length: " +
            std::to_string(size) + "\r\nX-Vagus-Sequence: " + std::to_string(frame.sequence) +
            "\r\nX-Vagus-Time: " + format_time(frame.time) + "\r\n\r\n");
      out->raw_jpeg_head = head(RawFrameFormat::Jpeg, size);
    }
  }
  if (rgba) {
    out->rgba = frame.rgba;  // the shared pixels themselves
    out->raw_rgba_head = head(RawFrameFormat::Rgba8, out->rgba->size());
  }
  if (!out->jpeg && !out->rgba) return;
  impl.publish_backlog.fetch_add(1);
  std::weak_ptr<Impl> weak = impl_;
  asio::post(impl.io, [weak, out] {
    auto self = weak.lock();
    if (!self) return;
    self->publish_backlog.fetch_sub(1);
    if (!self->stopped) self->on_publish(*out);
  });
}

void HttpServer::publish_audio(const HttpAudioChunk& chunk) {
  Impl& impl = *impl_;
  const bool valid = chunk.channels >= 1 && chunk.channels <= kMaxAudioChannels &&
                     chunk.sampleRate >= 1 && chunk.sampleRate <= kMaxAudioSampleRate &&
                     chunk.samples.size() % static_cast<std::size_t>(chunk.channels) == 0 &&
                     chunk.samples.size() / static_cast<std::size_t>(chunk.channels) <=
                         kMaxAudioChunkFrames;
  {
    std::lock_guard lock(impl.stats_mutex);
    ++(valid ? impl.stats_.audioPublished : impl.stats_.audioRefused);
  }
  if (!valid) return;
  const std::uint64_t sequence = impl.audio_sequence.fetch_add(1) + 1;
  if (impl.audio_listeners.load() == 0) return;
  auto message = encode_audio_chunk(chunk.sampleRate, chunk.channels, chunk.start, sequence,
                                    chunk.samples);
  if (message.empty()) return;
  auto out = std::make_shared<PublishedAudio>();
  out->message = blob(std::move(message));
  std::weak_ptr<Impl> weak = impl_;
  asio::post(impl.io, [weak, out] {
    if (auto self = weak.lock(); self && !self->stopped) self->on_audio(*out);
  });
}

HttpStats HttpServer::stats() const {
  std::lock_guard lock(impl_->stats_mutex);
  return impl_->stats_;
}

void HttpServer::stop() {
  if (impl_->stopped) return;
  impl_->stopped = true;
  boost::system::error_code ignored;
  impl_->acceptor.close(ignored);
  std::vector<std::shared_ptr<Connection>> open;
  for (auto& [id, weak] : impl_->connections)
    if (auto c = weak.lock()) open.push_back(c);
  for (auto& c : open) c->close();
}

}  // namespace vagus::http
