// The request reader and the trust rules (vagus/http/request.h), from memory.
#include <gtest/gtest.h>

#include "vagus/http/request.h"

namespace vagus::http {
namespace {

TEST(RequestReader, TakesARequestInPieces) {
  RequestReader r(1024, 1024);
  std::string input = "POST /bml HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 5\r\n\r\nhello";
  std::string pending;
  for (char c : input) {  // one byte at a time, keeping what the reader did not take
    pending += c;
    pending.erase(0, r.feed(pending));
  }
  ASSERT_TRUE(r.done());
  EXPECT_EQ(r.request().body(), "hello");
  EXPECT_EQ(sv(r.request().target()), "/bml");
}

TEST(RequestReader, RefusalsHaveTheirStatus) {
  auto status = [](std::string input, std::size_t header = 1024, std::size_t body = 1024) {
    RequestReader r(header, body);
    r.feed(input);
    return r.failed() ? r.error_status() : r.done() ? 200 : 0;
  };
  EXPECT_EQ(status("GET / HTTP/1.1\r\n\r\n"), 200);
  EXPECT_EQ(status("GET / HTTP/1.1\r\nX: " + std::string(2000, 'a') + "\r\n\r\n"), 431);
  EXPECT_EQ(status("POST /bml HTTP/1.1\r\nContent-Length: 2000\r\n\r\n"), 413);
  EXPECT_EQ(status("POST /bml HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n"), 411);
  EXPECT_EQ(status("GET / HTTP/2.0\r\n\r\n"), 505);
  EXPECT_EQ(status("get / HTTP/1.1\r\n\r\n"), 400);
  EXPECT_EQ(status("GET nopath HTTP/1.1\r\n\r\n"), 400);
  EXPECT_EQ(status("GET / HTTP/1.1\r\nno colon\r\n\r\n"), 400);
  EXPECT_EQ(status("GET / HTTP/1.1\r\n"), 0);  // not whole yet
}

TEST(TrustRules, HostsNamingLoopbackOrAllowed) {
  const std::vector<std::string> none, lan = {"face.lan"};
  for (const char* h : {"localhost", "LOCALHOST:7580", "127.0.0.1", "127.0.0.1:1", "[::1]",
                        "[::1]:7580"})
    EXPECT_TRUE(host_allowed(h, none)) << h;
  for (const char* h : {"", "attacker.example", "127.0.0.1.attacker.example", "localhost.",
                        "127.0.0.2", "[::1", "localhost:", "localhost:99999", "face.lan"})
    EXPECT_FALSE(host_allowed(h, none)) << h;
  EXPECT_TRUE(host_allowed("face.lan:7580", lan));
}

TEST(TrustRules, OriginsAreTheDaemonsOwnOrAllowed) {
  HttpOptions o;
  o.allow_origins = {"http://localhost:3000"};
  EXPECT_TRUE(origin_allowed("http://127.0.0.1:7580", o, 7580));
  EXPECT_TRUE(origin_allowed("http://localhost:7580", o, 7580));
  EXPECT_TRUE(origin_allowed("http://localhost:3000", o, 7580));
  EXPECT_FALSE(origin_allowed("http://localhost:7581", o, 7580));
  EXPECT_FALSE(origin_allowed("https://localhost:7580", o, 7580));
  EXPECT_FALSE(origin_allowed("http://attacker.example:7580", o, 7580));
  EXPECT_FALSE(origin_allowed("null", o, 7580));
}

TEST(TrustRules, ContentTypesAndTokens) {
  EXPECT_TRUE(bml_content_type_allowed("application/xml"));
  EXPECT_TRUE(bml_content_type_allowed("Text/XML; charset=utf-8"));
  EXPECT_FALSE(bml_content_type_allowed("text/plain"));
  EXPECT_FALSE(bml_content_type_allowed("application/x-www-form-urlencoded"));
  EXPECT_FALSE(bml_content_type_allowed("multipart/form-data; boundary=x"));
  EXPECT_TRUE(constant_time_equal("secret", "secret"));
  EXPECT_FALSE(constant_time_equal("secret", "secreT"));
  EXPECT_FALSE(constant_time_equal("secret", "secret2"));
  EXPECT_FALSE(constant_time_equal("", "x"));
}

}  // namespace
}  // namespace vagus::http
