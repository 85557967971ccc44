// Faults: vagusd killed with SIGKILL in the middle of a recording and of a clip take. The
// finished files already in the output folder are untouched and whole, and nothing but
// `.part` names is left beside them (docs/SECURITY.md, "Files a client names").
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "daemon_process.h"
#include "scratch.h"

namespace {

namespace fs = std::filesystem;
using vagus::test::file_text;
using vagus::testing::Connection;
using vagus::testing::DaemonProcess;
using vagus::testing::Feedback;
using vagus::testing::Rendering;

// Everything in `dir` (recursively) that is neither `keep` nor under a `.part` name.
std::vector<std::string> leftovers(const fs::path& dir, const std::string& keep) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name == keep || name.find(".part") != std::string::npos) continue;
    out.push_back(name);
  }
  return out;
}

Feedback ask(Connection& c, const std::string& text, const std::string& answer) {
  c.send("<?vagus " + text + "?>\n");
  auto got = c.until(
      [&](const Feedback& f) {
        return (f.element == "?" && f.id.starts_with(answer)) || f.element == "warningFeedback";
      },
      60.0);
  return got.empty() ? Feedback{} : got.back();
}

// Starts a take over an existing finished file, lets it run, kills the daemon.
void kill_mid_take(const std::string& kind, const std::string& name, Rendering rendering) {
  const fs::path dir = vagus::test::fresh_temp_dir("vagus_faults_" + kind);
  const fs::path out = dir / "out";
  fs::create_directories(out);
  const std::string finished = "a finished " + kind + " from an earlier take";
  std::ofstream(out / name) << finished;

  {
    DaemonProcess d({"--render-size", "160x120", "--output-dir", out.string()}, rendering);
    Connection c(d.port());
    const Feedback started = ask(c, kind + " start " + name, kind + " start");
    ASSERT_EQ(started.element, "?") << started.raw;
    c.send("<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" id=\"b\">"
           "<wait id=\"w\" end=\"5\"/></bml>\n");
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    d.signal(SIGKILL);
    d.wait_exit(10.0);
  }
  // An encoder left behind by the killed daemon ends when its input pipe closes; give it a
  // moment, as a user would before looking.
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  EXPECT_EQ(file_text(out / name), finished) << "the finished " << kind << " was touched";
  EXPECT_TRUE(leftovers(out, name).empty())
      << "only .part names may be left: " << ::testing::PrintToString(leftovers(out, name));
}

TEST(Faults, KillDuringAClipTakeLeavesTheFinishedClipWhole) {
  kill_mid_take("clip", "take.json", Rendering::Off);
}

TEST(Faults, KillDuringARecordingLeavesTheFinishedRecordingWhole) {
  kill_mid_take("record", "take.mp4", Rendering::On);
}

}  // namespace
