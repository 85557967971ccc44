// The VMC protocol: names after the VRM presets, the bundle's bound, Unity's rotation signs,
// and vagusd's stream received by Debian's oscdump (liblo-tools), whose text the test parses.
#include <gtest/gtest.h>

#include <arpa/inet.h>

#include <cmath>
#include <map>
#include <sstream>

#include "receiver_process.h"
#include "vagus/outputs/vmc.h"

using namespace vagus;
using namespace vagus::outputs;
using vagus::testing::Connection;
using vagus::testing::DaemonProcess;
using vagus::testing::LineProcess;

namespace {

std::map<std::string, float> by_name(const std::vector<VmcBlend>& blends) {
  std::map<std::string, float> m;
  for (const auto& b : blends) {
    EXPECT_FALSE(m.contains(b.name)) << b.name << " twice";
    m[b.name] = b.value;
  }
  return m;
}

// One oscdump line: "TIMETAG /address TYPES ARG...", strings in double quotes.
struct OscLine {
  std::string address, types;
  std::vector<std::string> args;
};

OscLine parse_oscdump(const std::string& line) {
  std::istringstream in(line);
  OscLine o;
  std::string timetag;
  in >> timetag >> o.address;
  in >> o.types;
  for (std::string a; in >> a;) {
    if (a.size() >= 2 && a.front() == '"' && a.back() == '"') a = a.substr(1, a.size() - 2);
    o.args.push_back(a);
  }
  return o;
}

// A UDP datagram holding the OSC message "/probe" with no arguments.
void probe(int port) {
  int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const char msg[12] = {'/', 'p', 'r', 'o', 'b', 'e', 0, 0, ',', 0, 0, 0};
  ::sendto(fd, msg, sizeof msg, 0, reinterpret_cast<sockaddr*>(&a), sizeof a);
  ::close(fd);
}

}  // namespace

TEST(Vmc, NamesFollowTheVrmPresetsAndArkitElsewhere) {
  FaceChannels c;
  c.arkit[0] = 0.75f;   // eyeBlinkLeft
  c.arkit[17] = 0.5f;   // jawOpen
  c.arkit[20] = 0.25f;  // mouthPucker
  auto v0 = by_name(vmc_blends(c, VmcNames::Vrm0));
  EXPECT_EQ(v0.at("Blink_L"), 0.75f);
  EXPECT_FALSE(v0.contains("eyeBlinkLeft"));
  EXPECT_EQ(v0.at("A"), 0.5f) << "the open jaw is the vowel a";
  EXPECT_EQ(v0.at("U"), 0.25f);
  for (const char* n : {"I", "E", "O", "Blink_R", "jawOpen", "browInnerUp", "vagusSkinTone"})
    EXPECT_TRUE(v0.contains(n)) << n;
  auto v1 = by_name(vmc_blends(c, VmcNames::Vrm1));
  EXPECT_EQ(v1.at("blinkLeft"), 0.75f);
  EXPECT_EQ(v1.at("aa"), 0.5f);
  EXPECT_EQ(v1.at("ou"), 0.25f);
  for (const char* n : {"ih", "ee", "oh", "blinkRight"}) EXPECT_TRUE(v1.contains(n)) << n;
  auto ar = by_name(vmc_blends(c, VmcNames::Arkit));
  EXPECT_EQ(ar.size(), face_channel_names().size()) << "every channel, no vowels";
  EXPECT_EQ(ar.at("eyeBlinkLeft"), 0.75f);
  EXPECT_FALSE(ar.contains("A"));
  EXPECT_EQ(parse_vmc_names("vrm1"), VmcNames::Vrm1);
  EXPECT_FALSE(parse_vmc_names("vrm2"));
}

TEST(Vmc, BonesTurnTheWayUnityMeans) {
  FaceChannels c;
  c.leftEyeYaw = c.rightEyeYaw = 0.4f;  // to the character's left
  c.head.pitch = 0.2f;                  // up
  const auto bones = vmc_bones(c);
  EXPECT_STREQ(bones[0].name, "Head");
  EXPECT_STREQ(bones[1].name, "Neck");
  EXPECT_STREQ(bones[2].name, "LeftEye");
  EXPECT_STREQ(bones[3].name, "RightEye");
  // Unity: +Y rotation turns toward +X, the avatar's right; +X rotation looks down.
  EXPECT_NEAR(bones[2].rotation[1], -std::sin(0.2f), 1e-6f);
  EXPECT_NEAR(bones[2].rotation[3], std::cos(0.2f), 1e-6f);
  EXPECT_NEAR(bones[0].rotation[0], -std::sin(0.1f), 1e-6f);
}

TEST(Vmc, OneBundleAFrameWithinItsBound) {
  FaceChannels c;
  for (auto names : {VmcNames::Vrm0, VmcNames::Vrm1, VmcNames::Arkit}) {
    const auto b = encode_vmc_bundle(vmc_blends(c, names), vmc_bones(c), 1.25);
    ASSERT_FALSE(b.empty());
    EXPECT_LE(b.size(), kVmcMaxBundleBytes);
    EXPECT_EQ(std::string(b.begin(), b.begin() + 8), std::string("#bundle\0", 8));
  }
  // Past the bound nothing is sent rather than a datagram receivers cut.
  std::vector<VmcBlend> many(400, VmcBlend{"aVeryLongBlendShapeNameIndeed", 0.5f});
  EXPECT_TRUE(encode_vmc_bundle(many, vmc_bones(c), 0.0).empty());
}

TEST(Vmc, OscdumpReceivesVagusdsBundles) {
  const std::string oscdump = vagus::testing::find_program("oscdump");
  if (oscdump.empty())
    GTEST_SKIP() << "oscdump is not installed (Debian liblo-tools; scripts/setup.sh installs it)";
  const int port = vagus::testing::free_udp_port();
  LineProcess dump({oscdump, "-L", std::to_string(port)});
  bool ready = false;
  for (int i = 0; i < 50 && !ready; ++i) {
    probe(port);
    if (auto l = dump.line(0.2)) ready = l->find("/probe") != std::string::npos;
  }
  ASSERT_TRUE(ready) << "oscdump did not start on port " << port;

  constexpr double kUntil = 1.0;
  DaemonProcess d({"--virtual-time", "--vmc", "127.0.0.1:" + std::to_string(port), "--vmc-names",
                   "vrm1"});
  Connection c(d.port());
  c.send(vagus::testing::jaw_and_gaze_bml(1.0));
  c.until_id("out:start");

  // Step by step, each step's bundles read before the next: oscdump prints slower than a
  // virtual-time advance sends, and its socket buffer would overflow.
  std::vector<OscLine> frame, last;
  int frames = 0;
  constexpr double kStep = 0.25;
  for (double t = kStep; t < kUntil + 1e-9; t += kStep) {
    c.advance(kStep);
    vagus::testing::wait_face_outputs_idle(d.http_port());
    while (auto l = dump.line(20.0)) {
      OscLine o = parse_oscdump(*l);
      if (o.address == "/probe") continue;
      frame.push_back(o);
      if (o.address != "/VMC/Ext/T") continue;
      ++frames;
      last = std::move(frame);
      frame.clear();
      ASSERT_EQ(last.back().args.size(), 1u);
      if (std::stod(last.back().args[0]) >= t - 1e-4) break;
    }
  }
  ASSERT_FALSE(last.empty()) << "no bundle reached oscdump";
  EXPECT_EQ(frames, static_cast<int>(kUntil * 60) + 1);

  std::map<std::string, double> blends;
  std::map<std::string, std::vector<double>> bones;
  std::vector<std::string> order;
  for (const auto& o : last) {
    if (order.empty() || order.back() != o.address) order.push_back(o.address);
    if (o.address == "/VMC/Ext/Blend/Val") {
      ASSERT_EQ(o.types, "sf");
      blends[o.args.at(0)] = std::stod(o.args.at(1));
    } else if (o.address == "/VMC/Ext/Bone/Pos") {
      ASSERT_EQ(o.types, "sfffffff");
      for (std::size_t i = 1; i < 8; ++i) bones[o.args.at(0)].push_back(std::stod(o.args[i]));
    } else if (o.address == "/VMC/Ext/OK") {
      EXPECT_EQ(o.types, "i");
      EXPECT_EQ(o.args.at(0), "1");
    }
  }
  EXPECT_EQ(order, (std::vector<std::string>{"/VMC/Ext/Blend/Val", "/VMC/Ext/Blend/Apply",
                                             "/VMC/Ext/Bone/Pos", "/VMC/Ext/OK", "/VMC/Ext/T"}));
  FaceState held;
  held.actionUnits.set(26, Side::Both, 1.0f);
  const double weight = FaceChannelMapper().map(held).arkit[17];
  EXPECT_NEAR(blends.at("jawOpen"), weight, 2e-6 + 1e-3);
  EXPECT_NEAR(blends.at("aa"), weight, 2e-6 + 1e-3) << "the VRM 1.0 vowel follows the jaw";
  EXPECT_TRUE(blends.contains("blinkLeft"));
  EXPECT_FALSE(blends.contains("eyeBlinkLeft"));
  EXPECT_EQ(blends.size(), face_channel_names().size() + 5);
  // Both eyes turned to the character's left: a negative Unity yaw (qy < 0).
  ASSERT_EQ(bones.size(), 4u);
  EXPECT_LT(bones.at("LeftEye").at(4), -0.05);
  EXPECT_LT(bones.at("RightEye").at(4), -0.05);
}
