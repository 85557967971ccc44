// The recorder's side of the one-buffer frame path: RecordSink queues the renderer's shared
// frame itself (no copy), writes it, and lets it go once written.
#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "vagus/face_state.h"
#include "vagus/renderer.h"
#include "vagus/server/record_sink.h"

namespace {

namespace fs = std::filesystem;

struct Answers {
  std::mutex m;
  std::condition_variable cv;
  std::vector<std::string> lines;
  vagus::server::LineSender sender() {
    return [this](vagus::ClientId, std::string line) {
      std::lock_guard lock(m);
      lines.push_back(std::move(line));
      cv.notify_all();
    };
  }
  std::string wait(std::size_t n) {  // ffmpeg on a busy machine: up to a minute
    std::unique_lock lock(m);
    cv.wait_for(lock, std::chrono::seconds(60), [&] { return lines.size() > n; });
    return lines.size() > n ? lines[n] : std::string("(no answer)");
  }
};

std::shared_ptr<const vagus::Image> shared_frame(int w, int h, std::uint8_t level) {
  auto f = std::make_shared<vagus::Image>();
  f->width = w;
  f->height = h;
  f->rgba.assign(static_cast<std::size_t>(w) * h * 4, level);
  return f;
}

TEST(RecordSinkSharedFrames, QueuesTheRenderersFrameAndReleasesItOnceWritten) {
  const fs::path dir = fs::temp_directory_path() / ("vagus-handoff-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  vagus::server::RecordOptions o;
  o.outputDir = dir.string();
  o.width = 64;
  o.height = 48;
  o.fps = 25.0;
  o.preset = "ultrafast";
  o.audio = false;
  Answers answers;
  vagus::server::RecordSink sink(o);
  sink.attach(answers.sender());
  sink.start();
  vagus::FaceState state;
  // Not recording: the frame is not taken.
  auto idle = shared_frame(64, 48, 10);
  sink.on_frame(idle, 0.0);
  EXPECT_EQ(idle.use_count(), 1);

  ASSERT_TRUE(sink.instruction(1, "tcp:1", "record", "start shared.mp4", 0.0, state));
  ASSERT_EQ(answers.wait(0).rfind("<?vagus record start ", 0), 0u) << answers.wait(0);
  std::vector<std::weak_ptr<const vagus::Image>> sent;
  for (int k = 0; k < 10; ++k) {
    auto f = shared_frame(64, 48, static_cast<std::uint8_t>(20 * k));
    sent.push_back(f);
    sink.on_frame(std::move(f), k / 25.0);  // the caller keeps nothing: the queue holds it
  }
  sink.on_frame(nullptr, 0.5);  // nothing, not a crash
  ASSERT_TRUE(sink.instruction(1, "tcp:1", "record", "stop", 0.4, state));
  const std::string stop = answers.wait(1);
  EXPECT_EQ(stop.rfind("<?vagus record stop frames=10 duration=0.400 dropped=0 ", 0), 0u) << stop;
  for (const auto& w : sent) EXPECT_TRUE(w.expired());  // written and released
  sink.stop();
  EXPECT_GT(fs::file_size(dir / "shared.mp4"), 0u);
  fs::remove_all(dir);
}

}  // namespace
