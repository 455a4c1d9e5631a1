#include "autodt/mesh/mesh_report.h"

#include <algorithm>
#include <numeric>
#include <unordered_map>
#include <string>
#include <vector>

#include "autodt/core/error.h"

namespace autodt {
namespace {

int find_root(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

}  // namespace

MeshReport mesh_report(const MatrixX3d& V, const MatrixX3i& F) {
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      if (F(f, k) < 0 || F(f, k) >= V.rows())
        throw Error("mesh report: face " + std::to_string(f) + " refers to vertex " + std::to_string(F(f, k)) +
                    ", outside 0.." + std::to_string(V.rows() - 1));
  MeshReport r;
  r.vertices = static_cast<int>(V.rows());
  r.faces = static_cast<int>(F.rows());
  if (V.rows() > 0) {
    r.bbox_min = V.colwise().minCoeff().transpose();
    r.bbox_max = V.colwise().maxCoeff().transpose();
  }
  std::unordered_map<long long, int> edge_faces;
  edge_faces.reserve(static_cast<std::size_t>(F.rows()) * 3);
  std::vector<int> parent(V.rows());
  std::iota(parent.begin(), parent.end(), 0);
  std::vector<char> used(V.rows(), 0);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const int a = F(f, 0), b = F(f, 1), c = F(f, 2);
    const double area = (V.row(b) - V.row(a)).cross(V.row(c) - V.row(a)).norm();
    if (a == b || b == c || a == c || area == 0.0) ++r.degenerate_faces;
    for (int k = 0; k < 3; ++k) {
      const int i = F(f, k), j = F(f, (k + 1) % 3);
      used[i] = 1;
      if (i == j) continue;
      const long long key = static_cast<long long>(std::min(i, j)) * V.rows() + std::max(i, j);
      ++edge_faces[key];
      parent[find_root(parent, i)] = find_root(parent, j);
    }
  }
  r.edges = static_cast<int>(edge_faces.size());
  for (const auto& [key, count] : edge_faces) {
    if (count == 1) ++r.boundary_edges;
    if (count >= 3) ++r.nonmanifold_edges;
  }
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    if (!used[i])
      ++r.unreferenced_vertices;
    else if (find_root(parent, static_cast<int>(i)) == i)
      ++r.components;
  }
  return r;
}

}  // namespace autodt
