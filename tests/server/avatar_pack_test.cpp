// vagusd --avatar takes a character pack (vagus-character import): /status names it and its
// kind, and a block asking for an AU the pack's rig does not drive is told so, once.
#include "vagus_tool_paths.h"  // generated: the programs built
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "daemon_process.h"

namespace {

using vagus::testing::DaemonProcess;
using vagus::testing::http_request;
namespace fs = std::filesystem;

constexpr const char* kNs = "xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" "
                            "xmlns:ext=\"http://www.bml-initiative.org/bml/coreextensions-1.0\"";

int shell(const std::string& command) {
  const int status = std::system((command + " >/dev/null 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// The built-in head exported and imported into a pack named "ada" whose own AU mapping drives
// AU 12 only.
fs::path make_pack() {
  const fs::path dir = fs::temp_directory_path() / ("vagus-avatar-pack-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const std::string tool = VAGUS_CHARACTER_PATH;
  const std::string glb = dir.string() + ".glb";
  EXPECT_EQ(shell("'" + tool + "' export builtin --identity-modes 0 -o '" + glb + "'"), 0);
  EXPECT_EQ(shell("'" + tool + "' import '" + glb + "' --out '" + dir.string() + "' --no-preview"), 0);
  std::ifstream in(dir / "character.json");
  std::stringstream ss;
  ss << in.rdbuf();
  nlohmann::json j = nlohmann::json::parse(ss.str());
  j["name"] = "ada";
  j["auMapping"] = {{"format", "vagus-au-mapping"}, {"version", 1}, {"name", "smile-only"},
                    {"actionUnits",
                     {{{"au", 12}, {"name", "Lip corner puller"},
                       {"left", {{{"morph", "mouthSmile_L"}}}},
                       {"right", {{{"morph", "mouthSmile_R"}}}}},
                      {{"au", 9}, {"name", "Nose wrinkler"},
                       {"both", {{{"morph", "noSuchShape"}}}}}}}};
  std::ofstream(dir / "character.json", std::ios::trunc) << j.dump(2);
  return dir;
}

TEST(VagusdAvatar, APackIsLoadedNamedInStatusAndItsMissingAusAreTold) {
  const fs::path pack = make_pack();
  DaemonProcess d({"--virtual-time", "--avatar", pack.string()});
  const auto status = http_request(d.http_port(), "GET", "/status");
  ASSERT_EQ(status.status, 200);
  const auto j = nlohmann::json::parse(status.body);
  EXPECT_EQ(j["daemon"]["character"], "ada");
  EXPECT_EQ(j["daemon"]["characterKind"], "pack");
  EXPECT_EQ(j["daemon"]["characterSource"], pack.string());

  vagus::testing::Connection c(d.port());
  c.send(std::string("<bml ") + kNs + " id=\"m\">"
         "<ext:faceFacs id=\"f9\" au=\"9\" amount=\"0.8\" start=\"0\" end=\"0.5\"/>"
         "<ext:faceFacs id=\"f12\" au=\"12\" amount=\"0.8\" start=\"0\" end=\"0.5\"/></bml>");
  int warnings = 0;
  bool ended = false;
  for (auto& f : c.advance(1.0)) {
    if (f.element == "warningFeedback") {
      ++warnings;
      EXPECT_EQ(f.type, "BEHAVIOR_TYPE_NOT_SUPPORTED") << f.raw;
      // The feedback's text as XML escapes it (the one escaping routine writes &apos;).
      EXPECT_NE(f.raw.find("character &apos;ada&apos; lacks AU 9 (nose wrinkler)"), std::string::npos)
          << f.raw;
      EXPECT_EQ(f.raw.find("AU 12"), std::string::npos) << f.raw;
    }
    if (f.id == "m:end") ended = true;
  }
  EXPECT_EQ(warnings, 1);
  EXPECT_TRUE(ended) << "the rest of the block plays";
  fs::remove_all(pack);
}

TEST(VagusdAvatar, StatusNamesTheKindOfEverySource) {
  DaemonProcess d({"--virtual-time", "--avatar", "builtin"});
  const auto j = nlohmann::json::parse(http_request(d.http_port(), "GET", "/status").body);
  EXPECT_EQ(j["daemon"]["characterKind"], "builtin");
  DaemonProcess def({"--virtual-time"});
  const auto k = nlohmann::json::parse(http_request(def.http_port(), "GET", "/status").body);
  EXPECT_EQ(k["daemon"]["characterKind"], "default");
  // A folder that is not a pack stops the start.
  EXPECT_THROW(DaemonProcess bad({"--avatar", fs::temp_directory_path().string()}), std::runtime_error);
}

}  // namespace
