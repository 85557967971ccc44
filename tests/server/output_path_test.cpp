// Output paths confined under --output-dir (vagus/server/output_path.h): the rules on the
// text, and the file system tricks a path could otherwise use (symlinked folders, planted
// temporaries, symlinked or folder destinations, in-place truncation).
#include "vagus/server/output_path.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "scratch.h"

namespace {

namespace fs = std::filesystem;
using vagus::test::file_text;
using vagus::server::check_output_path;
using vagus::server::OutputDir;

fs::path scratch(const std::string& name) {
  return vagus::test::fresh_temp_dir("vagus_output_path_" + name);
}

void spit(const fs::path& file, const std::string& text) {
  std::ofstream(file, std::ios::binary) << text;
}

// A refusal whose message names `word`.
bool mentions(const vagus::Status& status, const std::string& word) {
  return !status.ok() && status.message().find(word) != std::string::npos;
}

// Names in `folder` other than `keep`: a temporary left behind shows here.
std::size_t others(const fs::path& folder, const std::string& keep) {
  std::size_t n = 0;
  for (const auto& e : fs::directory_iterator(folder))
    if (e.path().filename() != keep) ++n;
  return n;
}

TEST(OutputPath, RelativePathsInsideTheOutputDirPass) {
  EXPECT_TRUE(check_output_path("take.mp4").ok());
  EXPECT_TRUE(check_output_path("panel/recording.mp4").ok());
  EXPECT_TRUE(check_output_path("takes/2026/one.json").ok());
  EXPECT_TRUE(check_output_path("caf\xc3\xa9/still.png").ok());  // UTF-8 is fine
  EXPECT_TRUE(check_output_path(".hidden.png").ok());
}

TEST(OutputPath, EachBrokenRuleIsNamed) {
  EXPECT_TRUE(mentions(check_output_path("/etc/passwd"), "absolute"));
  EXPECT_TRUE(mentions(check_output_path("../x.json"), "(..)"));
  EXPECT_TRUE(mentions(check_output_path("a/../../x.json"), "(..)"));
  EXPECT_TRUE(mentions(check_output_path("a/.."), "(..)"));
  EXPECT_TRUE(mentions(check_output_path("./x.png"), "(.)"));
  EXPECT_TRUE(mentions(check_output_path("a//x.png"), "empty component"));
  EXPECT_TRUE(mentions(check_output_path("a/"), "empty component"));
  EXPECT_TRUE(mentions(check_output_path("\xff.png"), "UTF-8"));
  EXPECT_TRUE(mentions(check_output_path("a\xc0\xaf.png"), "UTF-8"));  // overlong '/'
  EXPECT_TRUE(mentions(check_output_path("a\nb.png"), "control"));
  EXPECT_TRUE(mentions(check_output_path(std::string("a\0b.png", 7)), "control"));
  EXPECT_TRUE(mentions(check_output_path("a\x7f.png"), "control"));
  EXPECT_TRUE(mentions(check_output_path("a?>b.png"), "?>"));
  EXPECT_TRUE(mentions(check_output_path(""), "empty"));
}

TEST(OutputPath, LengthAndDepthAreBounded) {
  using vagus::server::kMaxOutputNameBytes;
  using vagus::server::kMaxOutputPathBytes;
  using vagus::server::kMaxOutputPathDepth;
  std::string deep;
  for (std::size_t i = 0; i < kMaxOutputPathDepth; ++i) deep += "d/";
  EXPECT_TRUE(mentions(check_output_path(deep + "x.png"), "components"));
  std::string ok;
  for (std::size_t i = 0; i + 1 < kMaxOutputPathDepth; ++i) ok += "d/";
  EXPECT_TRUE(check_output_path(ok + "x.png").ok());
  EXPECT_TRUE(mentions(check_output_path(std::string(kMaxOutputPathBytes + 1, 'a')), "longer"));
  EXPECT_TRUE(mentions(check_output_path(std::string(kMaxOutputNameBytes + 1, 'a')), "longer"));
}

TEST(OutputPath, MissingFoldersAreCreatedInside) {
  const fs::path root = scratch("folders");
  OutputDir out(root / "out");
  ASSERT_EQ(out.error(), "");
  ASSERT_TRUE(out.write_file("a/b/c.json", "{}\n").ok());
  EXPECT_EQ(file_text(root / "out/a/b/c.json"), "{}\n");
  EXPECT_EQ(others(root / "out/a/b", "c.json"), 0u) << "no temporary left behind";
  EXPECT_EQ(out.root(), fs::canonical(root / "out"));
}

TEST(OutputPath, RefusedPathsWriteNothing) {
  const fs::path root = scratch("refused");
  OutputDir out(root / "out");
  EXPECT_TRUE(mentions(out.write_file("../escape.json", "x"), "(..)"));
  EXPECT_TRUE(mentions(out.write_file((root / "abs.json").string(), "x"), "absolute"));
  EXPECT_TRUE(mentions(out.write_file("\xff.json", "x"), "UTF-8"));
  EXPECT_FALSE(fs::exists(root / "escape.json"));
  EXPECT_FALSE(fs::exists(root / "abs.json"));
  EXPECT_TRUE(fs::is_empty(root / "out"));
}

TEST(OutputPath, SymlinkedFolderInsideTheOutputDirIsNotFollowed) {
  const fs::path root = scratch("linked_folder");
  fs::create_directories(root / "elsewhere");
  OutputDir out(root / "out");
  fs::create_directory_symlink(root / "elsewhere", root / "out/link");
  const vagus::Status why = out.write_file("link/x.json", "x");
  EXPECT_TRUE(mentions(why, "symlink")) << why.message();
  EXPECT_TRUE(fs::is_empty(root / "elsewhere"));
  // Nor deeper down, nor when the missing part would be created beyond the link.
  EXPECT_TRUE(mentions(out.write_file("link/new/x.json", "x"), "symlink"));
  EXPECT_TRUE(fs::is_empty(root / "elsewhere"));
}

TEST(OutputPath, PlantedPartSymlinkRedirectsNothing) {
  const fs::path root = scratch("planted_part");
  spit(root / "victim", "precious");
  OutputDir out(root / "out");
  for (const char* planted : {"x.json.part", "x.json.part.0000000000000000", "x.json.tmp"})
    fs::create_symlink(root / "victim", root / "out" / planted);
  ASSERT_TRUE(out.write_file("x.json", "new").ok());
  EXPECT_EQ(file_text(root / "victim"), "precious");
  EXPECT_EQ(file_text(root / "out/x.json"), "new");
  EXPECT_TRUE(fs::is_symlink(root / "out/x.json.part")) << "the planted link is left alone";
  EXPECT_FALSE(fs::is_symlink(root / "out/x.json"));
}

TEST(OutputPath, SymlinkDestinationIsRefused) {
  const fs::path root = scratch("link_destination");
  spit(root / "victim", "precious");
  OutputDir out(root / "out");
  fs::create_symlink(root / "victim", root / "out/d.png");
  const vagus::Status why = out.write_file("d.png", "new");
  EXPECT_TRUE(mentions(why, "symlink")) << why.message();
  EXPECT_EQ(file_text(root / "victim"), "precious");
  EXPECT_TRUE(fs::is_symlink(root / "out/d.png"));
  EXPECT_EQ(others(root / "out", "d.png"), 0u);
  // A dangling link is refused too (it would create its target).
  fs::create_symlink(root / "created_by_link", root / "out/dangling.png");
  EXPECT_TRUE(mentions(out.write_file("dangling.png", "new"), "symlink"));
  EXPECT_FALSE(fs::exists(root / "created_by_link"));
}

TEST(OutputPath, FolderDestinationIsRefused) {
  const fs::path root = scratch("folder_destination");
  OutputDir out(root / "out");
  fs::create_directories(root / "out/d.json/inner");
  const vagus::Status why = out.write_file("d.json", "new");
  EXPECT_TRUE(mentions(why, "folder")) << why.message();
  EXPECT_TRUE(fs::is_directory(root / "out/d.json/inner"));
  EXPECT_EQ(others(root / "out", "d.json"), 0u);
}

TEST(OutputPath, ExistingRegularFileIsReplacedAtomically) {
  const fs::path root = scratch("replace");
  OutputDir out(root / "out");
  spit(root / "out/panel.png", "old");
  struct stat before{};
  ASSERT_EQ(::stat((root / "out/panel.png").c_str(), &before), 0);
  // A reader that has the old file open keeps reading the whole old file: it was renamed
  // over, never truncated in place.
  std::ifstream reader(root / "out/panel.png", std::ios::binary);
  ASSERT_TRUE(out.write_file("panel.png", "new and longer").ok());
  std::stringstream old;
  old << reader.rdbuf();
  EXPECT_EQ(old.str(), "old");
  EXPECT_EQ(file_text(root / "out/panel.png"), "new and longer");
  struct stat after{};
  ASSERT_EQ(::stat((root / "out/panel.png").c_str(), &after), 0);
  EXPECT_NE(before.st_ino, after.st_ino);
  EXPECT_EQ(others(root / "out", "panel.png"), 0u);
  // The demo and the panel reuse their names: again and again.
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(out.write_file("panel.png", std::to_string(i)).ok());
  EXPECT_EQ(file_text(root / "out/panel.png"), "2");
}

TEST(OutputPath, HardLinkedDestinationOnlyLosesItsName) {
  const fs::path root = scratch("hard_link");
  spit(root / "victim", "precious");
  OutputDir out(root / "out");
  fs::create_hard_link(root / "victim", root / "out/h.json");
  ASSERT_TRUE(out.write_file("h.json", "new").ok());
  EXPECT_EQ(file_text(root / "victim"), "precious");
  EXPECT_EQ(file_text(root / "out/h.json"), "new");
}

TEST(OutputPath, WorkFolderIsPrivateAndRemoved) {
  const fs::path root = scratch("work");
  OutputDir out(root / "out");
  auto place = out.place("rec/take.mp4");
  ASSERT_EQ(place.error, "");
  auto work = OutputDir::make_work_folder(place);
  ASSERT_EQ(work.error, "");
  const fs::path folder = root / "out/rec" / work.name;
  ASSERT_TRUE(fs::is_directory(folder));
  EXPECT_EQ(work.name.rfind("take.mp4.part.", 0), 0u) << work.name;
  EXPECT_EQ(fs::status(folder).permissions() & fs::perms::all, fs::perms::owner_all);
  spit(OutputDir::fd_path(work.folder.get()) + "/video.mp4", "frames");
  EXPECT_EQ(file_text(folder / "video.mp4"), "frames");
  ASSERT_TRUE(
      OutputDir::commit(work.folder.get(), "video.mp4", place.folder.get(), place.name).ok());
  EXPECT_EQ(file_text(root / "out/rec/take.mp4"), "frames");
  OutputDir::remove_work_folder(place.folder.get(), work);
  EXPECT_FALSE(fs::exists(folder));
  EXPECT_EQ(others(root / "out/rec", "take.mp4"), 0u);
}

TEST(OutputPath, TheOutputDirIsPinnedWhenOpened) {
  const fs::path root = scratch("pinned");
  OutputDir out(root / "out");
  fs::rename(root / "out", root / "moved");
  fs::create_directories(root / "out");
  ASSERT_TRUE(out.write_file("x.json", "x").ok());
  EXPECT_TRUE(fs::exists(root / "moved/x.json"));
  EXPECT_FALSE(fs::exists(root / "out/x.json"));
}

}  // namespace
