// Scratch folders and file contents for tests that write files (output paths, takes).
#pragma once

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "temp_dir.h"

namespace vagus::test {

// An empty folder of its own for this process (unique_temp_dir), emptied first.
inline std::filesystem::path fresh_temp_dir(const std::string& name) {
  const std::filesystem::path dir = unique_temp_dir(name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// What `file` holds ("" when it cannot be read).
inline std::string file_text(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace vagus::test
