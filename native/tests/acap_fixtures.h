// Meshes built in the ACAP tests: a closed twisted bar and a sheet of obtuse triangles.
#pragma once

#include <cmath>

#include <Eigen/Geometry>

#include "autodt/mesh/mesh.h"

namespace autodt::test {

// A closed cylinder along x (length `length`, radius `radius`), `around` vertices per ring and
// `rings` rings, capped by one centre vertex at each end.
inline Mesh capped_bar(int around, int rings, double length, double radius) {
  Mesh m;
  const int nv = around * rings + 2;
  m.V.resize(nv, 3);
  for (int r = 0; r < rings; ++r)
    for (int a = 0; a < around; ++a) {
      const double angle = 2.0 * M_PI * a / around;
      m.V.row(r * around + a) << length * r / (rings - 1), radius * std::cos(angle), radius * std::sin(angle);
    }
  const int first = around * rings, last = first + 1;
  m.V.row(first) << 0, 0, 0;
  m.V.row(last) << length, 0, 0;
  std::vector<Eigen::Vector3i> f;
  for (int r = 0; r + 1 < rings; ++r)
    for (int a = 0; a < around; ++a) {
      const int i = r * around + a, j = r * around + (a + 1) % around;
      f.emplace_back(i, i + around, j);
      f.emplace_back(j, i + around, j + around);
    }
  for (int a = 0; a < around; ++a) {
    f.emplace_back(first, a, (a + 1) % around);
    const int base = (rings - 1) * around;
    f.emplace_back(last, base + (a + 1) % around, base + a);
  }
  m.F.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (std::size_t k = 0; k < f.size(); ++k) m.F.row(static_cast<Eigen::Index>(k)) = f[k].transpose();
  return m;
}

// Twists V about the x axis by `total` radians spread linearly over x in [0, length].
inline MatrixX3d twist(const MatrixX3d& V, double total, double length) {
  MatrixX3d out = V;
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    const double a = total * V(i, 0) / length;
    out(i, 1) = std::cos(a) * V(i, 1) - std::sin(a) * V(i, 2);
    out(i, 2) = std::sin(a) * V(i, 1) + std::cos(a) * V(i, 2);
  }
  return out;
}

// A w x h sheet whose odd rows are shifted by half a cell and whose rows are `row_height` apart:
// with a small row height every triangle has an angle far above 90 degrees.
inline Mesh obtuse_sheet(int w, int h, double row_height) {
  Mesh m;
  m.V.resize(w * h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) m.V.row(y * w + x) << x + 0.5 * (y % 2), y * row_height, 0.0;
  std::vector<Eigen::Vector3i> f;
  for (int y = 0; y + 1 < h; ++y)
    for (int x = 0; x + 1 < w; ++x) {
      const int a = y * w + x, b = a + 1, c = a + w, d = c + 1;
      if (y % 2 == 0) {
        f.emplace_back(a, b, c);
        f.emplace_back(b, d, c);
      } else {
        f.emplace_back(a, d, c);
        f.emplace_back(a, b, d);
      }
    }
  m.F.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (std::size_t k = 0; k < f.size(); ++k) m.F.row(static_cast<Eigen::Index>(k)) = f[k].transpose();
  return m;
}

}  // namespace autodt::test
