// BML connections, on the I/O thread: accepting (max-clients, max-clients-per-address), the
// token's auth line, reading and framing with input backpressure, idle and auth timeouts, and
// each connection's bounded output queue.
#include <algorithm>
#include <cctype>
#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "daemon_impl.h"
#include "vagus/asio.h"
#include "vagus/server/token.h"

namespace vagus::server {

using detail::format_time;
using detail::printable;
using detail::warning_line;

namespace {

// What a connection may send before its <?vagus auth TOKEN?> line is complete: the line
// itself, with room for leading whitespace.
constexpr std::size_t kMaxAuthLineBytes = kMaxTokenBytes + 64;
constexpr std::string_view kAuthPrefix = "<?vagus auth ";
// A refused connection is closed after its warning only once what it sent meanwhile has been
// read (closing with unread input resets the connection, and the warning may be lost), for at
// most this long and this much.
constexpr int kRefusedDrainMs = 500;
constexpr std::size_t kMaxRefusedDrainBytes = std::size_t{1} << 20;

// An auth line after the first, or on a daemon without a token, is accepted and ignored, so
// that a client holding a token works with any daemon.
bool is_auth_instruction(std::string_view text) {
  return text == "auth" || text.starts_with("auth ");
}

// The peer's address as text, IPv4-mapped IPv6 written as IPv4.
std::string peer_address(const asio::ip::tcp::socket& socket) {
  boost::system::error_code ec;
  auto endpoint = socket.remote_endpoint(ec);
  if (ec) return "?";
  auto a = endpoint.address();
  if (a.is_v6() && a.to_v6().is_v4_mapped())
    return asio::ip::make_address_v4(asio::ip::v4_mapped, a.to_v6()).to_string();
  return a.to_string();
}

}  // namespace

void Daemon::Impl::accept() {
  acceptor.async_accept([this](boost::system::error_code ec, tcp::socket socket) {
    if (stopping || ec == asio::error::operation_aborted) return;
    if (ec) {  // e.g. out of file descriptors: report, keep serving the others
      log("accept failed: " + ec.message());
      accept();
      return;
    }
    ++connections;
    boost::system::error_code ignored;
    socket.set_option(tcp::no_delay(true), ignored);
    const std::string peer = peer_address(socket);
    if (sessions.size() >= opt.maxClients) {
      refuse(std::move(socket), "too many clients (max-clients=" +
                                    std::to_string(opt.maxClients) + "): connection closed");
    } else if (clientsPerAddress > 0 && connectionsByAddress[peer] >= clientsPerAddress) {
      refuse(std::move(socket), "too many connections from " + peer +
                                    " (max-clients-per-address=" +
                                    std::to_string(clientsPerAddress) + "): connection closed");
    } else {
      auto s = std::make_shared<Session>(std::move(socket), nextClient++,
                                         FramerOptions{.maxDocumentBytes = opt.maxDocumentBytes});
      s->peer = peer;
      // On loopback every local program shares one address: each connection has its own
      // share there. Beyond, a peer gets one share however often it reconnects.
      s->quotaKey = is_loopback_address(peer) ? s->owner : "address:" + peer;
      s->authenticated = opt.token.empty();
      ++connectionsByAddress[peer];
      sessions.emplace(s->id, s);
      clients = sessions.size();
      if (opt.logConnections)
        log("client " + std::to_string(s->id) + " connected from " + peer);
      read(s);
    }
    accept();
  });
}

void Daemon::Impl::refuse(tcp::socket socket, const std::string& why) {
  ++refused;
  auto sock = std::make_shared<tcp::socket>(std::move(socket));
  auto line = std::make_shared<std::string>(
      warning_line("", bml::WarningType::CannotCreateBehaviour, why) + "\n");
  if (opt.logConnections) log("connection refused: " + why);
  asio::async_write(*sock, asio::buffer(*line), [sock, line](boost::system::error_code, std::size_t) {
    boost::system::error_code ignored;
    sock->shutdown(tcp::socket::shutdown_both, ignored);
    sock->close(ignored);
  });
}

void Daemon::Impl::read(const std::shared_ptr<Session>& s) {
  s->socket.async_read_some(
      asio::buffer(s->readBuf), [this, s](boost::system::error_code ec, std::size_t n) {
        // closeAfterFlush: refused or idle, or shutting down; what it sends now is not read.
        if (s->closed || s->closeAfterFlush) return;
        if (ec) {
          end_of_input(s, ec);
          return;
        }
        s->lastInput = Clock::now();
        if (!stopping) {
          std::string_view data(s->readBuf.data(), n);
          std::string afterAuth;
          if (!s->authenticated) {
            if (!authenticate(s, data, afterAuth)) {
              if (!s->closeAfterFlush) read(s);  // the auth line is not complete yet
              return;
            }
            data = afterAuth;
          }
          frames.clear();
          s->framer.feed(data, frames);
          std::size_t bytes = hand_over(s->id, frames, s->owner, s->quotaKey);
          s->queuedBytes += bytes;
          queuedTotal += bytes;
        }
        if (input_full(*s)) {
          // Backpressure: the socket is read again once the clock thread has taken enough
          // (input_taken); meanwhile TCP's own flow control holds the client.
          s->paused = true;
          ++pausedReads;
          return;
        }
        read(s);
      });
}

bool Daemon::Impl::input_full(const Session& s) const {
  return s.queuedBytes >= opt.maxInputQueueBytes || queuedTotal >= opt.maxTotalInputBytes;
}

// Posted by the clock thread: what it took from the inbox and how the live blocks changed.
void Daemon::Impl::input_taken(const std::unordered_map<ClientId, std::size_t>& taken,
                               const std::unordered_map<ClientId, long long>& blocks) {
  for (const auto& [id, bytes] : taken) {
    auto it = sessions.find(id);
    if (it == sessions.end()) continue;  // its bytes left queuedTotal when it closed
    std::size_t n = std::min(bytes, it->second->queuedBytes);
    it->second->queuedBytes -= n;
    queuedTotal -= std::min(n, queuedTotal);
  }
  for (const auto& [id, delta] : blocks) {
    auto it = sessions.find(id);
    if (it == sessions.end()) continue;
    long long now = static_cast<long long>(it->second->liveBlocks) + delta;
    it->second->liveBlocks = static_cast<std::size_t>(std::max(0LL, now));
  }
  if (taken.empty() || stopping) return;
  std::vector<std::shared_ptr<Session>> resume;
  for (auto& [id, s] : sessions)
    if (s->paused && !input_full(*s)) resume.push_back(s);
  for (auto& s : resume) {
    s->paused = false;
    read(s);
  }
}

// With a token in force: collects the first line. false: not (yet) authenticated, and
// closeAfterFlush says whether the connection was refused; true: `rest` is what followed
// the auth line.
bool Daemon::Impl::authenticate(const std::shared_ptr<Session>& s, std::string_view data,
                                std::string& rest) {
  // At most kMaxAuthLineBytes plus one read are held: longer without "?>" is refused below.
  s->preAuth.append(data);
  std::string_view text = s->preAuth;
  std::size_t lead = 0;
  while (lead < text.size() && std::isspace(static_cast<unsigned char>(text[lead]))) ++lead;
  text.remove_prefix(lead);
  std::size_t common = std::min(text.size(), kAuthPrefix.size());
  if (text.substr(0, common) != kAuthPrefix.substr(0, common)) {
    deny_auth(s, "authentication required: a token is in force, and the first line must be "
                 "<?vagus auth TOKEN?> (vagus-send and the Python client send it from "
                 "--token, VAGUS_TOKEN or the daemon's token file)");
    return false;
  }
  auto end = text.find("?>");
  if (end == std::string_view::npos || lead + end + 2 > kMaxAuthLineBytes) {
    if (end != std::string_view::npos || s->preAuth.size() > kMaxAuthLineBytes)
      deny_auth(s, "authentication line longer than " + std::to_string(kMaxAuthLineBytes) +
                       " bytes refused");
    return false;
  }
  std::string_view given = text.substr(kAuthPrefix.size(), end - kAuthPrefix.size());
  while (!given.empty() && std::isspace(static_cast<unsigned char>(given.back())))
    given.remove_suffix(1);
  if (!tokens_equal(opt.token, given)) {
    deny_auth(s, "wrong token in <?vagus auth TOKEN?>: connection closed");
    return false;
  }
  rest = s->preAuth.substr(lead + end + 2);
  s->preAuth.clear();
  s->preAuth.shrink_to_fit();
  s->authenticated = true;
  return true;
}

// `drain`: the refusal came from a read, none is pending, and the rest of the client's input
// is read away before the close.
void Daemon::Impl::deny_auth(const std::shared_ptr<Session>& s, const std::string& why,
                             bool drain) {
  ++refusedAuth;
  if (opt.logConnections) log("client " + std::to_string(s->id) + " from " + s->peer + ": " + why);
  s->drainBeforeClose = drain;
  say_and_close(s, warning_line("", bml::WarningType::CannotCreateBehaviour, why));
}

// One last line, then the connection closes once it is written; nothing more is read.
void Daemon::Impl::say_and_close(const std::shared_ptr<Session>& s, const std::string& line) {
  s->pending += line;
  s->pending += '\n';
  s->closeAfterFlush = true;
  s->inputEnded = true;
  write(s);
}

// Idle and unauthenticated connections (docs/DAEMON.md, "Limits").
void Daemon::Impl::sweep_idle() {
  if (idleTimeout <= 0 && opt.token.empty()) return;
  idleTimer.expires_after(std::chrono::milliseconds(kIdleSweepMs));
  idleTimer.async_wait([this](boost::system::error_code ec) {
    if (ec || stopping) return;
    const auto now = Clock::now();
    const auto idleLimit = std::chrono::duration<double>(idleTimeout);
    const auto authLimit = std::chrono::duration<double>(kAuthTimeout);
    std::vector<std::shared_ptr<Session>> all;
    for (auto& [id, s] : sessions) all.push_back(s);
    for (auto& s : all) {
      if (s->closed || s->closeAfterFlush) continue;
      if (!s->authenticated) {
        if (now - s->connected > authLimit) {
          ++idleClosed;
          deny_auth(s,
                    "no <?vagus auth TOKEN?> within " + format_time(kAuthTimeout) +
                        " s: connection closed",
                    false);
        }
        continue;
      }
      if (idleTimeout > 0 && !s->inputEnded && s->liveBlocks == 0 && s->queuedBytes == 0 &&
          now - s->lastInput > idleLimit) {
        ++idleClosed;
        if (opt.logConnections) log("client " + std::to_string(s->id) + " idle: closed");
        say_and_close(s, warning_line("", bml::WarningType::CannotCreateBehaviour,
                                      "nothing sent for idle-timeout=" +
                                          format_time(idleTimeout) +
                                          " s and no block running: connection closed"));
      }
    }
    sweep_idle();
  });
}

// Hands frames to the clock thread; returns the input bytes queued (the backpressure count).
std::size_t Daemon::Impl::hand_over(ClientId client, std::vector<BmlMessage>& list,
                                    const std::string& owner, const std::string& quotaKey) {
  if (list.empty()) return 0;
  std::size_t bytes = 0;
  {
    std::lock_guard lock(inMutex);
    for (auto& f : list) {
      if (f.kind == BmlMessage::Kind::Instruction && is_auth_instruction(f.text)) continue;
      switch (f.kind) {
        case BmlMessage::Kind::Document:
          inbox.push_back({Input::Kind::Document, client, std::move(f.text), owner, quotaKey,
                           f.blockId});
          break;
        case BmlMessage::Kind::Instruction:
          inbox.push_back({Input::Kind::Instruction, client, std::move(f.text), owner});
          break;
        case BmlMessage::Kind::Oversize:
          inbox.push_back(
              {Input::Kind::Line, client,
               warning_line(f.blockId, bml::WarningType::ParsingFailure,
                            "document longer than max-document-bytes=" +
                                std::to_string(opt.maxDocumentBytes) +
                                " refused; input skipped to the next <bml")});
          break;
        case BmlMessage::Kind::StrayText:
          inbox.push_back({Input::Kind::Line, client,
                           warning_line("", bml::WarningType::ParsingFailure,
                                        "text outside any <bml> document ignored (" +
                                            std::to_string(f.bytes) + " bytes): " +
                                            printable(f.text))});
          break;
      }
      bytes += inbox.back().text.size();
    }
  }
  inCv.notify_one();
  return bytes;
}

// The peer closed its sending side (or the connection broke). What it sent in full is
// performed; an unfinished document is dropped. A clean half-close keeps the session for
// the feedback of its blocks; an error closes it now.
void Daemon::Impl::end_of_input(const std::shared_ptr<Session>& s, boost::system::error_code ec) {
  if (s->inputEnded) return;
  s->inputEnded = true;
  frames.clear();
  std::size_t dropped = s->framer.finish(frames);
  if (!stopping && s->authenticated) {
    std::size_t bytes = hand_over(s->id, frames, s->owner, s->quotaKey);
    s->queuedBytes += bytes;
    queuedTotal += bytes;
  }
  if (dropped > 0 && opt.logConnections)
    log("client " + std::to_string(s->id) + " left mid-document (" + std::to_string(dropped) +
        " bytes dropped)");
  if (ec != asio::error::eof || stopping) {
    close_session(s);
    return;
  }
  {
    std::lock_guard lock(inMutex);
    inbox.push_back({Input::Kind::EndOfInput, s->id, {}});
  }
  inCv.notify_one();
}

void Daemon::Impl::close_session(const std::shared_ptr<Session>& s) {
  if (s->closed) return;
  s->closed = true;
  boost::system::error_code ignored;
  if (s->drainBeforeClose && !stopping) {
    s->socket.shutdown(tcp::socket::shutdown_send, ignored);
    auto timer = std::make_shared<asio::steady_timer>(io);
    timer->expires_after(std::chrono::milliseconds(kRefusedDrainMs));
    timer->async_wait([s](boost::system::error_code) {
      boost::system::error_code e;
      s->socket.close(e);
    });
    discard_input(s, timer, 0);
  } else {
    s->socket.shutdown(tcp::socket::shutdown_both, ignored);
    s->socket.close(ignored);
  }
  queuedTotal -= std::min(s->queuedBytes, queuedTotal);
  s->queuedBytes = 0;
  if (auto it = connectionsByAddress.find(s->peer);
      it != connectionsByAddress.end() && --it->second == 0)
    connectionsByAddress.erase(it);
  sessions.erase(s->id);
  clients = sessions.size();
  post_owner_gone(s->owner, s->id);
  if (opt.logConnections) log("client " + std::to_string(s->id) + " disconnected");
  if (finalFlushing && sessions.empty()) finish();
}

void Daemon::Impl::discard_input(const std::shared_ptr<Session>& s,
                                 const std::shared_ptr<asio::steady_timer>& timer,
                                 std::size_t total) {
  s->socket.async_read_some(asio::buffer(s->readBuf), [this, s, timer, total](
                                                          boost::system::error_code ec,
                                                          std::size_t n) {
    if (ec || total + n > kMaxRefusedDrainBytes) {
      timer->cancel();  // its handler closes the socket
      return;
    }
    discard_input(s, timer, total + n);
  });
}

void Daemon::Impl::deliver(std::vector<Output>& batch) {
  if (!externals.empty()) deliver_external(batch);
  for (auto& o : batch) {
    auto it = sessions.find(o.client);
    if (it == sessions.end()) {
      if (!o.line.empty()) ++droppedLines;
      continue;
    }
    std::shared_ptr<Session> s = it->second;
    if (!o.line.empty()) {
      s->pending += o.line;
      s->pending += '\n';
    }
    if (o.close) s->closeAfterFlush = true;
    if (s->pending.size() + s->inFlight.size() > opt.maxOutputQueueBytes) {
      ++slowClients;
      log("client " + std::to_string(s->id) + " did not read its feedback (max-output-queue=" +
          std::to_string(opt.maxOutputQueueBytes) + " bytes): disconnected");
      close_session(s);
      continue;
    }
    write(s);
  }
}

void Daemon::Impl::write(const std::shared_ptr<Session>& s) {
  if (s->writing || s->closed) return;
  if (s->pending.empty()) {
    if (s->closeAfterFlush) close_session(s);
    return;
  }
  s->inFlight.swap(s->pending);
  s->pending.clear();
  s->writing = true;
  asio::async_write(s->socket, asio::buffer(s->inFlight),
                    [this, s](boost::system::error_code ec, std::size_t) {
                      s->writing = false;
                      s->inFlight.clear();
                      if (s->closed) return;
                      if (ec) {
                        close_session(s);
                        return;
                      }
                      write(s);
                    });
}

}  // namespace vagus::server
