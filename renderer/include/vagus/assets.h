// The asset search path: VAGUS_ASSETS (a ':'-separated list), then ../shared/assets beside the
// source tree, then the user cache ($XDG_CACHE_HOME/vagus/assets or ~/.cache/vagus/assets),
// then the assets that ship with the project (data/assets: the compact default head).
// Assets are read in place, never copied into the project. VAGUS_ASSETS_EXCLUSIVE=1 limits
// the search to VAGUS_ASSETS (so tests can hide the default folders).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace vagus {

// Folders searched, in order; only folders that exist.
std::vector<std::filesystem::path> asset_search_path();

// The first `<folder>/<relative>` that exists along the search path.
std::optional<std::filesystem::path> find_asset(const std::filesystem::path& relative);

// The project's own assets: $VAGUS_BUNDLED_ASSETS if set, else data/assets of the source tree.
std::filesystem::path bundled_assets_dir();

// Where caches of imported characters and the fetched asset copy live (created on demand).
std::filesystem::path user_cache_dir();

}  // namespace vagus
