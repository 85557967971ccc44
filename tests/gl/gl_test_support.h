// Shared pieces of the GL tests: one character and one offscreen renderer per test program
// (llvmpipe compiles pipelines at create; paying that once keeps the suite fast), masks from
// the MaterialId view and small image statistics.
#pragma once

#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "vagus/character_io.h"
#include "vagus/renderer.h"

namespace vagus::test {

inline std::shared_ptr<const Character> shared_character() {
  static std::shared_ptr<const Character> c = [] {
    std::string log;
    return std::make_shared<Character>(load_default_character(&log));
  }();
  return c;
}

// Tests whose regions (teeth, forehead, inner eye corners, the neck) or thresholds are the
// ICT-FaceKit head's skip, with the reason, when the asset search path has no ICT head and
// the built-in head was loaded instead.
#define VAGUS_SKIP_WITHOUT_ICT(character)                                              \
  if ((character).name != "ict-facekit")                                               \
  GTEST_SKIP() << "ICT-FaceKit not found along the asset search path (loaded "         \
               << (character).name << ")"

// A mask of the pixels whose MaterialId colour is `kind`.
inline std::vector<bool> mask_of(const Image& ids, MaterialKind kind) {
  const auto want = material_id_colour(kind);
  std::vector<bool> mask(static_cast<std::size_t>(ids.width) * ids.height);
  for (std::size_t i = 0; i < mask.size(); ++i) {
    const std::uint8_t* p = ids.rgba.data() + i * 4;
    mask[i] = std::abs(p[0] - want[0]) < 8 && std::abs(p[1] - want[1]) < 8 &&
              std::abs(p[2] - want[2]) < 8;
  }
  return mask;
}

inline std::size_t count(const std::vector<bool>& mask) {
  std::size_t n = 0;
  for (bool b : mask) n += b;
  return n;
}

struct Rgb {
  double r = 0, g = 0, b = 0;
  std::size_t n = 0;
};

inline Rgb mean_over(const Image& f, const std::vector<bool>& mask) {
  Rgb m;
  for (std::size_t i = 0; i < mask.size(); ++i) {
    if (!mask[i]) continue;
    m.r += f.rgba[i * 4];
    m.g += f.rgba[i * 4 + 1];
    m.b += f.rgba[i * 4 + 2];
    ++m.n;
  }
  if (m.n) {
    m.r /= static_cast<double>(m.n);
    m.g /= static_cast<double>(m.n);
    m.b /= static_cast<double>(m.n);
  }
  return m;
}

// Mean absolute RGB difference of two frames over a box (pixels, clamped to the frame).
inline double mean_diff_box(const Image& a, const Image& b, int x0, int y0, int x1, int y1) {
  x0 = std::max(x0, 0);
  y0 = std::max(y0, 0);
  x1 = std::min(x1, a.width);
  y1 = std::min(y1, a.height);
  double sum = 0;
  std::size_t n = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      const std::size_t o = (static_cast<std::size_t>(y) * a.width + x) * 4;
      for (int c = 0; c < 3; ++c) sum += std::abs(int(a.rgba[o + c]) - int(b.rgba[o + c]));
      ++n;
    }
  return n ? sum / (3.0 * static_cast<double>(n)) : 0.0;
}

inline FaceState neutral_state(const Character& c) {
  FaceState s;
  s.character = c.name;
  return s;
}

}  // namespace vagus::test
