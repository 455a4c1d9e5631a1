// Where each vertex of one character's rest mesh lies on another character's, from the two meshes
// alone (no landmarks, no correspondences given).
//
// Both rest meshes are normalised as the light field distance normalises them (bounding-box centre at
// the origin, largest side 1), so the characters must share an up axis and a facing, as the
// generated pairs and the real sets here do. Each vertex of the mesh mapped is then paired with the
// vertex of the other mesh nearest to it in position and unit normal together:
//   |p_a - p_b|^2 + normal_weight^2 |n_a - n_b|^2,
// the normal term keeping a paw's inside off the other leg's outside and the belly off the back. The
// map is good where the two characters have similar build (a cat and a lion); across very different
// builds (legs half as long) it pairs the wrong parts, which is why the transfer built on it is only
// chosen where a check without ground truth says it fits (direct_transfer.h).
#pragma once

#include <Eigen/Core>

#include "autodt/acap/acap.h"
#include "autodt/mesh/mesh.h"

namespace autodt {

struct SurfaceMapOptions {
  // Weight of the unit normals against the normalised positions (0: positions only). 0.15 was the
  // best of 0, 0.05, 0.1, 0.15, 0.2, 0.4 for transfer between cat-poses and lion-poses.
  double normal_weight = 0.15;
};

// For every vertex of (from, from_F), the index of its partner vertex in (onto, onto_F): #from by 1.
// Brute force over all pairs in blocks (#from x #onto distance evaluations; 12k x 12k takes well
// under a second). Throws autodt::Error when either mesh has no vertices, a face refers to a vertex
// outside its mesh, a coordinate is not finite, or a mesh has no extent.
Eigen::VectorXi map_rest_surfaces(const MatrixX3d& from, const MatrixX3i& from_F, const MatrixX3d& onto,
                                  const MatrixX3i& onto_F, const SurfaceMapOptions& options = {});

// Per-vertex features of the `onto` mesh carried to the `from` mesh by a map of map_rest_surfaces:
// row v of the result is row map(v) of onto_features (#onto by 9); returns #from by 9. Throws
// autodt::Error when the map refers to a row onto_features does not have.
AcapFeatures pull_features(const Eigen::VectorXi& map, const AcapFeatures& onto_features);

}  // namespace autodt
