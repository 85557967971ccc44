// vagus-render --clips DIR: a clip from a user directory (e.g. a session recorded by vagusd)
// plays through vg:animation, and its eye tracks reach the rendered state (the sidecar).
#include "vagus_tool_paths.h"  // generated: the programs built
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "temp_dir.h"

namespace {

namespace fs = std::filesystem;

TEST(VagusRenderClips, AUserClipPlaysWithItsEyeTracks) {
  const fs::path dir = vagus::test::unique_temp_dir("vagus-render-clips");
  fs::remove_all(dir);
  fs::create_directories(dir / "clips");
  std::ofstream(dir / "clips" / "wink_smile.json") << R"({"format": "vagus-clip", "version": 2,
    "tracks": [
      {"type": "au", "au": 12, "keys": [{"time": 0, "value": 0}, {"time": 0.4, "value": 0.9}]},
      {"type": "eye", "eye": "left", "axis": "lid", "keys": [{"time": 0, "value": 0}, {"time": 0.4, "value": 1}]},
      {"type": "eye", "eye": "left", "axis": "yaw", "keys": [{"time": 0, "value": 12}]}
    ]})";
  std::ofstream(dir / "play.bml")
      << R"(<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:vg="urn:vagus:bml:1.0" id="p">)"
         R"(<gaze id="g" target="camera" start="0" end="2" vg:blinkRate="0"/>)"
         R"(<vg:animation id="a" name="wink_smile" start="0" attackPeak="0" relax="2" end="2"/></bml>)";
  auto render = [&](const std::string& extra) {
    const std::string cmd = std::string("'") + VAGUS_RENDER_PATH +
                            "' --character builtin --size 64x48 --still 0.5 " + extra + " -o '" +
                            (dir / "still.png").string() + "' '" + (dir / "play.bml").string() + "' 2>'" +
                            (dir / "err.txt").string() + "'";
    return std::system(cmd.c_str());
  };
  ASSERT_EQ(render("--clips '" + (dir / "clips").string() + "'"), 0);
  std::ifstream in(dir / "still.json");
  const nlohmann::json sidecar = nlohmann::json::parse(in);
  double au12 = 0;
  for (const auto& a : sidecar.at("actionUnits"))
    if (a.at("au") == 12) au12 = a.at("intensity").get<double>();
  EXPECT_NEAR(au12, 0.9, 1e-4);
  const std::string text = sidecar.dump();
  // The left lid closed and the left eye turned 12 degrees by the clip, the right eye not.
  const auto& left = sidecar.at("gaze").at("leftEye");
  EXPECT_NEAR(left.at("lidClosure").get<double>(), 1.0, 1e-4) << text;
  EXPECT_NEAR(left.at("yaw").get<double>(), 12.0 * 3.14159265358979 / 180.0, 1e-4) << text;
  EXPECT_LT(sidecar.at("gaze").at("rightEye").at("lidClosure").get<double>(), 0.5) << text;

  // Without --clips the clip is unknown: a warning that names it, and no smile.
  ASSERT_EQ(render(""), 0);
  std::stringstream err;
  err << std::ifstream(dir / "err.txt").rdbuf();
  EXPECT_NE(err.str().find("wink_smile"), std::string::npos) << err.str();
  fs::remove_all(dir);
}

}  // namespace
