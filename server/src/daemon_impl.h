// Daemon::Impl, the daemon's state and the jobs of its two threads, shared by the files that
// do them; internal to vagus_server (vagus/server/daemon.h is the API).
//
//   daemon.cpp               the API, listen(), run() and shutdown
//   daemon_connections.cpp   BML connections (I/O thread): accept, auth, framing, idle, output
//   daemon_in_process.cpp    in-process clients (Daemon::submit) and their callbacks
//   daemon_clock.cpp         the clock thread: its loop, stepping, feedback back to the I/O thread
//   daemon_shares.cpp        per-client block and speech shares, and a client's departure
//   daemon_prepare.cpp       documents performed now or prepared in the pools first
//   daemon_instructions.cpp  <?vagus advance|time|status ...?>, and those a TickSink serves
//   daemon_clip.cpp          <?vagus clip start|stop?> and the take it records
//
// Each member says which thread may touch it; a function runs on the thread of its section.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <vector>

#include "vagus/asio.h"

#include "vagus/clip.h"
#include "vagus/feedback.h"
#include "vagus/realizer.h"
#include "vagus/server/daemon.h"
#include "vagus/server/framer.h"
#include "vagus/server/output_path.h"
#include "vagus/server/prepare_pool.h"
#include "vagus/status.h"

namespace vagus::server {
namespace detail {

using Clock = std::chrono::steady_clock;
using tcp = asio::ip::tcp;

constexpr std::size_t kReadChunk = 64 * 1024;

inline std::string warning_line(std::string id, bml::WarningType type, std::string text) {
  return to_xml(Feedback{bml::Warning{std::move(id), type, std::move(text)}});
}

// Quoted input in a warning: printable ASCII only, so that the line stays valid XML whatever
// bytes a client sent.
inline std::string printable(std::string_view text) {
  std::string out(text);
  for (char& c : out)
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) > 0x7e) c = '?';
  return out;
}

inline std::string format_time(double t) {
  char b[40];
  std::snprintf(b, sizeof b, "%.6f", t);
  return b;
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
inline bool counts_as_input(Input::Kind kind) {
  return kind == Input::Kind::Document || kind == Input::Kind::Instruction ||
         kind == Input::Kind::Line;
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

}  // namespace detail

struct Daemon::Impl {
  using Clock = detail::Clock;
  using tcp = detail::tcp;
  using Input = detail::Input;
  using Output = detail::Output;
  using Session = detail::Session;
  using ClipTake = detail::ClipTake;

  explicit Impl(DaemonOptions o);  // daemon.cpp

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

  // Any thread.
  void log(const std::string& line);

  // ===== I/O thread ==========================================================================

  // daemon.cpp
  Status listen();
  void remove_token_file();
  int run();  // the calling thread becomes the I/O thread
  void begin_shutdown();
  void final_flush();
  void finish();

  // daemon_connections.cpp
  void accept();
  void refuse(tcp::socket socket, const std::string& why);
  void read(const std::shared_ptr<Session>& s);
  bool input_full(const Session& s) const;
  void input_taken(const std::unordered_map<ClientId, std::size_t>& taken,
                   const std::unordered_map<ClientId, long long>& blocks);
  bool authenticate(const std::shared_ptr<Session>& s, std::string_view data, std::string& rest);
  void deny_auth(const std::shared_ptr<Session>& s, const std::string& why, bool drain = true);
  void say_and_close(const std::shared_ptr<Session>& s, const std::string& line);
  void sweep_idle();
  std::size_t hand_over(ClientId client, std::vector<BmlMessage>& list, const std::string& owner,
                        const std::string& quotaKey);
  void end_of_input(const std::shared_ptr<Session>& s, boost::system::error_code ec);
  void close_session(const std::shared_ptr<Session>& s);
  void discard_input(const std::shared_ptr<Session>& s,
                     const std::shared_ptr<asio::steady_timer>& timer, std::size_t total);
  void deliver(std::vector<Output>& batch);
  void write(const std::shared_ptr<Session>& s);

  // daemon_in_process.cpp
  void submit(std::string text, ExternalCallback done, std::string owner);
  void deliver_external(std::vector<Output>& batch);
  void release_externals();

  // ===== clock thread ========================================================================

  // daemon_clock.cpp
  double current_time() const;
  double tick_period() const;
  double next_tick() const;
  void collect(std::vector<Output>& batch);
  void hand_back(std::vector<Output>& batch);
  void advance_to(double target, std::vector<Output>& batch);
  void report_speech();
  void sink_reply(ClientId client, std::string line);  // any thread
  void take_sink_reply(Input& in, std::vector<Output>& batch);
  void reply(ClientId client, std::string line, std::vector<Output>& batch);
  void clock_main();

  // daemon_shares.cpp
  void post_owner_gone(std::string owner, ClientId client = 0);  // any thread
  void take_owner_gone(const Input& in, std::vector<Output>& batch);
  void depart(ClientId client, std::vector<Output>& batch);
  void forget_key_if_done(ClientId client);
  void reserve_block(ClientId client);
  bool release_reserved(ClientId client);
  void release_speech(ClientId client, const std::string& block);
  void take_speech(const std::string& key, double seconds);
  std::vector<std::pair<std::uint64_t, std::string>> speech_blocks_of(ClientId client) const;
  void count_block(ClientId client, int change);
  bool over_block_share(const Input& in, std::vector<Output>& batch);

  // daemon_prepare.cpp (start_prepare_pools: at construction)
  void start_prepare_pools();
  PreparePool* pool_for(std::string_view xml) const;
  void perform_document(ClientId client, std::string_view xml, PreparedDocument* prepared,
                        std::vector<Output>& batch);
  void perform_prepared(ClientId client, PreparedDocument& document, std::vector<Output>& batch);
  bool hold_behind_prepared(Input& in);
  void hold(PrepareWait& wait, Input in, bool fromClient = true);
  void document(Input& in, std::vector<Output>& batch);
  void submit(PreparePool& pool, Input& in, std::vector<Output>& batch);
  void take_prepared(std::vector<Output>& batch);
  void prepared(PreparePool::Result& result, std::vector<Output>& batch);
  void settle_prepared(std::vector<Output>& batch);

  // daemon_instructions.cpp
  void instruction(const Input& in, std::vector<Output>& batch);

  // daemon_clip.cpp
  void record_clip(std::vector<Output>& batch);
  void clip_instruction(ClientId client, const std::string& owner, std::string_view argument,
                        std::vector<Output>& batch);
  void finish_clip(ClientId client);
};

}  // namespace vagus::server
