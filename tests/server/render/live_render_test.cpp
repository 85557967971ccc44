// vagusd with its live renderer on: feedback is unchanged, stills match the BML, the window
// backend renders under Xvfb.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <regex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "daemon_process.h"
#include "vagus/character_io.h"
#include "vagus/image_io.h"
#include "vagus/server/render_sink.h"

using vagus::testing::Connection;
using vagus::testing::DaemonProcess;
using vagus::testing::Feedback;
using vagus::testing::Rendering;
using vagus::testing::status_value;

namespace {

namespace fs = std::filesystem;

// A fresh folder per test for stills.
fs::path scratch(const std::string& name) {
  fs::path dir = fs::temp_directory_path() /
                 ("vagus-live-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::vector<std::string> render_args(const fs::path& out, std::vector<std::string> more = {}) {
  std::vector<std::string> args = {"--render-size", "160x120", "--output-dir", out.string()};
  args.insert(args.end(), more.begin(), more.end());
  return args;
}

const char* kSmile = R"(<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0"
  xmlns:bmlext="http://www.bml-initiative.org/bml/coreextensions-1.0" id="smile">
  <bmlext:faceFacs id="au12" au="12" side="BOTH" amount="0.7" start="0" end="3"/>
</bml>)";

// Reads everything up to the answer of a still request (its <?vagus still?> or a warning).
std::vector<Feedback> still(Connection& c, const std::string& path) {
  c.send("<?vagus still " + path + "?>\n");
  return c.until([](const Feedback& f) {
    return (f.element == "?" && f.id.starts_with("still ")) ||
           (f.element == "warningFeedback" && f.id.empty());
  }, 60.0);
}

double au_intensity(const nlohmann::json& sidecar, int au) {
  for (const auto& entry : sidecar["actionUnits"])
    if (entry["au"].get<int>() == au) return entry["intensity"].get<double>();
  return 0.0;
}

// The share of pixels that differ from the top-left one: a drawn face, not a cleared frame.
double varied_share(const vagus::Image& f) {
  std::size_t differ = 0;
  for (std::size_t i = 0; i + 3 < f.rgba.size(); i += 4)
    if (std::abs(f.rgba[i] - f.rgba[0]) + std::abs(f.rgba[i + 1] - f.rgba[1]) +
            std::abs(f.rgba[i + 2] - f.rgba[2]) > 24)
      ++differ;
  return static_cast<double>(differ) / static_cast<double>(f.rgba.size() / 4);
}

// The status line once the first live frame is drawn. Live frames are drawn at a low
// priority, paced by the wall clock: on a loaded machine the first one may take seconds.
std::string status_after_first_frame(Connection& c, double timeout = 60.0) {
  std::string status;
  auto deadline = std::chrono::steady_clock::now() +
                  std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                      std::chrono::duration<double>(timeout));
  do {
    status = c.status();
    if (status_value(status, "framesDrawn") > 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  } while (std::chrono::steady_clock::now() < deadline);
  return status;
}

std::vector<std::string> raw_lines_until_end(Connection& c, const std::string& endId) {
  std::vector<std::string> lines;
  for (int i = 0; i < 40; ++i) {
    for (auto& f : c.advance(0.25)) lines.push_back(f.raw);
    if (std::any_of(lines.begin(), lines.end(),
                    [&](const std::string& l) { return l.find("\"" + endId + "\"") != std::string::npos; }))
      break;
  }
  return lines;
}

}  // namespace

TEST(LiveRender, FeedbackIsExactlyTheSameWithRenderingOn) {
  auto out = scratch("same");
  std::string demo = vagus::testing::example("demo.bml");
  std::vector<std::string> off, on;
  {
    DaemonProcess d({"--virtual-time"});  // --no-render: the same character, no GL
    Connection c(d.port());
    c.send(demo);
    off = raw_lines_until_end(c, "demo:end");
  }
  {
    DaemonProcess d(render_args(out, {"--virtual-time"}), Rendering::On);
    Connection c(d.port());
    c.send(demo);
    on = raw_lines_until_end(c, "demo:end");
    // Live frames are paced by the wall clock, also in virtual time: the advances above took
    // milliseconds, so the first frame may still be in the making.
    EXPECT_GT(status_value(status_after_first_frame(c), "framesDrawn"), 0);
  }
  ASSERT_GT(off.size(), 10u);
  EXPECT_EQ(on, off);
}

TEST(LiveRender, StillAtTheFaceFacsPeakCarriesItsActionUnit) {
  auto out = scratch("peak");
  DaemonProcess d(render_args(out, {"--virtual-time"}), Rendering::On);
  Connection c(d.port());
  auto before = still(c, "before.png");
  ASSERT_EQ(before.back().element, "?") << before.back().raw;
  c.send(kSmile);
  c.advance(1.5);  // well inside the hold: AU12 at its full amount
  auto got = still(c, "nested/peak.png");
  ASSERT_EQ(got.back().element, "?") << got.back().raw;
  fs::path png = out / "nested" / "peak.png";
  EXPECT_EQ(got.back().id, "still " + png.string());

  std::string error;
  auto frame = vagus::read_png(png, &error);
  ASSERT_TRUE(frame) << error;
  EXPECT_EQ(frame->width, 160);
  EXPECT_EQ(frame->height, 120);
  EXPECT_GT(varied_share(*frame), 0.05) << "the still shows nothing but background";

  std::ifstream in(out / "nested" / "peak.json");
  ASSERT_TRUE(in);
  auto sidecar = nlohmann::json::parse(in);
  EXPECT_EQ(sidecar["format"], "vagus-sidecar");
  EXPECT_EQ(sidecar["image"]["file"], "peak.png");
  EXPECT_EQ(sidecar["image"]["width"], 160);
  EXPECT_NEAR(sidecar["time"].get<double>(), 1.5, 1e-6);
  EXPECT_NEAR(au_intensity(sidecar, 12), 0.7, 0.02);

  std::ifstream in0(out / "before.json");
  ASSERT_TRUE(in0);
  auto neutral = nlohmann::json::parse(in0);
  EXPECT_EQ(au_intensity(neutral, 12), 0.0);

  // The smile changes the picture.
  auto frame0 = vagus::read_png(out / "before.png", &error);
  ASSERT_TRUE(frame0) << error;
  EXPECT_NE(frame0->rgba, frame->rgba);
}

TEST(LiveRender, SameBmlAndSeedGiveTheSameStill) {
  auto out = scratch("repeat");
  std::vector<std::vector<std::uint8_t>> pixels;
  for (int run = 0; run < 2; ++run) {
    DaemonProcess d(render_args(out, {"--virtual-time"}), Rendering::On);
    Connection c(d.port());
    c.send(kSmile);
    c.advance(0.4);  // mid-attack: depends on exact timing
    std::string name = "run" + std::to_string(run) + ".png";
    ASSERT_EQ(still(c, name).back().element, "?");
    std::string error;
    auto f = vagus::read_png(out / name, &error);
    ASSERT_TRUE(f) << error;
    pixels.push_back(f->rgba);
  }
  EXPECT_EQ(pixels[0], pixels[1]);
}

TEST(LiveRender, BadStillRequestsAreWarningsAndTheDaemonGoesOn) {
  auto out = scratch("bad");
  DaemonProcess d(render_args(out, {"--virtual-time"}), Rendering::On);
  Connection c(d.port());
  EXPECT_EQ(still(c, "").back().type, "PARSING_FAILURE");
  EXPECT_EQ(still(c, "picture.txt").back().type, "PARSING_FAILURE");
  // A folder that cannot be created (a file stands in the way).
  std::ofstream(out / "blocker") << "x";
  auto blocked = still(c, "blocker/x.png");
  EXPECT_EQ(blocked.back().type, "CANNOT_CREATE_BEHAVIOR") << blocked.back().raw;
  EXPECT_EQ(still(c, "fine.png").back().element, "?");
  auto status = c.status();
  EXPECT_EQ(status_value(status, "stills"), 1);
}

TEST(LiveRender, StillsAreRefusedWithoutRendering) {
  DaemonProcess d({"--virtual-time"});  // --no-render
  Connection c(d.port());
  auto got = still(c, "x.png");
  EXPECT_EQ(got.back().element, "warningFeedback");
  EXPECT_NE(got.back().raw.find("live rendering"), std::string::npos) << got.back().raw;
}

TEST(LiveRender, HalfClosedClientStillGetsItsStillAnswer) {
  auto out = scratch("halfclosed");
  DaemonProcess d(render_args(out, {"--virtual-time"}), Rendering::On);
  Connection c(d.port());
  c.send("<?vagus still last.png?>\n");
  c.shutdown_write();
  auto line = c.line(60.0);
  ASSERT_TRUE(line);
  EXPECT_TRUE(line->starts_with("<?vagus still ")) << *line;
  EXPECT_TRUE(c.at_eof());
  EXPECT_TRUE(fs::exists(out / "last.png"));
  EXPECT_TRUE(fs::exists(out / "last.json"));
}

TEST(LiveRender, StatusNamesTheLoadedCharacterAndFeedbackUsesIt) {
  auto out = scratch("status");
  DaemonProcess d(render_args(out), Rendering::On);  // real time
  Connection c(d.port());
  std::string status = status_after_first_frame(c);
  EXPECT_GT(status_value(status, "framesDrawn"), 0) << status;
  EXPECT_NE(status.find(" renderFps="), std::string::npos);
  std::smatch m;
  ASSERT_TRUE(std::regex_search(status, m, std::regex(" character=([^ ?]+)"))) << status;
  std::string character = m[1];
  EXPECT_TRUE(character == "ict-facekit" || character == "builtin-head") << character;
  c.send(R"(<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="b"><head id="h" lexeme="NOD" start="0" end="0.2"/></bml>)");
  auto lines = c.until_id("b:end");
  EXPECT_NE(lines.back().raw.find("characterId=\"" + character + "\""), std::string::npos)
      << lines.back().raw;
}

TEST(LiveRender, StillOnExitIsWrittenAtShutdown) {
  auto out = scratch("exit");
  {
    DaemonProcess d(render_args(out, {"--virtual-time", "--still-on-exit", "bye.png"}),
                    Rendering::On);
    Connection c(d.port());
    c.send(kSmile);
    c.advance(1.0);
    d.signal(SIGTERM);
    EXPECT_EQ(d.wait_exit(60.0), 0);
  }
  ASSERT_TRUE(fs::exists(out / "bye.png"));
  std::ifstream in(out / "bye.json");
  ASSERT_TRUE(in);
  auto sidecar = nlohmann::json::parse(in);
  // The face as it was when shutdown began, not after every block was ended.
  EXPECT_NEAR(au_intensity(sidecar, 12), 0.7, 0.02);
}

TEST(LiveRender, WindowBackendRendersUnderXvfb) {
  const char* candidates[] = {"/usr/bin/Xvfb", "/usr/local/bin/Xvfb"};
  std::string xvfb;
  for (const char* p : candidates)
    if (::access(p, X_OK) == 0) xvfb = p;
  if (xvfb.empty()) GTEST_SKIP() << "Xvfb is not installed";

  // Xvfb picks a free display and writes its number on the pipe (-displayfd).
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  pid_t x = ::fork();
  if (x == 0) {
    ::close(fds[0]);
    std::string fd = std::to_string(fds[1]);
    ::execl(xvfb.c_str(), xvfb.c_str(), "-displayfd", fd.c_str(), "-screen", "0", "320x240x24",
            "-nolisten", "tcp", static_cast<char*>(nullptr));
    std::_Exit(127);
  }
  ::close(fds[1]);
  std::string number;
  char ch;
  while (::read(fds[0], &ch, 1) == 1 && ch != '\n') number += ch;
  ::close(fds[0]);
  struct KillX {
    pid_t pid;
    ~KillX() {
      ::kill(pid, SIGTERM);
      int s = 0;
      ::waitpid(pid, &s, 0);
    }
  } killX{x};
  if (number.empty()) GTEST_SKIP() << "Xvfb did not start";
  ::setenv("DISPLAY", (":" + number).c_str(), 1);

  auto out = scratch("window");
  DaemonProcess d(render_args(out, {"--window"}), Rendering::On);
  ::unsetenv("DISPLAY");
  Connection c(d.port());
  std::string status = status_after_first_frame(c);
  EXPECT_GT(status_value(status, "framesDrawn"), 0) << status;
  auto got = still(c, "window.png");
  ASSERT_EQ(got.back().element, "?") << got.back().raw;
  std::ifstream in(out / "window.json");
  ASSERT_TRUE(in);
  auto sidecar = nlohmann::json::parse(in);
  EXPECT_EQ(sidecar["renderer"]["backend"], "glfw-window");
  std::string error;
  auto frame = vagus::read_png(out / "window.png", &error);
  ASSERT_TRUE(frame) << error;
  EXPECT_GT(varied_share(*frame), 0.05);
}

TEST(RenderSinkLibrary, DrawsDueTicksAndHandsFramesToTheListener) {
  vagus::server::LiveRenderOptions o;
  o.width = 64;
  o.height = 48;
  o.fps = 1000.0 / 30.0;  // every tick below is due
  auto sink = std::make_shared<vagus::server::RenderSink>(
      o, std::make_shared<const vagus::Character>(vagus::make_builtin_head()));
  std::mutex m;
  std::vector<std::pair<int, int>> sizes;
  std::shared_ptr<const vagus::Image> last;
  sink->set_frame_listener([&](const std::shared_ptr<const vagus::Image>& f, double) {
    std::lock_guard lock(m);
    sizes.emplace_back(f->width, f->height);
    last = f;
  });
  ASSERT_TRUE(sink->open().ok());
  EXPECT_EQ(sink->stats().character, "builtin-head");
  vagus::FaceState state;
  for (int i = 0; i < 200 && sink->stats().framesDrawn < 3; ++i) {
    state.time = i * 0.03;
    // A face that looks the same is not redrawn: this one moves its jaw.
    state.actionUnits.set(26, vagus::Side::Both, static_cast<float>(i % 10) / 10.0f);
    sink->tick(state.time, state);
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
  }
  sink->stop();
  auto stats = sink->stats();
  EXPECT_GE(stats.framesDrawn, 3u);
  const auto latest = sink->latest_frame();
  ASSERT_TRUE(latest);
  EXPECT_EQ(latest->width, 64);
  std::lock_guard lock(m);
  // One frame, one buffer: the listener was handed the very frame the sink keeps as latest.
  EXPECT_EQ(latest, last);
  EXPECT_EQ(latest->rgba.size(), 64u * 48u * 4u);
  ASSERT_EQ(sizes.size(), stats.framesDrawn + stats.framesResent);
  EXPECT_EQ(sizes.front(), std::make_pair(64, 48));
}
