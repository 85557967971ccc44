// In-process clients (Daemon::submit: the HTTP side, tests), on the I/O thread: their text is
// framed as a connection's would be, and their feedback goes to a callback, a batch at a time.
#include <algorithm>
#include <mutex>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "daemon_impl.h"

namespace vagus::server {

using detail::warning_line;

// Performs a document or instruction for an in-process client (Daemon::submit).
void Daemon::Impl::submit(std::string text, ExternalCallback done, std::string owner) {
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
void Daemon::Impl::deliver_external(std::vector<Output>& batch) {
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
void Daemon::Impl::release_externals() {
  auto rest = std::move(externals);
  externals.clear();
  for (auto& [id, cb] : rest)
    if (cb) cb({}, true);
}

}  // namespace vagus::server
