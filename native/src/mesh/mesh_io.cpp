#include <OpenMesh/Core/IO/IOManager.hh>
#include <OpenMesh/Core/IO/importer/BaseImporter.hh>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <vector>

#include "autodt/core/error.h"
#include "autodt/io/file_bytes.h"
#include "autodt/core/memory.h"
#include "autodt/io/staged_output.h"
#include "autodt/mesh/mesh.h"
#include "file_checks.h"

namespace fs = std::filesystem;

namespace autodt {
namespace {

using namespace OpenMesh;

// Collects vertices and polygons exactly as the file lists them; no halfedge structure, so nothing
// is merged or duplicated. Attributes we do not use are ignored.
//
// A reader trusts the counts in a file's header and loops that many times even past the end of the
// file, so the importer refuses more vertices or faces than the file's size can hold (every vertex
// takes at least 3 bytes and every face at least 3 in any of the formats), before memory grows.
class ArrayImporter : public IO::BaseImporter {
public:
  struct TooMany {};  // thrown out of OpenMesh's reader, caught by read_mesh
  std::vector<Vec3d> points;
  std::vector<std::vector<int>> polygons;
  std::uintmax_t max_vertices = 0, max_faces = 0;

  VertexHandle add_vertex(const Vec3f& p) override { return add_vertex(Vec3d(p)); }
  VertexHandle add_vertex(const Vec3d& p) override {
    if (points.size() >= max_vertices) throw TooMany{};
    points.push_back(p);
    return VertexHandle(static_cast<int>(points.size()) - 1);
  }
  VertexHandle add_vertex() override { return add_vertex(Vec3d(0, 0, 0)); }
  HalfedgeHandle add_edge(VertexHandle, VertexHandle) override { return HalfedgeHandle(); }
  FaceHandle add_face(const VHandles& indices) override {
    if (polygons.size() >= max_faces) throw TooMany{};
    std::vector<int> polygon;
    polygon.reserve(indices.size());
    for (const auto& vh : indices) polygon.push_back(vh.idx());
    polygons.push_back(std::move(polygon));
    return FaceHandle(static_cast<int>(polygons.size()) - 1);
  }
  FaceHandle add_face(HalfedgeHandle) override { return FaceHandle(); }
  void add_face_texcoords(FaceHandle, VertexHandle, const std::vector<Vec2f>&) override {}
  void add_face_texcoords(FaceHandle, VertexHandle, const std::vector<Vec3f>&) override {}
  void set_face_texindex(FaceHandle, int) override {}
  void set_point(VertexHandle vh, const Vec3f& p) override {
    if (vh.idx() >= 0 && vh.idx() < static_cast<int>(points.size())) points[vh.idx()] = Vec3d(p);
  }
  void set_halfedge(VertexHandle, HalfedgeHandle) override {}
  void set_normal(VertexHandle, const Vec3f&) override {}
  void set_normal(VertexHandle, const Vec3d&) override {}
  void set_color(VertexHandle, const Vec3uc&) override {}
  void set_color(VertexHandle, const Vec4uc&) override {}
  void set_color(VertexHandle, const Vec3f&) override {}
  void set_color(VertexHandle, const Vec4f&) override {}
  void set_texcoord(VertexHandle, const Vec2f&) override {}
  void set_status(VertexHandle, const Attributes::StatusInfo&) override {}
  void set_next(HalfedgeHandle, HalfedgeHandle) override {}
  void set_face(HalfedgeHandle, FaceHandle) override {}
  void request_face_texcoords2D() override {}
  void set_texcoord(HalfedgeHandle, const Vec2f&) override {}
  void set_texcoord(VertexHandle, const Vec3f&) override {}
  void set_texcoord(HalfedgeHandle, const Vec3f&) override {}
  void set_status(HalfedgeHandle, const Attributes::StatusInfo&) override {}
  void set_color(EdgeHandle, const Vec3uc&) override {}
  void set_color(EdgeHandle, const Vec4uc&) override {}
  void set_color(EdgeHandle, const Vec3f&) override {}
  void set_color(EdgeHandle, const Vec4f&) override {}
  void set_status(EdgeHandle, const Attributes::StatusInfo&) override {}
  void set_normal(FaceHandle, const Vec3f&) override {}
  void set_normal(FaceHandle, const Vec3d&) override {}
  void set_color(FaceHandle, const Vec3uc&) override {}
  void set_color(FaceHandle, const Vec4uc&) override {}
  void set_color(FaceHandle, const Vec3f&) override {}
  void set_color(FaceHandle, const Vec4f&) override {}
  void set_status(FaceHandle, const Attributes::StatusInfo&) override {}
  void add_texture_information(int, std::string) override {}
  size_t n_vertices() const override { return points.size(); }
  size_t n_faces() const override { return polygons.size(); }
  size_t n_edges() const override { return 0; }
};

// OpenMesh prints its warnings (for example about degenerate faces) on std::cerr through omlog;
// they would clutter CLI output, and we report such facts ourselves.
class SilenceStderr {
public:
  SilenceStderr() : saved_(std::cerr.rdbuf(sink_.rdbuf())) {}
  ~SilenceStderr() { std::cerr.rdbuf(saved_); }

private:
  std::ostringstream sink_;
  std::streambuf* saved_;
};

}  // namespace

namespace {

Mesh read_mesh_unguarded(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw Error("cannot read " + path.string() + ": no such file");
  if (fs::is_directory(path, ec)) throw Error("cannot read " + path.string() + ": it is a folder, not a mesh file");
  if (!std::ifstream(path).good()) throw Error("cannot read " + path.string() + ": permission denied");
  if (fs::file_size(path, ec) == 0) throw Error("cannot read " + path.string() + ": the file is empty");

  std::string text;
  if (!read_file_bytes(path, text)) throw Error("cannot read " + path.string() + ": read failed");
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".off") mesh_detail::check_off(path, text);
  if (ext == ".ply") mesh_detail::check_ply(path, text);
  if (ext == ".stl") mesh_detail::check_stl(path, text);
  if (ext == ".obj") mesh_detail::check_obj(path, text);

  ArrayImporter importer;
  importer.max_vertices = text.size() / 3;
  importer.max_faces = text.size() / 3;
  IO::Options options;
  bool ok;
  try {
    SilenceStderr quiet;
    ok = IO::IOManager().read(path.string(), importer, options);
  } catch (const ArrayImporter::TooMany&) {
    throw Error("cannot read " + path.string() + ": it claims more vertices or faces than its " +
                std::to_string(text.size()) + " bytes can hold (truncated or damaged)");
  }
  if (!ok) throw Error("cannot read " + path.string() + ": not a valid OBJ, OFF, PLY or STL mesh");
  if (ext == ".obj") {
    try {
      mesh_detail::check_obj_counts(path, text, importer.points.size(), importer.polygons.size());
    } catch (const Error&) {
      // OpenMesh's reader stops early, silently, when its stream cannot grow a line: short of
      // memory (room for less than a few copies of the file), the counts differ for that reason.
      if (!address_space_allows(4 * text.size())) throw OutOfMemory(4 * text.size(), "reading " + path.string());
      throw;
    }
  }
  if (importer.points.empty()) throw Error("cannot read " + path.string() + ": the mesh has no vertices");
  if (importer.polygons.empty()) throw Error("cannot read " + path.string() + ": the mesh has no faces");

  Mesh mesh;
  const int nv = static_cast<int>(importer.points.size());
  mesh.V.resize(nv, 3);
  for (int i = 0; i < nv; ++i) {
    for (int c = 0; c < 3; ++c) {
      const double x = importer.points[i][c];
      if (!std::isfinite(x))
        throw Error(path.string() + ": vertex " + std::to_string(i + 1) + " has a non-finite coordinate (NaN or infinity)");
      mesh.V(i, c) = x;
    }
  }
  std::size_t triangles = 0;
  for (const auto& polygon : importer.polygons) {
    if (polygon.size() < 3)
      throw Error(path.string() + ": a face has fewer than 3 vertices");
    triangles += polygon.size() - 2;
  }
  mesh.F.resize(static_cast<Eigen::Index>(triangles), 3);
  Eigen::Index row = 0;
  for (std::size_t f = 0; f < importer.polygons.size(); ++f) {
    const auto& polygon = importer.polygons[f];
    for (int idx : polygon)
      if (idx < 0 || idx >= nv)
        throw Error(path.string() + ": face " + std::to_string(f + 1) + " refers to vertex " +
                    std::to_string(idx + 1) + " of " + std::to_string(nv));
    std::vector<int> corners = polygon;
    std::sort(corners.begin(), corners.end());
    if (std::adjacent_find(corners.begin(), corners.end()) != corners.end())
      throw Error(path.string() + ": face " + std::to_string(f + 1) +
                  " uses one vertex twice (a degenerate face)");
    for (std::size_t k = 1; k + 1 < polygon.size(); ++k)
      mesh.F.row(row++) << polygon[0], polygon[k], polygon[k + 1];
  }
  return mesh;
}

}  // namespace

Mesh read_mesh(const fs::path& path) {
  try {
    return read_mesh_unguarded(path);
  } catch (const std::bad_alloc&) {
    std::error_code ec;
    throw OutOfMemory(static_cast<std::size_t>(fs::file_size(path, ec)), "reading " + path.string());
  }
}

void write_obj(const fs::path& path, const MatrixX3d& V, const MatrixX3i& F) {
  std::string out;
  out.reserve(static_cast<std::size_t>(V.rows()) * 40 + static_cast<std::size_t>(F.rows()) * 24);
  char line[128];
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    const int n = std::snprintf(line, sizeof line, "v %.9g %.9g %.9g\n", V(i, 0), V(i, 1), V(i, 2));
    out.append(line, static_cast<std::size_t>(n));
  }
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const int n = std::snprintf(line, sizeof line, "f %d %d %d\n", F(f, 0) + 1, F(f, 1) + 1, F(f, 2) + 1);
    out.append(line, static_cast<std::size_t>(n));
  }
  write_file_atomically(path, out);
}

}  // namespace autodt
