// Topological and geometric facts about a mesh that autodt accepts but reports.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "autodt/mesh/mesh.h"

namespace autodt {

struct MeshReport {
  int vertices = 0;
  int faces = 0;
  int edges = 0;
  int components = 0;            // connected components of the vertices used by faces
  int unreferenced_vertices = 0; // vertices no face uses
  int boundary_edges = 0;        // edges with one face
  int nonmanifold_edges = 0;     // edges with three or more faces
  int degenerate_faces = 0;      // zero area (or repeated index)
  Eigen::Vector3d bbox_min = Eigen::Vector3d::Zero();
  Eigen::Vector3d bbox_max = Eigen::Vector3d::Zero();
  double bbox_diagonal() const { return (bbox_max - bbox_min).norm(); }
};

// Computes the report of V (#V by 3) and F (#F by 3, 0-based). Throws autodt::Error when a face
// refers to a vertex outside 0..#V-1.
MeshReport mesh_report(const MatrixX3d& V, const MatrixX3i& F);

}  // namespace autodt
