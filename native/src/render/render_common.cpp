#include "render_common.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "autodt/core/error.h"

namespace autodt::render_detail {

ViewBasis view_basis(const OrthoCamera& camera) {
  Eigen::Vector3d back = camera.eye - camera.target;
  if (!(back.norm() > 0)) throw Error("renderer: camera eye and target coincide");
  back.normalize();
  Eigen::Vector3d up = camera.up;
  if (!(up.norm() > 0) || std::abs(back.dot(up.normalized())) > 1.0 - 1e-9) {
    // The view direction is parallel to `up`: take the world axis least aligned with it.
    const Eigen::Vector3d a = back.cwiseAbs();
    int axis = 0;
    if (a.y() < a(axis)) axis = 1;
    if (a.z() < a(axis)) axis = 2;
    up = Eigen::Vector3d::Unit(axis);
  }
  ViewBasis b;
  b.back = back;
  b.right = up.cross(back).normalized();
  b.up = back.cross(b.right);
  return b;
}

void check_mesh(const MatrixX3d& V, const MatrixX3i& F) {
  if (F.size() > 0 && (F.minCoeff() < 0 || F.maxCoeff() >= V.rows()))
    throw Error("renderer: a face index lies outside the " + std::to_string(V.rows()) + " vertices");
}

SurfaceBoundary surface_boundary(const std::vector<std::uint32_t>& index) {
  const std::size_t ne = index.size();
  std::vector<std::uint64_t> edges(ne);
  for (std::size_t e = 0; e < ne; ++e)
    edges[e] = static_cast<std::uint64_t>(index[e]) << 32 | index[e % 3 == 2 ? e - 2 : e + 1];
  std::sort(edges.begin(), edges.end());
  SurfaceBoundary s;
  s.oriented = std::adjacent_find(edges.begin(), edges.end()) == edges.end();
  if (!s.oriented) return s;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> boundary;
  for (const std::uint64_t e : edges)
    if (!std::binary_search(edges.begin(), edges.end(), (e << 32) | (e >> 32)))
      boundary.push_back({static_cast<std::uint32_t>(e >> 32), static_cast<std::uint32_t>(e & 0xffffffffu)});
  // Chain into loops (sorted by start vertex; every boundary vertex has as many boundary edges
  // leaving as arriving, so following unused leaving edges closes each loop).
  std::vector<std::uint8_t> used(boundary.size(), 0);
  auto leaving = [&](std::uint32_t v) {
    std::size_t i = static_cast<std::size_t>(
        std::lower_bound(boundary.begin(), boundary.end(), std::make_pair(v, std::uint32_t{0})) - boundary.begin());
    while (i < boundary.size() && boundary[i].first == v && used[i]) ++i;
    return i < boundary.size() && boundary[i].first == v ? i : boundary.size();
  };
  for (std::size_t start = 0; start < boundary.size(); ++start) {
    if (used[start]) continue;
    s.loops.emplace_back();
    for (std::size_t e = start; e < boundary.size(); e = leaving(boundary[e].second)) {
      used[e] = 1;
      s.loops.back().push_back(boundary[e].first);
    }
  }
  return s;
}

}  // namespace autodt::render_detail
