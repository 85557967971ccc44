// The command line every Vagus program shares (vagus/cli.h) and the programs themselves.
#include "vagus_tool_paths.h"  // generated: the programs built
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <string>
#include <vector>

#include "vagus/cli.h"
#include "vagus/server/framer.h"

using vagus::cli::Parsed;

namespace {

Parsed parse(CLI::App& app, std::vector<const char*> args, std::string& message) {
  args.insert(args.begin(), "prog");
  return vagus::cli::parse(app, static_cast<int>(args.size()), args.data(), message);
}

// Runs a command; its exit status and what it printed (stdout and stderr together).
std::pair<int, std::string> run(const std::string& command) {
  std::string out;
  std::FILE* p = ::popen((command + " 2>&1").c_str(), "r");
  if (!p) return {-1, {}};
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
  const int status = ::pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

}  // namespace

TEST(Cli, FiniteRangeRefusesNanInfinityAndTextAndOutOfRange) {
  for (const char* bad : {"nan", "NaN", "inf", "-inf", "1e400", "fast", "", "0.5x", "11"}) {
    CLI::App app("t", "prog");
    vagus::cli::configure(app);
    double v = 1.0;
    app.add_option("--rate", v)->check(vagus::cli::finite_range(0.0, 10.0));
    std::string message;
    EXPECT_EQ(parse(app, {"--rate", bad}, message), Parsed::Error) << bad;
    EXPECT_NE(message.find("--rate"), std::string::npos) << message;
    EXPECT_NE(message.find("(see --help)"), std::string::npos) << message;
    EXPECT_EQ(v, 1.0) << bad;
  }
  CLI::App app("t", "prog");
  double v = 0;
  app.add_option("--rate", v)->check(vagus::cli::finite_range(0.0, 10.0));
  std::string message;
  ASSERT_EQ(parse(app, {"--rate=10"}, message), Parsed::Run) << message;
  EXPECT_EQ(v, 10.0);
}

TEST(Cli, FlagsTakeNoValueAndRepeatableOptionsTakeOneEach) {
  CLI::App app("t", "prog");
  vagus::cli::configure(app);
  bool on = false;
  std::vector<std::string> dirs, files;
  app.add_flag("--on", on);
  vagus::cli::repeatable(app.add_option("--dir", dirs));
  app.add_option("files", files);
  std::string message;
  ASSERT_EQ(parse(app, {"--dir", "a", "one.bml", "--dir=b", "--on", "two.bml"}, message),
            Parsed::Run)
      << message;
  EXPECT_TRUE(on);
  EXPECT_EQ(dirs, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(files, (std::vector<std::string>{"one.bml", "two.bml"}));
  for (const char* bad : {"--on=1", "--on=false"}) {
    CLI::App again("t", "prog");
    vagus::cli::configure(again);
    bool flag = false;
    again.add_flag("--on", flag);
    EXPECT_EQ(parse(again, {bad}, message), Parsed::Error) << bad;
    EXPECT_FALSE(flag) << bad;
  }
}

TEST(Cli, HelpShowsDefaultsAndVersionNamesTheProgram) {
  CLI::App app("does things", "prog");
  vagus::cli::configure(app, "9.8.7");
  int port = 7500;
  app.add_option("--port", port, "the port");
  std::string message;
  EXPECT_EQ(parse(app, {"--help"}, message), Parsed::Help);
  EXPECT_NE(message.find("does things"), std::string::npos) << message;
  EXPECT_NE(message.find("--port"), std::string::npos) << message;
  EXPECT_NE(message.find("7500"), std::string::npos) << message;
  EXPECT_EQ(parse(app, {"--version"}, message), Parsed::Version);
  EXPECT_EQ(message, "prog 9.8.7\n");
  EXPECT_EQ(parse(app, {"--frobnicate"}, message), Parsed::Error);
  EXPECT_NE(message.find("--frobnicate"), std::string::npos) << message;
}

// The programs answer --help, --version and a mistake the same way.
TEST(CliPrograms, HelpVersionAndMistakesAlike) {
  struct Program {
    std::string path, name, someOption;
    int errorStatus;
  };
  for (const Program& p : {Program{VAGUSD_PATH, "vagusd", "--max-document-bytes", 2},
                           Program{VAGUS_SEND_PATH, "vagus-send", "--still-at", 3},
                           Program{VAGUS_RENDER_PATH, "vagus-render", "--merge-manifests", 2},
                           Program{VAGUS_CHARACTER_PATH, "vagus-character", "export", 2}}) {
    auto [helpStatus, help] = run("'" + p.path + "' --help");
    EXPECT_EQ(helpStatus, 0) << p.name;
    EXPECT_NE(help.find("Usage: " + p.name), std::string::npos) << help;
    EXPECT_NE(help.find(p.someOption), std::string::npos) << help;
    EXPECT_NE(help.find("--version"), std::string::npos) << help;
    auto [versionStatus, version] = run("'" + p.path + "' --version");
    EXPECT_EQ(versionStatus, 0) << p.name;
    EXPECT_EQ(version, p.name + " " + VAGUS_VERSION + "\n");
    auto [badStatus, bad] = run("'" + p.path + "' --frobnicate");
    EXPECT_EQ(badStatus, p.errorStatus) << p.name << ": " << bad;
    EXPECT_NE(bad.find(p.name + ": "), std::string::npos) << bad;
    EXPECT_NE(bad.find("--frobnicate"), std::string::npos) << bad;
    EXPECT_NE(bad.find("(see --help)"), std::string::npos) << bad;
  }
}

TEST(CliPrograms, DefaultsInTheHelpAreTheRealOnes) {
  auto [status, help] = run(std::string("'") + VAGUSD_PATH + "' --help");
  ASSERT_EQ(status, 0);
  // --bml-port and --max-document-bytes with their defaults, from the option structs.
  EXPECT_NE(help.find("7500"), std::string::npos) << help;
  EXPECT_NE(help.find(std::to_string(vagus::server::kDefaultMaxDocumentBytes)), std::string::npos)
      << help;
  EXPECT_NE(help.find("640x480"), std::string::npos) << help;
}

// vagus-character: a character's parts and rig, and an export that loads again.
TEST(CliPrograms, CharacterInfoAndExport) {
  auto [status, info] = run(std::string("'") + VAGUS_CHARACTER_PATH + "' info builtin");
  ASSERT_EQ(status, 0) << info;
  EXPECT_NE(info.find("name: builtin-head"), std::string::npos) << info;
  EXPECT_NE(info.find("AU12"), std::string::npos) << info;
  EXPECT_NE(info.find("targets no AU drives:"), std::string::npos) << info;
  const std::string out = ::testing::TempDir() + "vagus-character-export.glb";
  auto [exportStatus, exported] = run(std::string("'") + VAGUS_CHARACTER_PATH +
                                      "' export builtin --quantise --identity-modes 0 -o '" + out + "'");
  ASSERT_EQ(exportStatus, 0) << exported;
  auto [againStatus, again] = run(std::string("'") + VAGUS_CHARACTER_PATH + "' info --no-rig '" + out + "'");
  ASSERT_EQ(againStatus, 0) << again;
  EXPECT_NE(again.find("name: builtin-head"), std::string::npos) << again;
  EXPECT_EQ(again.find("AU12"), std::string::npos) << again;
  auto [missingStatus, missing] = run(std::string("'") + VAGUS_CHARACTER_PATH + "' info /nonexistent.glb");
  EXPECT_EQ(missingStatus, 1) << missing;
  EXPECT_NE(missing.find("cannot load"), std::string::npos) << missing;
  auto [noSub, none] = run(std::string("'") + VAGUS_CHARACTER_PATH + "'");
  EXPECT_EQ(noSub, 2) << none;
}

// vagus-character import makes a pack; vagus-render --explain reads it and renders nothing.
TEST(CliPrograms, CharacterImportAndExplain) {
  const std::string dir = ::testing::TempDir() + "vagus-cli-pack-" + std::to_string(::getpid());
  const std::string glb = dir + ".glb";
  auto [exportStatus, exported] = run(std::string("'") + VAGUS_CHARACTER_PATH +
                                      "' export builtin --identity-modes 0 -o '" + glb + "'");
  ASSERT_EQ(exportStatus, 0) << exported;
  auto [importStatus, imported] =
      run(std::string("'") + VAGUS_CHARACTER_PATH + "' import '" + glb + "' --out '" + dir + "'");
  ASSERT_EQ(importStatus, 0) << imported;
  EXPECT_NE(imported.find("character.json"), std::string::npos) << imported;
  EXPECT_NE(imported.find("licence: (none in the file: fill it in)"), std::string::npos) << imported;
  // A preview, or a warning saying why there is none (no GL context): never a failure.
  std::FILE* preview = std::fopen((dir + "/preview.png").c_str(), "rb");
  if (preview) std::fclose(preview);
  else EXPECT_NE(imported.find("warning: no preview"), std::string::npos) << imported;

  const std::string out = dir + "/never.png";
  auto [status, text] = run(std::string("'") + VAGUS_RENDER_PATH + "' --character '" + dir +
                            "' --explain --software");
  ASSERT_EQ(status, 0) << text;
  EXPECT_NE(text.find("name: builtin-head"), std::string::npos) << text;
  EXPECT_NE(text.find("eyes: fitted"), std::string::npos) << text;
  EXPECT_NE(text.find("AU12"), std::string::npos) << text;
  EXPECT_NE(text.find("mouthSmile_L"), std::string::npos) << text;
  EXPECT_NE(text.find("action units not driven:"), std::string::npos) << text;
  EXPECT_EQ(text.find("ready in"), std::string::npos) << "nothing rendered without -o: " << text;
  // vagus-character info prints the same report.
  auto [infoStatus, info] = run(std::string("'") + VAGUS_CHARACTER_PATH + "' info '" + dir + "'");
  ASSERT_EQ(infoStatus, 0) << info;
  EXPECT_NE(info.find("action units not driven:"), std::string::npos) << info;
  // A folder that is no pack is refused with the reason.
  auto [badStatus, bad] = run(std::string("'") + VAGUS_RENDER_PATH + "' --character '" +
                              ::testing::TempDir() + "' --explain");
  EXPECT_EQ(badStatus, 2) << bad;
  EXPECT_NE(bad.find("character.json"), std::string::npos) << bad;
}
