// Polygonising an implicit surface by surface nets (Gibson 1998): one vertex per crossed grid cell,
// one quad per crossed grid edge. Unlike marching cubes it needs no case table and gives well-shaped,
// mostly valence-4 quads; the price, a non-manifold result where a cell face has alternating signs,
// is caught by the check after it and avoided by shifting the grid.
#include <array>
#include <cmath>

#include "autodt/core/error.h"
#include "internal.h"

namespace autodt::synth::detail {
namespace {

// Newton steps along the numerical gradient onto the zero level set, each at most h/2.
void project(const ImplicitFunction& f, std::vector<Eigen::Vector3d>& vertices, double h) {
  const double eps = 1e-3 * h;
  for (auto& x : vertices)
    for (int step = 0; step < 3; ++step) {
      const double fx = f(x);
      Eigen::Vector3d g;
      for (int d = 0; d < 3; ++d) {
        Eigen::Vector3d dx = Eigen::Vector3d::Zero();
        dx[d] = eps;
        g[d] = (f(x + dx) - f(x - dx)) / (2 * eps);
      }
      if (g.squaredNorm() < 1e-12) break;
      Eigen::Vector3d move = -fx * g / g.squaredNorm();
      if (move.norm() > 0.5 * h) move *= 0.5 * h / move.norm();
      x += move;
    }
}

Mesh surface_nets(const ImplicitFunction& f, const Eigen::Vector3d& origin, const Eigen::Array3i& n, double h) {
  auto point_index = [&](int i, int j, int k) { return (static_cast<long>(k) * n.y() + j) * n.x() + i; };
  auto position = [&](int i, int j, int k) { return Eigen::Vector3d(origin + h * Eigen::Vector3d(i, j, k)); };
  std::vector<double> value(static_cast<std::size_t>(n.prod()));
  for (int k = 0; k < n.z(); ++k)
    for (int j = 0; j < n.y(); ++j)
      for (int i = 0; i < n.x(); ++i) {
        double v = f(position(i, j, k));
        if (v == 0.0) v = 1e-12;  // no grid point exactly on the surface
        value[point_index(i, j, k)] = v;
      }

  // Cells are indexed by their lowest corner; a cell's vertex is the mean of its edge crossings.
  std::vector<int> cell_vertex(value.size(), -1);
  std::vector<Eigen::Vector3d> vertices;
  static const int corner[8][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}};
  static const int edge[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {0, 2}, {1, 3}, {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
  for (int k = 0; k + 1 < n.z(); ++k)
    for (int j = 0; j + 1 < n.y(); ++j)
      for (int i = 0; i + 1 < n.x(); ++i) {
        std::array<double, 8> v;
        for (int c = 0; c < 8; ++c) v[c] = value[point_index(i + corner[c][0], j + corner[c][1], k + corner[c][2])];
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        int crossings = 0;
        for (const auto& e : edge) {
          if ((v[e[0]] < 0) == (v[e[1]] < 0)) continue;
          const double t = v[e[0]] / (v[e[0]] - v[e[1]]);
          const Eigen::Vector3d a(corner[e[0]][0], corner[e[0]][1], corner[e[0]][2]);
          const Eigen::Vector3d b(corner[e[1]][0], corner[e[1]][1], corner[e[1]][2]);
          sum += a + t * (b - a);
          ++crossings;
        }
        if (!crossings) continue;
        cell_vertex[point_index(i, j, k)] = static_cast<int>(vertices.size());
        vertices.push_back(position(i, j, k) + h * sum / crossings);
      }

  // A crossed edge from grid point p along axis a is shared by the four cells p - {0, e_b} - {0, e_c};
  // listed counter-clockwise seen from +a (a, b, c cyclic), they face +a when p is inside.
  std::vector<std::array<int, 3>> faces;
  for (int k = 1; k + 1 < n.z(); ++k)
    for (int j = 1; j + 1 < n.y(); ++j)
      for (int i = 1; i + 1 < n.x(); ++i) {
        const int p[3] = {i, j, k};
        const double v0 = value[point_index(i, j, k)];
        for (int a = 0; a < 3; ++a) {
          int q[3] = {i, j, k};
          ++q[a];
          const double v1 = value[point_index(q[0], q[1], q[2])];
          if ((v0 < 0) == (v1 < 0)) continue;
          const int b = (a + 1) % 3, c = (a + 2) % 3;
          std::array<int, 4> quad;
          static const int offsets[4][2] = {{-1, -1}, {0, -1}, {0, 0}, {-1, 0}};
          for (int m = 0; m < 4; ++m) {
            int cell[3] = {p[0], p[1], p[2]};
            cell[b] += offsets[m][0];
            cell[c] += offsets[m][1];
            quad[m] = cell_vertex[point_index(cell[0], cell[1], cell[2])];
          }
          if (v0 >= 0) std::swap(quad[1], quad[3]);
          // Split along the shorter diagonal.
          const double d02 = (vertices[quad[0]] - vertices[quad[2]]).squaredNorm();
          const double d13 = (vertices[quad[1]] - vertices[quad[3]]).squaredNorm();
          if (d02 <= d13) {
            faces.push_back({quad[0], quad[1], quad[2]});
            faces.push_back({quad[0], quad[2], quad[3]});
          } else {
            faces.push_back({quad[0], quad[1], quad[3]});
            faces.push_back({quad[1], quad[2], quad[3]});
          }
        }
      }

  // Relax towards the neighbours' mean (evens out the slivers of nearly coincident cell vertices),
  // then pull back onto the surface, a few times.
  std::vector<std::vector<int>> neighbours(vertices.size());
  for (const auto& t : faces)
    for (int e = 0; e < 3; ++e) neighbours[t[e]].push_back(t[(e + 1) % 3]);
  for (int round = 0; round < 4; ++round) {
    if (round > 0) {
      std::vector<Eigen::Vector3d> relaxed(vertices.size());
      for (std::size_t v = 0; v < vertices.size(); ++v) {
        Eigen::Vector3d mean = Eigen::Vector3d::Zero();
        for (int w : neighbours[v]) mean += vertices[w];
        relaxed[v] = neighbours[v].empty() ? vertices[v] : 0.5 * (vertices[v] + mean / neighbours[v].size());
      }
      vertices.swap(relaxed);
    }
    project(f, vertices, h);
  }

  Mesh m;
  m.V.resize(static_cast<Eigen::Index>(vertices.size()), 3);
  for (std::size_t v = 0; v < vertices.size(); ++v) m.V.row(static_cast<Eigen::Index>(v)) = vertices[v].transpose();
  m.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (std::size_t t = 0; t < faces.size(); ++t)
    m.F.row(static_cast<Eigen::Index>(t)) << faces[t][0], faces[t][1], faces[t][2];
  return m;
}

}  // namespace

Mesh polygonise(const ImplicitFunction& f, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double h,
                const std::string& what) {
  std::string problem;
  for (int attempt = 0; attempt < 8; ++attempt) {
    // Deterministic sub-cell shifts (irrational-ish fractions) so a retry samples other points.
    const Eigen::Vector3d shift = h * Eigen::Vector3d(0.37 * attempt, 0.61 * attempt, 0.23 * attempt).array().unaryExpr(
                                          [](double x) { return x - std::floor(x); }).matrix();
    const Eigen::Vector3d origin = lo - 2 * h * Eigen::Vector3d::Ones() - shift;
    const Eigen::Array3i n = (((hi - origin) / h).array().ceil() + 3).cast<int>();
    Mesh m = surface_nets(f, origin, n, h);
    problem = closed_manifold_problem(m.V, m.F);
    if (problem.empty()) return m;
  }
  throw Error("cannot polygonise " + what + " into one closed manifold surface: " + problem);
}

}  // namespace autodt::synth::detail
