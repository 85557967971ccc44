// vagus/server/token.h: token rules, comparison, the token file and how clients find it.
#include <gtest/gtest.h>

#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "vagus/server/token.h"

namespace vs = vagus::server;

namespace {

// A private directory, removed afterwards, and environment variables restored.
class TokenFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/vagus-token-test-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir = tmpl;
    for (const char* name : {"XDG_RUNTIME_DIR", "HOME", "VAGUS_TOKEN"}) {
      const char* v = std::getenv(name);
      saved.emplace_back(name, v ? std::optional<std::string>(v) : std::nullopt);
    }
    ::setenv("XDG_RUNTIME_DIR", dir.c_str(), 1);
    ::unsetenv("VAGUS_TOKEN");
  }
  void TearDown() override {
    for (const auto& [name, value] : saved) {
      if (value) ::setenv(name.c_str(), value->c_str(), 1);
      else ::unsetenv(name.c_str());
    }
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
  std::string dir;
  std::vector<std::pair<std::string, std::optional<std::string>>> saved;
};

}  // namespace

TEST(Token, RulesAndComparison) {
  EXPECT_TRUE(vs::check_token("abc-DEF_0.9~").ok());
  EXPECT_FALSE(vs::check_token("").ok());
  EXPECT_FALSE(vs::check_token("with space").ok());
  EXPECT_FALSE(vs::check_token("a?>b").ok());
  EXPECT_FALSE(vs::check_token(std::string(vs::kMaxTokenBytes + 1, 'a')).ok());
  EXPECT_TRUE(vs::check_token(std::string(vs::kMaxTokenBytes, 'a')).ok());
  EXPECT_TRUE(vs::tokens_equal("secret", "secret"));
  EXPECT_FALSE(vs::tokens_equal("secret", "secreT"));
  EXPECT_FALSE(vs::tokens_equal("secret", "secre"));
  EXPECT_FALSE(vs::tokens_equal("secret", "secrets"));
  EXPECT_FALSE(vs::tokens_equal("secret", ""));
  const std::string a = vs::generate_token(), b = vs::generate_token();
  EXPECT_EQ(a.size(), 2 * vs::kAutoTokenBytes);
  EXPECT_TRUE(vs::check_token(a).ok());
  EXPECT_NE(a, b);
  EXPECT_EQ(vs::auth_line("t0k"), "<?vagus auth t0k?>\n");
}

TEST(Token, LoopbackAddresses) {
  for (const char* a : {"127.0.0.1", "127.1.2.3", "::1", "::ffff:127.0.0.1"})
    EXPECT_TRUE(vs::is_loopback_address(a)) << a;
  for (const char* a : {"0.0.0.0", "::", "192.168.1.2", "10.0.0.1", "localhost", "", "::ffff:10.0.0.1"})
    EXPECT_FALSE(vs::is_loopback_address(a)) << a;
}

TEST_F(TokenFiles, PathIsPerPortUnderTheRuntimeDirElseTheCache) {
  EXPECT_EQ(vs::token_file_path(7500), dir + "/vagus/token-7500");
  EXPECT_NE(vs::token_file_path(7500), vs::token_file_path(7501));
  ::unsetenv("XDG_RUNTIME_DIR");
  ::setenv("HOME", dir.c_str(), 1);
  EXPECT_EQ(vs::token_file_path(7500), dir + "/.cache/vagus/token-7500");
}

TEST_F(TokenFiles, WrittenPrivateReadBackAndFoundByClients) {
  const std::string path = vs::token_file_path(4242);
  ASSERT_TRUE(vs::write_token_file(path, "tok-1").ok());
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  ASSERT_EQ(::stat((dir + "/vagus").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0700u);
  EXPECT_EQ(vs::read_token_file(path), "tok-1");
  // A stale file (a killed daemon on the same port) is replaced.
  ASSERT_TRUE(vs::write_token_file(path, "tok-2").ok());
  EXPECT_EQ(vs::read_token_file(path), "tok-2");

  EXPECT_EQ(vs::find_client_token("", 4242), "tok-2");
  EXPECT_EQ(vs::find_client_token("given", 4242), "given");
  ::setenv("VAGUS_TOKEN", "from-env", 1);
  EXPECT_EQ(vs::find_client_token("", 4242), "from-env");
  ::unsetenv("VAGUS_TOKEN");
  EXPECT_EQ(vs::find_client_token("", 4243), "");  // no daemon there
}

TEST_F(TokenFiles, ADirectoryOpenToOthersIsRefused) {
  const std::string open = dir + "/shared";
  ASSERT_EQ(::mkdir(open.c_str(), 0777), 0);
  ASSERT_EQ(::chmod(open.c_str(), 0777), 0);
  EXPECT_FALSE(vs::write_token_file(open + "/token-1", "t").ok());
  EXPECT_FALSE(std::filesystem::exists(open + "/token-1"));
  // A symlinked directory is not followed either.
  std::filesystem::create_directory_symlink(open, dir + "/link");
  EXPECT_FALSE(vs::write_token_file(dir + "/link/token-1", "t").ok());
}

TEST_F(TokenFiles, ReadingChecksTheToken) {
  const std::string path = dir + "/t";
  std::ofstream(path) << "ok-token\r\nignored\n";
  EXPECT_EQ(vs::read_token_file(path), "ok-token");
  std::ofstream(path) << "not a token\n";
  std::string error;
  EXPECT_EQ(vs::read_token_file(path, &error), "");
  EXPECT_NE(error, "");
  EXPECT_EQ(vs::read_token_file(dir + "/missing", &error), "");
}
