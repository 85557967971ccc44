// StompBridge (vagus/stomp/bridge.h): broker messages in as daemon submits, feedback out.
#include "vagus/stomp/bridge.h"

#include <pugixml.hpp>

#include <algorithm>
#include <cstdio>
#include <utility>

#include "vagus/feedback.h"
#include "vagus/server/framer.h"

namespace vagus::stomp {
namespace {

constexpr const char* kBmlNamespace = "http://www.bml-initiative.org/bml/bml-1.0";

std::string warning_line(std::string id, bml::WarningType type, std::string text) {
  return to_xml(Feedback{bml::Warning{std::move(id), type, std::move(text)}});
}

// An id of a vrSpeak line: printable ASCII, bounded.
bool good_id(std::string_view id) {
  if (id.empty() || id.size() > kMaxVhmsgIdBytes) return false;
  return std::all_of(id.begin(), id.end(), [](char c) {
    return static_cast<unsigned char>(c) > 0x20 && static_cast<unsigned char>(c) < 0x7f;
  });
}

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

// Reads the next space-separated word of `s` from `pos`.
std::string_view next_word(std::string_view s, std::size_t& pos) {
  while (pos < s.size() && is_space(s[pos])) ++pos;
  std::size_t start = pos;
  while (pos < s.size() && !is_space(s[pos])) ++pos;
  return s.substr(start, pos - start);
}

struct StringWriter : pugi::xml_writer {
  std::string out;
  void write(const void* data, std::size_t size) override {
    out.append(static_cast<const char*>(data), size);
  }
};

}  // namespace

std::string destination_of(std::string_view topic) {
  if (!topic.empty() && topic.front() == '/') return std::string(topic);
  return "/topic/" + std::string(topic);
}

std::optional<VrSpeak> parse_vrspeak(std::string_view body) {
  std::size_t pos = 0;
  if (next_word(body, pos) != "vrSpeak") return std::nullopt;
  VrSpeak v;
  v.character = next_word(body, pos);
  v.addressee = next_word(body, pos);
  v.utterance = next_word(body, pos);
  while (pos < body.size() && is_space(body[pos])) ++pos;
  v.xml = body.substr(pos);
  return v;
}

bool bml_from_vrspeak(const VrSpeak& speak, std::string& bml, std::string& error) {
  if (!good_id(speak.character) || !good_id(speak.addressee) || !good_id(speak.utterance)) {
    error = "needs a character, an addressee and an utterance id (printable, at most " +
            std::to_string(kMaxVhmsgIdBytes) + " bytes each)";
    return false;
  }
  if (speak.xml.empty()) {
    error = "has no XML after its ids";
    return false;
  }
  pugi::xml_document doc;
  pugi::xml_parse_result parsed = doc.load_buffer(speak.xml.data(), speak.xml.size(),
                                                  pugi::parse_default, pugi::encoding_utf8);
  if (!parsed) {
    error = std::string("XML does not parse: ") + parsed.description();
    return false;
  }
  pugi::xml_node root = doc.document_element();
  pugi::xml_node node;
  if (std::string_view(root.name()) == "act") {
    node = root.child("bml");
    // Namespaces declared on the <act> stay in force for the <bml> taken out of it.
    for (pugi::xml_attribute a : root.attributes()) {
      std::string_view n = a.name();
      if ((n == "xmlns" || n.starts_with("xmlns:")) && !node.attribute(a.name()))
        node.append_attribute(a.name()) = a.value();
    }
  } else if (std::string_view(root.name()) == "bml") {
    node = root;
  }
  if (!node) {
    error = "holds no <act> with a <bml> (nor a <bml>)";
    return false;
  }
  if (!node.attribute("xmlns")) node.prepend_attribute("xmlns") = kBmlNamespace;
  if (!node.attribute("id")) node.append_attribute("id") = speak.utterance.c_str();
  if (!node.attribute("characterId"))
    node.append_attribute("characterId") = speak.character.c_str();
  StringWriter w;
  node.print(w, "", pugi::format_raw);
  bml = std::move(w.out);
  return true;
}

BrokerRequest request_from_message(std::string_view body, bool fromVhmsgTopic,
                                   bool allowInstructions, std::size_t maxDocumentBytes) {
  BrokerRequest r;
  std::string converted;
  if (auto speak = parse_vrspeak(body)) {
    r.vrspeak = true;
    std::string error;
    if (!bml_from_vrspeak(*speak, converted, error)) {
      r.warnings.push_back(warning_line(good_id(speak->utterance) ? speak->utterance : "",
                                        bml::WarningType::ParsingFailure,
                                        "vrSpeak " + error + ": not performed"));
      return r;
    }
    body = converted;
  } else if (fromVhmsgTopic) {
    r.ignored = true;  // the scope carries every VHMsg; only vrSpeak is for a realizer
    return r;
  }
  server::BmlFramer framer(server::FramerOptions{.maxDocumentBytes = maxDocumentBytes});
  std::vector<server::BmlMessage> frames;
  framer.feed(body, frames);
  std::size_t unfinished = framer.finish(frames);
  const bool instructions =
      std::any_of(frames.begin(), frames.end(), [](const server::BmlMessage& m) {
        return m.kind == server::BmlMessage::Kind::Instruction;
      });
  if (!instructions || allowInstructions) {
    r.text.assign(body);  // framed again by the daemon, exactly as a TCP client's input
    return r;
  }
  // Without the instructions: the documents as they came, every other part told as the
  // daemon tells it.
  for (auto& m : frames) {
    switch (m.kind) {
      case server::BmlMessage::Kind::Document:
        r.text += m.text;
        r.text += '\n';
        break;
      case server::BmlMessage::Kind::Instruction:
        ++r.instructionsRefused;
        r.warnings.push_back(warning_line(
            "", bml::WarningType::CannotCreateBehaviour,
            "instruction refused: broker messages may not send <?vagus ...?> "
            "(vagusd --stomp-allow-instructions)"));
        break;
      case server::BmlMessage::Kind::Oversize:
        r.warnings.push_back(warning_line(m.blockId, bml::WarningType::ParsingFailure,
                                          "document longer than max-document-bytes=" +
                                              std::to_string(maxDocumentBytes) + " refused"));
        break;
      case server::BmlMessage::Kind::StrayText:
        r.warnings.push_back(warning_line("", bml::WarningType::ParsingFailure,
                                          "text outside any <bml> document ignored (" +
                                              std::to_string(m.bytes) + " bytes)"));
        break;
    }
  }
  if (unfinished > 0)
    r.warnings.push_back(warning_line("", bml::WarningType::ParsingFailure,
                                      "incomplete document (" + std::to_string(unfinished) +
                                          " bytes) not performed"));
  return r;
}

StompBridge::StompBridge(asio::io_context& io, BridgeOptions options, SubmitFunction submit)
    : io_(io), options_(std::move(options)), submit_(std::move(submit)),
      feedbackDestination_(destination_of(options_.feedbackTopic)) {
  options_.client.subscriptions = {destination_of(options_.requestTopic)};
  if (!options_.vhmsgTopic.empty())
    options_.client.subscriptions.push_back(destination_of(options_.vhmsgTopic));
  // Never more unacknowledged messages than may wait for their acknowledgement.
  options_.client.prefetch = std::min(options_.client.prefetch, kMaxHeldAcks);
}

void StompBridge::start() {
  if (client_) return;
  std::weak_ptr<StompBridge> weak = weak_from_this();
  ClientHandlers h;
  h.on_message = [weak](const Frame& f, std::size_t subscription, std::uint64_t session) {
    if (auto self = weak.lock()) self->on_message(f, subscription, session);
  };
  h.log = [](const std::string& line) { std::fprintf(stderr, "vagusd: %s\n", line.c_str()); };
  client_ = std::make_shared<StompClient>(io_, options_.client, std::move(h));
  client_->start();
}

void StompBridge::stop() {
  if (client_) client_->stop();
}

void StompBridge::publish(std::string line) {
  ++stats_.feedback;
  if (client_) client_->publish(feedbackDestination_, std::move(line));
}

void StompBridge::on_message(const Frame& f, std::size_t subscription, std::uint64_t session) {
  const bool vhmsg = subscription == 1;
  BrokerRequest r = request_from_message(f.body, vhmsg, options_.allowInstructions,
                                         options_.maxDocumentBytes);
  std::optional<std::string> ackId;
  if (auto a = f.header("ack")) ackId = std::string(*a);
  stats_.instructionsRefused += r.instructionsRefused;
  for (auto& w : r.warnings) publish(std::move(w));
  if (r.ignored) ++stats_.ignored;
  if (r.text.empty()) {
    if (ackId) client_->ack(*ackId, session);
    return;
  }
  if (stats_.inFlight >= options_.maxInFlight && heldAcks_.size() >= kMaxHeldAcks) {
    // A broker that ignores the prefetch: refused, and acknowledged so it is not resent.
    ++stats_.refused;
    publish(warning_line("", bml::WarningType::CannotCreateBehaviour,
                         "too many broker messages in progress: not performed"));
    if (ackId) client_->ack(*ackId, session);
    return;
  }
  ++stats_.requests;
  if (r.vrspeak) ++stats_.vrspeak;
  ++stats_.inFlight;
  if (ackId) {
    if (stats_.inFlight <= options_.maxInFlight)
      client_->ack(*ackId, session);
    else
      heldAcks_.push_back({std::move(*ackId), session});
  }
  std::weak_ptr<StompBridge> weak = weak_from_this();
  submit_(std::move(r.text),
          [weak](std::vector<std::string> lines, bool done) {
            auto self = weak.lock();
            if (!self) return;
            for (auto& l : lines) self->publish(std::move(l));
            if (done) self->done_one();
          },
          kBrokerOwner);
}

void StompBridge::done_one() {
  if (stats_.inFlight > 0) --stats_.inFlight;
  while (!heldAcks_.empty() && stats_.inFlight < options_.maxInFlight) {
    client_->ack(heldAcks_.front().id, heldAcks_.front().session);
    heldAcks_.pop_front();
  }
}

BridgeStats StompBridge::stats() const {
  BridgeStats s = stats_;
  if (client_) s.client = client_->stats();
  return s;
}

}  // namespace vagus::stomp
