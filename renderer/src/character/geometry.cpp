// Geometry helpers shared by the importers.
#include <array>
#include <cmath>

#include "vagus/character_io.h"

namespace vagus {

bool fit_sphere(const glm::vec3* points, std::size_t count, glm::vec3& centre, float& radius) {
  if (count < 4 || points == nullptr) return false;
  // Algebraic fit |p|^2 = 2 c.p + k with k = r^2 - |c|^2, on points centred at their mean
  // (keeps the normal equations well conditioned for a small sphere far from the origin).
  glm::dvec3 mean(0.0);
  for (std::size_t i = 0; i < count; ++i) mean += glm::dvec3(points[i]);
  mean /= static_cast<double>(count);
  std::array<std::array<double, 5>, 4> a{};  // [A | b], 4x4 normal equations
  for (std::size_t i = 0; i < count; ++i) {
    const glm::dvec3 q = glm::dvec3(points[i]) - mean;
    const double row[4] = {2.0 * q.x, 2.0 * q.y, 2.0 * q.z, 1.0};
    const double rhs = glm::dot(q, q);
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) a[r][c] += row[r] * row[c];
      a[r][4] += row[r] * rhs;
    }
  }
  // Gaussian elimination with partial pivoting.
  for (int col = 0; col < 4; ++col) {
    int pivot = col;
    for (int r = col + 1; r < 4; ++r)
      if (std::fabs(a[r][col]) > std::fabs(a[pivot][col])) pivot = r;
    if (std::fabs(a[pivot][col]) < 1e-18) return false;
    std::swap(a[col], a[pivot]);
    for (int r = 0; r < 4; ++r) {
      if (r == col) continue;
      const double f = a[r][col] / a[col][col];
      for (int c = col; c < 5; ++c) a[r][c] -= f * a[col][c];
    }
  }
  const glm::dvec3 c(a[0][4] / a[0][0], a[1][4] / a[1][1], a[2][4] / a[2][2]);
  const double k = a[3][4] / a[3][3];
  const double r2 = k + glm::dot(c, c);
  if (!(r2 > 0.0) || !std::isfinite(r2)) return false;
  centre = glm::vec3(c + mean);
  radius = static_cast<float>(std::sqrt(r2));
  return true;
}

}  // namespace vagus
