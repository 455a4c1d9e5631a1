// A shape set: N meshes with one connectivity, the input of every autodt method.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "autodt/core/cancel.h"
#include "autodt/mesh/mesh.h"

namespace autodt {

// names   N file names (without folder), in set order
// paths   N source paths (empty for sets made in memory)
// F       #F by 3 faces shared by every shape
// shapes  N vertex arrays, each #V by 3
struct ShapeSet {
  std::vector<std::string> names;
  std::vector<std::filesystem::path> paths;
  MatrixX3i F;
  std::vector<MatrixX3d> shapes;

  int size() const { return static_cast<int>(shapes.size()); }
  int vertex_count() const { return shapes.empty() ? 0 : static_cast<int>(shapes.front().rows()); }
  Mesh mesh(int i) const { return Mesh{shapes.at(i), F}; }
};

struct ShapeSetOptions {
  // A set of one shape has no deformation to learn; commands that only read meshes allow it.
  int min_shapes = 2;
};

// True when `a` and `b` list the same oriented triangles, in any order and each from any of its
// corners ((1 2 3) is (2 3 1), not (1 3 2)): over the same vertices they describe the same surface,
// so a set whose files list their faces differently is still one connectivity (issue 25).
bool same_triangles(const MatrixX3i& a, const MatrixX3i& b);

// True when `a` sorts before `b` in natural order: runs of digits compare as numbers, so "2.obj"
// comes before "10.obj"; otherwise byte order.
bool natural_less(const std::string& a, const std::string& b);

// Extensions read_mesh understands: .obj .off .ply .stl (case-insensitive).
bool is_mesh_file(const std::filesystem::path& path);

// Loads a set from a folder (every mesh file in it, natural order) or from one mesh file.
// Throws autodt::Error naming the file for: a missing path, an empty folder, an entry with a mesh
// extension that is not a readable file (a dangling link, a folder), any error of
// read_mesh, a vertex count or face list that differs from the first shape (saying how many parts,
// pieces joined by faces, each is made of when those differ, else which count or which face; faces
// that are the same triangles in another order are the same, see same_triangles), or
// fewer than options.min_shapes shapes.
// progress gets stage "reading", the files read of the set's, every 0.2 s from 0.2 s on and at the end
// (a set read sooner says nothing); cancel is polled between files (throws autodt::Cancelled): two
// sets of 2000 small shapes took 17 s.
ShapeSet load_shape_set(const std::filesystem::path& folder_or_file,
                        const ShapeSetOptions& options = {}, const ProgressCallback& progress = {},
                        const CancelToken* cancel = nullptr);

// Loads a set from an explicit list of mesh files, in the given order, with the checks, progress and
// cancellation above.
ShapeSet load_shape_set(const std::vector<std::filesystem::path>& files,
                        const ShapeSetOptions& options = {}, const ProgressCallback& progress = {},
                        const CancelToken* cancel = nullptr);

// Builds a set from arrays made in memory (the Python module, generators), with the same checks.
// `names` may be empty: names become "0", "1", ...
ShapeSet make_shape_set(std::vector<MatrixX3d> shapes, MatrixX3i F,
                        std::vector<std::string> names = {},
                        const ShapeSetOptions& options = {});

// True when `name` is a file name without a folder: not empty, ".", "..", and no '/', '\\' or NUL.
bool is_plain_file_name(const std::string& name);

// Writes every shape as NAME.obj (NAME as it is when it ends in .obj) into `folder`, created if
// needed; files of other names there are kept. The files are staged and moved in together, so a
// failure leaves none of them. Throws autodt::UsageError when a name is not a plain file name (a
// set made in memory may carry any names) or two names give one file, autodt::Error on I/O failure.
void save_shape_set(const ShapeSet& set, const std::filesystem::path& folder);

// Resolves a rest-shape choice: an integer index into the set, or a file name (or path) of one of its
// members. Throws autodt::UsageError when it names no member.
int resolve_rest_index(const ShapeSet& set, const std::string& index_or_file);

}  // namespace autodt
