#include "vagus_paths.h"  // generated: where the tree lies
#include "vagus/assets.h"

#include <cstdlib>
#include <system_error>

namespace vagus {
namespace fs = std::filesystem;

fs::path user_cache_dir() {
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg) return fs::path(xdg) / "vagus";
  if (const char* home = std::getenv("HOME"); home && *home)
    return fs::path(home) / ".cache" / "vagus";
  return fs::temp_directory_path() / "vagus-cache";
}

fs::path bundled_assets_dir() {
  if (const char* env = std::getenv("VAGUS_BUNDLED_ASSETS"); env && *env) return fs::path(env);
  return fs::path(VAGUS_SOURCE_DIR) / "data" / "assets";
}

std::vector<fs::path> asset_search_path() {
  std::vector<fs::path> candidates;
  if (const char* env = std::getenv("VAGUS_ASSETS"); env && *env) {
    std::string list = env;
    std::size_t begin = 0;
    while (begin <= list.size()) {
      std::size_t end = list.find(':', begin);
      if (end == std::string::npos) end = list.size();
      if (end > begin) candidates.emplace_back(list.substr(begin, end - begin));
      begin = end + 1;
    }
  }
  // VAGUS_ASSETS_EXCLUSIVE=1: only VAGUS_ASSETS is searched (tests of the built-in fallback).
  const char* exclusive = std::getenv("VAGUS_ASSETS_EXCLUSIVE");
  if (!(exclusive && exclusive[0] == '1')) {
    candidates.emplace_back(VAGUS_DEFAULT_ASSETS);
    candidates.emplace_back(user_cache_dir() / "assets");
    // Last, so that any folder above can put a fuller or another head first.
    candidates.emplace_back(bundled_assets_dir());
  }
  std::vector<fs::path> existing;
  std::error_code ec;
  for (auto& c : candidates)
    if (fs::is_directory(c, ec)) existing.push_back(c);
  return existing;
}

std::optional<fs::path> find_asset(const fs::path& relative) {
  std::error_code ec;
  for (const auto& dir : asset_search_path()) {
    fs::path p = dir / relative;
    if (fs::exists(p, ec)) return p;
  }
  return std::nullopt;
}

}  // namespace vagus
