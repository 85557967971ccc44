// Daemon: the BML server behind vagusd. Sockets on one I/O thread, the Realizer on a clock
// thread that owns it (and, through TickSink, whatever draws its FaceState).
//
//   vagus::server::DaemonOptions options;         // zero-config: 127.0.0.1:7500, real time
//   options.bmlPort = 0;                           // pick a free port
//   vagus::server::Daemon daemon(options);
//   if (vagus::Status s = daemon.listen(); !s.ok()) { report(s.message()); return 2; }
//   std::printf("bml-port=%u\n", daemon.bml_port());
//   return daemon.run();                           // until SIGINT/SIGTERM or request_shutdown()
//
// Data path: socket bytes -> BmlFramer (per client, I/O thread) -> inbox (mutex + condition
// variable) -> clock thread: Realizer::perform / step -> feedback, addressed by ClientId ->
// asio::post to the I/O thread -> that client's bounded output queue -> socket, one feedback
// element per line. The clock thread sleeps exactly until Realizer::next_event_time() (or the
// next tick, or new input), so a sync point's feedback leaves within a fraction of a
// millisecond of its scheduled time. docs/DAEMON.md has the protocol, options and limits.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vagus/asio.h"

#include "vagus/face_state.h"
#include "vagus/realizer.h"
#include "vagus/server/framer.h"
#include "vagus/status.h"

namespace vagus::server {

inline constexpr std::uint16_t kDefaultBmlPort = 7500;
inline constexpr std::size_t kDefaultMaxClients = 64;
inline constexpr std::size_t kDefaultMaxOutputQueueBytes = std::size_t{4} << 20;  // 4 MiB
inline constexpr double kDefaultTickRate = 60.0;         // Hz
inline constexpr const char* kDefaultClipOutputDir = "out";
inline constexpr double kDefaultMaxClipSeconds = 1800.0;  // 30 min: ~110 MB at 60 Hz
inline constexpr double kDefaultShutdownTimeout = 2.0;   // seconds
inline constexpr double kDefaultMaxAdvance = 3600.0;     // seconds of virtual time per command
inline constexpr int kShutdownHookDelayMs = 200;  // in-process answers' grace before their servers stop
// Input backpressure (Redis' client-query-buffer-limit): framed bytes a client may have
// waiting for the clock thread before its socket is no longer read. Four maximal documents:
// enough to keep the clock thread busy, small enough that 300 pipelined documents cost
// megabytes, not hundreds.
inline constexpr std::size_t kDefaultMaxInputQueueBytes = 4 * kDefaultMaxDocumentBytes;
// The same across all clients: memory stays bounded however many connect.
inline constexpr std::size_t kDefaultMaxTotalInputBytes = std::size_t{64} << 20;  // 64 MiB
// A client's share of max-active-blocks when --max-blocks-per-client is not given: a quarter,
// so that one client (or one address) leaves three quarters to everyone else.
inline constexpr std::size_t kDefaultBlocksShareDivisor = 4;
// Beyond loopback (a non-loopback bind), unless the options say otherwise: connections per
// peer address, and seconds a connection may send nothing with no block running.
inline constexpr std::size_t kDefaultMaxClientsPerAddress = 8;
inline constexpr double kDefaultIdleTimeout = 300.0;  // seconds
// With a token in force, a connection has this long to send <?vagus auth TOKEN?>.
inline constexpr double kAuthTimeout = 10.0;  // seconds
// How often idle and unauthenticated connections are looked for.
inline constexpr int kIdleSweepMs = 250;

struct DaemonOptions {
  std::string bindAddress = "127.0.0.1";
  std::uint16_t bmlPort = kDefaultBmlPort;  // 0: the system picks a free port
  // Largest BML document (prolog included); longer ones get PARSING_FAILURE and the
  // connection re-synchronises at the next <bml (see BmlFramer).
  std::size_t maxDocumentBytes = kDefaultMaxDocumentBytes;
  // Connections beyond this get one warningFeedback line and are closed.
  std::size_t maxClients = kDefaultMaxClients;
  // Feedback bytes waiting for one client's socket. A client that lets more pile up is
  // disconnected (feedback is never dropped silently); its blocks still run to the end.
  std::size_t maxOutputQueueBytes = kDefaultMaxOutputQueueBytes;
  // The realizer is stepped at this rate (and at every event) so that physiology evolves and
  // every TickSink gets frames; 0 steps only at events and input.
  double tickRate = kDefaultTickRate;
  // Virtual time: the clock starts at 0 and moves only by <?vagus advance S?>.
  bool virtualTime = false;
  // Longest single <?vagus advance S?> (virtual time), to bound the work one line can ask.
  double maxAdvance = kDefaultMaxAdvance;
  // At shutdown, how long clients get to read the final feedback before sockets close.
  double shutdownTimeout = kDefaultShutdownTimeout;
  bool handleSignals = true;  // SIGINT and SIGTERM shut down cleanly (vagusd); off in tests
  bool logConnections = false;  // one stderr line per connect / disconnect
  // Clip recording (<?vagus clip start PATH?>): relative paths go under outputDir; a take
  // keeps at most maxClipSeconds of performance (every realizer step is one frame, about
  // 1 KB), then stops growing and says so.
  std::string outputDir = kDefaultClipOutputDir;
  double maxClipSeconds = kDefaultMaxClipSeconds;
  // vagusd --allow-foreign-stop: any client may stop a clip take or a recording, not only the
  // one that started it (vagus/server/take_owner.h).
  bool allowForeignStop = false;
  RealizerOptions realizer;     // characterId, seed, maxBehavioursPerBlock, maxActiveBlocks

  // ---- trust (docs/DAEMON.md, "Token and protected mode" and "Limits") ----
  // The BML port's token: when set, a connection's first line must be <?vagus auth TOKEN?>.
  // listen() refuses a non-loopback bindAddress without one (protected mode).
  std::string token;
  // Where listen() leaves the token for local clients (mode 0600): "" picks
  // token_file_path(port) (vagus/server/token.h); "-": nowhere. Removed at shutdown.
  std::string tokenFilePath;
  // Framed bytes waiting for the clock thread, per client and in all; over them, sockets are
  // not read until the clock thread has taken its share.
  std::size_t maxInputQueueBytes = kDefaultMaxInputQueueBytes;
  std::size_t maxTotalInputBytes = kDefaultMaxTotalInputBytes;
  // Blocks one client may have scheduled or running; 0: max-active-blocks divided by
  // kDefaultBlocksShareDivisor. Counted per peer address beyond loopback, per connection on
  // loopback, per owner for in-process clients; blocks of a client that left still count.
  std::size_t maxBlocksPerClient = 0;
  // Connections at once from one peer address, 0: no cap. Unset: kDefaultMaxClientsPerAddress
  // on a non-loopback bind, none on loopback (local programs are trusted).
  std::optional<std::size_t> maxClientsPerAddress;
  // Seconds a connection may send nothing while no block of it runs, 0: forever. Unset:
  // kDefaultIdleTimeout on a non-loopback bind, off on loopback.
  std::optional<double> idleTimeout;
};

// Something that runs on the clock thread, next to the realizer: the live renderer, a
// recorder, a state exporter. The clock thread calls start() once before the first tick,
// tick() after every scheduled tick (tickRate) with the realizer's state, and stop() after
// the last feedback at shutdown. Calls come from the one thread that owns the realizer, so
// the state may be read without locks; tick() must not block for long (a slow sink should
// drop frames, not slow the timeline) and must not throw (report errors its own way).
//
// A sink may also serve control instructions (`<?vagus still PATH?>`) and add fields to
// `<?vagus status?>`. An instruction it takes is answered later, from any thread, through
// the LineSender given to attach(); the daemon keeps that client's connection open until the
// answer has gone out, also when the client has closed its sending side.
using LineSender = std::function<void(ClientId client, std::string line)>;

// Feedback lines for an in-process client (Daemon::submit); done on the last call.
using ExternalCallback = std::function<void(std::vector<std::string> lines, bool done)>;

class TickSink {
 public:
  virtual ~TickSink() = default;
  // Before start(), on the thread that calls Daemon::run(): how to answer a client later.
  virtual void attach(LineSender /*send*/) {}
  virtual void start() {}
  virtual void tick(double time, const FaceState& state) = 0;
  // After a realizer step at an event between two ticks (a block's start, a sync point such as
  // an attack's peak), with the state there: a sink that shows the face can show the change
  // without waiting for the next tick. Clock thread; must not block.
  virtual void between_ticks(double /*time*/, const FaceState& /*state*/) {}
  // Shutdown has begun: the face as it was then, before every block is ended.
  virtual void shutting_down(double /*time*/, const FaceState& /*state*/) {}
  virtual void stop() {}
  // A <?vagus COMMAND ARGUMENT?> the daemon does not serve itself, with the state at the
  // clock time it was read. true: taken, and the sink sends exactly one line for it through
  // the LineSender (its answer or a warningFeedback). Clock thread; must not block.
  // `owner` names the sender for the ownership of takes: "tcp:N" for BML connection N, or
  // what an in-process client gave Daemon::submit.
  virtual bool instruction(ClientId /*client*/, std::string_view /*owner*/,
                           std::string_view /*command*/, std::string_view /*argument*/,
                           double /*time*/, const FaceState& /*state*/) {
    return false;
  }
  // The connection `owner` names ("tcp:N", "ws:N") has closed: a take it started may now be
  // stopped by any client (vagus/server/take_owner.h). Clock thread; must not block.
  virtual void owner_gone(std::string_view /*owner*/) {}
  // Fields appended to the <?vagus status ...?> answer: " key=value" pairs. Clock thread.
  virtual std::string status() const { return {}; }
  // A sink that records or plays speech audio says so here; it then gets speech() after every
  // realizer step (events included, so an interruption is seen at its exact time) with the
  // utterances scheduled or playing (Realizer::speech_audio()). One that vanishes before its
  // start + duration was interrupted or replaced at `time`. Clock thread; must not block.
  virtual bool wants_speech() const { return false; }
  virtual void speech(double /*time*/, const std::vector<SpeechAudio>& /*utterances*/) {}
};

// Counters, readable from any thread (also sent as <?vagus status ...?>).
struct DaemonStats {
  std::size_t clients = 0;          // connected now
  std::size_t activeBlocks = 0;     // scheduled or running
  std::size_t preparing = 0;        // documents in the prepare pools (speech, large)
  std::uint64_t connections = 0;    // accepted since start
  std::uint64_t refusedConnections = 0;  // over maxClients
  std::uint64_t documents = 0;      // framed and handed to the realizer
  std::uint64_t feedbackLines = 0;  // produced for clients (feedback and answers)
  std::uint64_t droppedLines = 0;   // addressed to a client that had gone
  std::uint64_t slowClients = 0;    // disconnected for exceeding maxOutputQueueBytes
  std::uint64_t pausedReads = 0;    // times a socket was left unread (maxInputQueueBytes)
  std::uint64_t refusedAuth = 0;    // connections closed for a missing or wrong token
  std::uint64_t idleClosed = 0;     // connections closed by idleTimeout or kAuthTimeout
  std::uint64_t quotaRefused = 0;   // documents refused by maxBlocksPerClient
  std::uint64_t ticks = 0;          // TickSink ticks
  double time = 0.0;                // realizer clock
};

class Daemon {
 public:
  explicit Daemon(DaemonOptions options = {});
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  // Binds and listens on the BML port. Ok, or a description of what failed.
  // A non-loopback bind without options.token is refused (protected mode). With a token,
  // it is left in the token file (DaemonOptions::tokenFilePath), removed when run() ends.
  Status listen();
  std::uint16_t bml_port() const;
  std::string token_file() const;  // after listen(): the token file written, or ""  // after listen(): the actual port (also when 0 was asked)

  // Before run(): adds a sink on the clock thread.
  void add_tick_sink(std::shared_ptr<TickSink> sink);

  // A client inside the process (the HTTP server, a test): `text` holds BML documents and
  // <?vagus ...?> instructions, as a TCP client would send them, then its input ends. Every
  // feedback line they cause reaches `callback` (on the I/O thread, in order, a batch at a
  // time); the last call has done = true, once every block it started has ended and every
  // instruction was answered (or at shutdown). Thread-safe.
  // `owner` names the sender across submits (one WebSocket), for the ownership of takes;
  // empty: this submit alone ("local:N").
  void submit(std::string text, ExternalCallback callback, std::string owner = {});
  // The in-process client `owner` (one WebSocket) has gone: its takes may be stopped by any
  // client, as those of a closed TCP connection may. Thread-safe.
  void owner_gone(std::string owner);

  // The I/O thread's context, for servers that share it (vagus::http::HttpServer); run()
  // runs it. Hooks added by on_shutdown() run on it after the final feedback has gone out,
  // before run() returns (to stop those servers).
  asio::io_context& io_context();
  void on_shutdown(std::function<void()> hook);

  // Serves until shutdown; the calling thread becomes the I/O thread. Returns 0 after a
  // clean shutdown (every block ended with feedback, queues flushed or timed out).
  int run();

  // Thread-safe: begins the shutdown that SIGINT/SIGTERM begins.
  void request_shutdown();

  // Real time: the steady_clock instant that is time 0 on the realizer's clock.
  std::chrono::steady_clock::time_point clock_origin() const;
  DaemonStats stats() const;
  const DaemonOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vagus::server
