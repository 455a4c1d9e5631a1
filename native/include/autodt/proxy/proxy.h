// Training on a proxy, transferring at full resolution (issue 15).
//
// A production character has 20k-200k vertices; the networks' cost and memory grow with the vertex
// count. Each set is therefore simplified once, on its rest shape, to a proxy of a few thousand
// vertices, and a map ties every full-resolution vertex to the proxy surface. The networks see only
// proxy shapes; a shape decoded on the proxy comes back to the full mesh through its ACAP features:
// the proxy's per-vertex rotation logs and stretches are interpolated onto the full mesh and the full
// mesh's own ACAP reconstruction (autodt/acap/acap.h) rebuilds the positions, so the full mesh's
// detail rides on the deformation instead of being smoothed away by interpolating positions.
//
// The simplifier is OpenMesh's Decimater (quadric error, Garland & Heckbert 1997, with the
// Decimater's link-condition checks, so a closed manifold stays closed and its genus is kept; normal
// flips and needle triangles are refused). Its halfedge collapses move no vertex: the proxy's
// vertices are a subset of the full mesh's, so a full shape gives its proxy shape by picking rows.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "autodt/acap/acap.h"
#include "autodt/mesh/mesh.h"
#include "autodt/mesh/shape_set.h"

namespace autodt {

struct ProxyOptions {
  // Vertices of the proxy. A mesh with at most this many vertices is its own proxy; 0 turns
  // proxies off (every mesh is its own). The Decimater may stop a little above it where no legal
  // collapse is left (tiny closed components, a fine boundary).
  int vertices = 6000;
};

// A proxy of one rest mesh and the map from the full mesh onto it.
//   kept     #P      index in the full mesh of each proxy vertex, increasing
//   F        #PF by 3  the proxy's triangles (indices into kept), oriented as the full mesh's
//   corners  #V by 3   per full vertex, the proxy vertices (indices into kept) of the proxy
//                      triangle nearest to it, found among the triangles around the proxy vertex the
//                      decimation merged it into
//   weights  #V by 3   the barycentric coordinates of the vertex's nearest point on that triangle
//                      (>= 0, summing to 1); a full vertex that is a proxy vertex maps to itself:
//                      corners (k, k, k), weights (1, 0, 0)
struct Proxy {
  int full_vertices = 0;
  Eigen::VectorXi kept;
  MatrixX3i F;
  MatrixX3i corners;
  MatrixX3d weights;

  int vertex_count() const { return static_cast<int>(kept.size()); }
  // True when the proxy is the full mesh itself (every vertex kept, the map the identity).
  bool is_identity() const { return vertex_count() == full_vertices; }
};

// The proxy of the rest mesh (rest, F): the identity proxy when rest has at most options.vertices
// vertices or options.vertices is 0, otherwise the Decimater's simplification to options.vertices
// vertices and the map above (computed once; it depends only on the rest shape).
// Throws autodt::UsageError when options.vertices is negative or between 1 and 3, and autodt::Error
// when F refers to vertices outside rest, rest has non-finite coordinates, or the mesh is not a
// manifold the simplifier can hold (an edge of three or more triangles, a vertex whose triangles do
// not form one fan), naming the first such triangle.
Proxy make_proxy(const MatrixX3d& rest, const MatrixX3i& F, const ProxyOptions& options = {});

// The identity proxy of a mesh with `vertices` vertices and faces F.
Proxy identity_proxy(int vertices, const MatrixX3i& F);

// The proxy's vertex positions in one shape of the full mesh: #P by 3, the rows `kept` of
// full_shape. Throws autodt::Error when full_shape has another vertex count than the proxy's mesh.
MatrixX3d proxy_shape(const Proxy& proxy, const MatrixX3d& full_shape);

// A whole set carried to the proxy: the same names and paths, faces proxy.F, every shape through
// proxy_shape. Throws autodt::Error when the set's vertex count is not the proxy's full mesh's.
ShapeSet proxy_shape_set(const Proxy& proxy, const ShapeSet& full);

// Per-vertex ACAP features of a proxy shape carried onto the full mesh: each full vertex gets the
// barycentric blend of its proxy triangle's corner features (rotation logs and stretches alike; the
// rotation representatives of neighbouring vertices are consistent, see acap.h, so their blend is a
// rotation between theirs). proxy_features #P by 9, returns #V by 9. Throws autodt::Error on a
// wrong row count.
AcapFeatures full_features(const Proxy& proxy, const AcapFeatures& proxy_features);

// A full-resolution shape from the features of a proxy shape: full_features, then `full`'s
// reconstruction (an AcapReconstructor of the full rest mesh), its centroid at `centroid` (or the
// rest centroid when null). Throws autodt::Error when `full` has another vertex count than the proxy's
// full mesh, and the errors above.
MatrixX3d reconstruct_full(const Proxy& proxy, const AcapReconstructor& full, const AcapFeatures& proxy_features,
                           const Eigen::RowVector3d* centroid = nullptr);

// Files of a proxy beside a model (PREFIX is e.g. "target"):
//   PREFIX_proxy.obj           the proxy's rest mesh (rows `kept` of the full rest, faces F), for
//                              people and tools to look at
//   PREFIX_proxy_vertices.npy  float32 [#P]: kept (exact: indices below 2^24)
//   PREFIX_proxy_map.npy       float32 [#V, 6]: corners, then weights, per full vertex
// Each file is written beside its place and renamed. Throws autodt::Error on an I/O failure.
void write_proxy_files(const std::filesystem::path& dir, const std::string& prefix, const Proxy& proxy,
                       const MatrixX3d& full_rest);

// Reads what write_proxy_files wrote, for a full mesh of `full_vertices` vertices. Throws
// autodt::Error naming the file when one is missing or unreadable, or when they disagree with each
// other or with full_vertices (an index out of range, a kept vertex that does not map to itself,
// weights that are negative or do not sum to 1).
Proxy read_proxy_files(const std::filesystem::path& dir, const std::string& prefix, int full_vertices);

// The names of those three files for PREFIX, in the order above.
std::vector<std::string> proxy_file_names(const std::string& prefix);

// True when all three proxy files of PREFIX are in dir.
bool has_proxy_files(const std::filesystem::path& dir, const std::string& prefix);

}  // namespace autodt
