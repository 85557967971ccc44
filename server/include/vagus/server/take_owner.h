// Who may stop a take (a recording, a clip take): the client that started it. The owner is
// the connection it came from ("tcp:N", "ws:N"; docs/DAEMON.md). A POST /bml or in-process
// submission ("http:N", "local:N") is answered and gone, so a take it started has no
// connection left to stop it from: any client may stop that one (the panel's POST fallback
// sends start and stop on different requests). Likewise once the connection that started a
// take closes: the take's owner becomes gone_owner(owner), and any client may stop it.
// vagusd --allow-foreign-stop lets any client stop any take.
#pragma once

#include <string>
#include <string_view>

namespace vagus::server {

inline constexpr std::string_view kGoneOwnerPrefix = "gone:";

// The owner of a take whose connection has closed ("gone:tcp:3").
inline std::string gone_owner(std::string_view owner) {
  return std::string(kGoneOwnerPrefix) + std::string(owner);
}

// "" when `asker` may stop `what` (e.g. "recording take.mp4"), started by `owner`; else the
// warning text, naming the rule.
inline std::string foreign_stop_refusal(std::string_view what, std::string_view owner,
                                        std::string_view asker, bool allowForeignStop) {
  if (owner == asker || allowForeignStop) return {};
  if (owner.starts_with("http:") || owner.starts_with("local:") ||
      owner.starts_with(kGoneOwnerPrefix))
    return {};
  return std::string(what) + " was started by another client (" + std::string(owner) +
         "): only the client that started a take may stop it (vagusd --allow-foreign-stop "
         "lifts this rule)";
}

}  // namespace vagus::server
