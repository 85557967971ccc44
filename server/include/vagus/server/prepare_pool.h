// PreparePool: the daemon's costly document work off the clock thread. A few worker threads
// prepare documents (parse them and synthesise their speech, Realizer::prepare); each result is
// handed to a callback on the worker thread, which passes it to the clock thread's inbox. vagusd
// runs two: one for documents with <speech> (seconds of espeak-ng each), one for large
// documents without (milliseconds of parsing), so that a long synthesis never holds up a parse.
//
//   PreparePool pool({}, [&](std::string_view xml) { return realizer.prepare(xml); },
//                    [&](PreparePool::Result r) { hand to the clock thread });
//   if (!pool.submit(client, std::move(xml))) refuse;  // queue full
//
// The pool keeps no order between jobs: the daemon submits one document per client at a time,
// so that each client's documents are still performed in the order it sent them.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "vagus/realizer.h"

namespace vagus::server {

// espeak-ng serialises syntheses process-wide, so one worker does all the synthesis there is;
// more would only overlap parsing.
inline constexpr std::size_t kDefaultSpeechWorkers = 1;
// Documents waiting for a worker, all clients together. Each client has at most one there,
// so this bounds the clients (TCP, HTTP, WebSocket) whose speech is waiting at once.
inline constexpr std::size_t kMaxQueuedSpeechDocuments = 256;
// Bytes of documents holding <speech> that one client may have waiting for synthesis (being
// synthesised, or held behind that one). A document beyond it is refused with a warning. The
// whole document counts: the clock thread does not parse it to find its speech text.
inline constexpr std::size_t kMaxPendingSpeechBytesPerClient = 256u << 10;
// Seconds of synthesised speech one share of max-active-blocks may hold in blocks that have
// not ended (a connection on loopback, a peer address beyond it, and all loopback connections
// that have gone together): the audio stays in memory until its block ends (PCM16 at
// 22,050 Hz, 2.6 MB a minute), so a client that queues long speeches and goes again would
// otherwise grow vagusd by a quarter of max-active-blocks times 120 s of audio. A block over it
// is refused with a warning, after synthesis (only then is its length known).
inline constexpr double kMaxSpeechSecondsPerShare = 600.0;
// A document without speech of at least this many bytes is parsed on the large-document pool:
// on the clock thread it would delay every client's feedback by its parse. bench_parse reads
// 17-20 MB/s of dense behaviours (1,000 chained faceFacs: 2.9 ms), so below this a parse
// costs the clock thread at most about 0.4 ms; the bench_load clients send 0.3 KB.
inline constexpr std::size_t kMinLargeDocumentBytes = 8u << 10;
// Large documents waiting for the parse worker, all clients together (one per client).
inline constexpr std::size_t kMaxQueuedLargeDocuments = 256;
// Input of one client held behind its document in a pool (documents, instructions), bytes;
// each held input also counts kHeldInputOverheadBytes, so that empty ones are bounded too.
// Held input still counts against the client's input cap (--max-input-queue) until it is
// performed, so its socket is not read meanwhile and this bound is reached only with a cap set
// above it. Beyond: dropped, with one warning when the wait ends.
inline constexpr std::size_t kMaxHeldInputBytesPerClient = 8u << 20;
inline constexpr std::size_t kHeldInputOverheadBytes = 64;

// The workers' nice value relative to the daemon, as for the render thread: the clock and I/O
// threads, which carry feedback, win a contested core while a long text is synthesised or a
// large document parsed.
inline constexpr int kPrepareWorkerNiceness = 10;

struct PreparePoolOptions {
  std::size_t workers = kDefaultSpeechWorkers;
  std::size_t maxQueued = kMaxQueuedSpeechDocuments;
  int niceness = kPrepareWorkerNiceness;
};

class PreparePool {
 public:
  struct Result {
    ClientId client = 0;
    PreparedDocument document;  // empty when `error` is set
    std::string error;          // what escaped preparation (out of memory), else empty
  };
  using Prepare = std::function<PreparedDocument(std::string_view xml)>;
  using Done = std::function<void(Result)>;  // called on a worker thread

  PreparePool(PreparePoolOptions options, Prepare prepare, Done done);
  // Drops the jobs still queued and waits for the ones being prepared (their results are
  // still handed to `done`).
  ~PreparePool();
  PreparePool(const PreparePool&) = delete;
  PreparePool& operator=(const PreparePool&) = delete;

  // Queues the document; false when maxQueued documents are already waiting.
  bool submit(ClientId client, std::string xml);
  std::size_t queued() const;

 private:
  struct Job {
    ClientId client = 0;
    std::string xml;
  };
  void work();

  PreparePoolOptions options_;
  Prepare prepare_;
  Done done_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Job> jobs_;
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace vagus::server
