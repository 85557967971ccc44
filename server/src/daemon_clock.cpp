// The clock thread, which owns the realizer: it sleeps until the next event, tick or input,
// steps the realizer through every event and tick in time order, performs what the I/O thread
// handed over, and hands feedback back to the I/O thread (asio::post).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "daemon_impl.h"
#include "vagus/asio.h"

namespace vagus::server {

using detail::counts_as_input;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// The most the clock thread works through a backlog of input before it steps the realizer to
// now and sends what is due: a burst of costly documents from one client (each bounded by the
// parser's caps) then delays everyone else's feedback by about one document, not the burst.
constexpr auto kClockSlice = std::chrono::milliseconds(1);

}  // namespace

double Daemon::Impl::current_time() const {
  if (opt.virtualTime) return virtualNow;
  return std::chrono::duration<double>(Clock::now() - origin).count();
}

double Daemon::Impl::tick_period() const { return opt.tickRate > 0 ? 1.0 / opt.tickRate : kInf; }

double Daemon::Impl::next_tick() const {
  return opt.tickRate > 0 ? static_cast<double>(tickIndex) / opt.tickRate : kInf;
}

void Daemon::Impl::collect(std::vector<Output>& batch) {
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

// The clock thread's batch, the inbox bytes it took and the block changes, to the I/O thread.
void Daemon::Impl::hand_back(std::vector<Output>& batch) {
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
void Daemon::Impl::advance_to(double target, std::vector<Output>& batch) {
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
    } else {
      for (auto& sink : sinks) sink->between_ticks(next, realizer.state());
      // An event the step did not consume: do not spin on it; the final step below runs.
      if (!(realizer.next_event_time() > next)) break;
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

void Daemon::Impl::report_speech() {
  if (!speechSinks) return;
  auto utterances = realizer.speech_audio();
  for (auto& sink : sinks)
    if (sink->wants_speech()) sink->speech(lastStep, utterances);
}

// Any thread: a TickSink's answer goes through the inbox so that it keeps its place after
// the feedback the clock thread has already produced for that client.
// Notified under the lock: once the clock thread has taken the reply, the sink's thread is
// done with this object, so a daemon that has delivered every reply may be destroyed.
void Daemon::Impl::sink_reply(ClientId client, std::string line) {
  std::lock_guard lock(inMutex);
  inbox.push_back({Input::Kind::SinkReply, client, std::move(line)});
  inCv.notify_one();
}

void Daemon::Impl::take_sink_reply(Input& in, std::vector<Output>& batch) {
  if (auto it = owedReplies.find(in.client); it != owedReplies.end() && --it->second == 0)
    owedReplies.erase(it);
  batch.push_back({in.client, std::move(in.text), false});
}

void Daemon::Impl::reply(ClientId client, std::string line, std::vector<Output>& batch) {
  batch.push_back({client, std::move(line), false});
}

void Daemon::Impl::clock_main() {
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

}  // namespace vagus::server
