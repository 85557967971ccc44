// StompBridge: BML over a message broker (ActiveMQ's STOMP connector, docs/BROKER.md).
//
//   vagus::stomp::BridgeOptions options;            // topics of AsapRealizer's adapter
//   options.client.host = "127.0.0.1"; options.client.port = 61613;
//   auto bridge = std::make_shared<vagus::stomp::StompBridge>(daemon.io_context(), options,
//       [&daemon](std::string text, vagus::server::ExternalCallback cb, std::string owner) {
//         daemon.submit(std::move(text), std::move(cb), std::move(owner));
//       });
//   bridge->start();                                  // on_shutdown: bridge->stop()
//
// Each message on the request topic is one submit to the daemon, as a TCP client's input
// would be (framed, checked against the share of max-active-blocks of the one owner
// kBrokerOwner, performed in order); each feedback line it causes is published as one text
// message on the feedback topic. The body is either BML documents (optionally with
// instructions) or the Virtual Human Toolkit's `vrSpeak CHAR ADDRESSEE UTTERANCE XML`, whose
// <act> holds the <bml>. Broker messages are untrusted: `<?vagus ...?>` instructions are
// refused with a warning unless allowInstructions. Flow control: at most maxInFlight
// messages are being performed (not yet done) before acknowledgements are held back, so the
// broker, which sends at most its prefetch of unacknowledged messages, waits.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vagus/server/daemon.h"
#include "vagus/stomp/client.h"

namespace vagus::stomp {

inline constexpr const char* kDefaultRequestTopic = "asap.bml.request";
inline constexpr const char* kDefaultFeedbackTopic = "asap.bml.feedback";
// Whose share of max-active-blocks the broker's documents count against, and who owns the
// takes they start: all broker messages together are one client.
inline constexpr const char* kBrokerOwner = "stomp";
// Messages being performed before acknowledgements wait, and messages waiting for theirs.
inline constexpr std::size_t kMaxInFlightMessages = 64;
inline constexpr std::size_t kMaxHeldAcks = 256;
// The ids of a vrSpeak line (character, addressee, utterance).
inline constexpr std::size_t kMaxVhmsgIdBytes = 256;

struct BridgeOptions {
  ClientOptions client;  // host, port, credentials; subscriptions are set by the bridge
  std::string requestTopic = kDefaultRequestTopic;
  std::string feedbackTopic = kDefaultFeedbackTopic;
  std::string vhmsgTopic;  // a VHMsg scope to take vrSpeak from (e.g. DEFAULT_SCOPE); "" none
  bool allowInstructions = false;
  std::size_t maxDocumentBytes = server::kDefaultMaxDocumentBytes;
  std::size_t maxInFlight = kMaxInFlightMessages;
};

// "/topic/NAME" for a bare name; a destination that begins with '/' is kept as it is.
std::string destination_of(std::string_view topic);

// VHMsg's `vrSpeak <char-id> <addressee-id> <utterance-id> <xml>`.
struct VrSpeak {
  std::string character, addressee, utterance, xml;
};
// nullopt: the body is not a vrSpeak message.
std::optional<VrSpeak> parse_vrspeak(std::string_view body);
// The <bml> inside a vrSpeak's <act> (or the xml itself when it is a <bml>), given the
// utterance id as its id and the character as characterId where it has none, and the BML
// 1.0 namespace where it has no namespace. false: `error` says why.
bool bml_from_vrspeak(const VrSpeak& speak, std::string& bml, std::string& error);

// What one broker message asks of the daemon.
struct BrokerRequest {
  std::string text;                   // to submit; empty: nothing
  std::vector<std::string> warnings;  // feedback lines to publish at once
  bool ignored = false;               // not for vagusd (another VHMsg on the VHMsg topic)
  std::size_t instructionsRefused = 0;
  bool vrspeak = false;
};
// Pure: the body of a MESSAGE from the request topic (fromVhmsgTopic false) or the VHMsg
// topic (true) into the text to submit, with refused instructions taken out.
BrokerRequest request_from_message(std::string_view body, bool fromVhmsgTopic,
                                   bool allowInstructions, std::size_t maxDocumentBytes);

struct BridgeStats {
  ClientStats client;
  std::uint64_t requests = 0;       // messages submitted
  std::uint64_t vrspeak = 0;        // of them, vrSpeak
  std::uint64_t ignored = 0;        // other VHMsg traffic on the VHMsg topic
  std::uint64_t refused = 0;        // messages not performed at all (held acks full)
  std::uint64_t instructionsRefused = 0;
  std::uint64_t feedback = 0;       // lines handed to the client for publishing
  std::size_t inFlight = 0;
};

using SubmitFunction =
    std::function<void(std::string text, server::ExternalCallback callback, std::string owner)>;

class StompBridge : public std::enable_shared_from_this<StompBridge> {
 public:
  StompBridge(asio::io_context& io, BridgeOptions options, SubmitFunction submit);
  void start();
  void stop();
  BridgeStats stats() const;
  const BridgeOptions& options() const { return options_; }

 private:
  void on_message(const Frame& f, std::size_t subscription, std::uint64_t session);
  void publish(std::string line);
  void done_one();

  struct HeldAck {
    std::string id;
    std::uint64_t session;
  };
  asio::io_context& io_;
  BridgeOptions options_;
  SubmitFunction submit_;
  std::string feedbackDestination_;
  std::shared_ptr<StompClient> client_;
  std::deque<HeldAck> heldAcks_;
  BridgeStats stats_;
};

}  // namespace vagus::stomp
