#include "vagus/server/daemon.h"

#include <unistd.h>

#include <algorithm>
#include <map>
#include <array>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <deque>
#include <cstdio>
#include <cstdlib>
#include <cctype>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <variant>
#include <vector>

#include "vagus/asio.h"
#include "vagus/server/prepare_pool.h"

#include "vagus/clip.h"
#include "vagus/feedback.h"
#include "vagus/server/output_path.h"
#include "vagus/server/take_owner.h"
#include "vagus/server/token.h"

namespace vagus::server {
namespace {

using Clock = std::chrono::steady_clock;
using asio::ip::tcp;

constexpr std::size_t kReadChunk = 64 * 1024;
// What a connection may send before its <?vagus auth TOKEN?> line is complete: the line
// itself, with room for leading whitespace.
constexpr std::size_t kMaxAuthLineBytes = kMaxTokenBytes + 64;
constexpr std::string_view kAuthPrefix = "<?vagus auth ";
// A refused connection is closed after its warning only once what it sent meanwhile has been
// read (closing with unread input resets the connection, and the warning may be lost), for at
// most this long and this much.
constexpr int kRefusedDrainMs = 500;
constexpr std::size_t kMaxRefusedDrainBytes = std::size_t{1} << 20;
constexpr double kInf = std::numeric_limits<double>::infinity();
// The most the clock thread works through a backlog of input before it steps the realizer to
// now and sends what is due: a burst of costly documents from one client (each bounded by the
// parser's caps) then delays everyone else's feedback by about one document, not the burst.
constexpr auto kClockSlice = std::chrono::milliseconds(1);
// The quota key of the blocks left behind by loopback connections that have closed: together
// they hold one share of max-active-blocks (a connection's own key is per connection there).
constexpr std::string_view kDepartedLoopbackKey = "departed:loopback";

std::string warning_line(std::string id, bml::WarningType type, std::string text) {
  return to_xml(Feedback{bml::Warning{std::move(id), type, std::move(text)}});
}

// Quoted input in a warning: printable ASCII only, so that the line stays valid XML whatever
// bytes a client sent.
std::string printable(std::string_view text) {
  std::string out(text);
  for (char& c : out)
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) > 0x7e) c = '?';
  return out;
}

std::string format_time(double t) {
  char b[40];
  std::snprintf(b, sizeof b, "%.6f", t);
  return b;
}

// Whether a document may hold <speech>, and so goes to the speech pool: a cheap over-estimate
// (element names are literal in XML, so every <speech> passes).
bool mentions_speech(std::string_view xml) { return xml.find("speech") != std::string_view::npos; }

// The id of a document's root element, for a warning about a document that is not parsed
// (the framer reads it on the way).
std::string root_id(std::string_view xml) {
  BmlFramer framer;
  std::vector<BmlMessage> frames;
  framer.feed(xml, frames);
  framer.finish(frames);
  for (const BmlMessage& f : frames)
    if (f.kind == BmlMessage::Kind::Document || f.kind == BmlMessage::Kind::Oversize)
      return printable(f.blockId);
  return {};
}

// What the I/O thread hands to the clock thread, in stream order per client.
struct Input {
  enum class Kind {
    Document,     // perform it
    Instruction,  // <?vagus ...?>
    Line,         // a ready feedback line for the client (framer warnings)
    EndOfInput,   // the client will send nothing more (it may still read)
    SinkReply,    // a TickSink's late answer to an instruction it took
    Shutdown,
    Prepared,     // a prepare pool has finished a document (Impl::preparedDocs)
    OwnerGone,    // the connection `owner` names has closed (take_owner.h)
  };
  Input(Kind k, ClientId c, std::string t = {}, std::string o = {}, std::string q = {},
        std::string b = {})
      : kind(k), client(c), text(std::move(t)), owner(std::move(o)), quotaKey(std::move(q)),
        blockId(std::move(b)) {}
  Kind kind;
  ClientId client;
  std::string text;
  std::string owner;  // Instruction: who sent it ("tcp:N", or what submit() was given); OwnerGone: who left
  std::string quotaKey;  // Document: whose share of max-active-blocks its block counts against
  std::string blockId;   // Document: the root's id, when the framer read it
  // Held behind a preparation: input bytes not yet reported taken, so that the client's
  // socket stays paused by its input cap until this input is performed.
  std::size_t untakenBytes = 0;
};

// Input bytes a client has waiting for the clock thread (the backpressure count).
bool counts_as_input(Input::Kind kind) {
  return kind == Input::Kind::Document || kind == Input::Kind::Instruction ||
         kind == Input::Kind::Line;
}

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

// What the clock thread hands back: a line for a client, or "close once flushed".
struct Output {
  ClientId client = 0;
  std::string line;
  bool close = false;
};

struct Session {
  Session(tcp::socket s, ClientId i, FramerOptions framing)
      : socket(std::move(s)), id(i), owner("tcp:" + std::to_string(i)), framer(framing) {}
  tcp::socket socket;
  ClientId id;
  std::string owner;
  std::string peer;      // the peer's address
  std::string quotaKey;  // its share of max-active-blocks: per address, or per connection on loopback
  BmlFramer framer;
  bool authenticated = false;  // no token in force, or <?vagus auth TOKEN?> received
  std::string preAuth;         // the auth line so far (at most kMaxAuthLineBytes)
  std::size_t queuedBytes = 0; // framed input in the inbox, not yet taken by the clock thread
  bool paused = false;         // not being read until queuedBytes drains
  bool drainBeforeClose = false;  // refused mid-input: read its input away, then close
  std::size_t liveBlocks = 0;  // as the clock thread last reported them (idle timeout)
  Clock::time_point connected = Clock::now(), lastInput = connected;
  std::array<char, kReadChunk> readBuf{};
  std::string pending;   // lines not yet handed to the socket
  std::string inFlight;  // the write in progress
  bool writing = false;
  bool closeAfterFlush = false;
  bool closed = false;
  bool inputEnded = false;
};

// One clip take (Impl::clipTake). At namespace scope, because clang cannot default-construct
// a nested class with member initializers inside the class that encloses it.
struct ClipTake {
  ClientId client = 0;
  std::string owner;       // who may stop it (take_owner.h)
  std::filesystem::path file;
  std::string asked;       // the path as the client wrote it, confined under outputDir
  double start = 0.0;
  ClipRecorder recorder;
  bool full = false;       // maxClipSeconds reached: no more frames
};

}  // namespace

struct Daemon::Impl {
  explicit Impl(DaemonOptions o) : opt(std::move(o)), realizer(opt.realizer) {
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

  DaemonOptions opt;
  // The limits in force, defaults resolved by the bind (docs/DAEMON.md, "Limits").
  bool loopbackBind = true;
  std::size_t blocksShare = 0;
  std::size_t clientsPerAddress = 0;  // 0: no cap
  double idleTimeout = 0.0;           // 0: off

  // ---- I/O thread -------------------------------------------------------------------------
  asio::io_context io{1};
  asio::executor_work_guard<asio::io_context::executor_type> work = asio::make_work_guard(io);
  tcp::acceptor acceptor{io};
  asio::signal_set signals{io};
  asio::steady_timer shutdownTimer{io};
  std::unordered_map<ClientId, std::shared_ptr<Session>> sessions;
  ClientId nextClient = 1;
  bool stopping = false;       // shutdown begun: accept nothing, perform nothing new
  bool finalFlushing = false;  // the clock thread is done; close sessions once flushed
  std::uint16_t boundPort = 0;
  std::vector<BmlMessage> frames;   // scratch
  // Clients inside the process (the HTTP side): their lines go to a callback, not a socket.
  std::unordered_map<ClientId, ExternalCallback> externals;
  std::vector<std::function<void()>> shutdownHooks;
  asio::steady_timer hookTimer{io};
  asio::steady_timer idleTimer{io};
  std::size_t queuedTotal = 0;  // Session::queuedBytes of every session
  std::unordered_map<std::string, std::size_t> connectionsByAddress;
  std::string tokenFile;  // written by listen(), removed when run() ends

  // ---- handed across ------------------------------------------------------------------------
  std::mutex inMutex;
  std::condition_variable inCv;
  std::vector<Input> inbox;

  // ---- clock thread -------------------------------------------------------------------------
  Realizer realizer;
  std::vector<std::shared_ptr<TickSink>> sinks;
  bool speechSinks = false;  // some sink wants_speech()
  Clock::time_point origin = Clock::now();  // fixed at construction: readable from any thread
  std::thread clockThread;
  double virtualNow = 0.0;
  double lastStep = 0.0;
  std::uint64_t tickIndex = 0;
  // Blocks accepted and not yet ended, per client: a client that has stopped sending is
  // disconnected once its last block has ended and its feedback is flushed.
  std::unordered_map<ClientId, std::unordered_set<std::string>> liveBlocks;
  // The share of max-active-blocks: live blocks per quota key (Input::quotaKey), and the key
  // of each client with live blocks. A client that has gone keeps counting until they end.
  std::unordered_map<std::string, std::size_t> blocksByKey;
  // Seconds of speech audio held by blocks that have not ended, per quota key, and each such
  // block's seconds, with its order of arrival (kMaxSpeechSecondsPerShare).
  std::unordered_map<std::string, double> speechByKey;
  struct HeldSpeech {
    double seconds = 0.0;
    std::uint64_t order = 0;
  };
  std::map<std::pair<ClientId, std::string>, HeldSpeech> blockSpeech;
  std::uint64_t speechOrder = 0;
  std::unordered_map<ClientId, std::string> clientKey;
  // Documents of each client in a prepare pool: each holds a slot of its share from the
  // moment it passes the share check, so that what is in flight counts exactly. When a
  // loopback connection goes with more than the departed share has room for, the excess is
  // cancelled and dropped when the pool hands it back.
  std::unordered_map<ClientId, std::size_t> reservedBlocks;
  std::unordered_map<ClientId, std::size_t> cancelledDocs;
  // Handed back to the I/O thread with the next batch: input bytes taken from the inbox, and
  // the change in live blocks, per client.
  std::unordered_map<ClientId, std::size_t> takenBytes;
  std::unordered_map<ClientId, long long> blockDelta;
  std::unordered_set<ClientId> inputEnded;
  // Instructions taken by a TickSink and not yet answered, per client: like a live block,
  // an owed answer keeps a half-closed connection open.
  std::unordered_map<ClientId, std::size_t> owedReplies;
  // A performance being recorded as a clip (<?vagus clip start PATH?>): every state the
  // realizer produces, ticks and events alike, until <?vagus clip stop?> or shutdown.
  std::optional<ClipTake> clipTake;
  std::thread clipWriter;    // writes the last finished take's file off the clock thread
  std::shared_ptr<const OutputDir> clipOutput;  // opened at the first take

  // ---- any thread ---------------------------------------------------------------------------
  std::atomic<std::size_t> clients{0}, activeBlocks{0};
  std::atomic<std::uint64_t> connections{0}, refused{0}, documents{0}, feedbackLines{0},
      droppedLines{0}, slowClients{0}, ticks{0}, pausedReads{0}, refusedAuth{0}, idleClosed{0},
      quotaRefused{0};
  // Set by begin_shutdown(), read by the clock thread between inputs: a backlog in hand is
  // not performed once shutdown has begun.
  std::atomic<bool> shutdownRequested{false};
  std::atomic<double> clockTime{0.0};

  // ---- speech synthesis and large parses off the clock thread (prepare_pool.h) -------------
  // Documents the pools have prepared, guarded by inMutex; an Input::Kind::Prepared in the
  // inbox wakes the clock thread for them.
  std::deque<PreparePool::Result> preparedDocs;
  // Clock thread: a client with a document in the pool, and its later inputs held behind it
  // so that they are performed in the order it sent them.
  struct PrepareWait {
    bool preparing = false;
    std::size_t documentBytes = 0;  // of the document in the pool, when it mentions speech
    std::size_t pendingBytes = 0;   // of it and of the held documents that mention speech
    std::deque<Input> held;
    std::size_t heldBytes = 0;      // at most kMaxHeldInputBytesPerClient
    std::size_t dropped = 0;        // inputs that did not fit, told once the wait ends
  };
  std::unordered_map<ClientId, PrepareWait> prepareWaits;
  // Documents in the pools, all clients together: changed by the clock thread, read by stats().
  std::atomic<std::size_t> preparing{0};
  bool settling = false;      // settle_prepared() is running (it does not nest)
  // Last members: their workers are stopped before anything they hand results to goes.
  std::unique_ptr<PreparePool> speechPool;  // documents with <speech>, when synthesis is on
  std::unique_ptr<PreparePool> largePool;   // documents of kMinLargeDocumentBytes or more

  void log(const std::string& line) { std::fprintf(stderr, "vagusd: %s\n", line.c_str()); }

  // ===== I/O thread ==========================================================================

  Status listen() {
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

  void remove_token_file() {
    if (tokenFile.empty()) return;
    ::unlink(tokenFile.c_str());
    tokenFile.clear();
  }

  void accept() {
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

  void refuse(tcp::socket socket, const std::string& why) {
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

  void read(const std::shared_ptr<Session>& s) {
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

  bool input_full(const Session& s) const {
    return s.queuedBytes >= opt.maxInputQueueBytes || queuedTotal >= opt.maxTotalInputBytes;
  }

  // Posted by the clock thread: what it took from the inbox and how the live blocks changed.
  void input_taken(const std::unordered_map<ClientId, std::size_t>& taken,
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
  bool authenticate(const std::shared_ptr<Session>& s, std::string_view data, std::string& rest) {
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
  void deny_auth(const std::shared_ptr<Session>& s, const std::string& why, bool drain = true) {
    ++refusedAuth;
    if (opt.logConnections) log("client " + std::to_string(s->id) + " from " + s->peer + ": " + why);
    s->drainBeforeClose = drain;
    say_and_close(s, warning_line("", bml::WarningType::CannotCreateBehaviour, why));
  }

  // One last line, then the connection closes once it is written; nothing more is read.
  void say_and_close(const std::shared_ptr<Session>& s, const std::string& line) {
    s->pending += line;
    s->pending += '\n';
    s->closeAfterFlush = true;
    s->inputEnded = true;
    write(s);
  }

  // Idle and unauthenticated connections (docs/DAEMON.md, "Limits").
  void sweep_idle() {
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
  std::size_t hand_over(ClientId client, std::vector<BmlMessage>& list, const std::string& owner,
                        const std::string& quotaKey) {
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
  void end_of_input(const std::shared_ptr<Session>& s, boost::system::error_code ec) {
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

  void close_session(const std::shared_ptr<Session>& s) {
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

  void discard_input(const std::shared_ptr<Session>& s,
                     const std::shared_ptr<asio::steady_timer>& timer, std::size_t total) {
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

  // Any thread: the takes of `owner` become anyone's to stop (take_owner.h).
  // `client`: the BML connection that closed, 0 for an in-process one.
  void post_owner_gone(std::string owner, ClientId client = 0) {
    std::lock_guard lock(inMutex);
    inbox.push_back({Input::Kind::OwnerGone, client, {}, std::move(owner)});
    inCv.notify_one();
  }

  void take_owner_gone(const Input& in, std::vector<Output>& batch) {
    if (clipTake && clipTake->owner == in.owner) clipTake->owner = gone_owner(in.owner);
    for (auto& sink : sinks) sink->owner_gone(in.owner);
    if (in.client != 0) depart(in.client, batch);
  }

  // A connection that closed keeps its blocks running (docs/DAEMON.md). Beyond loopback they
  // go on counting against its address. On loopback, where each connection has its own share,
  // they move to one share for all the connections that have gone, and those beyond it end
  // now: connecting, leaving endless blocks and going again cannot fill max-active-blocks.
  void depart(ClientId client, std::vector<Output>& batch) {
    auto key = clientKey.find(client);
    if (key == clientKey.end() || key->second.starts_with("address:")) return;
    auto live = liveBlocks.find(client);
    const std::size_t running = live == liveBlocks.end() ? 0 : live->second.size();
    auto reserved = reservedBlocks.find(client);
    const std::size_t inPool = reserved == reservedBlocks.end() ? 0 : reserved->second;
    const std::size_t mine = running + inPool;
    if (auto it = blocksByKey.find(key->second); it != blocksByKey.end()) {
      it->second -= std::min(mine, it->second);
      if (it->second == 0) blocksByKey.erase(it);
    }
    // Its speech seconds move with its blocks.
    double speech = 0.0;
    for (auto it = blockSpeech.lower_bound({client, std::string()});
         it != blockSpeech.end() && it->first.first == client; ++it)
      speech += it->second.seconds;
    take_speech(key->second, speech);
    if (speech > 0.0) speechByKey[std::string(kDepartedLoopbackKey)] += speech;
    key->second = std::string(kDepartedLoopbackKey);
    std::size_t& pool = blocksByKey[key->second];
    pool += mine;
    if (pool > blocksShare) {
      // Documents still in a pool go first: they have not begun.
      const std::size_t over = std::min(pool - blocksShare, mine);
      const std::size_t cancel = std::min(over, inPool);
      if (cancel > 0) {
        pool -= cancel;
        cancelledDocs[client] += cancel;
        if ((reserved->second -= cancel) == 0) reservedBlocks.erase(reserved);
      }
      if (over > cancel) {
        realizer.end_blocks_of(client, lastStep, running - (over - cancel));
        collect(batch);  // their end feedback, for nobody; count_block() lowers the pool
      }
    }
    // The same for speech: its newest speech blocks end until the departed share's audio fits.
    for (const auto& [order, block] : speech_blocks_of(client)) {
      auto held = speechByKey.find(std::string(kDepartedLoopbackKey));
      if (held == speechByKey.end() || held->second <= kMaxSpeechSecondsPerShare) break;
      realizer.end_block(client, block, lastStep);
      collect(batch);  // release_speech() lowers the share
    }
    if (auto it = blocksByKey.find(std::string(kDepartedLoopbackKey));
        it != blocksByKey.end() && it->second == 0)
      blocksByKey.erase(it);
    forget_key_if_done(client);
  }

  // A client's quota key is kept while anything of it counts, or may yet count, against its
  // share: live blocks, documents in a pool, or inputs held behind them. Once its loopback
  // connection has gone, that key is the departed share's.
  void forget_key_if_done(ClientId client) {
    if (liveBlocks.contains(client) || reservedBlocks.contains(client) ||
        cancelledDocs.contains(client) || prepareWaits.contains(client))
      return;
    clientKey.erase(client);
  }

  // A document of `client` went to a pool: it holds a slot of its share until it is back.
  void reserve_block(ClientId client) {
    auto key = clientKey.find(client);
    if (key == clientKey.end()) return;
    ++reservedBlocks[client];
    ++blocksByKey[key->second];
  }

  // A document of `client` is back from a pool: its slot is free again, and the block it
  // begins counts instead. False when it was cancelled because its connection had gone.
  bool release_reserved(ClientId client) {
    if (auto c = cancelledDocs.find(client); c != cancelledDocs.end()) {
      if (--c->second == 0) cancelledDocs.erase(c);
      return false;
    }
    auto r = reservedBlocks.find(client);
    if (r == reservedBlocks.end()) return true;
    if (--r->second == 0) reservedBlocks.erase(r);
    if (auto key = clientKey.find(client); key != clientKey.end())
      if (auto it = blocksByKey.find(key->second); it != blocksByKey.end() && --it->second == 0)
        blocksByKey.erase(it);
    return true;
  }

  // Performs a document or instruction for an in-process client (Daemon::submit).
  void submit(std::string text, ExternalCallback done, std::string owner) {
    if (stopping) {
      done({warning_line("", bml::WarningType::CannotCreateBehaviour,
                         "the daemon is shutting down: not performed")},
           true);
      return;
    }
    ClientId id = nextClient++;
    if (owner.empty()) owner = "local:" + std::to_string(id);
    externals.emplace(id, std::move(done));
    BmlFramer framer(FramerOptions{.maxDocumentBytes = opt.maxDocumentBytes});
    frames.clear();
    framer.feed(text, frames);
    std::size_t dropped = framer.finish(frames);
    hand_over(id, frames, owner, owner);
    {
      std::lock_guard lock(inMutex);
      if (dropped > 0)
        inbox.push_back({Input::Kind::Line, id,
                         warning_line("", bml::WarningType::ParsingFailure,
                                      "incomplete document (" + std::to_string(dropped) +
                                          " bytes) not performed")});
      inbox.push_back({Input::Kind::EndOfInput, id, {}});
    }
    inCv.notify_one();
  }

  // Gathers each external client's lines of one batch into one callback call.
  void deliver_external(std::vector<Output>& batch) {
    std::unordered_map<ClientId, std::vector<std::string>> lines;
    std::vector<ClientId> order, closed;
    for (auto& o : batch) {
      if (!externals.contains(o.client)) continue;
      auto [it, fresh] = lines.try_emplace(o.client);
      if (fresh) order.push_back(o.client);
      if (!o.line.empty()) it->second.push_back(o.line);
      if (o.close) closed.push_back(o.client);
    }
    std::erase_if(batch, [&](const Output& o) { return lines.contains(o.client); });
    for (ClientId id : order) {
      bool done = std::find(closed.begin(), closed.end(), id) != closed.end();
      auto it = externals.find(id);
      ExternalCallback cb = done ? std::move(it->second) : it->second;
      if (done) externals.erase(it);
      if (cb) cb(std::move(lines[id]), done);
    }
  }

  // Shutdown: every external client that is still waiting is told it is done.
  void release_externals() {
    auto rest = std::move(externals);
    externals.clear();
    for (auto& [id, cb] : rest)
      if (cb) cb({}, true);
  }

  void deliver(std::vector<Output>& batch) {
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

  void write(const std::shared_ptr<Session>& s) {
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

  void begin_shutdown() {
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
  void final_flush() {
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

  void finish() {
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

  // ===== clock thread ========================================================================

  double current_time() const {
    if (opt.virtualTime) return virtualNow;
    return std::chrono::duration<double>(Clock::now() - origin).count();
  }

  double tick_period() const { return opt.tickRate > 0 ? 1.0 / opt.tickRate : kInf; }
  double next_tick() const {
    return opt.tickRate > 0 ? static_cast<double>(tickIndex) / opt.tickRate : kInf;
  }

  void collect(std::vector<Output>& batch) {
    for (auto& ev : realizer.take_feedback()) {
      if (const auto* p = std::get_if<BlockProgress>(&ev.feedback)) {
        auto colon = p->id.rfind(':');
        if (colon != std::string::npos) {
          std::string block = p->id.substr(0, colon);
          if (p->id.compare(colon + 1, std::string::npos, "end") == 0) {
            release_speech(ev.client, block);
            auto it = liveBlocks.find(ev.client);
            if (it != liveBlocks.end() && it->second.erase(block) > 0) {
              if (it->second.empty()) liveBlocks.erase(it);
              count_block(ev.client, -1);
            }
          } else if (liveBlocks[ev.client].insert(block).second) {
            count_block(ev.client, +1);
          }
        }
      } else if (const auto* pr = std::get_if<PredictionFeedback>(&ev.feedback)) {
        if (liveBlocks[ev.client].insert(pr->blockId).second) count_block(ev.client, +1);
      }
      batch.push_back({ev.client, to_xml(ev.feedback), false});
    }
  }

  // The speech seconds a block held go back to its client's share once it ends.
  void release_speech(ClientId client, const std::string& block) {
    auto it = blockSpeech.find({client, block});
    if (it == blockSpeech.end()) return;
    if (auto key = clientKey.find(client); key != clientKey.end())
      take_speech(key->second, it->second.seconds);
    blockSpeech.erase(it);
  }

  void take_speech(const std::string& key, double seconds) {
    auto held = speechByKey.find(key);
    if (held == speechByKey.end()) return;
    held->second -= seconds;
    if (held->second <= 1e-6) speechByKey.erase(held);
  }

  // The speech blocks of `client` still held, newest first.
  std::vector<std::pair<std::uint64_t, std::string>> speech_blocks_of(ClientId client) const {
    std::vector<std::pair<std::uint64_t, std::string>> found;
    for (auto it = blockSpeech.lower_bound({client, std::string()});
         it != blockSpeech.end() && it->first.first == client; ++it)
      found.emplace_back(it->second.order, it->first.second);
    std::sort(found.rbegin(), found.rend());
    return found;
  }

  // A block of `client` began (+1) or ended (-1): its quota key's count and the I/O thread's.
  void count_block(ClientId client, int change) {
    blockDelta[client] += change;
    auto key = clientKey.find(client);
    if (key == clientKey.end()) return;  // blocks of a client that never sent a document
    auto it = blocksByKey.find(key->second);
    if (change > 0) {
      ++blocksByKey[key->second];
    } else if (it != blocksByKey.end() && --it->second == 0) {
      blocksByKey.erase(it);
    }
    if (change < 0) forget_key_if_done(client);
  }

  // The per-client share of max-active-blocks (docs/DAEMON.md, "Limits"): true when the
  // document was refused with a warning.
  // A client whose loopback connection has gone counts against the departed share, also for
  // the inputs it left held behind a document in a pool.
  bool over_block_share(const Input& in, std::vector<Output>& batch) {
    if (in.quotaKey.empty()) return false;
    auto known = clientKey.find(in.client);
    const std::string key = known != clientKey.end() && known->second == kDepartedLoopbackKey
                                ? known->second
                                : in.quotaKey;
    auto it = blocksByKey.find(key);
    if (it == blocksByKey.end() || it->second < blocksShare) {
      clientKey[in.client] = key;
      return false;
    }
    ++quotaRefused;
    reply(in.client,
          warning_line(in.blockId, bml::WarningType::CannotCreateBehaviour,
                       "block refused: this client already has " + std::to_string(it->second) +
                           " blocks scheduled or running (max-blocks-per-client=" +
                           std::to_string(blocksShare) + ")"),
          batch);
    return true;
  }

  // The clock thread's batch, the inbox bytes it took and the block changes, to the I/O thread.
  void hand_back(std::vector<Output>& batch) {
    if (batch.empty() && takenBytes.empty() && blockDelta.empty()) return;
    for (const auto& o : batch) feedbackLines += o.line.empty() ? 0 : 1;
    asio::post(io, [this, out = std::move(batch), taken = std::move(takenBytes),
                    blocks = std::move(blockDelta)]() mutable {
      input_taken(taken, blocks);
      deliver(out);
    });
    batch = {};
    takenBytes = {};
    blockDelta = {};
  }

  // Steps the realizer through every event and tick up to `target`, in time order, so that
  // sync points fire at their own times even when the thread woke late.
  void advance_to(double target, std::vector<Output>& batch) {
    if (target < lastStep) target = lastStep;
    if (!opt.virtualTime && opt.tickRate > 0 && next_tick() < target - tick_period()) {
      // Real time fell behind (a slow sink, a busy machine): drop the missed ticks.
      tickIndex = static_cast<std::uint64_t>(std::floor(target * opt.tickRate));
    }
    while (true) {
      double event = realizer.next_event_time();
      double tick = next_tick();
      double next = std::min(event, tick);
      if (!(next <= target)) break;
      if (next < lastStep) next = lastStep;
      realizer.step(next);
      lastStep = next;
      collect(batch);
      report_speech();
      record_clip(batch);
      if (tick <= next) {
        ++tickIndex;
        ++ticks;
        for (auto& sink : sinks) sink->tick(next, realizer.state());
      } else if (!(realizer.next_event_time() > next)) {
        // An event the step did not consume: do not spin on it; the final step below runs.
        break;
      }
    }
    if (target > lastStep || realizer.now() < target) {
      realizer.step(target);
      lastStep = target;
      report_speech();
      record_clip(batch);
    }
    collect(batch);
  }

  // ---- clip recording ----
  void record_clip(std::vector<Output>& batch) {
    if (!clipTake || clipTake->full) return;
    if (lastStep - clipTake->start > opt.maxClipSeconds) {
      clipTake->full = true;
      reply(clipTake->client,
            warning_line("", bml::WarningType::CannotCreateBehaviour,
                         "clip " + clipTake->asked + " is full: max-clip-seconds=" +
                             format_time(opt.maxClipSeconds) +
                             " reached, later frames are not recorded"),
            batch);
      return;
    }
    clipTake->recorder.add(realizer.state());
  }

  void clip_instruction(ClientId client, const std::string& owner, std::string_view argument,
                        std::vector<Output>& batch) {
    auto refuse = [&](const std::string& why,
                      bml::WarningType type = bml::WarningType::ParsingFailure) {
      reply(client, warning_line("", type, why), batch);
    };
    std::istringstream words{std::string(argument)};
    std::string verb;
    words >> verb;
    std::string path;
    std::getline(words >> std::ws, path);
    while (!path.empty() && std::isspace(static_cast<unsigned char>(path.back()))) path.pop_back();
    if (verb == "start") {
      if (clipTake) return refuse("a clip is already being recorded (" + clipTake->asked + ")");
      if (path.empty()) return refuse("<?vagus clip start PATH?> needs a path (a .json file)");
      if (Status rule = check_output_path(path); !rule.ok())
        return refuse("clip " + quote_output_path(path) + " not recorded: " + rule.message());
      std::filesystem::path file(path);
      if (file.extension() != ".json")
        return refuse("clip " + path + " not recorded: the path must end in .json");
      if (!clipOutput) clipOutput = std::make_shared<const OutputDir>(opt.outputDir);
      if (!clipOutput->error().empty())
        return refuse("clip " + path + " not recorded: " + clipOutput->error(),
                      bml::WarningType::CannotCreateBehaviour);
      file = (std::filesystem::path(opt.outputDir) / file).lexically_normal();
      clipTake.emplace();
      clipTake->client = client;
      clipTake->owner = owner;
      clipTake->file = file;
      clipTake->asked = path;
      clipTake->start = lastStep;
      clipTake->recorder.add(realizer.state());
      reply(client, "<?vagus clip start " + file.string() + "?>", batch);
    } else if (verb == "stop") {
      if (!clipTake) return refuse("<?vagus clip stop?> with no clip being recorded");
      if (std::string why = foreign_stop_refusal("clip take " + clipTake->asked, clipTake->owner,
                                                 owner, opt.allowForeignStop);
          !why.empty())
        return refuse(why, bml::WarningType::CannotCreateBehaviour);
      finish_clip(client);
    } else {
      refuse("<?vagus clip " + printable(argument) + "?>: expected clip start PATH or clip stop");
    }
  }

  // Ends the take now: the clip is playable by vg:animation at once (named after the file),
  // and its file is written off the clock thread; the answer goes to `client` then.
  void finish_clip(ClientId client) {
    ClipTake take = std::move(*clipTake);
    clipTake.reset();
    if (!take.full) take.recorder.add(realizer.state());
    Clip clip = take.recorder.finish(take.file.stem().string());
    std::size_t keys = clip.gaze.size();
    for (const auto& track : clip.tracks) keys += track.keys.size();
    const std::string summary = "frames=" + std::to_string(take.recorder.frames()) +
                                " tracks=" + std::to_string(clip.tracks.size()) +
                                " keys=" + std::to_string(keys) +
                                " duration=" + format_time(lastStep - take.start) +
                                " name=" + clip.name + (take.full ? " full=1" : "");
    std::string text = write_clip(clip);
    realizer.add_clip(std::move(clip));
    if (clipWriter.joinable()) clipWriter.join();
    ++owedReplies[client];
    clipWriter = std::thread([this, client, output = clipOutput, asked = take.asked,
                              file = take.file, text = std::move(text), summary] {
      // Confined and atomic (output_path.h): a clip is never seen half written, and never
      // written through a symlink. Nothing may end this thread: the client gets a warning.
      std::string error;
      try {
        error = output->write_file(asked, text).message();
      } catch (const std::exception& e) {
        error = e.what();
        log("clip " + file.string() + ": " + error);
      }
      if (!error.empty()) {
        sink_reply(client, warning_line("", bml::WarningType::CannotCreateBehaviour,
                                        "clip " + file.string() + " not written (" + summary +
                                            "): " + error));
        return;
      }
      sink_reply(client, "<?vagus clip stop " + summary + " " + file.string() + "?>");
    });
  }

  void report_speech() {
    if (!speechSinks) return;
    auto utterances = realizer.speech_audio();
    for (auto& sink : sinks)
      if (sink->wants_speech()) sink->speech(lastStep, utterances);
  }

  // Any thread: a TickSink's answer goes through the inbox so that it keeps its place after
  // the feedback the clock thread has already produced for that client.
  // Notified under the lock: once the clock thread has taken the reply, the sink's thread is
  // done with this object, so a daemon that has delivered every reply may be destroyed.
  void sink_reply(ClientId client, std::string line) {
    std::lock_guard lock(inMutex);
    inbox.push_back({Input::Kind::SinkReply, client, std::move(line)});
    inCv.notify_one();
  }

  void take_sink_reply(Input& in, std::vector<Output>& batch) {
    if (auto it = owedReplies.find(in.client); it != owedReplies.end() && --it->second == 0)
      owedReplies.erase(it);
    batch.push_back({in.client, std::move(in.text), false});
  }

  void reply(ClientId client, std::string line, std::vector<Output>& batch) {
    batch.push_back({client, std::move(line), false});
  }

  void instruction(const Input& in, std::vector<Output>& batch) {
    std::istringstream words(in.text);
    std::string command;
    words >> command;
    if (command == "advance") {
      std::string arg;
      words >> arg;
      char* end = nullptr;
      double dt = std::strtod(arg.c_str(), &end);
      if (!opt.virtualTime) {
        reply(in.client,
              warning_line("", bml::WarningType::ParsingFailure,
                           "<?vagus advance?> needs a daemon started with --virtual-time"),
              batch);
        return;
      }
      if (arg.empty() || *end != '\0' || !std::isfinite(dt) || dt < 0 || dt > opt.maxAdvance) {
        reply(in.client,
              warning_line("", bml::WarningType::ParsingFailure,
                           "<?vagus advance S?> needs 0 <= S <= max-advance=" +
                               format_time(opt.maxAdvance) + " seconds, got '" +
                               printable(arg) + "'"),
              batch);
        return;
      }
      settle_prepared(batch);
      virtualNow += dt;
      advance_to(virtualNow, batch);
      reply(in.client, "<?vagus time " + format_time(virtualNow) + "?>", batch);
    } else if (command == "time") {
      reply(in.client, "<?vagus time " + format_time(lastStep) + "?>", batch);
    } else if (command == "status") {
      std::string s = "<?vagus status time=" + format_time(lastStep) +
                      " clients=" + std::to_string(clients.load()) +
                      " activeBlocks=" + std::to_string(realizer.active_blocks()) +
                      " preparing=" + std::to_string(preparing.load()) +
                      " documents=" + std::to_string(documents.load()) +
                      " feedbackLines=" + std::to_string(feedbackLines.load()) +
                      " droppedLines=" + std::to_string(droppedLines.load()) +
                      " connections=" + std::to_string(connections.load()) +
                      " refusedConnections=" + std::to_string(refused.load()) +
                      " slowClients=" + std::to_string(slowClients.load()) +
                      " pausedReads=" + std::to_string(pausedReads.load()) +
                      " refusedAuth=" + std::to_string(refusedAuth.load()) +
                      " idleClosed=" + std::to_string(idleClosed.load()) +
                      " quotaRefused=" + std::to_string(quotaRefused.load()) +
                      " ticks=" + std::to_string(ticks.load()) +
                      " virtualTime=" + (opt.virtualTime ? "1" : "0");
      for (const auto& sink : sinks) s += sink->status();
      s += "?>";
      reply(in.client, std::move(s), batch);
    } else if (command == "clip") {
      std::string argument;
      std::getline(words >> std::ws, argument);
      clip_instruction(in.client, in.owner, argument, batch);
    } else {
      std::string argument;
      std::getline(words >> std::ws, argument);
      for (auto& sink : sinks) {
        if (sink->instruction(in.client, in.owner, command, argument, lastStep,
                              realizer.state())) {
          ++owedReplies[in.client];
          return;
        }
      }
      std::string why = command == "still" || command == "record"
                            ? "<?vagus " + command + " ...?> needs live rendering, which is off here"
                            : "unknown instruction <?vagus " + printable(in.text) +
                                  "?> (known: advance S, time, status, clip start PATH, clip stop, still PATH, record start PATH, record stop)";
      reply(in.client, warning_line("", bml::WarningType::ParsingFailure, std::move(why)), batch);
    }
  }

  // ---- speech and large documents off the clock thread ----
  // A document that holds <speech> is prepared (parsed, synthesised) by the speech pool, one
  // of kMinLargeDocumentBytes or more (parsed) by the large-document pool. It is performed when
  // it comes back, at the time it comes back: a block with speech starts after its synthesis.
  // Until then that client's later inputs are held, so that its documents keep their order
  // (composition, APPEND and REPLACE depend on it); other clients are not held.

  void start_prepare_pools() {
    auto prepare = [this](std::string_view xml) { return realizer.prepare(xml); };
    auto done = [this](PreparePool::Result result) {
      std::lock_guard lock(inMutex);  // notified under it, as sink_reply() is
      preparedDocs.push_back(std::move(result));
      inbox.push_back({Input::Kind::Prepared, 0, {}});
      inCv.notify_one();
    };
    if (opt.realizer.synthesizeSpeech)
      speechPool = std::make_unique<PreparePool>(PreparePoolOptions{}, prepare, done);
    largePool = std::make_unique<PreparePool>(
        PreparePoolOptions{.workers = 1, .maxQueued = kMaxQueuedLargeDocuments}, prepare, done);
  }

  // The pool that prepares this document, or null: performed at once.
  PreparePool* pool_for(std::string_view xml) const {
    if (speechPool && mentions_speech(xml)) return speechPool.get();
    if (xml.size() >= kMinLargeDocumentBytes) return largePool.get();
    return nullptr;
  }

  // Performs a document at the current time; `prepared`: its speech already synthesised.
  void perform_document(ClientId client, std::string_view xml, PreparedDocument* prepared,
                        std::vector<Output>& batch) {
    double now = std::max(current_time(), lastStep);
    advance_to(now, batch);
    try {
      if (prepared) realizer.perform(std::move(*prepared), client, now);
      else realizer.perform(xml, client, now);
    } catch (const std::exception& e) {
      // The realizer answers bad BML with feedback; should anything still escape
      // (out of memory), only this document fails, not the daemon.
      batch.push_back({client,
                       warning_line("", bml::WarningType::CannotCreateBehaviour,
                                    std::string("document not performed: ") + e.what()),
                       false});
    }
    advance_to(now, batch);
  }

  // A prepared document, unless its speech would take its share past
  // kMaxSpeechSecondsPerShare: the audio stays in memory until the block ends.
  void perform_prepared(ClientId client, PreparedDocument& document, std::vector<Output>& batch) {
    const double seconds = document.speech_seconds();
    auto key = clientKey.find(client);
    if (!(seconds > 0.0) || key == clientKey.end()) {
      perform_document(client, {}, &document, batch);
      return;
    }
    const std::string quotaKey = key->second;
    const auto heldNow = speechByKey.find(quotaKey);
    const double held = heldNow == speechByKey.end() ? 0.0 : heldNow->second;
    const std::string block = document.block_id();
    if (held + seconds > kMaxSpeechSecondsPerShare) {
      ++quotaRefused;
      batch.push_back({client,
                       warning_line(block, bml::WarningType::CannotCreateBehaviour,
                                    "block refused: its speech (" + format_time(seconds) +
                                        " s) and the " + format_time(held) +
                                        " s this client has scheduled would pass "
                                        "max-speech-seconds-per-share=" +
                                        format_time(kMaxSpeechSecondsPerShare)),
                       false});
      return;
    }
    auto before = liveBlocks.find(client);
    const bool idRunning = before != liveBlocks.end() && before->second.contains(block);
    perform_document(client, {}, &document, batch);
    auto live = liveBlocks.find(client);
    if (!idRunning && live != liveBlocks.end() && live->second.contains(block)) {
      speechByKey[quotaKey] += seconds;
      blockSpeech[{client, block}] = {seconds, ++speechOrder};
    }
  }

  // An input of a client whose document is being synthesised waits behind it.
  bool hold_behind_prepared(Input& in) {
    if (in.kind != Input::Kind::Instruction && in.kind != Input::Kind::Line &&
        in.kind != Input::Kind::EndOfInput)
      return false;
    auto it = prepareWaits.find(in.client);
    if (it == prepareWaits.end()) return false;
    hold(it->second, std::move(in));
    return true;
  }

  // Held input is taken out of the inbox, so it is bounded here: what does not fit is dropped
  // (and counted); the end of input always fits, so that the client is still closed. Client
  // input (`fromClient`) is reported taken only when it is performed (backpressure).
  void hold(PrepareWait& wait, Input in, bool fromClient = true) {
    const std::size_t bytes = in.text.size() + kHeldInputOverheadBytes;
    if (in.kind != Input::Kind::EndOfInput &&
        wait.heldBytes + bytes > kMaxHeldInputBytesPerClient) {
      ++wait.dropped;
      return;
    }
    if (fromClient && counts_as_input(in.kind)) {
      in.untakenBytes = in.text.size();
      // Counted as taken when the clock loop took it from the inbox, just before.
      auto taken = takenBytes.find(in.client);
      if (taken != takenBytes.end()) taken->second -= std::min(taken->second, in.untakenBytes);
    }
    wait.heldBytes += bytes;
    wait.held.push_back(std::move(in));
  }

  void document(Input& in, std::vector<Output>& batch) {
    PreparePool* pool = pool_for(in.text);
    if (pool != speechPool.get() || !pool) {
      auto it = prepareWaits.find(in.client);
      if (it != prepareWaits.end()) hold(it->second, std::move(in));
      else if (pool) submit(*pool, in, batch);
      else perform_document(in.client, in.text, nullptr, batch);
      return;
    }
    auto it = prepareWaits.find(in.client);
    const std::size_t pending = it == prepareWaits.end() ? 0 : it->second.pendingBytes;
    if (pending + in.text.size() > kMaxPendingSpeechBytesPerClient) {
      Input refusal{Input::Kind::Line, in.client,
                    warning_line(root_id(in.text), bml::WarningType::CannotCreateBehaviour,
                                 "document with speech refused: " + std::to_string(pending) +
                                     " bytes of this client's speech documents are waiting "
                                     "for synthesis, and this one (" +
                                     std::to_string(in.text.size()) +
                                     " bytes) would pass max-pending-speech-bytes=" +
                                     std::to_string(kMaxPendingSpeechBytesPerClient))};
      if (it != prepareWaits.end()) hold(it->second, std::move(refusal), false);
      else batch.push_back({in.client, std::move(refusal.text), false});
      return;
    }
    if (it != prepareWaits.end()) {
      const std::size_t before = it->second.held.size();
      const std::size_t bytes = in.text.size();
      hold(it->second, std::move(in));
      if (it->second.held.size() > before) it->second.pendingBytes += bytes;
      return;
    }
    submit(*pool, in, batch);
  }

  // Hands a document to a pool; the client's inputs are held until it is back.
  void submit(PreparePool& pool, Input& in, std::vector<Output>& batch) {
    const bool speech = &pool == speechPool.get();
    const std::size_t bytes = speech ? in.text.size() : 0;
    const std::size_t cap = speech ? kMaxQueuedSpeechDocuments : kMaxQueuedLargeDocuments;
    const std::string id = pool.queued() >= cap ? root_id(in.text) : "";
    if (!pool.submit(in.client, std::move(in.text))) {
      const std::string why =
          speech ? "document with speech refused: " + std::to_string(cap) +
                       " documents of all clients are waiting for synthesis "
                       "(kMaxQueuedSpeechDocuments)"
                 : "large document refused: " + std::to_string(cap) +
                       " documents of all clients are waiting to be parsed "
                       "(kMaxQueuedLargeDocuments)";
      batch.push_back(
          {in.client, warning_line(id, bml::WarningType::CannotCreateBehaviour, why), false});
      return;
    }
    ++preparing;
    reserve_block(in.client);
    PrepareWait& wait = prepareWaits[in.client];
    wait.preparing = true;
    wait.documentBytes = bytes;
    wait.pendingBytes += bytes;
  }

  // Performs the documents the pool has finished, each followed by the inputs its client sent
  // after it, up to the next document that goes to a pool.
  // One at a time from the shared queue, so that a settle_prepared() reached from one of them
  // (an advance held behind it) finds the others there.
  void take_prepared(std::vector<Output>& batch) {
    while (true) {
      PreparePool::Result result;
      {
        std::lock_guard lock(inMutex);
        if (preparedDocs.empty()) return;
        result = std::move(preparedDocs.front());
        preparedDocs.pop_front();
      }
      prepared(result, batch);
    }
  }

  void prepared(PreparePool::Result& result, std::vector<Output>& batch) {
    const ClientId client = result.client;
    --preparing;
    if (!release_reserved(client)) {
      // Its loopback connection went with more than the departed share had room for.
    } else if (!result.error.empty()) {
      batch.push_back({client,
                       warning_line("", bml::WarningType::CannotCreateBehaviour,
                                    "document not performed: " + result.error),
                       false});
    } else {
      perform_prepared(client, result.document, batch);
    }
    auto it = prepareWaits.find(client);
    if (it == prepareWaits.end()) {
      forget_key_if_done(client);
      return;
    }
    it->second.preparing = false;
    it->second.pendingBytes -= it->second.documentBytes;
    it->second.documentBytes = 0;
    // Found again each time: an instruction (advance) may settle other clients meanwhile.
    while ((it = prepareWaits.find(client)) != prepareWaits.end() && !it->second.preparing &&
           !it->second.held.empty()) {
      Input in = std::move(it->second.held.front());
      it->second.held.pop_front();
      it->second.heldBytes -= in.text.size() + kHeldInputOverheadBytes;
      if (in.untakenBytes > 0) takenBytes[client] += in.untakenBytes;
      switch (in.kind) {
        case Input::Kind::Document:
          if (over_block_share(in, batch)) break;
          ++documents;
          if (PreparePool* pool = pool_for(in.text)) {
            if (pool == speechPool.get()) it->second.pendingBytes -= in.text.size();
            submit(*pool, in, batch);
          } else {
            perform_document(client, in.text, nullptr, batch);
          }
          break;
        case Input::Kind::Instruction: instruction(in, batch); break;
        case Input::Kind::Line: batch.push_back({client, std::move(in.text), false}); break;
        case Input::Kind::EndOfInput: inputEnded.insert(client); break;
        default: break;
      }
    }
    if (it != prepareWaits.end() && !it->second.preparing && it->second.held.empty()) {
      if (it->second.dropped > 0)
        batch.push_back({client,
                         warning_line("", bml::WarningType::CannotCreateBehaviour,
                                      std::to_string(it->second.dropped) +
                                          " documents or instructions sent while a document "
                                          "was being prepared were dropped: more than "
                                          "kMaxHeldInputBytesPerClient=" +
                                          std::to_string(kMaxHeldInputBytesPerClient) +
                                          " bytes were waiting behind it"),
                         false});
      prepareWaits.erase(it);
      forget_key_if_done(client);
    }
  }

  // --virtual-time: the clock moves only by <?vagus advance?>, which first waits for every
  // preparation in flight (all clients, so that runs are deterministic) and performs those
  // documents at the current time, as if synthesis and parsing took no time.
  void settle_prepared(std::vector<Output>& batch) {
    if (settling) return;
    settling = true;
    while (preparing > 0) {
      {
        std::unique_lock lock(inMutex);
        inCv.wait(lock, [this] { return !preparedDocs.empty(); });
      }
      take_prepared(batch);
    }
    settling = false;
  }

  void clock_main() {
    for (auto& sink : sinks) sink->start();
    std::vector<Input> items;
    std::vector<Output> batch;
    bool running = true;
    while (running) {
      {
        std::unique_lock lock(inMutex);
        auto ready = [this] { return !inbox.empty(); };
        if (inbox.empty()) {
          double event = realizer.next_event_time();
          // advance_to() has stepped every event up to lastStep; one still reported there was
          // not consumed, so look again shortly instead of spinning on it.
          if (event <= lastStep) event = lastStep + 1e-3;
          double next = opt.virtualTime ? kInf : std::min(event, next_tick());
          if (std::isinf(next)) {
            inCv.wait(lock, ready);
          } else {
            auto deadline = origin + std::chrono::duration_cast<Clock::duration>(
                                         std::chrono::duration<double>(next));
            inCv.wait_until(lock, deadline, ready);
          }
        }
        items.swap(inbox);
      }
      advance_to(current_time(), batch);
      auto sliceStart = Clock::now();
      std::size_t done = 0;
      for (auto& in : items) {
        if (!opt.virtualTime && Clock::now() - sliceStart > kClockSlice) {
          advance_to(current_time(), batch);
          hand_back(batch);
          sliceStart = Clock::now();
        }
        ++done;
        // Input counts as taken (backpressure) once it is handled, not when the batch is: a
        // slice handed back early must not let the I/O thread read past the client's cap.
        if (counts_as_input(in.kind)) takenBytes[in.client] += in.text.size();
        // Shutdown overtakes the backlog: what is still in hand is not performed.
        if (shutdownRequested && in.kind != Input::Kind::Shutdown &&
            in.kind != Input::Kind::SinkReply)
          continue;
        if (hold_behind_prepared(in)) continue;
        switch (in.kind) {
          case Input::Kind::Document:
            if (over_block_share(in, batch)) break;
            ++documents;
            document(in, batch);
            break;
          case Input::Kind::Prepared: take_prepared(batch); break;
          case Input::Kind::Instruction: instruction(in, batch); break;
          case Input::Kind::Line: batch.push_back({in.client, std::move(in.text), false}); break;
          case Input::Kind::EndOfInput: inputEnded.insert(in.client); break;
          case Input::Kind::SinkReply: take_sink_reply(in, batch); break;
          case Input::Kind::OwnerGone: take_owner_gone(in, batch); break;
          case Input::Kind::Shutdown: {
            double now = std::max(current_time(), lastStep);
            advance_to(now, batch);
            for (auto& sink : sinks) sink->shutting_down(now, realizer.state());
            if (clipTake) finish_clip(clipTake->client);  // an open take is kept, like a recording
            realizer.end_all(now);
            collect(batch);
            running = false;
            break;
          }
        }
        if (!running) break;
      }
      if (!running) {
        // Answers owed to clients still go out; documents after the shutdown are not performed.
        for (std::size_t i = done; i < items.size(); ++i)
          if (items[i].kind == Input::Kind::SinkReply) take_sink_reply(items[i], batch);
      }
      items.clear();
      for (auto it = inputEnded.begin(); it != inputEnded.end();) {
        if (!liveBlocks.contains(*it) && !owedReplies.contains(*it)) {
          batch.push_back({*it, {}, true});
          it = inputEnded.erase(it);
        } else {
          ++it;
        }
      }
      activeBlocks = realizer.active_blocks();
      clockTime = lastStep;
      hand_back(batch);
    }
    for (auto& sink : sinks) sink->stop();
    if (clipWriter.joinable()) clipWriter.join();
    // stop() has answered everything its sink had taken (a sink finishes its work there):
    // those answers go out with the final flush. Anything else left in the inbox arrived
    // after shutdown began and is not performed.
    {
      std::lock_guard lock(inMutex);
      for (auto& in : inbox)
        if (in.kind == Input::Kind::SinkReply) take_sink_reply(in, batch);
      inbox.clear();
    }
    hand_back(batch);
    asio::post(io, [this] { final_flush(); });
  }

  int run() {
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
    clockThread = std::thread([this] { clock_main(); });
    io.run();
    if (clockThread.joinable()) clockThread.join();
    remove_token_file();
    return 0;
  }
};

Daemon::Daemon(DaemonOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}

Daemon::~Daemon() {
  if (impl_->clockThread.joinable()) {
    // run() was left by an exception: stop the clock thread before the members go.
    {
      std::lock_guard lock(impl_->inMutex);
      impl_->inbox.push_back({Input::Kind::Shutdown, 0, {}});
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
