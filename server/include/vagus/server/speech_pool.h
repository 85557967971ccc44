// SpeechPool: the daemon's speech synthesis off the clock thread. Documents that hold <speech>
// are prepared (parsed and synthesised, Realizer::prepare) by a few worker threads; each result
// is handed to a callback on the worker thread, which passes it to the clock thread's inbox.
//
//   SpeechPool pool({}, [&](std::string_view xml) { return realizer.prepare(xml); },
//                   [&](SpeechPool::Result r) { hand to the clock thread });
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
// Input of one client held behind its document in synthesis (documents, instructions), bytes;
// each held input also counts kHeldInputOverheadBytes, so that empty ones are bounded too.
// Beyond: dropped, with one warning when the wait ends. Held input has left the inbox, so the
// input caps there do not see it.
inline constexpr std::size_t kMaxHeldInputBytesPerClient = 8u << 20;
inline constexpr std::size_t kHeldInputOverheadBytes = 64;

// The workers' nice value relative to the daemon, as for the render thread: the clock and I/O
// threads, which carry feedback, win a contested core while a long text is synthesised.
inline constexpr int kSpeechWorkerNiceness = 10;

struct SpeechPoolOptions {
  std::size_t workers = kDefaultSpeechWorkers;
  std::size_t maxQueued = kMaxQueuedSpeechDocuments;
  int niceness = kSpeechWorkerNiceness;
};

class SpeechPool {
 public:
  struct Result {
    ClientId client = 0;
    PreparedDocument document;  // empty when `error` is set
    std::string error;          // what escaped preparation (out of memory), else empty
  };
  using Prepare = std::function<PreparedDocument(std::string_view xml)>;
  using Done = std::function<void(Result)>;  // called on a worker thread

  SpeechPool(SpeechPoolOptions options, Prepare prepare, Done done);
  // Drops the jobs still queued and waits for the ones being prepared (their results are
  // still handed to `done`).
  ~SpeechPool();
  SpeechPool(const SpeechPool&) = delete;
  SpeechPool& operator=(const SpeechPool&) = delete;

  // Queues the document; false when maxQueued documents are already waiting.
  bool submit(ClientId client, std::string xml);
  std::size_t queued() const;

 private:
  struct Job {
    ClientId client = 0;
    std::string xml;
  };
  void work();

  SpeechPoolOptions options_;
  Prepare prepare_;
  Done done_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Job> jobs_;
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace vagus::server
