// The proxy's files beside a model: its rest mesh, the kept vertices and the map (see proxy.h).
#include <cmath>

#include "autodt/core/error.h"
#include "autodt/io/npy.h"
#include "autodt/proxy/proxy.h"

namespace fs = std::filesystem;

namespace autodt {
namespace {

fs::path mesh_file(const fs::path& dir, const std::string& prefix) { return dir / (prefix + "_proxy.obj"); }
fs::path vertices_file(const fs::path& dir, const std::string& prefix) { return dir / (prefix + "_proxy_vertices.npy"); }
fs::path map_file(const fs::path& dir, const std::string& prefix) { return dir / (prefix + "_proxy_map.npy"); }

}  // namespace

std::vector<std::string> proxy_file_names(const std::string& prefix) {
  return {mesh_file({}, prefix).string(), vertices_file({}, prefix).string(), map_file({}, prefix).string()};
}

bool has_proxy_files(const fs::path& dir, const std::string& prefix) {
  return fs::exists(mesh_file(dir, prefix)) && fs::exists(vertices_file(dir, prefix)) && fs::exists(map_file(dir, prefix));
}

void write_proxy_files(const fs::path& dir, const std::string& prefix, const Proxy& proxy, const MatrixX3d& full_rest) {
  write_obj(mesh_file(dir, prefix), proxy_shape(proxy, full_rest), proxy.F);
  std::vector<float> kept(proxy.kept.data(), proxy.kept.data() + proxy.kept.size());
  write_npy(vertices_file(dir, prefix), kept, {kept.size()});
  std::vector<float> map;
  map.reserve(static_cast<std::size_t>(proxy.full_vertices) * 6);
  for (int v = 0; v < proxy.full_vertices; ++v) {
    for (int k = 0; k < 3; ++k) map.push_back(static_cast<float>(proxy.corners(v, k)));
    for (int k = 0; k < 3; ++k) map.push_back(static_cast<float>(proxy.weights(v, k)));
  }
  write_npy(map_file(dir, prefix), map, {static_cast<std::size_t>(proxy.full_vertices), 6});
}

Proxy read_proxy_files(const fs::path& dir, const std::string& prefix, int full_vertices) {
  const fs::path mesh_path = mesh_file(dir, prefix), vertices_path = vertices_file(dir, prefix),
                 map_path = map_file(dir, prefix);
  const Mesh mesh = read_mesh(mesh_path);
  const NpyArray kept = read_npy(vertices_path);
  const NpyArray map = read_npy(map_path);
  Proxy p;
  p.full_vertices = full_vertices;
  const auto bad = [](const fs::path& file, const std::string& what) { throw Error("proxy file " + file.string() + ": " + what); };
  if (kept.shape.size() != 1 || static_cast<Eigen::Index>(kept.shape[0]) != mesh.V.rows())
    bad(vertices_path, "does not list one full-mesh vertex per vertex of " + mesh_path.filename().string());
  p.kept.resize(static_cast<Eigen::Index>(kept.shape[0]));
  for (Eigen::Index k = 0; k < p.kept.size(); ++k) {
    const float x = kept.data[static_cast<std::size_t>(k)];
    if (!(x >= 0 && x < full_vertices) || x != std::floor(x) || (k > 0 && x <= p.kept[k - 1]))
      bad(vertices_path, "entry " + std::to_string(k) + " is not an increasing vertex index below " + std::to_string(full_vertices));
    p.kept[k] = static_cast<int>(x);
  }
  p.F = mesh.F;
  if (map.shape.size() != 2 || static_cast<int>(map.shape[0]) != full_vertices || map.shape[1] != 6)
    bad(map_path, "is not a [" + std::to_string(full_vertices) + ", 6] array");
  p.corners.resize(full_vertices, 3);
  p.weights.resize(full_vertices, 3);
  for (int v = 0; v < full_vertices; ++v) {
    const float* row = map.data.data() + static_cast<std::size_t>(v) * 6;
    for (int k = 0; k < 3; ++k) {
      if (!(row[k] >= 0 && row[k] < p.vertex_count()) || row[k] != std::floor(row[k]))
        bad(map_path, "row " + std::to_string(v) + " names a proxy vertex outside 0.." + std::to_string(p.vertex_count() - 1));
      if (!(row[3 + k] >= 0)) bad(map_path, "row " + std::to_string(v) + " has a negative or non-finite weight");
      p.corners(v, k) = static_cast<int>(row[k]);
      p.weights(v, k) = row[3 + k];
    }
    const double sum = p.weights.row(v).sum();
    if (std::abs(sum - 1) > 1e-4) bad(map_path, "the weights of row " + std::to_string(v) + " do not sum to 1");
    p.weights.row(v) /= sum;
  }
  for (int k = 0; k < p.vertex_count(); ++k) {
    const int v = p.kept[k];
    if (p.corners(v, 0) != k || p.weights(v, 0) != 1.0)
      bad(map_path, "full vertex " + std::to_string(v) + " is proxy vertex " + std::to_string(k) + " but does not map to it");
  }
  return p;
}

}  // namespace autodt
