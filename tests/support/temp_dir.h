// Scratch folders for tests. ctest runs every test case as its own process, several at once, so
// a fixed name under /tmp would be shared (and removed) by parallel cases: the process id keeps
// each process to its own folder, while the same name still means the same folder within it.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

namespace vagus::test {

inline std::filesystem::path unique_temp_dir(const std::string& name) {
  return std::filesystem::temp_directory_path() / (name + "-" + std::to_string(::getpid()));
}

}  // namespace vagus::test
