// vagusd's --stomp options (vagus/server/options.h): the broker address, the credentials
// file, the topics, and what is refused.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "temp_dir.h"
#include "vagus/server/options.h"

namespace {

using vagus::server::CommandLine;
using vagus::server::CommandLineResult;

CommandLineResult parse(std::vector<std::string> args, CommandLine& out) {
  args.insert(args.begin(), "vagusd");
  std::vector<const char*> argv;
  for (auto& a : args) argv.push_back(a.c_str());
  return vagus::server::parse_command_line(static_cast<int>(argv.size()), argv.data(), out);
}

TEST(StompOptions, OffByDefaultWithAsapRealizersTopics) {
  CommandLine cl;
  ASSERT_EQ(parse({}, cl), CommandLineResult::Run) << cl.message;
  EXPECT_TRUE(cl.stomp.broker.empty());
  EXPECT_EQ(cl.stomp.requestTopic, "asap.bml.request");
  EXPECT_EQ(cl.stomp.feedbackTopic, "asap.bml.feedback");
  EXPECT_FALSE(cl.stomp.allowInstructions);
}

TEST(StompOptions, TheBrokerAddressTakesTheDefaultPortOrItsOwn) {
  CommandLine a;
  ASSERT_EQ(parse({"--stomp", "broker.local"}, a), CommandLineResult::Run) << a.message;
  EXPECT_EQ(a.stomp.host, "broker.local");
  EXPECT_EQ(a.stomp.port, 61613);
  CommandLine b;
  ASSERT_EQ(parse({"--stomp=127.0.0.1:61700", "--stomp-request", "/queue/in",
                   "--stomp-feedback", "out", "--stomp-vhmsg", "DEFAULT_SCOPE",
                   "--stomp-allow-instructions"},
                  b),
            CommandLineResult::Run)
      << b.message;
  EXPECT_EQ(b.stomp.host, "127.0.0.1");
  EXPECT_EQ(b.stomp.port, 61700);
  EXPECT_EQ(b.stomp.requestTopic, "/queue/in");
  EXPECT_EQ(b.stomp.vhmsgTopic, "DEFAULT_SCOPE");
  EXPECT_TRUE(b.stomp.allowInstructions);
  CommandLine c;
  ASSERT_EQ(parse({"--stomp", "[::1]:61614"}, c), CommandLineResult::Run) << c.message;
  EXPECT_EQ(c.stomp.host, "::1");
  EXPECT_EQ(c.stomp.port, 61614);
}

TEST(StompOptions, BadAddressesAndTopicsAreRefusedWithAReason) {
  for (std::vector<std::string> args :
       {std::vector<std::string>{"--stomp", "host:0"}, {"--stomp", "host:70000"},
        {"--stomp", "host:"}, {"--stomp", ":61613"}, {"--stomp", "[::1"},
        {"--stomp", "h", "--stomp-request", "same", "--stomp-feedback", "same"},
        {"--stomp", "h", "--stomp-login", std::string("a\nb")},
        {"--stomp", "h", "--stomp-request", std::string(300, 't')}}) {
    CommandLine cl;
    EXPECT_EQ(parse(args, cl), CommandLineResult::Error) << args[1];
    EXPECT_FALSE(cl.message.empty());
  }
}

TEST(StompOptions, CredentialsComeFromAFile) {
  auto dir = vagus::test::unique_temp_dir("vagus-stomp-options");
  std::filesystem::create_directories(dir);
  auto file = dir / "login";
  std::ofstream(file) << "vagus\r\ns3cret\n";
  CommandLine cl;
  ASSERT_EQ(parse({"--stomp", "h", "--stomp-login-file", file.string()}, cl),
            CommandLineResult::Run)
      << cl.message;
  EXPECT_EQ(cl.stomp.login, "vagus");
  EXPECT_EQ(cl.stomp.passcode, "s3cret");
  CommandLine both;
  EXPECT_EQ(parse({"--stomp", "h", "--stomp-login", "x", "--stomp-login-file", file.string()},
                  both),
            CommandLineResult::Error);
  CommandLine missing;
  EXPECT_EQ(parse({"--stomp", "h", "--stomp-login-file", (dir / "none").string()}, missing),
            CommandLineResult::Error);
  EXPECT_NE(missing.message.find("cannot read"), std::string::npos);
  std::filesystem::remove_all(dir);
}

}  // namespace
