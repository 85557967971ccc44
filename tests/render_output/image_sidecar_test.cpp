// PNG/JPEG writing and the sidecar, without GL.
#include <csetjmp>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <png.h>
#include <unistd.h>

#include "vagus/image_io.h"
#include "vagus/sidecar.h"

namespace vagus {
namespace {

namespace fs = std::filesystem;

fs::path temp_file(const std::string& name) {
  return fs::temp_directory_path() / ("vagus-render-output-" + std::to_string(getpid()) + "-" + name);
}

Image gradient(int w, int h) {
  Image f;
  f.width = w;
  f.height = h;
  f.rgba.resize(std::size_t(w) * h * 4);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = f.rgba.data() + (std::size_t(y) * w + x) * 4;
      p[0] = std::uint8_t(x * 255 / std::max(w - 1, 1));
      p[1] = std::uint8_t(y * 255 / std::max(h - 1, 1));
      p[2] = std::uint8_t((x + y) & 0xff);
      p[3] = std::uint8_t(255 - (x & 0x7f));
    }
  return f;
}

TEST(Png, RoundTripIsLosslessAndTopRowFirst) {
  const Image f = gradient(37, 21);
  const auto file = temp_file("a.png");
  std::string error;
  ASSERT_TRUE(write_png(file, f, &error)) << error;
  auto back = read_png(file, &error);
  ASSERT_TRUE(back) << error;
  EXPECT_EQ(back->width, 37);
  EXPECT_EQ(back->height, 21);
  EXPECT_EQ(back->rgba, f.rgba);
  EXPECT_FALSE(fs::exists(fs::path(file.string() + ".part")));
  fs::remove(file);
}

// An Adam7-interlaced PNG, written here with libpng, reads back pixel for pixel (rows are read
// one at a time, once per interlace pass).
TEST(Png, InterlacedFilesReadBackExactly) {
  const Image f = gradient(29, 17);
  const auto file = temp_file("interlaced.png");
  {
    std::FILE* fp = std::fopen(file.c_str(), "wb");
    ASSERT_NE(fp, nullptr);
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = png_create_info_struct(png);
    ASSERT_FALSE(setjmp(png_jmpbuf(png)));
    png_init_io(png, fp);
    png_set_IHDR(png, info, f.width, f.height, 8, PNG_COLOR_TYPE_RGBA, PNG_INTERLACE_ADAM7,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    const int passes = png_set_interlace_handling(png);
    for (int pass = 0; pass < passes; ++pass)
      for (int y = 0; y < f.height; ++y)
        png_write_row(png, f.rgba.data() + std::size_t(y) * f.width * 4);
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    std::fclose(fp);
  }
  std::string error;
  auto back = read_png(file, &error);
  ASSERT_TRUE(back) << error;
  EXPECT_EQ(back->width, f.width);
  EXPECT_EQ(back->height, f.height);
  EXPECT_EQ(back->rgba, f.rgba);
  fs::remove(file);
}

TEST(Png, LargestSizeIsWritten) {
  Image f;
  f.width = kMaxFrameWidth;
  f.height = kMaxFrameHeight;
  f.rgba.assign(std::size_t(f.width) * f.height * 4, 128);
  std::string error;
  const auto bytes = encode_png(f, &error, 1);
  ASSERT_FALSE(bytes.empty()) << error;
  EXPECT_EQ(bytes[1], 'P');
}

TEST(Png, RefusesBadFramesAndFiles) {
  std::string error;
  Image f;
  EXPECT_FALSE(write_png(temp_file("bad.png"), f, &error));
  EXPECT_NE(error.find("outside"), std::string::npos);
  f.width = f.height = 4;
  f.rgba.resize(10);
  EXPECT_FALSE(write_png(temp_file("bad.png"), f, &error));
  EXPECT_NE(error.find("bytes"), std::string::npos);
  f.width = kMaxFrameWidth + 1;
  f.height = 1;
  f.rgba.resize(std::size_t(f.width) * 4);
  EXPECT_FALSE(valid_image(f, &error));
  EXPECT_FALSE(write_png("/nonexistent-dir/x.png", gradient(2, 2), &error));
  EXPECT_FALSE(read_png("/nonexistent-dir/x.png", &error));
  const auto junk = temp_file("junk.png");
  std::ofstream(junk) << "not a png at all";
  EXPECT_FALSE(read_png(junk, &error));
  fs::remove(junk);
}

TEST(Jpeg, EncodesAndDecodesCloseToTheSource) {
  const Image f = gradient(64, 48);
  std::string error;
  const auto bytes = encode_jpeg(f, 95, &error);
  ASSERT_GT(bytes.size(), 100u) << error;
  EXPECT_EQ(bytes[0], 0xFF);
  EXPECT_EQ(bytes[1], 0xD8);
  auto back = decode_jpeg(bytes, &error);
  ASSERT_TRUE(back) << error;
  ASSERT_EQ(back->width, 64);
  double diff = 0;
  for (std::size_t i = 0; i < f.rgba.size(); i += 4)
    for (int c = 0; c < 3; ++c) diff += std::abs(int(f.rgba[i + c]) - int(back->rgba[i + c]));
  EXPECT_LT(diff / (64.0 * 48.0 * 3.0), 6.0);
  EXPECT_FALSE(decode_jpeg({1, 2, 3}, &error));
}

TEST(Sidecar, ListsEveryParameterOfTheFrame) {
  FaceState s;
  s.character = "ict-facekit";
  s.time = 1.25;
  s.seed = 0xFFFFFFFFFFFFFFF1ull;
  s.actionUnits.set(12, Side::Both, 1.0f);
  s.actionUnits.set(6, Side::Left, 0.5f);
  s.actionUnits.set(1, Side::Left, 0.25f);
  s.actionUnits.set(1, Side::Right, 0.75f);
  s.sympathetic = 80.0f;
  s.parasympathetic = 10.0f;
  s.effectors.pupil = 0.8f;
  s.pupilDiameterMm = 6.5f;
  s.identity = {0.5f, -1.0f};
  s.head.yaw = 0.1f;
  s.leftEye.lidClosure = 0.3f;
  SidecarInfo info;
  info.width = 1280;
  info.height = 720;
  info.imageFile = "still.png";
  info.renderer.backend = "egl-offscreen";
  info.renderer.device = "llvmpipe";
  info.view = "front";
  info.skin.melanin = 0.7f;
  info.characterSource = "data/assets/characters/ict-facekit-light.glb";
  const nlohmann::json j = make_sidecar(s, info);
  EXPECT_EQ(j["format"], "vagus-sidecar");
  EXPECT_EQ(j["software"]["version"], VAGUS_VERSION);
  EXPECT_EQ(j["renderer"]["device"], "llvmpipe");
  EXPECT_EQ(j["image"]["width"], 1280);
  EXPECT_EQ(j["character"]["name"], "ict-facekit");
  EXPECT_EQ(j["character"]["identity"].size(), 2u);
  EXPECT_EQ(j["character"]["source"], "data/assets/characters/ict-facekit-light.glb");
  EXPECT_EQ(j["seedString"], "18446744073709551601");
  EXPECT_DOUBLE_EQ(j["time"].get<double>(), 1.25);
  // AU12 both sides, AU6 left only, AU1 one entry per side.
  const auto& aus = j["actionUnits"];
  ASSERT_EQ(aus.size(), 4u);
  EXPECT_EQ(aus[0]["au"], 1);
  EXPECT_EQ(aus[0]["side"], "left");
  EXPECT_EQ(aus[1]["side"], "right");
  EXPECT_EQ(aus[2]["au"], 6);
  EXPECT_EQ(aus[2]["side"], "left");
  EXPECT_EQ(aus[3]["au"], 12);
  EXPECT_EQ(aus[3]["side"], "both");
  EXPECT_FLOAT_EQ(j["autonomic"]["sympathetic"].get<float>(), 80.0f);
  for (const char* e : kEffectorNames) EXPECT_TRUE(j["effectors"].contains(e)) << e;
  EXPECT_FLOAT_EQ(j["pupilDiameterMm"].get<float>(), 6.5f);
  EXPECT_FLOAT_EQ(j["gaze"]["leftEye"]["lidClosure"].get<float>(), 0.3f);
  EXPECT_FLOAT_EQ(j["head"]["yaw"].get<float>(), 0.1f);
  EXPECT_FLOAT_EQ(j["skin"]["melanin"].get<float>(), 0.7f);
  EXPECT_TRUE(j["light"].contains("keyIntensity"));
  EXPECT_EQ(j["camera"]["view"], "front");
}

TEST(Sidecar, NonFiniteValuesBecomeNullAndTheFileParses) {
  FaceState s;
  s.effectors.sweat = std::nanf("");
  s.time = std::numeric_limits<double>::infinity();
  const auto j = make_sidecar(s, {});
  EXPECT_TRUE(j["effectors"]["sweat"].is_null());
  EXPECT_TRUE(j["time"].is_null());
  const auto file = temp_file("s.json");
  std::string error;
  ASSERT_TRUE(write_sidecar(file, j, &error)) << error;
  std::ifstream in(file);
  const auto back = nlohmann::json::parse(in, nullptr, false);
  EXPECT_FALSE(back.is_discarded());
  EXPECT_EQ(back["format"], "vagus-sidecar");
  fs::remove(file);
  EXPECT_FALSE(write_sidecar("/nonexistent-dir/s.json", j, &error));
}

}  // namespace
}  // namespace vagus

namespace vagus {
namespace {

// A still's path comes from a client: a sidecar holding malformed UTF-8 is written with
// U+FFFD instead of throwing (it aborted the daemon's render thread).
TEST(Sidecar, MalformedUtf8IsReplacedNotThrown) {
  SidecarInfo info;
  info.width = 2;
  info.height = 2;
  info.imageFile = "\xff.png";
  info.source = "vagusd <?vagus still \xc3(?> at t=0";
  const nlohmann::json j = make_sidecar(FaceState{}, info);
  std::string text;
  ASSERT_NO_THROW(text = sidecar_text(j));
  EXPECT_NE(text.find("\xef\xbf\xbd.png"), std::string::npos) << text;
  EXPECT_EQ(text.back(), '\n');
  const fs::path file = temp_file("bad_utf8.json");
  std::string error;
  ASSERT_TRUE(write_sidecar(file, j, &error)) << error;
  nlohmann::json back;
  EXPECT_NO_THROW(back = nlohmann::json::parse(std::ifstream(file)));
  EXPECT_EQ(back["image"]["file"], "\xef\xbf\xbd.png");
  fs::remove(file);
}

}  // namespace
}  // namespace vagus
