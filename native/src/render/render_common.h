// Pieces shared by the renderer's backends (internal to autodt_render).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "autodt/render/renderer.h"

namespace autodt::render_detail {

// The camera's orthonormal frame (see renderer.h): right = normalize(up x back), back = normalize(eye -
// target), up re-orthogonalised; `up` is replaced by the world axis least aligned with the view
// direction when the two are parallel. Throws autodt::Error when eye and target coincide.
struct ViewBasis {
  Eigen::Vector3d right, up, back;
};
ViewBasis view_basis(const OrthoCamera& camera);

// Throws autodt::Error for a face index outside [0, #V).
void check_mesh(const MatrixX3d& V, const MatrixX3i& F);

// What the silhouette backends need to know to skip back faces (see both backends): `oriented` when
// every directed edge of the triangles `index` (3 per face) appears at most once, so the faces form
// an oriented surface; `loops` its boundary (the directed edges without a reverse) as closed vertex
// loops. Over any point, (front faces) - (back faces) covering it is the winding number of the
// projected boundary around it, which is 0 outside the loops' boxes: there a back face always has
// a front face over it. Loops are left empty when the surface is not oriented.
struct SurfaceBoundary {
  bool oriented = false;
  std::vector<std::vector<std::uint32_t>> loops;
};
SurfaceBoundary surface_boundary(const std::vector<std::uint32_t>& index);

}  // namespace autodt::render_detail
