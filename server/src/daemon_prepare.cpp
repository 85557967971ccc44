// Documents on the clock thread: performed at once, or prepared off it first by a prepare pool.
// A document that holds <speech> is prepared (parsed, synthesised) by the speech pool, one
// of kMinLargeDocumentBytes or more (parsed) by the large-document pool. It is performed when
// it comes back, at the time it comes back: a block with speech starts after its synthesis.
// Until then that client's later inputs are held, so that its documents keep their order
// (composition, APPEND and REPLACE depend on it); other clients are not held.
#include <algorithm>
#include <exception>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "daemon_impl.h"

namespace vagus::server {

using detail::counts_as_input;
using detail::format_time;
using detail::printable;
using detail::warning_line;

namespace {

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

}  // namespace

void Daemon::Impl::start_prepare_pools() {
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
PreparePool* Daemon::Impl::pool_for(std::string_view xml) const {
  if (speechPool && mentions_speech(xml)) return speechPool.get();
  if (xml.size() >= kMinLargeDocumentBytes) return largePool.get();
  return nullptr;
}

// Performs a document at the current time; `prepared`: its speech already synthesised.
void Daemon::Impl::perform_document(ClientId client, std::string_view xml,
                                    PreparedDocument* prepared, std::vector<Output>& batch) {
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
void Daemon::Impl::perform_prepared(ClientId client, PreparedDocument& document,
                                    std::vector<Output>& batch) {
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
bool Daemon::Impl::hold_behind_prepared(Input& in) {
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
void Daemon::Impl::hold(PrepareWait& wait, Input in, bool fromClient) {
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

void Daemon::Impl::document(Input& in, std::vector<Output>& batch) {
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
void Daemon::Impl::submit(PreparePool& pool, Input& in, std::vector<Output>& batch) {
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
void Daemon::Impl::take_prepared(std::vector<Output>& batch) {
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

void Daemon::Impl::prepared(PreparePool::Result& result, std::vector<Output>& batch) {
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
void Daemon::Impl::settle_prepared(std::vector<Output>& batch) {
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

}  // namespace vagus::server
