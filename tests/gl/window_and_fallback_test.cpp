// The window backend against the offscreen one, and the built-in head without any assets.
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <thread>

#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include "gl_test_support.h"

namespace vagus {
namespace {

using test::count;
using test::mask_of;

// Starts `Xvfb :N` for the test's lifetime; empty display() when Xvfb is not installed.
class Xvfb {
 public:
  Xvfb() {
    if (std::system("command -v Xvfb > /dev/null 2>&1") != 0) return;
    const int n = 90 + static_cast<int>(getpid() % 400);
    const std::string name = ":" + std::to_string(n);
    pid_ = fork();
    if (pid_ == 0) {
      execlp("Xvfb", "Xvfb", name.c_str(), "-screen", "0", "640x480x24", "-nolisten", "tcp",
             static_cast<char*>(nullptr));
      _exit(127);
    }
    // Wait for its socket.
    const std::string socket = "/tmp/.X11-unix/X" + std::to_string(n);
    for (int i = 0; i < 100 && !std::filesystem::exists(socket); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (std::filesystem::exists(socket)) display_ = name;
  }
  ~Xvfb() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      waitpid(pid_, nullptr, 0);
    }
  }
  const std::string& display() const { return display_; }

 private:
  pid_t pid_ = -1;
  std::string display_;
};

TEST(GlWindow, WindowAndOffscreenRendersAgree) {
  Xvfb xvfb;
  if (xvfb.display().empty()) GTEST_SKIP() << "Xvfb is not installed: window backend not tested";
  const std::string oldDisplay = std::getenv("DISPLAY") ? std::getenv("DISPLAY") : "";
  setenv("DISPLAY", xvfb.display().c_str(), 1);
  auto character = test::shared_character();
  RendererDesc desc;
  desc.width = 256;
  desc.height = 192;
  desc.backend = Backend::Window;
  desc.windowVisible = true;
  auto window = create_renderer(desc, character);
  ASSERT_NE(window.renderer, nullptr) << window.error;
  EXPECT_NE(window.renderer->info().backend.find("glfw"), std::string::npos);
  FaceState s = test::neutral_state(*character);
  s.actionUnits.set(12, Side::Both, 0.6f);
  s.effectors.skinTone = 0.8f;
  const Image fw = window.renderer->draw(s);
  EXPECT_FALSE(window.renderer->poll_close());
  window.renderer.reset();
  if (oldDisplay.empty()) unsetenv("DISPLAY");
  else setenv("DISPLAY", oldDisplay.c_str(), 1);

  desc.backend = Backend::Offscreen;
  auto offscreen = create_renderer(desc, character);
  ASSERT_NE(offscreen.renderer, nullptr) << offscreen.error;
  const Image fo = offscreen.renderer->draw(s);
  ASSERT_EQ(fw.rgba.size(), fo.rgba.size());
  const double diff = test::mean_diff_box(fw, fo, 0, 0, fw.width, fw.height);
  EXPECT_LT(diff, 0.5) << "same draw path, same image";
}

TEST(GlFallback, BuiltinHeadRendersWithNoAssets) {
  const auto empty = std::filesystem::temp_directory_path() /
                     ("vagus-empty-assets-" + std::to_string(getpid()));
  std::filesystem::create_directories(empty);
  const char* previous = std::getenv("VAGUS_ASSETS");
  const std::string saved = previous ? previous : "";
  setenv("VAGUS_ASSETS", empty.c_str(), 1);
  setenv("VAGUS_ASSETS_EXCLUSIVE", "1", 1);
  std::string log;
  auto character = std::make_shared<Character>(load_default_character(&log));
  unsetenv("VAGUS_ASSETS_EXCLUSIVE");
  if (previous) setenv("VAGUS_ASSETS", saved.c_str(), 1);
  else unsetenv("VAGUS_ASSETS");
  std::filesystem::remove_all(empty);
  EXPECT_EQ(character->name, "builtin-head") << log;

  RendererDesc desc;
  desc.width = 240;
  desc.height = 180;
  auto made = create_renderer(desc, character);
  ASSERT_NE(made.renderer, nullptr) << made.error;
  FaceState s = test::neutral_state(*character);
  made.renderer->set_debug_view(DebugView::MaterialId);
  const Image ids = made.renderer->draw(s);
  EXPECT_GT(count(mask_of(ids, MaterialKind::Skin)), std::size_t(240 * 180 / 10));
  EXPECT_GT(count(mask_of(ids, MaterialKind::Iris)), 4u);
  made.renderer->set_debug_view(DebugView::Shaded);
  const Image shaded = made.renderer->draw(s);
  // Lit skin is brighter than the backdrop and reddish, not grey.
  const test::Rgb m = test::mean_over(shaded, mask_of(ids, MaterialKind::Skin));
  EXPECT_GT(m.r, 90.0);
  EXPECT_GT(m.r, m.b * 1.15);
}

TEST(NullBackend, FramesOfTheRightSizeWithDocumentedContent) {
  RendererDesc desc;
  desc.backend = Backend::Null;
  desc.width = 8;
  desc.height = 5;
  auto made = create_renderer(desc, test::shared_character());
  ASSERT_NE(made.renderer, nullptr) << made.error;
  FaceState s = test::neutral_state(*test::shared_character());
  s.effectors.skinTone = 1.0f;
  s.effectors.pupil = 0.0f;
  const Image f = made.renderer->draw(s);
  ASSERT_EQ(f.rgba.size(), 8u * 5u * 4u);
  EXPECT_EQ(f.sequence, 1u);
  EXPECT_EQ(f.rgba[0], 255);  // R = skinTone
  EXPECT_EQ(f.rgba[1], 0);    // G = pupil
  EXPECT_EQ(f.rgba[2], 0);    // B = row 0
  EXPECT_EQ(f.rgba[(4 * 8) * 4 + 2], 255);  // last row
  EXPECT_EQ(made.renderer->info().backend, "null");
  EXPECT_EQ(made.renderer->info().quality, Quality::Live);
  EXPECT_TRUE(made.renderer->resize(16, 16));
  EXPECT_EQ(made.renderer->draw(s).rgba.size(), 16u * 16u * 4u);
  // It reports the tier asked for, as the GL backends do (sidecars name it).
  desc.quality = Quality::Still;
  auto still = create_renderer(desc, test::shared_character());
  ASSERT_NE(still.renderer, nullptr) << still.error;
  EXPECT_EQ(still.renderer->info().quality, Quality::Still);
}

}  // namespace
}  // namespace vagus
