// Rendering a stimulus grid: the expected files, skipping on re-run, shards equal the whole.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "grid.h"
#include "temp_dir.h"
#include "vagus/image_io.h"

namespace vagus::grid {
namespace {

namespace fs = std::filesystem;

// 2 emotions x 2 autonomic conditions x 2 views: 8 small stills of the built-in head.
const char* kGrid = R"({
  "format": "vagus-grid", "version": 1, "name": "gl-test",
  "emotions": ["happiness", "fear"], "autonomic": ["consistent", "inconsistent"],
  "views": ["front", {"name": "left", "yaw": 30, "zoom": 1.3}],
  "identities": [{"name": "dark", "melanin": 0.8}],
  "output": {"still": 2, "size": "96x64", "character": "builtin"}
})";

Grid grid_of(const std::string& text) {
  GridReadResult r = parse_grid(text, "gl-test.json");
  for (const auto& e : r.errors) ADD_FAILURE() << e;
  return r.grid ? *r.grid : Grid{};
}

struct Manifest {
  std::vector<std::string> header;
  std::vector<ManifestRow> rows;
  std::string col(std::size_t row, const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return rows.at(row).at(i);
    ADD_FAILURE() << "no column " << name;
    return {};
  }
};

Manifest read_manifest(const fs::path& file) {
  std::ifstream in(file);
  const std::string text{std::istreambuf_iterator<char>(in), {}};
  Manifest m;
  std::string error;
  EXPECT_TRUE(parse_csv(text, m.header, m.rows, error)) << file << ": " << error;
  return m;
}

class GridRender : public ::testing::Test {
 protected:
  void SetUp() override {
    root = vagus::test::unique_temp_dir(std::string("vagus_gl_grid_") +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root);
    fs::create_directories(root);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(root);
  }
  int run(const Grid& g, const fs::path& out, Shard shard = {}) {
    RunOptions o;
    o.out = out;
    o.shard = shard;
    o.quiet = true;
    return run_grid(g, o);
  }
  fs::path root;
};

TEST_F(GridRender, RendersEveryItemWithSidecarRecordAndManifest) {
  const Grid g = grid_of(kGrid);
  const auto items = expand(g);
  ASSERT_EQ(items.size(), 8u);
  ASSERT_EQ(run(g, root / "all"), 0);
  const Manifest m = read_manifest(root / "all" / "manifest.csv");
  ASSERT_EQ(m.rows.size(), 8u);
  for (std::size_t i = 0; i < items.size(); ++i) {
    const ItemFiles f = item_files(g, items[i]);
    EXPECT_EQ(m.col(i, "id"), items[i].id);
    EXPECT_EQ(m.col(i, "status"), "rendered");
    EXPECT_EQ(m.col(i, "png"), f.png);
    for (const std::string& name : {f.bml, f.png, f.stillSidecar, f.record})
      EXPECT_TRUE(fs::exists(root / "all" / name)) << name;
    EXPECT_FALSE(fs::exists(root / "all" / (f.png + ".part")));
    // The checksum and size in the manifest are the file's.
    EXPECT_EQ(m.col(i, "png_sha256"), *sha256_file(root / "all" / f.png));
    EXPECT_EQ(m.col(i, "png_bytes"), std::to_string(fs::file_size(root / "all" / f.png)));
    std::string error;
    const auto frame = read_png(root / "all" / f.png, &error);
    ASSERT_TRUE(frame) << error;
    EXPECT_EQ(frame->width, 96);
    EXPECT_EQ(frame->height, 64);
    // The sidecar says what was rendered, and which stimulus it is.
    std::ifstream in(root / "all" / f.stillSidecar);
    const auto j = nlohmann::json::parse(in);
    EXPECT_EQ(j["stimulus"]["id"], items[i].id);
    EXPECT_EQ(j["stimulus"]["index"], i);
    EXPECT_EQ(j["source"], f.bml);
    EXPECT_EQ(j["camera"]["view"], items[i].view.name);
    EXPECT_NEAR(j["time"].get<double>(), 2.0, 1e-9);
    EXPECT_NEAR(j["skin"]["melanin"].get<double>(), 0.8, 1e-6);
    const bool happy = items[i].emotion == "happiness";
    const bool consistent = items[i].autonomic.mode == AnsMode::Consistent;
    // Happiness consistent and fear inconsistent are parasympathetic; the others sympathetic.
    EXPECT_NEAR(j["autonomic"]["parasympathetic"].get<double>(), happy == consistent ? 100.0 : 0.0, 1e-3);
  }
  // The conditions differ in pixels: consistent and inconsistent happiness are not one image.
  EXPECT_NE(m.col(0, "png_sha256"), m.col(2, "png_sha256"));
  EXPECT_NE(m.col(0, "png_sha256"), m.col(1, "png_sha256"));  // front vs left view
}

TEST_F(GridRender, ReRunSkipsCompleteItemsAndRedoesBrokenOnes) {
  const Grid g = grid_of(kGrid);
  const auto items = expand(g);
  const fs::path out = root / "all";
  ASSERT_EQ(run(g, out), 0);
  const Manifest first = read_manifest(out / "manifest.csv");
  std::map<std::string, fs::file_time_type> times;
  for (const auto& e : fs::directory_iterator(out)) times[e.path().filename().string()] = e.last_write_time();

  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(run(g, out), 0);
  const double rerun = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const Manifest second = read_manifest(out / "manifest.csv");
  ASSERT_EQ(second.rows.size(), 8u);
  for (std::size_t i = 0; i < 8; ++i) {
    EXPECT_EQ(second.col(i, "status"), "existing");
    EXPECT_EQ(second.col(i, "png_sha256"), first.col(i, "png_sha256"));
  }
  for (const auto& e : fs::directory_iterator(out)) {
    const std::string name = e.path().filename().string();
    if (name != "manifest.csv") {
      EXPECT_EQ(e.last_write_time(), times[name]) << name << " was rewritten";
    }
  }
  EXPECT_LT(rerun, 2.0);  // no renderer was started

  // A cut-short image and a missing record are rendered again; the rest stays.
  const ItemFiles f2 = item_files(g, items[2]), f5 = item_files(g, items[5]);
  fs::resize_file(out / f2.png, 10);
  fs::remove(out / f5.record);
  ASSERT_EQ(run(g, out), 0);
  const Manifest third = read_manifest(out / "manifest.csv");
  for (std::size_t i = 0; i < 8; ++i)
    EXPECT_EQ(third.col(i, "status"), i == 2 || i == 5 ? "rendered" : "existing") << i;
  EXPECT_EQ(third.col(2, "png_sha256"), first.col(2, "png_sha256"));  // the same pixels again
  EXPECT_EQ(third.col(5, "png_sha256"), first.col(5, "png_sha256"));
}

TEST_F(GridRender, ShardsTogetherEqualTheWholeRun) {
  const Grid g = grid_of(kGrid);
  ASSERT_EQ(run(g, root / "whole"), 0);
  ASSERT_EQ(run(g, root / "sharded", {2, 2}), 0);  // any order: shards are independent
  ASSERT_EQ(run(g, root / "sharded", {1, 2}), 0);
  const Manifest one = read_manifest(root / "sharded" / "manifest-1-of-2.csv");
  const Manifest two = read_manifest(root / "sharded" / "manifest-2-of-2.csv");
  EXPECT_EQ(one.rows.size(), 4u);
  EXPECT_EQ(two.rows.size(), 4u);
  std::string error;
  ASSERT_EQ(merge_manifests(root / "sharded", error), std::optional<std::size_t>(8)) << error;
  const Manifest whole = read_manifest(root / "whole" / "manifest.csv");
  const Manifest merged = read_manifest(root / "sharded" / "manifest.csv");
  ASSERT_EQ(merged.rows.size(), whole.rows.size());
  for (std::size_t i = 0; i < whole.rows.size(); ++i) {
    EXPECT_EQ(merged.col(i, "id"), whole.col(i, "id"));
    EXPECT_EQ(merged.col(i, "png_sha256"), whole.col(i, "png_sha256")) << merged.col(i, "id");
  }
  EXPECT_EQ(merged.rows, whole.rows);  // every column, status included
}

TEST_F(GridRender, VideoItemsGetAnMp4AndATimeline) {
  if (std::system("ffmpeg -version > /dev/null 2>&1") != 0) GTEST_SKIP() << "ffmpeg not on PATH";
  const Grid g = grid_of(R"({"format": "vagus-grid", "version": 1, "emotions": ["surprise"],
      "output": {"still": 0.5, "video": 1, "fps": 10, "size": "64x64", "character": "builtin"},
      "performance": {"attack": 0.3, "blinks": true}})");
  const auto items = expand(g);
  ASSERT_EQ(items.size(), 1u);
  ASSERT_EQ(run(g, root), 0);
  const ItemFiles f = item_files(g, items[0]);
  ASSERT_TRUE(fs::exists(root / f.mp4));
  EXPECT_FALSE(fs::exists(root / (f.mp4 + ".part")));
  EXPECT_GT(fs::file_size(root / f.mp4), 100u);
  std::ifstream in(root / f.videoSidecar);
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["image"]["frames"], 10);
  EXPECT_EQ(j["timeline"].size(), 10u);
  EXPECT_EQ(j["stimulus"]["id"], items[0].id);
  const Manifest m = read_manifest(root / "manifest.csv");
  EXPECT_EQ(m.col(0, "mp4"), f.mp4);
  EXPECT_EQ(m.col(0, "mp4_sha256"), *sha256_file(root / f.mp4));
  EXPECT_EQ(m.col(0, "png"), f.png);
}

}  // namespace
}  // namespace vagus::grid
