// StompClient against a fake broker: CONNECT and SUBSCRIBE, messages and acknowledgements,
// heart-beats both ways, reconnecting with backoff, and the bounded publish queue.
#include <gtest/gtest.h>

#include <atomic>
#include <future>
#include <mutex>
#include <regex>
#include <thread>

#include "fake_broker.h"
#include "vagus/stomp/client.h"

namespace {

using namespace std::chrono_literals;
using vagus::stomp::ClientOptions;
using vagus::stomp::Frame;
using vagus::stomp::StompClient;
using vagus::test::FakeBroker;

// A client on its own I/O thread; calls to it are posted there.
struct Running {
  Running(ClientOptions o, vagus::stomp::ClientHandlers h = {}) {
    h.log = [this](const std::string& l) {
      std::lock_guard lock(m);
      logs.push_back(l);
    };
    auto onMessage = h.on_message;
    h.on_message = [this, onMessage](const Frame& f, std::size_t sub, std::uint64_t session) {
      {
        std::lock_guard lock(m);
        messages.push_back(f);
      }
      if (onMessage) onMessage(f, sub, session);
    };
    client = std::make_shared<StompClient>(io, std::move(o), std::move(h));
    asio::post(io, [this] { client->start(); });
    thread = std::thread([this] { io.run(); });
  }
  ~Running() {
    asio::post(io, [this] {
      client->stop();
      work.reset();
    });
    thread.join();
  }
  template <typename F>
  auto on_io(F f) {
    auto task = std::make_shared<std::packaged_task<decltype(f())()>>(std::move(f));
    auto fut = task->get_future();
    asio::post(io, [task] { (*task)(); });
    return fut.get();
  }
  std::vector<std::string> log_lines() {
    std::lock_guard lock(m);
    return logs;
  }
  asio::io_context io;
  asio::executor_work_guard<asio::io_context::executor_type> work = asio::make_work_guard(io);
  std::shared_ptr<StompClient> client;
  std::thread thread;
  std::mutex m;
  std::vector<std::string> logs;
  std::vector<Frame> messages;
};

ClientOptions options_for(const FakeBroker& b) {
  ClientOptions o;
  o.port = b.port();
  o.subscriptions = {"/topic/asap.bml.request", "/topic/DEFAULT_SCOPE"};
  o.login = "vagus";
  o.passcode = "secret";
  o.initialBackoff = 50ms;
  o.maxBackoff = 200ms;
  return o;
}

TEST(StompClient, ConnectsWithCredentialsAndSubscribesEveryTopic) {
  FakeBroker broker;
  Running r(options_for(broker));
  auto connect = broker.next();
  ASSERT_TRUE(connect);
  EXPECT_EQ(connect->command, "CONNECT");
  EXPECT_EQ(connect->header("accept-version").value(), "1.2");
  EXPECT_EQ(connect->header("login").value(), "vagus");
  EXPECT_EQ(connect->header("passcode").value(), "secret");
  EXPECT_EQ(connect->header("heart-beat").value(), "10000,10000");
  // Nothing is subscribed before CONNECTED.
  EXPECT_FALSE(broker.next(0.2));
  broker.connected();
  for (int i = 0; i < 2; ++i) {
    auto sub = broker.next();
    ASSERT_TRUE(sub);
    EXPECT_EQ(sub->command, "SUBSCRIBE");
    EXPECT_EQ(sub->header("id").value(), std::to_string(i));
    EXPECT_EQ(sub->header("destination").value(),
              i == 0 ? "/topic/asap.bml.request" : "/topic/DEFAULT_SCOPE");
    EXPECT_EQ(sub->header("ack").value(), "client-individual");
    EXPECT_EQ(sub->header("activemq.prefetchSize").value(),
              std::to_string(vagus::stomp::kDefaultPrefetch));
  }
  EXPECT_TRUE(r.on_io([&] { return r.client->stats().connected; }));
}

TEST(StompClient, DeliversMessagesOfItsSubscriptionsAndAcknowledgesThem) {
  FakeBroker broker;
  std::promise<std::pair<std::string, std::uint64_t>> got;
  std::atomic<int> count{0};
  vagus::stomp::ClientHandlers h;
  h.on_message = [&](const Frame& f, std::size_t sub, std::uint64_t session) {
    if (count++ == 0) got.set_value({f.body + "|" + std::to_string(sub), session});
  };
  Running r(options_for(broker), h);
  ASSERT_TRUE(broker.next_of("CONNECT"));
  broker.connected();
  ASSERT_TRUE(broker.next_of("SUBSCRIBE"));
  // Not ours: ignored.
  broker.send(Frame{"MESSAGE", {{"subscription", "7"}, {"ack", "x"}}, "stray"});
  broker.send(Frame{"MESSAGE", {{"subscription", "1"}, {"ack", "ID:a\nb"}}, "vrSpeak a b c"});
  auto fut = got.get_future();
  ASSERT_EQ(fut.wait_for(5s), std::future_status::ready);
  auto [body, session] = fut.get();
  EXPECT_EQ(body, "vrSpeak a b c|1");
  r.on_io([&] {
    r.client->ack("ID:a\nb", session);
    r.client->ack("old", session - 1);  // a past connection's: not sent
    return 0;
  });
  auto ack = broker.next_of("ACK");
  ASSERT_TRUE(ack);
  EXPECT_EQ(ack->header("id").value(), "ID:a\nb");  // escaped on the wire, whole again here
  EXPECT_FALSE(broker.next_of("ACK", 0.3));
  EXPECT_EQ(count.load(), 1);
}

TEST(StompClient, PublishesTextMessagesQueuedWhileDisconnected) {
  FakeBroker broker;
  ClientOptions o = options_for(broker);
  Running r(o);
  ASSERT_TRUE(broker.next_of("CONNECT"));
  r.on_io([&] { return r.client->publish("/topic/asap.bml.feedback", "<blockProgress id=\"b:start\"/>"); });
  EXPECT_FALSE(broker.next_of("SEND", 0.2));  // not before CONNECTED
  broker.connected();
  auto send = broker.next_of("SEND");
  ASSERT_TRUE(send);
  EXPECT_EQ(send->header("destination").value(), "/topic/asap.bml.feedback");
  EXPECT_FALSE(send->header("content-length"));  // JMS TextMessage
  EXPECT_EQ(send->body, "<blockProgress id=\"b:start\"/>");
}

TEST(StompClient, StopSendsWhatIsQueuedAndSaysGoodbye) {
  FakeBroker broker;
  auto r = std::make_unique<Running>(options_for(broker));
  ASSERT_TRUE(broker.next_of("CONNECT"));
  broker.connected();
  ASSERT_TRUE(broker.next_of("SUBSCRIBE"));
  constexpr int kQueued = 200;
  r->on_io([&] {
    for (int i = 0; i < kQueued; ++i) r->client->publish("/topic/f", "<f n=\"" + std::to_string(i) + "\"/>");
    r->client->stop();  // the shutdown of vagusd: the last feedback still goes out
    return 0;
  });
  int sends = 0;
  bool bye = false;
  while (auto f = broker.next(3.0)) {
    if (f->command == "SEND") ++sends;
    if (f->command == "DISCONNECT") {
      bye = true;
      break;
    }
  }
  EXPECT_EQ(sends, kQueued);
  EXPECT_TRUE(bye);
  EXPECT_EQ(r->on_io([&] { return r->client->stats().dropped; }), 0u);
  r.reset();
}

TEST(StompClient, ReconnectsAfterTheBrokerDropsAndSubscribesAgain) {
  FakeBroker broker;
  Running r(options_for(broker));
  ASSERT_TRUE(broker.next_of("CONNECT"));
  broker.connected();
  ASSERT_TRUE(broker.next_of("SUBSCRIBE"));
  broker.close();
  ASSERT_TRUE(broker.wait_accepted(2, 5.0));
  ASSERT_TRUE(broker.next_of("CONNECT"));
  broker.connected();
  ASSERT_TRUE(broker.next_of("SUBSCRIBE"));
  auto s = r.on_io([&] { return r.client->stats(); });
  EXPECT_EQ(s.connects, 2u);
  EXPECT_GE(s.failures, 1u);
  bool logged = false;
  for (auto& l : r.log_lines()) logged |= l.find("retrying in") != std::string::npos;
  EXPECT_TRUE(logged);
}

TEST(StompClient, AnErrorFrameOrAProtocolErrorIsADropAndARetry) {
  FakeBroker broker;
  Running r(options_for(broker));
  ASSERT_TRUE(broker.next_of("CONNECT"));
  broker.send(Frame{"ERROR", {{"message", "bad login"}}, ""});
  ASSERT_TRUE(broker.wait_accepted(2, 5.0));
  ASSERT_TRUE(broker.next_of("CONNECT"));
  broker.send(std::string("CONNECTED\nbad header line\n\n") + '\0');
  ASSERT_TRUE(broker.wait_accepted(3, 5.0));
  auto logs = r.log_lines();
  std::string all;
  for (auto& l : logs) all += l + "\n";
  EXPECT_NE(all.find("ERROR: bad login"), std::string::npos) << all;
  EXPECT_NE(all.find("protocol error"), std::string::npos) << all;
}

TEST(StompClient, RetriesAnAbsentBrokerWithADoublingBoundedBackoff) {
  std::uint16_t port;
  {
    asio::io_context io;
    asio::ip::tcp::acceptor a(io, {asio::ip::make_address("127.0.0.1"), 0});
    port = a.local_endpoint().port();
  }  // closed: nothing listens there now
  ClientOptions o;
  o.port = port;
  o.initialBackoff = 20ms;
  o.maxBackoff = 80ms;
  Running r(o);
  std::this_thread::sleep_for(600ms);
  std::vector<std::string> delays;
  std::regex re("retrying in ([0-9.]+) s");
  for (auto& l : r.log_lines()) {
    std::smatch m;
    if (std::regex_search(l, m, re)) delays.push_back(m[1]);
  }
  ASSERT_GE(delays.size(), 5u);
  EXPECT_EQ(delays[0], "0.02");
  EXPECT_EQ(delays[1], "0.04");
  EXPECT_EQ(delays[2], "0.08");
  EXPECT_EQ(delays[3], "0.08");  // the cap
  EXPECT_EQ(delays[4], "0.08");
  auto s = r.on_io([&] { return r.client->stats(); });
  EXPECT_FALSE(s.connected);
  EXPECT_GE(s.failures, 5u);
  // About 20 + 40 + 80 + 80 ... ms: not a tight loop.
  EXPECT_LE(s.failures, 12u);
}

TEST(StompClient, SendsHeartbeatsAndDropsABrokerThatFallsSilent) {
  FakeBroker broker;
  ClientOptions o = options_for(broker);
  o.heartbeat = 100ms;
  Running r(o);
  auto connect = broker.next_of("CONNECT");
  ASSERT_TRUE(connect);
  EXPECT_EQ(connect->header("heart-beat").value(), "100,100");
  broker.connected("100,100");
  std::this_thread::sleep_for(500ms);
  EXPECT_GE(broker.heartbeats(), 2u);  // about one every 100 ms
  EXPECT_EQ(broker.accepted(), 1);
  // Silent for 2 x 100 ms + the grace: dropped and reconnected.
  ASSERT_TRUE(broker.wait_accepted(2, 2 * 0.1 + 2.0 + 3.0));
  bool logged = false;
  for (auto& l : r.log_lines()) logged |= l.find("no heart-beat") != std::string::npos;
  EXPECT_TRUE(logged);
}

TEST(StompClient, ThePublishQueueIsBoundedAndCountsWhatItDrops) {
  asio::io_context io;
  ClientOptions o;
  o.port = 1;
  auto c = std::make_shared<StompClient>(io, o, vagus::stomp::ClientHandlers{});
  std::size_t accepted = 0;
  for (std::size_t i = 0; i < vagus::stomp::kMaxPendingFrames + 5; ++i)
    accepted += c->publish("/topic/t", "<x/>");
  EXPECT_EQ(accepted, vagus::stomp::kMaxPendingFrames);
  EXPECT_EQ(c->stats().dropped, 5u);
  EXPECT_EQ(c->stats().pending, vagus::stomp::kMaxPendingFrames);
  // Bytes too: one huge message beyond kMaxPendingBytes is refused.
  auto d = std::make_shared<StompClient>(io, o, vagus::stomp::ClientHandlers{});
  EXPECT_FALSE(d->publish("/topic/t", std::string(vagus::stomp::kMaxPendingBytes + 1, 'x')));
  EXPECT_EQ(d->stats().dropped, 1u);
}

}  // namespace
