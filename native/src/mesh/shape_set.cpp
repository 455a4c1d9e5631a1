#include "autodt/mesh/shape_set.h"

#include <array>

#include <algorithm>
#include <chrono>
#include <cctype>

#include "autodt/core/error.h"
#include "autodt/io/staged_output.h"
#include "autodt/mesh/part_ties.h"

namespace fs = std::filesystem;

namespace autodt {
namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

std::string describe(const ShapeSet& set, int i) {
  if (i < static_cast<int>(set.paths.size()) && !set.paths[i].empty()) return set.paths[i].string();
  return "shape " + set.names.at(i);
}

// Checks shape i against shape 0 and says precisely what differs: first whether its faces make
// another number of parts (separate pieces: a set whose files disagree in their part structure).
void check_same_connectivity(const ShapeSet& set, int i, const MatrixX3i& Fi) {
  const std::string first = describe(set, 0);
  if (set.shapes[i].rows() == set.shapes[0].rows() && Fi.rows() == set.F.rows() && Fi == set.F) return;
  // The same triangles listed in another order (an exporter's choice): the vertices alone carry the
  // shape, so the set keeps the first shape's list.
  if (set.shapes[i].rows() == set.shapes[0].rows() && same_triangles(Fi, set.F)) return;
  const int parts_i = mesh_parts(Fi, static_cast<int>(set.shapes[i].rows())).maxCoeff() + 1;
  const int parts_0 = mesh_parts(set.F, static_cast<int>(set.shapes[0].rows())).maxCoeff() + 1;
  if (parts_i != parts_0)
    throw Error(describe(set, i) + " is made of " + std::to_string(parts_i) + (parts_i == 1 ? " part" : " parts") +
                " (pieces joined by faces) but " + first + " of " + std::to_string(parts_0) +
                ": every shape of a set needs the same parts, vertices and faces");
  if (set.shapes[i].rows() != set.shapes[0].rows())
    throw Error(describe(set, i) + " has " + std::to_string(set.shapes[i].rows()) + " vertices but " +
                first + " has " + std::to_string(set.shapes[0].rows()) +
                ": every shape of a set needs the same vertices and faces");
  if (Fi.rows() != set.F.rows())
    throw Error(describe(set, i) + " has " + std::to_string(Fi.rows()) + " triangles but " + first +
                " has " + std::to_string(set.F.rows()) + ": every shape of a set needs the same faces");
  for (Eigen::Index f = 0; f < Fi.rows(); ++f) {
    if (Fi.row(f) != set.F.row(f))
      throw Error(describe(set, i) + ": triangle " + std::to_string(f + 1) + " is (" +
                  std::to_string(Fi(f, 0) + 1) + " " + std::to_string(Fi(f, 1) + 1) + " " +
                  std::to_string(Fi(f, 2) + 1) + ") but in " + first + " it is (" +
                  std::to_string(set.F(f, 0) + 1) + " " + std::to_string(set.F(f, 1) + 1) + " " +
                  std::to_string(set.F(f, 2) + 1) + "): every shape of a set needs the same faces (in any order)");
  }
}

void check_finite(const ShapeSet& set, int i) {
  if (!set.shapes[i].allFinite())
    throw Error(describe(set, i) + " has a non-finite coordinate (NaN or infinity)");
}

void check_size(const ShapeSet& set, const std::string& where, const ShapeSetOptions& options) {
  if (set.size() < options.min_shapes)
    throw Error(where + " has " + std::to_string(set.size()) + " shape" + (set.size() == 1 ? "" : "s") +
                "; a shape set needs at least " + std::to_string(options.min_shapes));
}

}  // namespace

bool same_triangles(const MatrixX3i& a, const MatrixX3i& b) {
  if (a.rows() != b.rows()) return false;
  // Each triangle from its smallest corner, orientation kept; then both lists sorted.
  const auto canonical = [](const MatrixX3i& F) {
    std::vector<std::array<int, 3>> out(static_cast<std::size_t>(F.rows()));
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
      const int first = F(f, 0) <= F(f, 1) && F(f, 0) <= F(f, 2) ? 0 : F(f, 1) <= F(f, 2) ? 1 : 2;
      out[static_cast<std::size_t>(f)] = {F(f, first), F(f, (first + 1) % 3), F(f, (first + 2) % 3)};
    }
    std::sort(out.begin(), out.end());
    return out;
  };
  return canonical(a) == canonical(b);
}

bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    const bool da = std::isdigit(static_cast<unsigned char>(a[i]));
    const bool db = std::isdigit(static_cast<unsigned char>(b[j]));
    if (da && db) {
      std::size_t ei = i, ej = j;
      while (ei < a.size() && std::isdigit(static_cast<unsigned char>(a[ei]))) ++ei;
      while (ej < b.size() && std::isdigit(static_cast<unsigned char>(b[ej]))) ++ej;
      std::size_t si = i, sj = j;
      while (si + 1 < ei && a[si] == '0') ++si;
      while (sj + 1 < ej && b[sj] == '0') ++sj;
      if (ei - si != ej - sj) return ei - si < ej - sj;
      const int c = a.compare(si, ei - si, b, sj, ej - sj);
      if (c != 0) return c < 0;
      if (ei - i != ej - j) return ei - i < ej - j;  // fewer leading zeros first
      i = ei;
      j = ej;
    } else {
      if (a[i] != b[j]) return static_cast<unsigned char>(a[i]) < static_cast<unsigned char>(b[j]);
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

bool is_mesh_file(const fs::path& path) {
  const std::string ext = lower(path.extension().string());
  return ext == ".obj" || ext == ".off" || ext == ".ply" || ext == ".stl";
}

ShapeSet load_shape_set(const fs::path& folder_or_file, const ShapeSetOptions& options, const ProgressCallback& progress,
                        const CancelToken* cancel) {
  std::error_code ec;
  if (!fs::exists(folder_or_file, ec))
    throw Error("cannot read shape set " + folder_or_file.string() + ": no such file or folder");
  std::vector<fs::path> files;
  if (fs::is_directory(folder_or_file, ec)) {
    for (const auto& entry : fs::directory_iterator(folder_or_file)) {
      if (!is_mesh_file(entry.path())) continue;
      // A mesh file that cannot be read (a dangling link, a folder named like a mesh) is an error,
      // not a shape silently left out of the set.
      if (entry.is_symlink(ec) && !fs::exists(entry.path(), ec))
        throw Error("shape set " + folder_or_file.string() + ": " + entry.path().string() +
                    " is a link to a missing file");
      if (!entry.is_regular_file(ec))
        throw Error("shape set " + folder_or_file.string() + ": " + entry.path().string() +
                    " is not a regular file");
      files.push_back(entry.path());
    }
    if (files.empty())
      throw Error("shape set " + folder_or_file.string() + " has no mesh files (.obj .off .ply .stl)");
    std::sort(files.begin(), files.end(), [](const fs::path& x, const fs::path& y) {
      return natural_less(x.filename().string(), y.filename().string());
    });
  } else {
    files.push_back(folder_or_file);
  }
  ShapeSet set = load_shape_set(files, ShapeSetOptions{0}, progress, cancel);
  check_size(set, "shape set " + folder_or_file.string(), options);
  return set;
}

ShapeSet load_shape_set(const std::vector<fs::path>& files, const ShapeSetOptions& options,
                        const ProgressCallback& progress, const CancelToken* cancel) {
  ShapeSet set;
  if (files.empty()) throw Error("shape set is empty: no mesh files given");
  // Said from 0.2 s on: a set read at once says nothing, so an error in it stays one line.
  const auto started = std::chrono::steady_clock::now();
  double reported = 0;
  for (const auto& file : files) {
    if (cancel) cancel->throw_if_cancelled();
    Mesh mesh = read_mesh(file);
    set.names.push_back(file.filename().string());
    set.paths.push_back(file);
    set.shapes.push_back(std::move(mesh.V));
    const int i = set.size() - 1;
    if (i == 0)
      set.F = std::move(mesh.F);
    else
      check_same_connectivity(set, i, mesh.F);
    if (!progress) continue;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    const bool last = set.size() == static_cast<int>(files.size());
    if (elapsed - reported < 0.2 && !(last && reported > 0)) continue;
    reported = elapsed;
    ProgressEvent e;
    e.stage = "reading";
    e.iteration = set.size();
    e.total = static_cast<long>(files.size());
    e.elapsed_s = elapsed;
    e.eta_s = elapsed / set.size() * static_cast<double>(e.total - e.iteration);
    progress(e);
  }
  check_size(set, "shape set " + files.front().parent_path().string(), options);
  return set;
}

ShapeSet make_shape_set(std::vector<MatrixX3d> shapes, MatrixX3i F, std::vector<std::string> names,
                        const ShapeSetOptions& options) {
  ShapeSet set;
  if (shapes.empty()) throw Error("shape set is empty: no shapes given");
  if (!names.empty() && names.size() != shapes.size())
    throw Error("shape set has " + std::to_string(shapes.size()) + " shapes but " +
                std::to_string(names.size()) + " names");
  if (names.empty())
    for (std::size_t i = 0; i < shapes.size(); ++i) names.push_back(std::to_string(i));
  set.names = std::move(names);
  set.shapes = std::move(shapes);
  set.F = std::move(F);
  if (set.F.rows() == 0) throw Error("shape set has no faces");
  const int nv = set.vertex_count();
  if (nv == 0) throw Error("shape set has no vertices");
  if (set.F.minCoeff() < 0 || set.F.maxCoeff() >= nv)
    throw Error("shape set: a face refers to a vertex outside 0.." + std::to_string(nv - 1));
  for (int i = 0; i < set.size(); ++i) {
    if (set.shapes[i].rows() != nv)
      throw Error("shape " + set.names[i] + " has " + std::to_string(set.shapes[i].rows()) +
                  " vertices but shape " + set.names[0] + " has " + std::to_string(nv) +
                  ": every shape of a set needs the same vertices and faces");
    check_finite(set, i);
  }
  check_size(set, "shape set", options);
  return set;
}

bool is_plain_file_name(const std::string& name) {
  return !name.empty() && name != "." && name != ".." && name.find('/') == std::string::npos &&
         name.find('\\') == std::string::npos && name.find('\0') == std::string::npos;
}

void save_shape_set(const ShapeSet& set, const fs::path& folder) {
  std::vector<std::string> files;
  for (const auto& name : set.names) {
    if (!is_plain_file_name(name))
      throw UsageError("cannot save the shape set into " + folder.string() + ": shape name '" + name +
                       "' is not a plain file name (no folders, '.' or '..')");
    files.push_back(lower(fs::path(name).extension().string()) == ".obj" ? name : name + ".obj");
    for (std::size_t k = 0; k + 1 < files.size(); ++k)
      if (files[k] == files.back())
        throw UsageError("cannot save the shape set into " + folder.string() + ": two shapes are named " + files.back());
  }
  StagedDirectory staged(folder);
  for (int i = 0; i < set.size(); ++i) write_obj(staged.file(files[i]), set.shapes[i], set.F);
  staged.commit();
}

int resolve_rest_index(const ShapeSet& set, const std::string& index_or_file) {
  if (!index_or_file.empty() &&
      std::all_of(index_or_file.begin(), index_or_file.end(), [](unsigned char c) { return std::isdigit(c); })) {
    const long index = std::stol(index_or_file);
    if (index >= set.size())
      throw UsageError("rest index " + index_or_file + " is out of range: the set has " +
                       std::to_string(set.size()) + " shapes");
    return static_cast<int>(index);
  }
  const std::string name = fs::path(index_or_file).filename().string();
  for (int i = 0; i < set.size(); ++i)
    if (set.names[i] == name) return i;
  throw UsageError("rest shape " + index_or_file + " is not a member of the set");
}

}  // namespace autodt
