// The status and state JSON, on the I/O thread: GET /status and /ws status messages (the
// daemon's hook and these counters), /ws state messages (the state hook's, checked and wrapped
// once however many sockets take them).
#include <mutex>
#include <optional>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

#include "server_impl.h"

namespace vagus::http {

nlohmann::json HttpServer::Impl::status_object() {
  nlohmann::json daemon = nullptr;
  if (hooks.status_json) {
    daemon = nlohmann::json::parse(hooks.status_json(), nullptr, false);
    if (daemon.is_discarded()) daemon = nullptr;
  }
  nlohmann::json http;
  {
    std::lock_guard lock(stats_mutex);
    http["connections"] = stats_.connections;
    http["requests"] = stats_.requests;
    http["refusedConnections"] = stats_.refused;
    http["framesPublished"] = stats_.framesPublished;
    http["framesEncoded"] = stats_.framesEncoded;
    http["framesSkipped"] = stats_.framesSkipped;
    http["audioPublished"] = stats_.audioPublished;
    http["audioRefused"] = stats_.audioRefused;
    http["websockets"] = stats_.websockets;
    http["outputOverflows"] = stats_.outputOverflows;
    http["refusedRequests"] = stats_.refusedRequests;
    http["viewers"] = nlohmann::json::array();
    for (const auto& v : stats_.viewers)
      http["viewers"].push_back({{"id", v.id},
                                 {"kind", v.kind},
                                 {"format", v.format},
                                 {"audio", v.audio},
                                 {"framesSent", v.framesSent},
                                 {"framesDropped", v.framesDropped},
                                 {"audioSent", v.audioSent},
                                 {"audioDropped", v.audioDropped}});
  }
  http["port"] = bound_port;
  return nlohmann::json{{"daemon", daemon}, {"http", http}};
}

std::optional<std::string> HttpServer::Impl::state_message() {
  if (!hooks.state_json) return std::nullopt;
  std::string json = hooks.state_json();
  // The daemon's snapshot changes at its own rate: several sockets, or a socket faster than
  // it, get the same text, checked and wrapped once.
  if (json == last_state_in) return last_state_out;
  auto j = nlohmann::json::parse(json, nullptr, false);
  last_state_in = std::move(json);
  if (!j.is_object()) {
    last_state_out.reset();
  } else {
    j["type"] = "state";
    last_state_out = j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  }
  return last_state_out;
}

}  // namespace vagus::http
