// Linear blend skinning, the random streams and mesh checks shared by the generators.
#include <Eigen/Geometry>
#include <algorithm>
#include <map>
#include <unordered_map>

#include "autodt/core/error.h"
#include "autodt/mesh/mesh_report.h"
#include "internal.h"

namespace autodt::synth {

MatrixX3d pose_character(const Character& character, const Pose& pose) {
  const Skeleton& s = character.skeleton;
  const int nb = s.size();
  if (static_cast<int>(pose.rotations.size()) != nb)
    throw Error("pose has " + std::to_string(pose.rotations.size()) + " bone rotations, the skeleton of " +
                character.name + " has " + std::to_string(nb) + " bones");
  // Each bone's rest-to-posed transform: its parent's, then its own rotation about its rest head.
  std::vector<Eigen::Isometry3d> global(nb);
  for (int b = 0; b < nb; ++b) {
    const Eigen::Vector3d& r = pose.rotations[b];
    const double angle = r.norm();
    const Eigen::Matrix3d R =
        angle > 0 ? Eigen::AngleAxisd(angle, r / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
    Eigen::Isometry3d local = Eigen::Isometry3d::Identity();
    local.linear() = R;
    local.translation() = s.head[b] - R * s.head[b];
    global[b] = s.parent[b] < 0 ? local : global[s.parent[b]] * local;
  }
  const MatrixX3d& rest = character.rest.V;
  MatrixX3d posed = MatrixX3d::Zero(rest.rows(), 3);
  for (Eigen::Index v = 0; v < rest.rows(); ++v) {
    const Eigen::Vector3d p = rest.row(v).transpose();
    Eigen::Vector3d q = Eigen::Vector3d::Zero();
    for (int b = 0; b < nb; ++b) {
      const double w = character.weights(v, b);
      if (w != 0.0) q += w * (global[b] * p);
    }
    posed.row(v) = q.transpose();
  }
  return posed;
}

std::vector<std::string> pair_names() { return {"bars", "quadrupeds", "builds", "parts", "elephant"}; }

SyntheticPair make_pair(const std::string& name, const PairOptions& options) {
  if (options.train < 2) throw UsageError("a training set needs at least 2 shapes, got " + std::to_string(options.train));
  if (options.test < 1) throw UsageError("at least 1 test shape is needed, got " + std::to_string(options.test));
  if (options.walk < 0) throw UsageError("the walk cycle cannot have " + std::to_string(options.walk) + " frames");
  if (!(options.density >= 0.1 && options.density <= 100))
    throw UsageError("the density must be in [0.1, 100], got " + std::to_string(options.density));
  if (name == "bars") return make_bars_pair(options);
  if (name == "quadrupeds") return make_quadrupeds_pair(options);
  if (name == "builds") return make_builds_pair(options);
  if (name == "parts") return make_parts_pair(options);
  if (name == "elephant") return make_elephant_pair(options);
  throw UsageError("unknown pair '" + name + "' (known: bars, quadrupeds, builds, parts, elephant)");
}

namespace detail {

Rng stream(std::uint64_t seed, const std::string& purpose) {
  // FNV-1a of the purpose, mixed with the seed.
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : purpose) h = (h ^ c) * 0x100000001b3ull;
  Rng mix(seed ^ h);
  mix.next();
  return Rng(mix.next());
}

double signed_volume(const MatrixX3d& V, const MatrixX3i& F) {
  double volume = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    volume += V.row(F(f, 0)).dot(V.row(F(f, 1)).cross(V.row(F(f, 2))));
  return volume / 6.0;
}

std::string closed_manifold_problem(const MatrixX3d& V, const MatrixX3i& F) {
  const MeshReport r = mesh_report(V, F);
  if (r.components != 1) return std::to_string(r.components) + " components";
  if (r.boundary_edges) return std::to_string(r.boundary_edges) + " boundary edges";
  if (r.nonmanifold_edges) return std::to_string(r.nonmanifold_edges) + " non-manifold edges";
  if (r.degenerate_faces) return std::to_string(r.degenerate_faces) + " degenerate faces";
  if (r.unreferenced_vertices) return std::to_string(r.unreferenced_vertices) + " unreferenced vertices";
  // Vertex manifoldness: the faces around each vertex must form one fan (one cycle of links a -> b
  // for faces (v, a, b)); a consistent orientation also means every directed edge occurs once.
  std::vector<std::vector<std::pair<int, int>>> links(V.rows());
  std::unordered_map<long long, int> directed;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int v = F(f, k), a = F(f, (k + 1) % 3), b = F(f, (k + 2) % 3);
      links[v].emplace_back(a, b);
      if (++directed[static_cast<long long>(v) * V.rows() + a] > 1) return "inconsistently oriented faces";
    }
  for (Eigen::Index v = 0; v < V.rows(); ++v) {
    std::map<int, int> next(links[v].begin(), links[v].end());
    if (next.size() != links[v].size()) return "a non-manifold vertex";
    int at = links[v].front().first;
    std::size_t steps = 0;
    do {
      auto it = next.find(at);
      if (it == next.end()) return "a non-manifold vertex";
      at = it->second;
      ++steps;
    } while (at != links[v].front().first && steps <= links[v].size());
    if (steps != links[v].size()) return "a non-manifold vertex (two fans)";
  }
  if (signed_volume(V, F) <= 0) return "inward-facing triangles";
  return {};
}

}  // namespace detail
}  // namespace autodt::synth
