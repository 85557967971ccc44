// POST /bml, on the I/O thread: the body goes to the perform_bml hook, and the answer holds the
// feedback it causes (max_bml_answer_bytes) once the block has ended (bml_timeout_s).
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "answer.h"
#include "connection.h"
#include "server_impl.h"
#include "vagus/asio.h"

namespace vagus::http {

using detail::error_response;
using detail::response;

// The body goes to the hook unchanged: a BML document or <?vagus ...?> instructions alike.
void Connection::start_bml() {
  if (!server_->hooks.perform_bml) return reply_and_close(error_response(503));
  std::string body = std::move(request_.body());
  if (body.empty()) return reply_and_close(error_response(400));
  state_ = State::Waiting;
  arm_timer(timer_, server_->options.bml_timeout_s, [](Connection& c) {
    if (c.state_ == State::Waiting) c.finish_bml(504);
  });
  server_->hooks.perform_bml(std::move(body), "http:" + std::to_string(id_),
                             feedback_callback(false));
  watch_for_close();  // keeps the connection alive while the block runs; notices a hang-up
}

// The hook may call back from any thread after the connection, or the server, is gone: it
// then reaches nothing (the server's I/O context is only used while the server exists).
FeedbackCallback Connection::feedback_callback(bool websocket) {
  std::weak_ptr<Connection> weak = shared_from_this();
  std::weak_ptr<HttpServer::Impl> server = server_;
  return [weak, server, websocket](std::vector<std::string> lines, bool done) {
    auto impl = server.lock();
    if (!impl || impl->stopped) return;
    asio::post(impl->io, [weak, lines = std::move(lines), done, websocket]() mutable {
      auto c = weak.lock();
      if (!c) return;
      if (websocket) {
        for (auto& line : lines) {
          if (c->state_ != State::WebSocket) return;
          c->send_ws_text(std::move(line));
        }
        return;
      }
      if (c->state_ != State::Waiting) return;
      for (auto& line : lines) c->add_feedback(line);
      if (done) c->finish_bml(200);
    });
  };
}

// The POST answer holds at most max_bml_answer_bytes of feedback: the rest is counted and
// said in a last line.
void Connection::add_feedback(const std::string& line) {
  if (left_out_ == 0 && feedback_.size() + line.size() + 1 <= server_->options.max_bml_answer_bytes) {
    feedback_ += line;
    feedback_ += '\n';
  } else {
    ++left_out_;
  }
}

void Connection::finish_bml(int status) {
  timer_.cancel();
  if (left_out_ > 0)
    feedback_ += "<warningFeedback xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" id=\"\" "
                 "type=\"CANNOT_CREATE_BEHAVIOR\">http: answer truncated at " +
                 std::to_string(server_->options.max_bml_answer_bytes) +
                 " bytes (max_bml_answer_bytes): " + std::to_string(left_out_) +
                 " feedback lines left out</warningFeedback>\n";
  reply_and_close(response(status, "text/xml; charset=utf-8", feedback_));
}

}  // namespace vagus::http
