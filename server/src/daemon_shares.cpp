// Per-client shares, on the clock thread: the blocks (max-blocks-per-client) and the speech
// seconds (kMaxSpeechSecondsPerShare) a quota key may hold, the slots documents in a prepare
// pool reserve, and what becomes of them when a client departs (docs/DAEMON.md, "Limits");
// post_owner_gone() hands a departure to the clock thread from any thread.
#include <algorithm>
#include <cstdint>
#include <mutex>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "daemon_impl.h"
#include "vagus/server/take_owner.h"

namespace vagus::server {

using detail::warning_line;

namespace {

// The quota key of the blocks left behind by loopback connections that have closed: together
// they hold one share of max-active-blocks (a connection's own key is per connection there).
constexpr std::string_view kDepartedLoopbackKey = "departed:loopback";

}  // namespace

// Any thread: the takes of `owner` become anyone's to stop (take_owner.h).
// `client`: the BML connection that closed, 0 for an in-process one.
void Daemon::Impl::post_owner_gone(std::string owner, ClientId client) {
  std::lock_guard lock(inMutex);
  inbox.push_back({Input::Kind::OwnerGone, client, {}, std::move(owner)});
  inCv.notify_one();
}

void Daemon::Impl::take_owner_gone(const Input& in, std::vector<Output>& batch) {
  if (clipTake && clipTake->owner == in.owner) clipTake->owner = gone_owner(in.owner);
  for (auto& sink : sinks) sink->owner_gone(in.owner);
  if (in.client != 0) depart(in.client, batch);
}

// A connection that closed keeps its blocks running (docs/DAEMON.md). Beyond loopback they
// go on counting against its address. On loopback, where each connection has its own share,
// they move to one share for all the connections that have gone, and those beyond it end
// now: connecting, leaving endless blocks and going again cannot fill max-active-blocks.
void Daemon::Impl::depart(ClientId client, std::vector<Output>& batch) {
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
void Daemon::Impl::forget_key_if_done(ClientId client) {
  if (liveBlocks.contains(client) || reservedBlocks.contains(client) ||
      cancelledDocs.contains(client) || prepareWaits.contains(client))
    return;
  clientKey.erase(client);
}

// A document of `client` went to a pool: it holds a slot of its share until it is back.
void Daemon::Impl::reserve_block(ClientId client) {
  auto key = clientKey.find(client);
  if (key == clientKey.end()) return;
  ++reservedBlocks[client];
  ++blocksByKey[key->second];
}

// A document of `client` is back from a pool: its slot is free again, and the block it
// begins counts instead. False when it was cancelled because its connection had gone.
bool Daemon::Impl::release_reserved(ClientId client) {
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

// The speech seconds a block held go back to its client's share once it ends.
void Daemon::Impl::release_speech(ClientId client, const std::string& block) {
  auto it = blockSpeech.find({client, block});
  if (it == blockSpeech.end()) return;
  if (auto key = clientKey.find(client); key != clientKey.end())
    take_speech(key->second, it->second.seconds);
  blockSpeech.erase(it);
}

void Daemon::Impl::take_speech(const std::string& key, double seconds) {
  auto held = speechByKey.find(key);
  if (held == speechByKey.end()) return;
  held->second -= seconds;
  if (held->second <= 1e-6) speechByKey.erase(held);
}

// The speech blocks of `client` still held, newest first.
std::vector<std::pair<std::uint64_t, std::string>> Daemon::Impl::speech_blocks_of(
    ClientId client) const {
  std::vector<std::pair<std::uint64_t, std::string>> found;
  for (auto it = blockSpeech.lower_bound({client, std::string()});
       it != blockSpeech.end() && it->first.first == client; ++it)
    found.emplace_back(it->second.order, it->first.second);
  std::sort(found.rbegin(), found.rend());
  return found;
}

// A block of `client` began (+1) or ended (-1): its quota key's count and the I/O thread's.
void Daemon::Impl::count_block(ClientId client, int change) {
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
bool Daemon::Impl::over_block_share(const Input& in, std::vector<Output>& batch) {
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

}  // namespace vagus::server
