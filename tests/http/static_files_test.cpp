// HttpOptions::web_root: the panel's files, their types, and every way out of the root refused.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "http_fixture.h"
#include "temp_dir.h"

namespace vagus::http {
namespace {

using namespace vagus::http::test;
namespace fs = std::filesystem;

void write_file(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

class StaticFilesTest : public HttpServerTest {
 protected:
  void SetUp() override {
    base_ = vagus::test::unique_temp_dir("vagus-http-static");
    fs::remove_all(base_);
    root_ = base_ / "www";
    write_file(root_ / "index.html", "<!doctype html><title>panel</title>");
    write_file(root_ / "app.js", "console.log('app');");
    write_file(root_ / "mod.mjs", "export const x = 1;");
    write_file(root_ / "style.css", "body{margin:0}");
    write_file(root_ / "data.json", R"({"a":1})");
    write_file(root_ / "icon.svg", "<svg xmlns=\"http://www.w3.org/2000/svg\"/>");
    write_file(root_ / "img.png", std::string("\x89PNG\r\n\x1a\n", 8));
    write_file(root_ / "favicon.ico", std::string("\0\0\1\0", 4));
    write_file(root_ / "UPPER.JS", "upper");
    write_file(root_ / "notes.xyz", "unknown type");
    write_file(root_ / "Makefile", "no extension");
    write_file(root_ / ".hidden.html", "hidden");
    write_file(root_ / "sub" / "page.html", "<p>sub page</p>");
    write_file(root_ / "sub dir" / "a b.css", "spaced");
    write_file(root_ / "big.js", std::string(200, 'x'));
    write_file(base_ / "secret.txt", "outside the root");
    write_file(base_ / "wwwx" / "sibling.html", "a sibling with the root's name as prefix");
    std::error_code ec;
    fs::create_symlink(base_ / "secret.txt", root_ / "out.txt", ec);
    fs::create_directory_symlink(base_, root_ / "up", ec);
    fs::create_symlink(root_ / "app.js", root_ / "alias.js", ec);
  }
  void TearDown() override {
    HttpServerTest::TearDown();
    std::error_code ec;
    fs::remove_all(base_, ec);
  }
  void start_with_root(std::size_t max_bytes = 100) {
    HttpOptions o;
    o.web_root = root_.string();
    o.max_static_file_bytes = max_bytes;
    start(o);
  }
  std::string get_path(const std::string& path) {
    return get("GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
  }
  fs::path base_, root_;
};

TEST_F(StaticFilesTest, RootServesIndexHtml) {
  start_with_root();
  const auto r = get_path("/");
  ASSERT_EQ(status_of(r), 200) << r;
  EXPECT_EQ(header_of(r, "Content-Type"), "text/html; charset=utf-8");
  EXPECT_EQ(body_of(r), "<!doctype html><title>panel</title>");
  EXPECT_EQ(body_of(get_path("/index.html")), body_of(r));
  EXPECT_EQ(body_of(get_path("/index.html?v=3")), body_of(r));  // a cache-busting query
}

TEST_F(StaticFilesTest, ContentTypesByExtension) {
  start_with_root();
  const std::map<std::string, std::string> expected = {
      {"/app.js", "text/javascript; charset=utf-8"},
      {"/mod.mjs", "text/javascript; charset=utf-8"},
      {"/style.css", "text/css; charset=utf-8"},
      {"/data.json", "application/json"},
      {"/icon.svg", "image/svg+xml"},
      {"/img.png", "image/png"},
      {"/favicon.ico", "image/x-icon"},
      {"/UPPER.JS", "text/javascript; charset=utf-8"},
      {"/sub/page.html", "text/html; charset=utf-8"},
      {"/sub%20dir/a%20b.css", "text/css; charset=utf-8"},
  };
  for (const auto& [path, type] : expected) {
    const auto r = get_path(path);
    EXPECT_EQ(status_of(r), 200) << path;
    EXPECT_EQ(header_of(r, "Content-Type"), type) << path;
    EXPECT_EQ(header_of(r, "X-Content-Type-Options"), "nosniff") << path;
  }
  EXPECT_EQ(body_of(get_path("/img.png")), std::string("\x89PNG\r\n\x1a\n", 8));  // binary intact
  EXPECT_EQ(body_of(get_path("/favicon.ico")), std::string("\0\0\1\0", 4));
  EXPECT_EQ(body_of(get_path("/sub%20dir/a%20b.css")), "spaced");
}

TEST_F(StaticFilesTest, TraversalAndEscapesAreRefused) {
  start_with_root();
  for (const char* path :
       {"/../secret.txt", "/sub/../../secret.txt", "/%2e%2e/secret.txt", "/%2E%2E/secret.txt",
        "/sub/%2e%2e/%2e%2e/secret.txt", "/..%2fsecret.txt", "/sub/..%2F..%2Fsecret.txt",
        "//etc/passwd", "/%2Fetc%2Fpasswd", "/sub//page.html", "/./index.html",
        "/sub/..\\..\\secret.txt", "/%5c..%5csecret.txt", "/../wwwx/sibling.html",
        "/out.txt", "/up/secret.txt", "/up/wwwx/sibling.html", "/.hidden.html"}) {
    const auto r = get_path(path);
    EXPECT_EQ(status_of(r), 404) << path;
    EXPECT_EQ(body_of(r).find("outside"), std::string::npos) << path;
  }
}

TEST_F(StaticFilesTest, SymlinkStayingInsideTheRootIsServed) {
  start_with_root();
  const auto r = get_path("/alias.js");
  ASSERT_EQ(status_of(r), 200);
  EXPECT_EQ(body_of(r), "console.log('app');");
}

TEST_F(StaticFilesTest, DirectoriesMissingFilesAndOtherTypesAre404) {
  start_with_root();
  for (const char* path : {"/sub", "/sub/", "/missing.html", "/sub/missing.js", "/notes.xyz",
                           "/Makefile"})
    EXPECT_EQ(status_of(get_path(path)), 404) << path;
}

TEST_F(StaticFilesTest, MalformedEscapesAre400) {
  start_with_root();
  EXPECT_EQ(status_of(get_path("/app%zz.js")), 400);
  EXPECT_EQ(status_of(get_path("/app.js%")), 400);
  EXPECT_EQ(status_of(get_path("/app.js%0")), 400);
  EXPECT_EQ(status_of(get_path("/app%00.js")), 400);
}

TEST_F(StaticFilesTest, FilesOverTheLimitAre403) {
  start_with_root(100);
  EXPECT_EQ(status_of(get_path("/big.js")), 403);
  EXPECT_EQ(status_of(get_path("/app.js")), 200);  // under it
}

TEST_F(StaticFilesTest, FilesUpToTheLimitAreServedWhole) {
  start_with_root(200);
  const auto r = get_path("/big.js");
  ASSERT_EQ(status_of(r), 200);
  EXPECT_EQ(body_of(r), std::string(200, 'x'));
}

TEST_F(StaticFilesTest, EndpointsWinOverFiles) {
  write_file(root_ / "status", "a file named like an endpoint");
  start_with_root();
  const auto r = get_path("/status");
  ASSERT_EQ(status_of(r), 200);
  EXPECT_EQ(header_of(r, "Content-Type"), "application/json");
  EXPECT_EQ(status_of(get_path("/frame.jpg")), 503);  // still the endpoint: no frame yet
}

TEST_F(StaticFilesTest, OtherMethodsAre405) {
  start_with_root();
  const auto r = get("POST /app.js HTTP/1.1\r\nContent-Length: 0\r\n\r\n");
  EXPECT_EQ(status_of(r), 405);
  EXPECT_EQ(header_of(r, "Allow"), "GET");
}

TEST_F(StaticFilesTest, WithoutWebRootTheOneLinePageStays) {
  start();
  const auto r = get_path("/");
  ASSERT_EQ(status_of(r), 200);
  EXPECT_NE(body_of(r).find("/stream.mjpg"), std::string::npos);
  EXPECT_EQ(status_of(get_path("/index.html")), 404);
  EXPECT_EQ(status_of(get_path("/app.js")), 404);
}

TEST_F(StaticFilesTest, MissingWebRootAnswers404NotACrash) {
  HttpOptions o;
  o.web_root = (base_ / "no-such-dir").string();
  start(o);
  EXPECT_EQ(status_of(get_path("/")), 404);
  EXPECT_EQ(status_of(get_path("/app.js")), 404);
  EXPECT_EQ(status_of(get_path("/status")), 200);
}

}  // namespace
}  // namespace vagus::http
