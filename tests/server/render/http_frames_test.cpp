// vagusd's HTTP frames with the live renderer on: /frame.png shows what the timeline asked
// for, and the MJPEG stream delivers parts while the renderer runs.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "daemon_process.h"
#include "vagus/image_io.h"

using vagus::testing::Connection;
using vagus::testing::DaemonProcess;
using vagus::testing::http_request;
using vagus::testing::Rendering;

namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  fs::path dir = fs::temp_directory_path() /
                 ("vagus-httpframes-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Waits until /frame.png answers with a frame whose X-Vagus-Time is at least `time`.
std::string frame_png_after(int httpPort, double time) {
  // Live frames are paced by the wall clock at a low priority: a loaded machine draws late.
  for (int i = 0; i < 1200; ++i) {
    auto a = http_request(httpPort, "GET", "/frame.png");
    if (a.status == 200) {
      auto p = a.headers.find("X-Vagus-Time: ");
      if (p != std::string::npos && std::atof(a.headers.c_str() + p + 14) >= time) return a.body;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return {};
}

}  // namespace

TEST(VagusdHttpFrames, FramePngFollowsTheTimeline) {
  auto out = scratch("follow");
  DaemonProcess d({"--virtual-time", "--render-size", "160x120", "--output-dir", out.string()},
                  Rendering::On);
  ASSERT_GT(d.http_port(), 0);
  Connection c(d.port());
  c.advance(0.5);
  std::string neutral = frame_png_after(d.http_port(), 0.5);
  ASSERT_FALSE(neutral.empty());
  ASSERT_TRUE(neutral.starts_with("\x89PNG"));
  // A broad smile and a jaw drop through POST /bml, then the clock moves on.
  std::thread driver([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    c.advance(1.5);
  });
  auto a = http_request(
      d.http_port(), "POST", "/bml",
      R"(<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:bmlext="http://www.bml-initiative.org/bml/coreextensions-1.0" id="smile">
  <bmlext:faceFacs id="au12" au="12" side="BOTH" amount="1" start="0" end="1"/>
  <bmlext:faceFacs id="au26" au="26" side="BOTH" amount="1" start="0" end="1"/></bml>)");
  driver.join();
  EXPECT_EQ(a.status, 200);
  EXPECT_NE(a.body.find("smile:end"), std::string::npos) << a.body;
  c.send(R"(<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:bmlext="http://www.bml-initiative.org/bml/coreextensions-1.0" id="hold">
  <bmlext:faceFacs id="au12" au="12" side="BOTH" amount="1" start="0" end="5"/>
  <bmlext:faceFacs id="au26" au="26" side="BOTH" amount="1" start="0" end="5"/></bml>)");
  c.advance(1.0);
  std::string smiling = frame_png_after(d.http_port(), 3.0);
  ASSERT_FALSE(smiling.empty());
  fs::path n = out / "neutral.png", s = out / "smiling.png";
  {
    std::FILE* f = std::fopen(n.c_str(), "wb");
    std::fwrite(neutral.data(), 1, neutral.size(), f);
    std::fclose(f);
    f = std::fopen(s.c_str(), "wb");
    std::fwrite(smiling.data(), 1, smiling.size(), f);
    std::fclose(f);
  }
  std::string error;
  auto fn = vagus::read_png(n, &error);
  auto fsm = vagus::read_png(s, &error);
  ASSERT_TRUE(fn && fsm) << error;
  ASSERT_EQ(fn->width, 160);
  ASSERT_EQ(fsm->rgba.size(), fn->rgba.size());
  std::size_t changed = 0;
  for (std::size_t i = 0; i < fn->rgba.size(); i += 4)
    if (std::abs(fn->rgba[i] - fsm->rgba[i]) + std::abs(fn->rgba[i + 1] - fsm->rgba[i + 1]) +
            std::abs(fn->rgba[i + 2] - fsm->rgba[i + 2]) > 30)
      ++changed;
  EXPECT_GT(changed, 50u) << "the open smiling mouth should change the frame";

  auto st = nlohmann::json::parse(http_request(d.http_port(), "GET", "/status").body);
  EXPECT_TRUE(st["daemon"]["render"]["ready"].get<bool>());
  EXPECT_GT(st["daemon"]["render"]["framesDrawn"].get<long long>(), 0);
  EXPECT_EQ(st["daemon"]["render"]["width"].get<int>(), 160);
}

TEST(VagusdHttpFrames, MjpegStreamDeliversParts) {
  auto out = scratch("mjpeg");
  DaemonProcess d({"--render-size", "160x120", "--output-dir", out.string()}, Rendering::On);
  Connection v(d.http_port());
  v.send("GET /stream.mjpg HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
  std::string got;
  auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline) {
    pollfd p{v.fd(), POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) continue;
    char chunk[65536];
    ssize_t n = ::recv(v.fd(), chunk, sizeof chunk, 0);
    if (n <= 0) break;
    got.append(chunk, static_cast<std::size_t>(n));
    std::size_t parts = 0;
    for (auto p2 = got.find("--vagusframe"); p2 != std::string::npos;
         p2 = got.find("--vagusframe", p2 + 1))
      ++parts;
    if (parts >= 3) break;
  }
  EXPECT_NE(got.find("multipart/x-mixed-replace"), std::string::npos);
  EXPECT_NE(got.find("Content-Type: image/jpeg"), std::string::npos);
  EXPECT_NE(got.find("\xff\xd8\xff"), std::string::npos);
}
