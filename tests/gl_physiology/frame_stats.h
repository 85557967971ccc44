// Pieces of the autonomic frame tests: one character and one offscreen renderer per test
// program (llvmpipe compiles its pipelines at create), masks from the MaterialId view, boxes
// placed in character space and the image statistics the tests compare. No byte goldens:
// every check is an ordering or a ratio of statistics between two renders.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <gtest/gtest.h>

#include "vagus/character_io.h"
#include "vagus/image_io.h"
#include "vagus/renderer.h"

namespace vagus::frames {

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

using Mask = std::vector<bool>;

// Pixels whose MaterialId colour is `kind`.
inline Mask mask_of(const Image& ids, MaterialKind kind) {
  const auto want = material_id_colour(kind);
  Mask mask(static_cast<std::size_t>(ids.width) * static_cast<std::size_t>(ids.height));
  for (std::size_t i = 0; i < mask.size(); ++i) {
    const std::uint8_t* p = ids.rgba.data() + i * 4;
    mask[i] = std::abs(p[0] - want[0]) < 8 && std::abs(p[1] - want[1]) < 8 &&
              std::abs(p[2] - want[2]) < 8;
  }
  return mask;
}

inline std::size_t count(const Mask& mask) {
  return static_cast<std::size_t>(std::count(mask.begin(), mask.end(), true));
}

// A pixel rectangle [x0, x1) x [y0, y1), clamped to the frame.
struct Box {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  int area() const { return std::max(0, x1 - x0) * std::max(0, y1 - y0); }
};

// The pixel box spanned by two character-space corners under the renderer's camera.
inline Box project_box(const Renderer& r, const glm::vec3& a, const glm::vec3& b) {
  glm::vec2 pa, pb;
  const bool ok = project_to_pixel(r.camera(), r.width(), r.height(), a, pa) &&
                  project_to_pixel(r.camera(), r.width(), r.height(), b, pb);
  EXPECT_TRUE(ok) << "box corner behind the camera";
  if (!ok) return {};
  Box box{static_cast<int>(std::floor(std::min(pa.x, pb.x))),
          static_cast<int>(std::floor(std::min(pa.y, pb.y))),
          static_cast<int>(std::ceil(std::max(pa.x, pb.x))),
          static_cast<int>(std::ceil(std::max(pa.y, pb.y)))};
  box.x0 = std::clamp(box.x0, 0, r.width());
  box.x1 = std::clamp(box.x1, 0, r.width());
  box.y0 = std::clamp(box.y0, 0, r.height());
  box.y1 = std::clamp(box.y1, 0, r.height());
  return box;
}

// Mask of the pixels of `box` that are also in `mask`.
inline Mask within(const Mask& mask, const Box& box, int width) {
  Mask out(mask.size(), false);
  for (int y = box.y0; y < box.y1; ++y)
    for (int x = box.x0; x < box.x1; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
                            static_cast<std::size_t>(x);
      out[i] = mask[i];
    }
  return out;
}

// sRGB byte to linear light.
inline double linear(std::uint8_t v) {
  const double c = v / 255.0;
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}

// Mean redness R / ((G + B) / 2) of the masked pixels, in linear light (a flush raises red
// against green and blue; a pallor lowers it).
inline double redness(const Image& f, const Mask& mask) {
  double r = 0.0, gb = 0.0;
  for (std::size_t i = 0; i < mask.size(); ++i) {
    if (!mask[i]) continue;
    r += linear(f.rgba[i * 4]);
    gb += 0.5 * (linear(f.rgba[i * 4 + 1]) + linear(f.rgba[i * 4 + 2]));
  }
  return gb > 0.0 ? r / gb : 0.0;
}

// Relative luminance (linear, Rec. 709) of every pixel.
inline std::vector<double> luminance(const Image& f) {
  std::vector<double> y(static_cast<std::size_t>(f.width) * static_cast<std::size_t>(f.height));
  for (std::size_t i = 0; i < y.size(); ++i)
    y[i] = 0.2126 * linear(f.rgba[i * 4]) + 0.7152 * linear(f.rgba[i * 4 + 1]) +
           0.0722 * linear(f.rgba[i * 4 + 2]);
  return y;
}

// High-frequency energy: the mean squared 4-neighbour Laplacian of the luminance over the
// masked pixels whose neighbours are all masked. Specular highlights and the normal
// perturbation of droplets put energy there; smooth diffuse shading does not.
inline double highlight_energy(const Image& f, const Mask& mask) {
  const std::vector<double> y = luminance(f);
  const auto w = static_cast<std::size_t>(f.width);
  double sum = 0.0;
  std::size_t n = 0;
  for (int py = 1; py + 1 < f.height; ++py)
    for (int px = 1; px + 1 < f.width; ++px) {
      const std::size_t i = static_cast<std::size_t>(py) * w + static_cast<std::size_t>(px);
      if (!mask[i] || !mask[i - 1] || !mask[i + 1] || !mask[i - w] || !mask[i + w]) continue;
      const double lap = 4.0 * y[i] - y[i - 1] - y[i + 1] - y[i - w] - y[i + w];
      sum += lap * lap;
      ++n;
    }
  return n ? sum / static_cast<double>(n) : 0.0;
}

// Mean absolute difference of two frames over the masked pixels, 0..255 per channel.
inline double mean_abs_diff(const Image& a, const Image& b, const Mask& mask) {
  double sum = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < mask.size(); ++i) {
    if (!mask[i]) continue;
    for (std::size_t c = 0; c < 3; ++c)
      sum += std::abs(int(a.rgba[i * 4 + c]) - int(b.rgba[i * 4 + c]));
    ++n;
  }
  return n ? sum / (3.0 * static_cast<double>(n)) : 0.0;
}

// Rows of the frame in which some masked pixel differs between a and b by more than
// `threshold` levels in a channel: the vertical extent of a change such as a tear's path.
inline int changed_rows(const Image& a, const Image& b, const Mask& mask, int threshold = 4) {
  int rows = 0;
  for (int y = 0; y < a.height; ++y) {
    bool changed = false;
    for (int x = 0; x < a.width && !changed; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * static_cast<std::size_t>(a.width) +
                            static_cast<std::size_t>(x);
      if (!mask[i]) continue;
      for (std::size_t c = 0; c < 3; ++c)
        changed |= std::abs(int(a.rgba[i * 4 + c]) - int(b.rgba[i * 4 + c])) > threshold;
    }
    rows += changed;
  }
  return rows;
}

// Pixels of `mask` darker than `threshold` (sum of the three sRGB bytes / 3): the pupil
// inside the iris.
inline std::size_t dark_pixels(const Image& f, const Mask& mask, int threshold = 22) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < mask.size(); ++i) {
    const std::uint8_t* p = f.rgba.data() + i * 4;
    if (mask[i] && p[0] + p[1] + p[2] < 3 * threshold) ++n;
  }
  return n;
}

// Prints a measured figure into the test log, so a failure (or a change of the renderer)
// can be read against the values the thresholds were set from.
inline void report(const std::string& what, double value) {
  std::printf("[ measured ] %s = %.6g\n", what.c_str(), value);
}

// With VAGUS_TEST_DUMP set to a directory, writes the frame there (to look at what a test
// measured); otherwise does nothing.
inline void dump(const Image& f, const std::string& name) {
  const char* dir = std::getenv("VAGUS_TEST_DUMP");
  if (!dir || !*dir) return;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  std::string error;
  write_png(std::filesystem::path(dir) / (name + ".png"), f, &error);
}

}  // namespace vagus::frames
