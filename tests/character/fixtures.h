// Shared fixtures of the character tests: the ICT-FaceKit character (imported once per test
// process through a test-owned cache folder) and the built-in head.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include <gtest/gtest.h>

#include "vagus/assets.h"
#include "temp_dir.h"
#include "vagus/character_io.h"

namespace vagus::test {

inline std::filesystem::path test_cache_dir() {
  return vagus::test::unique_temp_dir("vagus-test-character-cache");
}

inline std::optional<std::filesystem::path> ict_dir() {
  auto p = find_asset(kIctNeutralAsset);
  if (!p) return std::nullopt;
  return p->parent_path();
}

// nullptr when the asset is absent (callers GTEST_SKIP).
inline const Character* ict() {
  static const std::optional<Character> c = []() -> std::optional<Character> {
    auto dir = ict_dir();
    if (!dir) return std::nullopt;
    std::string log;
    return load_ict_facekit_cached(*dir, &log, nullptr, test_cache_dir());
  }();
  return c ? &*c : nullptr;
}

inline const Character& builtin() {
  static const Character c = make_builtin_head();
  return c;
}

#define VAGUS_REQUIRE_ICT(var)                                                   \
  const ::vagus::Character* var = ::vagus::test::ict();                          \
  if (!var) GTEST_SKIP() << "ICT-FaceKit not found along the asset search path"

}  // namespace vagus::test
