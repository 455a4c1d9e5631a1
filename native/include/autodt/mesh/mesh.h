// A triangle mesh as plain arrays, and reading / writing it.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>

namespace autodt {

using MatrixX3d = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using MatrixX3i = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;

// V  #V by 3 vertex positions, in file order
// F  #F by 3 vertex indices (0-based) of triangles, counter-clockwise seen from outside
struct Mesh {
  MatrixX3d V;
  MatrixX3i F;
};

// Reads an OBJ, OFF, PLY or STL file through OpenMesh's readers.
//
// Vertex order is the file's, exactly: no vertex is merged, dropped or duplicated (an OpenMesh
// halfedge mesh would duplicate vertices around non-manifold edges, so the file is read into plain
// arrays). A polygon with k corners (c0, ..., c(k-1)) becomes the fan (c0, c(i), c(i+1)), so two files
// with the same polygon list triangulate identically. STL stores no shared vertices; OpenMesh merges
// its coincident corners.
//
// Throws autodt::Error naming the file when it is missing, unreadable, has no vertices or no faces,
// a face index out of range, a face that uses one vertex twice, a non-finite or unreadable
// coordinate, or a header claiming more vertices or faces than the file holds (checked against the
// file's size before anything grows, see native/src/mesh/file_checks.h).
Mesh read_mesh(const std::filesystem::path& path);

// Writes V and F as a Wavefront OBJ (`v x y z`, `f a b c`, 1-based) with enough digits to round-trip
// a float32 exactly. Writes a temporary file next to `path` and renames it, so a failure leaves no
// partial file. Throws autodt::Error on an I/O failure.
void write_obj(const std::filesystem::path& path, const MatrixX3d& V, const MatrixX3i& F);

}  // namespace autodt
