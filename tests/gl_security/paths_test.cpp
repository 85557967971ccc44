// Attacks on the paths of stills and recordings, and on the ownership of a recording, against
// the real vagusd with live rendering. Among them the 30-byte crash: a still path that is not
// UTF-8 made the sidecar's JSON dump throw on the render thread (SIGABRT).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include "daemon_process.h"
#include "scratch.h"

namespace {

namespace fs = std::filesystem;
using vagus::test::file_text;
using vagus::testing::Connection;
using vagus::testing::DaemonProcess;
using vagus::testing::Feedback;
using vagus::testing::Rendering;

fs::path scratch(const std::string& name) {
  const fs::path dir = vagus::test::fresh_temp_dir("vagus_gl_security_paths_" + name);
  fs::create_directories(dir / "out");
  std::ofstream(dir / "victim") << "precious";
  return dir;
}

std::vector<std::string> args(const fs::path& dir, std::vector<std::string> more = {}) {
  std::vector<std::string> a = {"--render-size", "160x120", "--output-dir", (dir / "out").string()};
  a.insert(a.end(), more.begin(), more.end());
  return a;
}

// Waits until the open recording holds a few frames (a loaded machine draws slowly), so that
// the file its stop writes has something to play.
void wait_for_frames(Connection& c) {
  const std::regex frames(R"(recordFrames=([0-9]+))");
  for (int i = 0; i < 300; ++i) {
    std::smatch m;
    const std::string s = c.status();
    if (std::regex_search(s, m, frames) && std::stoi(m[1]) >= 3) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ADD_FAILURE() << "the recording got no frames in 30 s";
}

Feedback ask(Connection& c, const std::string& text, const std::string& answer,
             double timeout = 60.0) {
  c.send("<?vagus " + text + "?>\n");
  auto got = c.until(
      [&](const Feedback& f) {
        return (f.element == "?" && f.id.starts_with(answer)) ||
               (f.element == "warningFeedback" && f.id.empty());
      },
      timeout);
  return got.empty() ? Feedback{} : got.back();
}

void expect_refused(const Feedback& f, const std::string& rule) {
  EXPECT_EQ(f.element, "warningFeedback") << f.raw;
  EXPECT_NE(f.raw.find(rule), std::string::npos) << "the warning should name the rule: " << f.raw;
}

bool plays(const fs::path& mp4) {
  const std::string bytes = file_text(mp4);
  return bytes.size() > 1000 && bytes.compare(4, 4, "ftyp") == 0;
}

TEST(GlSecurityPaths, NonUtf8StillPathIsRefusedAndTheDaemonKeepsServing) {
  const fs::path dir = scratch("utf8");
  DaemonProcess d(args(dir, {"--virtual-time"}), Rendering::On);
  Connection c(d.port());
  // The whole attack, 30 bytes with its newline.
  const std::string attack = "<?vagus still \xff.png?>\n";
  c.send(attack);
  auto got = c.until([](const Feedback& f) {
    return f.element == "warningFeedback" || (f.element == "?" && f.id.starts_with("still"));
  });
  ASSERT_FALSE(got.empty()) << "the daemon died";
  expect_refused(got.back(), "UTF-8");
  expect_refused(ask(c, "still a\xc3(b.png", "still"), "UTF-8");
  // Still serving: the status, another client, and a good still from both.
  EXPECT_NE(c.status().find("status time="), std::string::npos);
  Connection other(d.port());
  Feedback ok = ask(other, "still fine.png", "still");
  ASSERT_EQ(ok.element, "?") << ok.raw;
  EXPECT_TRUE(fs::exists(dir / "out/fine.png"));
  EXPECT_TRUE(fs::exists(dir / "out/fine.json"));
  EXPECT_EQ(ask(c, "still again.png", "still").element, "?");
}

TEST(GlSecurityPaths, StillPathsAreConfined) {
  const fs::path dir = scratch("still_paths");
  fs::create_directories(dir / "elsewhere");
  fs::create_directory_symlink(dir / "elsewhere", dir / "out/link");
  fs::create_symlink(dir / "victim", dir / "out/dest.png");
  fs::create_symlink(dir / "victim", dir / "out/side.json");  // the sidecar's name
  fs::create_symlink(dir / "victim", dir / "out/planted.png.part");
  fs::create_symlink(dir / "victim", dir / "out/planted.json.part");
  DaemonProcess d(args(dir, {"--virtual-time"}), Rendering::On);
  Connection c(d.port());
  expect_refused(ask(c, "still ../escape.png", "still"), "(..)");
  expect_refused(ask(c, "still " + (dir / "abs.png").string(), "still"), "absolute");
  expect_refused(ask(c, "still link/x.png", "still"), "symlink");
  expect_refused(ask(c, "still dest.png", "still"), "symlink");
  expect_refused(ask(c, "still side.png", "still"), "symlink");
  Feedback planted = ask(c, "still planted.png", "still");
  ASSERT_EQ(planted.element, "?") << planted.raw;
  EXPECT_EQ(file_text(dir / "victim"), "precious");
  EXPECT_FALSE(fs::exists(dir / "escape.png"));
  EXPECT_FALSE(fs::exists(dir / "abs.png"));
  EXPECT_TRUE(fs::is_empty(dir / "elsewhere"));
  EXPECT_TRUE(fs::is_symlink(dir / "out/dest.png"));
  EXPECT_FALSE(fs::is_symlink(dir / "out/planted.png"));
}

TEST(GlSecurityPaths, StillOnExitFollowsTheSameRules) {
  const fs::path dir = scratch("still_on_exit");
  fs::create_symlink(dir / "victim", dir / "out/bye.png");
  {
    DaemonProcess d(args(dir, {"--virtual-time", "--still-on-exit", "bye.png"}), Rendering::On);
    Connection c(d.port());
    c.status();  // serving: SIGTERM is handled from here on
    d.signal(SIGTERM);
    EXPECT_EQ(d.wait_exit(60.0), 0);
  }
  EXPECT_EQ(file_text(dir / "victim"), "precious");
  EXPECT_TRUE(fs::is_symlink(dir / "out/bye.png"));
}

TEST(GlSecurityPaths, RecordingPathsAreConfined) {
  const fs::path dir = scratch("record_paths");
  // The temporaries' old fixed names, planted: nothing may be written through them.
  for (const char* name : {"take.mp4.part", "take.mp4.part.mp4", "take.mp4.part2.mp4",
                           "take.mp4.part.wav", "take.mp4.part.log"})
    fs::create_symlink(dir / "victim", dir / "out" / name);
  fs::create_symlink(dir / "victim", dir / "out/dest.mp4");
  DaemonProcess d(args(dir), Rendering::On);
  Connection c(d.port());
  expect_refused(ask(c, "record start ../escape.mp4", "record start"), "(..)");
  expect_refused(ask(c, "record start " + (dir / "abs.mp4").string(), "record start"), "absolute");
  expect_refused(ask(c, "record start \xfe.mp4", "record start"), "UTF-8");

  ASSERT_EQ(ask(c, "record start take.mp4", "record start").element, "?");
  wait_for_frames(c);
  Feedback stopped = ask(c, "record stop", "record stop", 120.0);
  ASSERT_EQ(stopped.element, "?") << stopped.raw;
  EXPECT_TRUE(plays(dir / "out/take.mp4"));
  EXPECT_EQ(file_text(dir / "victim"), "precious");

  // A destination that is a symlink: the recording fails at the end, the link is left alone.
  ASSERT_EQ(ask(c, "record start dest.mp4", "record start").element, "?");
  wait_for_frames(c);
  expect_refused(ask(c, "record stop", "record stop", 120.0), "symlink");
  EXPECT_EQ(file_text(dir / "victim"), "precious");
  EXPECT_TRUE(fs::is_symlink(dir / "out/dest.mp4"));
  // Only what was there before and the recording: no work folder (NAME.part.<random>) left.
  const std::regex work(R"(.*\.part\.[0-9a-f]{16})");
  for (const auto& e : fs::directory_iterator(dir / "out"))
    EXPECT_FALSE(std::regex_match(e.path().filename().string(), work)) << e.path();
  EXPECT_FALSE(fs::exists(dir / "escape.mp4"));
  EXPECT_FALSE(fs::exists(dir / "abs.mp4"));
}

TEST(GlSecurityPaths, AnotherClientCannotStopARecording) {
  const fs::path dir = scratch("record_owner");
  DaemonProcess d(args(dir), Rendering::On);
  Connection a(d.port()), b(d.port());
  ASSERT_EQ(ask(a, "record start mine.mp4", "record start").element, "?");
  expect_refused(ask(b, "record stop", "record stop"),
                 "only the client that started a take may stop it");
  wait_for_frames(a);
  Feedback stopped = ask(a, "record stop", "record stop", 120.0);
  ASSERT_EQ(stopped.element, "?") << stopped.raw;
  EXPECT_TRUE(plays(dir / "out/mine.mp4"));
}

}  // namespace
