// StompBridge: what a broker message asks of the daemon (BML, instructions refused unless
// allowed, VHMsg vrSpeak), and the whole path through a real Daemon to a fake broker.
#include <gtest/gtest.h>

#include <future>
#include <thread>

#include "fake_broker.h"
#include "vagus/server/daemon.h"
#include "vagus/stomp/bridge.h"

namespace {

using namespace std::chrono_literals;
using vagus::stomp::Frame;
using vagus::stomp::request_from_message;
using vagus::test::FakeBroker;

constexpr const char* kNs = "xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\"";
constexpr std::size_t kMax = std::size_t{1} << 20;

std::string wait_doc(const std::string& id, double seconds) {
  return std::string("<bml ") + kNs + " id=\"" + id + "\"><wait id=\"w\" start=\"0\" end=\"" +
         std::to_string(seconds) + "\"/></bml>";
}

TEST(StompRequest, BmlPassesAsItCame) {
  std::string body = wait_doc("b1", 0.1) + "\n" + wait_doc("b2", 0.1);
  auto r = request_from_message(body, false, false, kMax);
  EXPECT_EQ(r.text, body);
  EXPECT_TRUE(r.warnings.empty());
  EXPECT_FALSE(r.ignored);
  EXPECT_FALSE(r.vrspeak);
}

TEST(StompRequest, InstructionsAreRefusedUnlessAllowed) {
  std::string body = "<?vagus status?>" + wait_doc("b1", 0.1) + "<?vagus still a.png?>";
  auto r = request_from_message(body, false, false, kMax);
  EXPECT_EQ(r.text.find("<?vagus"), std::string::npos);
  EXPECT_NE(r.text.find("id=\"b1\""), std::string::npos);
  ASSERT_EQ(r.warnings.size(), 2u);
  EXPECT_EQ(r.instructionsRefused, 2u);
  EXPECT_NE(r.warnings[0].find("instruction refused"), std::string::npos);
  EXPECT_NE(r.warnings[0].find("--stomp-allow-instructions"), std::string::npos);
  auto allowed = request_from_message(body, false, true, kMax);
  EXPECT_EQ(allowed.text, body);
  EXPECT_TRUE(allowed.warnings.empty());
  // An instruction inside a document is part of the document, not one for the daemon.
  std::string inside = std::string("<bml ") + kNs + " id=\"b3\"><?vagus status?></bml>";
  EXPECT_EQ(request_from_message(inside, false, false, kMax).text, inside);
}

TEST(StompRequest, VrSpeakGivesTheBmlOfItsAct) {
  std::string body =
      "vrSpeak Brad User utt42 <?xml version=\"1.0\" encoding=\"UTF-8\"?>"
      "<act><participant id=\"Brad\" role=\"actor\"/><bml><gaze id=\"g\" target=\"User\"/>"
      "</bml></act>";
  auto r = request_from_message(body, false, false, kMax);
  EXPECT_TRUE(r.vrspeak);
  EXPECT_TRUE(r.warnings.empty());
  EXPECT_EQ(r.text.rfind("<bml", 0), 0u) << r.text;
  EXPECT_NE(r.text.find("xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\""), std::string::npos);
  EXPECT_NE(r.text.find("id=\"utt42\""), std::string::npos);
  EXPECT_NE(r.text.find("characterId=\"Brad\""), std::string::npos);
  EXPECT_NE(r.text.find("<gaze id=\"g\" target=\"User\""), std::string::npos);
  EXPECT_EQ(r.text.find("participant"), std::string::npos);
  // Its own id and namespace are kept.
  auto own = request_from_message(
      std::string("vrSpeak Brad User utt1 <act><bml ") + kNs + " id=\"mine\"/></act>", true,
      false, kMax);
  EXPECT_NE(own.text.find("id=\"mine\""), std::string::npos);
  EXPECT_EQ(own.text.find("utt1"), std::string::npos);
}

TEST(StompRequest, BadVrSpeakIsAWarningAndOtherVhmsgIsIgnored) {
  for (std::string bad : {"vrSpeak Brad User", "vrSpeak Brad User u1 <act><bml>",
                          "vrSpeak Brad User u1 <act><speech/></act>",
                          "vrSpeak Brad User u1 <other/>"}) {
    auto r = request_from_message(bad, true, false, kMax);
    EXPECT_TRUE(r.text.empty()) << bad;
    ASSERT_EQ(r.warnings.size(), 1u) << bad;
    EXPECT_NE(r.warnings[0].find("PARSING_FAILURE"), std::string::npos);
    EXPECT_NE(r.warnings[0].find("vrSpeak"), std::string::npos);
  }
  auto other = request_from_message("vrAgentBML Brad utt1 start", true, false, kMax);
  EXPECT_TRUE(other.ignored);
  EXPECT_TRUE(other.text.empty());
  EXPECT_TRUE(other.warnings.empty());
  // On the request topic, anything that is not vrSpeak is BML for the daemon to judge.
  EXPECT_EQ(request_from_message("hello", false, false, kMax).text, "hello");
}

TEST(StompRequest, DestinationsOfBareNamesAreTopics) {
  EXPECT_EQ(vagus::stomp::destination_of("asap.bml.request"), "/topic/asap.bml.request");
  EXPECT_EQ(vagus::stomp::destination_of("/queue/bml"), "/queue/bml");
}

// A daemon on its own thread with a bridge on its I/O thread, as vagusd wires them.
struct DaemonWithBridge {
  explicit DaemonWithBridge(std::uint16_t brokerPort, bool allowInstructions = false)
      : daemon(options()) {
    EXPECT_TRUE(daemon.listen().ok());
    vagus::stomp::BridgeOptions so;
    so.client.port = brokerPort;
    so.client.initialBackoff = 50ms;
    so.vhmsgTopic = "DEFAULT_SCOPE";
    so.allowInstructions = allowInstructions;
    bridge = std::make_shared<vagus::stomp::StompBridge>(
        daemon.io_context(), so,
        [this](std::string text, vagus::server::ExternalCallback cb, std::string owner) {
          daemon.submit(std::move(text), std::move(cb), std::move(owner));
        });
    auto b = bridge;
    daemon.on_shutdown([b] { b->stop(); });
    asio::post(daemon.io_context(), [b] { b->start(); });
    io = std::thread([this] { daemon.run(); });
  }
  ~DaemonWithBridge() {
    daemon.request_shutdown();
    io.join();
  }
  static vagus::server::DaemonOptions options() {
    vagus::server::DaemonOptions o;
    o.bmlPort = 0;
    o.handleSignals = false;
    o.tokenFilePath = "-";
    return o;
  }
  vagus::server::Daemon daemon;
  std::shared_ptr<vagus::stomp::StompBridge> bridge;
  std::thread io;
};

// SEND bodies to the feedback topic until one contains `until`.
std::vector<std::string> feedback_until(FakeBroker& broker, const std::string& until,
                                        double seconds = 10.0) {
  std::vector<std::string> got;
  auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    auto f = broker.next_of("SEND", 0.5);
    if (!f) continue;
    EXPECT_EQ(f->header("destination").value_or(""), "/topic/asap.bml.feedback");
    got.push_back(f->body);
    if (f->body.find(until) != std::string::npos) break;
  }
  return got;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (auto& l : v) s += l + "\n";
  return s;
}

TEST(StompBridge, BrokerBmlIsPerformedAndEveryFeedbackElementPublished) {
  FakeBroker broker;
  DaemonWithBridge d(broker.port());
  ASSERT_TRUE(broker.next_of("CONNECT"));
  broker.connected();
  auto sub = broker.next_of("SUBSCRIBE");
  ASSERT_TRUE(sub);
  EXPECT_EQ(sub->header("destination").value(), "/topic/asap.bml.request");
  broker.send(Frame{"MESSAGE",
                    {{"subscription", "0"}, {"message-id", "m1"}, {"ack", "a1"}},
                    wait_doc("sb1", 0.2)});
  auto ack = broker.next_of("ACK");
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->header("id").value(), "a1");
  auto lines = feedback_until(broker, "sb1:end");
  std::string all = joined(lines);
  EXPECT_NE(all.find("id=\"sb1:start\""), std::string::npos) << all;
  EXPECT_NE(all.find("id=\"sb1:end\""), std::string::npos) << all;
  // One feedback element per message, each exactly a TCP feedback line.
  for (auto& l : lines) {
    EXPECT_EQ(l.find('\n'), std::string::npos);
    EXPECT_EQ(l.front(), '<');
  }
}

TEST(StompBridge, InstructionsFromTheBrokerAreRefusedByDefault) {
  FakeBroker broker;
  DaemonWithBridge d(broker.port());
  ASSERT_TRUE(broker.next_of("CONNECT"));
  broker.connected();
  ASSERT_TRUE(broker.next_of("SUBSCRIBE"));
  broker.send(Frame{"MESSAGE", {{"subscription", "0"}, {"ack", "a1"}},
                    "<?vagus status?>" + wait_doc("sb2", 0.05)});
  auto all = joined(feedback_until(broker, "sb2:end"));
  EXPECT_NE(all.find("instruction refused"), std::string::npos) << all;
  EXPECT_EQ(all.find("<?vagus status"), std::string::npos) << all;
  EXPECT_NE(all.find("sb2:end"), std::string::npos) << all;
}

TEST(StompBridge, InstructionsArePerformedWhenAllowed) {
  FakeBroker broker;
  DaemonWithBridge d(broker.port(), true);
  ASSERT_TRUE(broker.next_of("CONNECT"));
  broker.connected();
  ASSERT_TRUE(broker.next_of("SUBSCRIBE"));
  broker.send(Frame{"MESSAGE", {{"subscription", "0"}, {"ack", "a1"}}, "<?vagus status?>"});
  auto all = joined(feedback_until(broker, "activeBlocks"));
  EXPECT_NE(all.find("activeBlocks"), std::string::npos) << all;
  EXPECT_EQ(all.find("instruction refused"), std::string::npos) << all;
}

TEST(StompBridge, VrSpeakOnTheVhmsgTopicIsPerformedUnderItsUtteranceId) {
  FakeBroker broker;
  DaemonWithBridge d(broker.port());
  ASSERT_TRUE(broker.next_of("CONNECT"));
  broker.connected();
  ASSERT_TRUE(broker.next_of("SUBSCRIBE"));
  auto vh = broker.next_of("SUBSCRIBE");
  ASSERT_TRUE(vh);
  EXPECT_EQ(vh->header("destination").value(), "/topic/DEFAULT_SCOPE");
  broker.send(Frame{"MESSAGE", {{"subscription", "1"}, {"ack", "v0"}}, "vrAllCall"});
  broker.send(Frame{"MESSAGE",
                    {{"subscription", "1"}, {"ack", "v1"}},
                    "vrSpeak Brad User utt7 <act><bml><wait id=\"w\" start=\"0\" end=\"0.05\"/>"
                    "</bml></act>"});
  auto all = joined(feedback_until(broker, "utt7:end"));
  EXPECT_NE(all.find("id=\"utt7:start\""), std::string::npos) << all;
  EXPECT_NE(all.find("utt7:end"), std::string::npos) << all;
  EXPECT_EQ(all.find("vrAllCall"), std::string::npos) << all;
}

TEST(StompBridge, TheDaemonGoesOnWithoutABroker) {
  std::uint16_t port;
  {
    asio::io_context io;
    asio::ip::tcp::acceptor a(io, {asio::ip::make_address("127.0.0.1"), 0});
    port = a.local_endpoint().port();
  }
  DaemonWithBridge d(port);
  std::this_thread::sleep_for(300ms);
  // TCP and in-process clients are served while the broker is retried.
  std::promise<std::string> p;
  std::string lines;
  d.daemon.submit(wait_doc("tcp1", 0.05), [&](std::vector<std::string> got, bool done) {
    for (auto& l : got) lines += l;
    if (done) p.set_value(lines);
  });
  auto fut = p.get_future();
  ASSERT_EQ(fut.wait_for(10s), std::future_status::ready);
  EXPECT_NE(fut.get().find("tcp1:end"), std::string::npos);
}

}  // namespace
