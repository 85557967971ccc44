// LiveLink Face: the packet against the published layout, byte by byte, and vagusd's stream
// decoded by clients/python's vagus.outputs (written from the layout, not from the sender):
// a held AU26 shows jawOpen at the mapping's weight, a gaze to the character's left a
// positive eye yaw, and every value equals the mapping of the daemon's own /ws state.
#include "vagus_paths.h"  // generated: where the tree lies
#include "vagus_tool_paths.h"  // generated: the programs built
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <map>

#include <nlohmann/json.hpp>

#include "http_fixture.h"
#include "receiver_process.h"
#include "vagus/outputs/livelink.h"

using namespace vagus;
using namespace vagus::outputs;
using vagus::testing::Connection;
using vagus::testing::DaemonProcess;
using vagus::testing::LineProcess;

namespace {

std::uint32_t be32(const std::vector<std::uint8_t>& p, std::size_t at) {
  return std::uint32_t{p[at]} << 24 | std::uint32_t{p[at + 1]} << 16 |
         std::uint32_t{p[at + 2]} << 8 | p[at + 3];
}

constexpr int kJawOpen = 17;

// The Python decoder on a free port, and that port.
struct PythonReceiver {
  std::unique_ptr<LineProcess> process;
  int port = 0;
};

std::optional<PythonReceiver> python_receiver(const std::string& python, double untilTime) {
  PythonReceiver r;
  r.process = std::make_unique<LineProcess>(
      std::vector<std::string>{python, "-m", "vagus.outputs", "livelink", "--port", "0",
                               "--until-time", std::to_string(untilTime), "--timeout", "60"},
      vagus::testing::Environment{{"PYTHONPATH", VAGUS_PYTHON_CLIENT_DIR}});
  auto first = r.process->line(20.0);
  if (!first || !first->starts_with("port=")) return std::nullopt;
  r.port = std::atoi(first->c_str() + 5);
  return r;
}

// Every decoded frame up to `untilTime`, by frame number.
std::map<int, nlohmann::json> frames_until(LineProcess& p, double untilTime) {
  std::map<int, nlohmann::json> frames;
  while (auto l = p.line(30.0)) {
    auto j = nlohmann::json::parse(*l, nullptr, false);
    if (!j.is_object()) continue;
    EXPECT_FALSE(j.contains("error")) << *l;
    if (j.contains("error")) continue;
    frames[j["frame"].get<int>()] = j;
    if (j["time"].get<double>() >= untilTime - 1e-6) break;
  }
  return frames;
}

FaceState state_from_ws(const nlohmann::json& j) {
  FaceState s;
  s.time = j["time"].get<double>();
  for (const auto& [au, lr] : j["actionUnits"].items()) {
    s.actionUnits.set(std::stoi(au), Side::Left, lr[0].get<float>());
    s.actionUnits.set(std::stoi(au), Side::Right, lr[1].get<float>());
  }
  auto eye = [](const nlohmann::json& e, EyeState& out) {
    out.yaw = e[0].get<float>();
    out.pitch = e[1].get<float>();
    out.lidClosure = e[2].get<float>();
  };
  eye(j["gaze"]["leftEye"], s.leftEye);
  eye(j["gaze"]["rightEye"], s.rightEye);
  s.head = {j["head"][0].get<float>(), j["head"][1].get<float>(), j["head"][2].get<float>()};
  return s;
}

}  // namespace

TEST(LiveLink, PacketFollowsThePublishedLayout) {
  FaceChannels c;
  c.arkit[kJawOpen] = 0.625f;
  c.head.yaw = 0.25f;
  c.leftEyeYaw = 0.125f;
  c.rightEyePitch = -0.5f;
  std::vector<std::uint8_t> p;
  encode_livelink(c, livelink_frame_time(1.5, 60.0), "vagusd", "Ada", p);
  // version, int32 length + "vagusd", int32 length + "Ada", frame, sub-frame, rate num/den,
  // count, 61 floats; all big-endian (Unreal's network byte order).
  ASSERT_EQ(p.size(), 1u + 4 + 6 + 4 + 3 + 16 + 1 + 61 * 4);
  EXPECT_EQ(p[0], 6);
  EXPECT_EQ(be32(p, 1), 6u);
  EXPECT_EQ(std::string(p.begin() + 5, p.begin() + 11), "vagusd");
  EXPECT_EQ(be32(p, 11), 3u);
  EXPECT_EQ(std::string(p.begin() + 15, p.begin() + 18), "Ada");
  EXPECT_EQ(be32(p, 18), 90u);                              // frame 90 at 60 fps
  EXPECT_EQ(std::bit_cast<float>(be32(p, 22)), 0.0f);       // sub-frame
  EXPECT_EQ(be32(p, 26), 60u);
  EXPECT_EQ(be32(p, 30), 1u);
  EXPECT_EQ(p[34], 61);
  auto value = [&](int i) { return std::bit_cast<float>(be32(p, 35 + 4 * i)); };
  EXPECT_EQ(value(kJawOpen), 0.625f);
  EXPECT_EQ(value(52), 0.25f);   // headYaw
  EXPECT_EQ(value(55), 0.125f);  // leftEyeYaw
  EXPECT_EQ(value(57), 0.0f);    // leftEyeRoll
  EXPECT_EQ(value(59), -0.5f);   // rightEyePitch
  EXPECT_EQ(std::string(kArkitShapeNames[kJawOpen]), "jawOpen");
}

TEST(LiveLink, FrameTimesCountFramesAtTheRate) {
  auto t = livelink_frame_time(2.0 / 60.0, 60.0);
  EXPECT_EQ(t.frame, 2);
  EXPECT_EQ(t.subFrame, 0.0f) << "a tick time k/60 is whole frame k";
  t = livelink_frame_time(1.0 / 60.0, 30.0);
  EXPECT_EQ(t.frame, 0);
  EXPECT_NEAR(t.subFrame, 0.5f, 1e-6f);
  t = livelink_frame_time(1.0, 29.97);
  EXPECT_EQ(t.rateNumerator, 2997);
  EXPECT_EQ(t.rateDenominator, 100);
  EXPECT_EQ(t.frame, 29);
}

TEST(LiveLink, NamesLongerThanTheReceiverTakesAreCut) {
  std::vector<std::uint8_t> p;
  encode_livelink(FaceChannels{}, {}, std::string(500, 'd'), "s", p);
  EXPECT_EQ(be32(p, 1), kLiveLinkMaxNameBytes);
  EXPECT_LE(p.size(), kLiveLinkMaxPacketBytes);
}

TEST(LiveLink, VagusdSendsTheHeldJawAndTheGazeToAnIndependentDecoder) {
  const std::string python = vagus::testing::find_program("python3");
  if (python.empty()) GTEST_SKIP() << "python3 is not installed (scripts/setup.sh installs it)";
  constexpr double kUntil = 2.0;
  auto rx = python_receiver(python, kUntil);
  ASSERT_TRUE(rx) << "the decoder did not announce its port";
  DaemonProcess d({"--virtual-time", "--livelink", "127.0.0.1:" + std::to_string(rx->port),
                   "--livelink-subject", "Ada"});
  Connection c(d.port());
  c.send(vagus::testing::jaw_and_gaze_bml(1.0));
  c.until_id("out:start");
  vagus::testing::advance_paced(c, d.http_port(), kUntil);
  auto frames = frames_until(*rx->process, kUntil);
  ASSERT_FALSE(frames.empty());
  const nlohmann::json& last = frames.rbegin()->second;
  EXPECT_EQ(last["subject"], "Ada");
  EXPECT_EQ(last["rate"], nlohmann::json::array({60, 1}));
  EXPECT_NEAR(last["time"].get<double>(), kUntil, 1e-6);
  // Virtual time: every tick is a frame, and none was dropped on the way.
  EXPECT_EQ(frames.size(), static_cast<std::size_t>(kUntil * 60) + 1);

  FaceState held;
  held.actionUnits.set(26, Side::Both, 1.0f);
  const float weight = FaceChannelMapper().map(held).arkit[kJawOpen];
  ASSERT_GT(weight, 0.3f);
  const auto& v = last["values"];
  EXPECT_NEAR(v["jawOpen"].get<double>(), weight, 1e-3) << "AU26 at 1 through the mapping";
  // The target is at the character's left: both eyes turn there (yaw > 0), the left eye out
  // and the right eye in.
  EXPECT_GT(v["leftEyeYaw"].get<double>(), 0.1);
  EXPECT_GT(v["rightEyeYaw"].get<double>(), 0.1);
  EXPECT_GT(v["eyeLookOutLeft"].get<double>(), 0.1);
  EXPECT_GT(v["eyeLookInRight"].get<double>(), 0.1);
  EXPECT_EQ(v["eyeLookInLeft"].get<double>(), 0.0);

  auto status = vagus::testing::http_request(d.http_port(), "GET", "/status");
  auto j = nlohmann::json::parse(status.body);
  const auto& fo = j["daemon"]["faceOutputs"];
  ASSERT_TRUE(fo.is_object()) << status.body;
  EXPECT_GE(fo["frames"].get<int>(), static_cast<int>(kUntil * 60));
  EXPECT_EQ(fo["dropped"].get<int>(), 0);
  EXPECT_EQ(fo["outputs"][0]["name"], "livelink");
  EXPECT_GE(fo["outputs"][0]["sent"].get<int>(), static_cast<int>(kUntil * 60));
  EXPECT_EQ(fo["outputs"][0]["sendErrors"].get<int>(), 0);
}

TEST(LiveLink, DecodedFramesAgreeWithTheDaemonsOwnWsState) {
  const std::string python = vagus::testing::find_program("python3");
  if (python.empty()) GTEST_SKIP() << "python3 is not installed (scripts/setup.sh installs it)";
  constexpr double kUntil = 1.5;
  auto rx = python_receiver(python, kUntil);
  ASSERT_TRUE(rx);
  DaemonProcess d({"--virtual-time", "--livelink", "127.0.0.1:" + std::to_string(rx->port)});
  Connection c(d.port());
  c.send(vagus::testing::jaw_and_gaze_bml(0.7));
  c.until_id("out:start");
  vagus::testing::advance_paced(c, d.http_port(), kUntil);
  auto frames = frames_until(*rx->process, kUntil);

  // The daemon's state stream: a status message on connect, then the state.
  vagus::http::test::Client ws(static_cast<std::uint16_t>(d.http_port()));
  ASSERT_NE(vagus::http::test::ws_connect(ws, "?state=60").find(" 101 "), std::string::npos);
  nlohmann::json state;
  for (int i = 0; i < 10 && !state.is_object(); ++i) {
    auto j = nlohmann::json::parse(vagus::http::test::read_ws_text(ws), nullptr, false);
    if (j.is_object() && j["type"] == "state") state = j;
  }
  ASSERT_TRUE(state.is_object());
  const double t = state["time"].get<double>();
  const int frame = static_cast<int>(std::lround(t * 60));
  ASSERT_TRUE(frames.contains(frame)) << "no packet for the state at " << t;
  EXPECT_NEAR(frames[frame]["time"].get<double>(), t, 1e-9);

  const auto expected = livelink_values(FaceChannelMapper().map(state_from_ws(state)));
  const auto& got = frames[frame]["values"];
  ASSERT_EQ(got.size(), expected.size());
  static const char* kTail[] = {"headYaw",     "headPitch",   "headRoll",
                                "leftEyeYaw",  "leftEyePitch", "leftEyeRoll",
                                "rightEyeYaw", "rightEyePitch", "rightEyeRoll"};
  for (int i = 0; i < kLiveLinkValueCount; ++i) {
    const std::string name = i < kArkitShapeCount ? kArkitShapeNames[static_cast<std::size_t>(i)]
                                                  : kTail[i - kArkitShapeCount];
    // The /ws state carries six significant digits.
    EXPECT_NEAR(got[name].get<double>(), expected[static_cast<std::size_t>(i)], 2e-5) << name;
  }
  EXPECT_GT(got["jawOpen"].get<double>(), 0.1);
}

TEST(Vagusd, RefusesAFaceOutputDestinationItCannotUse) {
  for (const std::string bad : {"127.0.0.1:0", "127.0.0.1:99999", ":11111", "[::1"}) {
    LineProcess p({VAGUSD_PATH, "--no-render", "--no-http", "--bml-port", "0", "--livelink", bad});
    std::string all;
    while (auto l = p.line(20.0)) all += *l + "\n";
    EXPECT_EQ(all.find("bml-port="), std::string::npos) << bad << ": " << all;
    EXPECT_NE(all.find("vagusd: "), std::string::npos) << bad << ": " << all;
  }
}
