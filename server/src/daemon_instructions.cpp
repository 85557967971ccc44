// <?vagus ...?> instructions, on the clock thread: advance (virtual time), time and status
// are answered here, clip by daemon_clip.cpp, any other by the first TickSink that takes it
// (still and record: the live renderer).
#include <cmath>
#include <cstdlib>
#include <istream>
#include <sstream>
#include <string>
#include <utility>

#include "daemon_impl.h"

namespace vagus::server {

using detail::format_time;
using detail::printable;
using detail::warning_line;

void Daemon::Impl::instruction(const Input& in, std::vector<Output>& batch) {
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

}  // namespace vagus::server
