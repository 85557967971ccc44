// Daemon: the API, and what frames the two threads' lives: the constructor's limits, listen()
// (the BML port and the token file), run() and the shutdown. The jobs themselves are in the
// files daemon_impl.h lists.
#include "vagus/server/daemon.h"

#include <pthread.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "daemon_impl.h"
#include "vagus/asio.h"
#include "vagus/server/token.h"

namespace vagus::server {

Daemon::Impl::Impl(DaemonOptions o) : opt(std::move(o)), realizer(opt.realizer) {
  loopbackBind = is_loopback_address(opt.bindAddress);
  blocksShare = opt.maxBlocksPerClient > 0
                    ? opt.maxBlocksPerClient
                    : std::max<std::size_t>(1, opt.realizer.maxActiveBlocks /
                                                   kDefaultBlocksShareDivisor);
  clientsPerAddress =
      opt.maxClientsPerAddress.value_or(loopbackBind ? 0 : kDefaultMaxClientsPerAddress);
  idleTimeout = opt.idleTimeout.value_or(loopbackBind ? 0.0 : kDefaultIdleTimeout);
  start_prepare_pools();
}

void Daemon::Impl::log(const std::string& line) {
  std::fprintf(stderr, "vagusd: %s\n", line.c_str());
}

Status Daemon::Impl::listen() {
  boost::system::error_code ec;
  auto address = asio::ip::make_address(opt.bindAddress, ec);
  if (ec) return Status::failure("bad bind address '" + opt.bindAddress + "': " + ec.message());
  if (!opt.token.empty()) {
    if (Status s = check_token(opt.token); !s.ok())
      return Status::failure("--token: " + s.message());
  } else if (!loopbackBind) {
    return Status::failure(protected_mode_refusal(opt.bindAddress));
  }
  tcp::endpoint endpoint(address, opt.bmlPort);
  if (acceptor.is_open()) acceptor.close(ec);
  acceptor.open(endpoint.protocol(), ec);
  if (!ec) acceptor.set_option(tcp::acceptor::reuse_address(true), ec);
  if (!ec) acceptor.bind(endpoint, ec);
  if (!ec) acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) {
    boost::system::error_code ignored;
    acceptor.close(ignored);
    return Status::failure("cannot listen on " + opt.bindAddress + ":" +
                           std::to_string(opt.bmlPort) + ": " + ec.message());
  }
  boundPort = acceptor.local_endpoint().port();
  if (opt.handleSignals) {
    // From here on, before run(): a signal right after bml-port=N is printed is queued by
    // the signal_set, not fatal.
    signals.add(SIGINT, ec);
    signals.add(SIGTERM, ec);
  }
  if (!opt.token.empty() && opt.tokenFilePath != "-" && tokenFile.empty()) {
    std::string path = opt.tokenFilePath.empty() ? token_file_path(boundPort) : opt.tokenFilePath;
    if (path.empty()) {
      log("no XDG_RUNTIME_DIR or HOME: the token is in no file; clients need --token or " +
          std::string(kTokenEnvironment));
    } else if (Status written = write_token_file(path, opt.token); !written.ok()) {
      log("token file not written (" + written.message() + "); clients need --token or " +
          std::string(kTokenEnvironment));
    } else {
      tokenFile = path;
    }
  }
  return {};
}

void Daemon::Impl::remove_token_file() {
  if (tokenFile.empty()) return;
  ::unlink(tokenFile.c_str());
  tokenFile.clear();
}

int Daemon::Impl::run() {
  if (!acceptor.is_open()) {
    if (Status listening = listen(); !listening.ok()) {
      log(listening.message());
      return 2;
    }
  }
  if (opt.handleSignals) {
    signals.async_wait([this](boost::system::error_code ec, int) {
      if (!ec) begin_shutdown();
    });
  }
  accept();
  sweep_idle();
  for (auto& sink : sinks)
    sink->attach([this](ClientId client, std::string line) { sink_reply(client, std::move(line)); });
  clockThread = std::thread([this] {
    // Named for top -H, perf sched and /proc/PID/task/*/comm (docs/DAEMON.md).
    pthread_setname_np(pthread_self(), "vagus-clock");
    clock_main();
  });
  io.run();
  if (clockThread.joinable()) clockThread.join();
  remove_token_file();
  return 0;
}

void Daemon::Impl::begin_shutdown() {
  if (stopping) return;
  stopping = true;
  shutdownRequested = true;
  boost::system::error_code ignored;
  acceptor.close(ignored);
  signals.cancel(ignored);
  idleTimer.cancel();
  {
    std::lock_guard lock(inMutex);
    inbox.push_back({Input::Kind::Shutdown, 0, {}});
  }
  inCv.notify_one();
}

// Posted by the clock thread after its last batch: every block has ended with feedback.
void Daemon::Impl::final_flush() {
  finalFlushing = true;
  release_externals();
  std::vector<std::shared_ptr<Session>> all;
  for (auto& [id, s] : sessions) all.push_back(s);
  for (auto& s : all) {
    s->closeAfterFlush = true;
    write(s);
  }
  if (sessions.empty()) {
    finish();
    return;
  }
  shutdownTimer.expires_after(std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(opt.shutdownTimeout)));
  shutdownTimer.async_wait([this](boost::system::error_code ec) {
    if (ec) return;
    log(std::to_string(sessions.size()) + " client(s) did not take their final feedback within " +
        "shutdown-timeout: closed");
    std::vector<std::shared_ptr<Session>> rest;
    for (auto& [id, s] : sessions) rest.push_back(s);
    for (auto& s : rest) close_session(s);
  });
}

void Daemon::Impl::finish() {
  shutdownTimer.cancel();
  if (shutdownHooks.empty()) {
    work.reset();
    return;
  }
  // Answers just handed to in-process clients (HTTP) get a moment to be written before
  // their servers close.
  hookTimer.expires_after(std::chrono::milliseconds(kShutdownHookDelayMs));
  hookTimer.async_wait([this](boost::system::error_code) {
    auto hooks = std::move(shutdownHooks);
    shutdownHooks.clear();
    for (auto& hook : hooks) hook();
    work.reset();
  });
}

Daemon::Daemon(DaemonOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}

Daemon::~Daemon() {
  if (impl_->clockThread.joinable()) {
    // run() was left by an exception: stop the clock thread before the members go.
    {
      std::lock_guard lock(impl_->inMutex);
      impl_->inbox.push_back({detail::Input::Kind::Shutdown, 0, {}});
    }
    impl_->inCv.notify_one();
    impl_->clockThread.join();
  }
  impl_->remove_token_file();
}

Status Daemon::listen() { return impl_->listen(); }
std::uint16_t Daemon::bml_port() const { return impl_->boundPort; }
std::string Daemon::token_file() const { return impl_->tokenFile; }
void Daemon::add_tick_sink(std::shared_ptr<TickSink> sink) {
  if (!sink) return;
  impl_->speechSinks = impl_->speechSinks || sink->wants_speech();
  impl_->sinks.push_back(std::move(sink));
}
int Daemon::run() { return impl_->run(); }
asio::io_context& Daemon::io_context() { return impl_->io; }
void Daemon::on_shutdown(std::function<void()> hook) {
  impl_->shutdownHooks.push_back(std::move(hook));
}
void Daemon::submit(std::string text, ExternalCallback callback, std::string owner) {
  asio::post(impl_->io, [impl = impl_.get(), text = std::move(text),
                         callback = std::move(callback), owner = std::move(owner)]() mutable {
    impl->submit(std::move(text), std::move(callback), std::move(owner));
  });
}
// Through the I/O thread, as submit() goes, so that it follows that owner's last submission.
void Daemon::owner_gone(std::string owner) {
  asio::post(impl_->io, [impl = impl_.get(), owner = std::move(owner)]() mutable {
    impl->post_owner_gone(std::move(owner));
  });
}

void Daemon::request_shutdown() {
  asio::post(impl_->io, [impl = impl_.get()] { impl->begin_shutdown(); });
}
std::chrono::steady_clock::time_point Daemon::clock_origin() const { return impl_->origin; }
const DaemonOptions& Daemon::options() const { return impl_->opt; }

DaemonStats Daemon::stats() const {
  DaemonStats s;
  s.clients = impl_->clients;
  s.activeBlocks = impl_->activeBlocks;
  s.preparing = impl_->preparing;
  s.connections = impl_->connections;
  s.refusedConnections = impl_->refused;
  s.documents = impl_->documents;
  s.feedbackLines = impl_->feedbackLines;
  s.droppedLines = impl_->droppedLines;
  s.slowClients = impl_->slowClients;
  s.pausedReads = impl_->pausedReads;
  s.refusedAuth = impl_->refusedAuth;
  s.idleClosed = impl_->idleClosed;
  s.quotaRefused = impl_->quotaRefused;
  s.ticks = impl_->ticks;
  s.time = impl_->clockTime;
  return s;
}

}  // namespace vagus::server
