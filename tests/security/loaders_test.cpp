// Attack class: hostile files given to the loaders (docs/SECURITY.md). A 1 KB glTF file whose
// accessor count is 2^40 made vagus-render abort with an uncaught bad_alloc; now the real
// binary refuses it with a message naming the limit and exits with status 2.
#include "vagus_paths.h"  // generated: where the tree lies
#include "vagus_tool_paths.h"  // generated: the programs built
#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "temp_dir.h"

namespace {

namespace fs = std::filesystem;

struct RenderRun {
  bool exited = false;  // false: killed by a signal (an abort)
  int status = -1;
  std::string output;
};

RenderRun render_with_character(const fs::path& character, const fs::path& dir) {
  const fs::path out = dir / "still.png", log = dir / "log.txt";
  const std::string command = std::string("'") + VAGUS_RENDER_PATH + "' --quiet --software --character '" +
                              character.string() + "' --still 0.1 -o '" + out.string() + "' '" +
                              VAGUS_EXAMPLES_DIR + "/nod.bml' >'" + log.string() + "' 2>&1";
  const int raw = std::system(command.c_str());
  RenderRun r;
  r.exited = raw != -1 && WIFEXITED(raw);
  r.status = r.exited ? WEXITSTATUS(raw) : -1;
  std::ifstream in(log);
  std::ostringstream ss;
  ss << in.rdbuf();
  r.output = ss.str();
  EXPECT_FALSE(fs::exists(out)) << "nothing is rendered from a refused character";
  return r;
}

nlohmann::json accessor_2e40(bool withBufferView) {
  nlohmann::json j = {{"asset", {{"version", "2.0"}}},
                      {"scenes", {{{"nodes", {0}}}}},
                      {"nodes", {{{"mesh", 0}}}},
                      {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}}}}}}}}},
                      {"accessors", {{{"componentType", 5126}, {"count", 1ull << 40}, {"type", "VEC3"}}}}};
  if (withBufferView) {
    j["accessors"][0]["bufferView"] = 0;
    j["bufferViews"] = {{{"buffer", 0}, {"byteLength", 12}}};
    j["buffers"] = {{{"byteLength", 12}, {"uri", "data:application/octet-stream;base64,AAAAAAAAAAAAAAAA"}}};
  }
  return j;
}

TEST(LoaderAttacks, GltfAccessorCountOf2To40IsRefusedByVagusRender) {
  const fs::path dir = vagus::test::unique_temp_dir("vagus-security-loaders");
  fs::create_directories(dir);
  for (const bool withView : {false, true}) {
    const fs::path file = dir / (withView ? "view.gltf" : "zeros.gltf");
    std::ofstream(file) << accessor_2e40(withView).dump();
    ASSERT_LT(fs::file_size(file), 1024u);
    const RenderRun r = render_with_character(file, dir);
    ASSERT_TRUE(r.exited) << "vagus-render was killed by a signal:\n" << r.output;
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find("kMaxGltfVertices"), std::string::npos) << r.output;  // the limit it broke
    EXPECT_EQ(r.output.find("bad_alloc"), std::string::npos) << r.output;
  }
}

TEST(LoaderAttacks, MalformedGltfIsAClearErrorNotAnAbort) {
  const fs::path dir = vagus::test::unique_temp_dir("vagus-security-loaders");
  fs::create_directories(dir);
  const fs::path file = dir / "broken.glb";
  std::ofstream(file, std::ios::binary) << "glTF\x02\0\0\0garbage";
  const RenderRun r = render_with_character(file, dir);
  ASSERT_TRUE(r.exited) << r.output;
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("glTF"), std::string::npos) << r.output;
}

}  // namespace
