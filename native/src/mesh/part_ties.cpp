// Parts of a mesh and the virtual edges that tie them (see autodt/mesh/part_ties.h).
#include "autodt/mesh/part_ties.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <tuple>
#include <utility>
#include <vector>

#include "autodt/core/error.h"
#include "autodt/io/npy.h"

namespace autodt {
namespace {

int find_root(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

// A k-d tree over a subset of the rows of V, for radius and k-nearest queries. Ties between equal
// distances go to the lower vertex index, so results do not depend on the tree's shape.
class PointTree {
public:
  PointTree(const MatrixX3d& V, std::vector<int> points) : V_(V), index_(std::move(points)) {
    axis_.assign(index_.size(), 0);
    build(0, static_cast<int>(index_.size()));
  }

  // Every point within distance r of q: (squared distance, vertex) pairs, unordered.
  void within(const Eigen::RowVector3d& q, double r, std::vector<std::pair<double, int>>& out) const {
    out.clear();
    within(q, r * r, 0, static_cast<int>(index_.size()), out);
  }

  // The k nearest points to q, nearest first.
  void nearest(const Eigen::RowVector3d& q, int k, std::vector<std::pair<double, int>>& out) const {
    out.clear();
    nearest(q, k, 0, static_cast<int>(index_.size()), out);
    std::sort(out.begin(), out.end());
  }

private:
  const MatrixX3d& V_;
  std::vector<int> index_;  // the points, in tree order: a node's median at the middle of its range
  std::vector<int> axis_;   // the split axis of the node whose median sits at that position

  void build(int begin, int end) {
    if (end - begin <= 1) return;
    Eigen::RowVector3d lo = V_.row(index_[begin]), hi = lo;
    for (int k = begin + 1; k < end; ++k) {
      lo = lo.cwiseMin(V_.row(index_[k]));
      hi = hi.cwiseMax(V_.row(index_[k]));
    }
    int axis = 0;
    (hi - lo).maxCoeff(&axis);
    const int mid = (begin + end) / 2;
    std::nth_element(index_.begin() + begin, index_.begin() + mid, index_.begin() + end,
                     [&](int a, int b) { return V_(a, axis) < V_(b, axis) || (V_(a, axis) == V_(b, axis) && a < b); });
    axis_[mid] = axis;
    build(begin, mid);
    build(mid + 1, end);
  }

  void within(const Eigen::RowVector3d& q, double r2, int begin, int end, std::vector<std::pair<double, int>>& out) const {
    if (begin >= end) return;
    const int mid = (begin + end) / 2, p = index_[mid];
    const double d2 = (V_.row(p) - q).squaredNorm();
    if (d2 <= r2) out.emplace_back(d2, p);
    const double delta = q(axis_[mid]) - V_(p, axis_[mid]);
    if (delta <= 0 || delta * delta <= r2) within(q, r2, begin, mid, out);
    if (delta >= 0 || delta * delta <= r2) within(q, r2, mid + 1, end, out);
  }

  // out holds at most k candidates as a max-heap on (distance, vertex).
  void nearest(const Eigen::RowVector3d& q, int k, int begin, int end, std::vector<std::pair<double, int>>& out) const {
    if (begin >= end) return;
    const int mid = (begin + end) / 2, p = index_[mid];
    const std::pair<double, int> candidate((V_.row(p) - q).squaredNorm(), p);
    if (static_cast<int>(out.size()) < k) {
      out.push_back(candidate);
      std::push_heap(out.begin(), out.end());
    } else if (candidate < out.front()) {
      std::pop_heap(out.begin(), out.end());
      out.back() = candidate;
      std::push_heap(out.begin(), out.end());
    }
    const double delta = q(axis_[mid]) - V_(p, axis_[mid]);
    const bool left_first = delta <= 0;
    nearest(q, k, left_first ? begin : mid + 1, left_first ? mid : end, out);
    if (static_cast<int>(out.size()) < k || delta * delta <= out.front().first)
      nearest(q, k, left_first ? mid + 1 : begin, left_first ? end : mid, out);
  }
};

std::string part_name(int part, const std::vector<int>& first_vertex, const std::vector<int>& size) {
  return "part " + std::to_string(part + 1) + " (from vertex " + std::to_string(first_vertex[part]) + ", " +
         std::to_string(size[part]) + " vertices)";
}

}  // namespace

Eigen::VectorXi mesh_parts(const MatrixX3i& F, int vertex_count) {
  if (F.size() > 0 && (F.minCoeff() < 0 || F.maxCoeff() >= vertex_count))
    throw Error("faces refer to vertices outside the mesh's " + std::to_string(vertex_count));
  std::vector<int> parent(vertex_count);
  std::iota(parent.begin(), parent.end(), 0);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) parent[find_root(parent, F(f, k))] = find_root(parent, F(f, (k + 1) % 3));
  Eigen::VectorXi part(vertex_count);
  std::vector<int> root_part(vertex_count, -1);
  int count = 0;
  for (int i = 0; i < vertex_count; ++i) {
    const int r = find_root(parent, i);
    if (root_part[r] < 0) root_part[r] = count++;
    part(i) = root_part[r];
  }
  return part;
}

void check_ties(const TieEdges& ties, int vertex_count, const std::string& what) {
  for (Eigen::Index t = 0; t < ties.rows(); ++t) {
    const int i = ties(t, 0), j = ties(t, 1);
    if (i < 0 || j >= vertex_count || i >= j)
      throw Error(what + ": tie " + std::to_string(t) + " (" + std::to_string(i) + ", " + std::to_string(j) +
                  ") is not a pair of distinct vertices i < j of the " + std::to_string(vertex_count));
    if (t > 0 && !(std::make_pair(ties(t - 1, 0), ties(t - 1, 1)) < std::make_pair(i, j)))
      throw Error(what + ": ties are not sorted and distinct (at tie " + std::to_string(t) + ")");
  }
}

PartTies part_ties(const MatrixX3d& rest, const MatrixX3i& F, const PartTieOptions& options, const std::string& what) {
  if (!(options.reach > 0.0 && options.reach <= 1.0))
    throw UsageError("part ties: reach must be a share of the bounding-box diagonal in (0, 1]");
  if (options.per_vertex < 1 || options.per_vertex > 16) throw UsageError("part ties: per_vertex must be 1 to 16");
  const int nv = static_cast<int>(rest.rows());
  if (F.size() > 0 && (F.minCoeff() < 0 || F.maxCoeff() >= nv))
    throw Error(what + ": faces refer to vertices outside its " + std::to_string(nv) + " vertices");
  std::vector<char> used(nv, 0);
  for (Eigen::Index k = 0; k < F.size(); ++k) used[F.data()[k]] = 1;
  for (int i = 0; i < nv; ++i)
    if (!used[i])
      throw Error(what + ": vertex " + std::to_string(i) + " belongs to no face (a part of one vertex cannot be tied to the others)");
  PartTies out;
  out.part = mesh_parts(F, nv);
  std::vector<int> first_vertex, size;
  for (int i = 0; i < nv; ++i) {
    if (out.part(i) == static_cast<int>(first_vertex.size())) {
      first_vertex.push_back(i);
      size.push_back(0);
    }
    ++size[out.part(i)];
  }
  out.parts = static_cast<int>(first_vertex.size());
  if (out.parts <= 1) return out;

  const double diagonal = (rest.colwise().maxCoeff() - rest.colwise().minCoeff()).norm();
  std::vector<double> largest_area(out.parts, 0.0);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const double area =
        (rest.row(F(f, 1)) - rest.row(F(f, 0))).cross(rest.row(F(f, 2)) - rest.row(F(f, 0))).norm();
    double& a = largest_area[out.part(F(f, 0))];
    a = std::max(a, area);
  }
  for (int p = 0; p < out.parts; ++p)
    if (!(largest_area[p] > 1e-12 * diagonal * diagonal))
      throw Error(what + ": " + part_name(p, first_vertex, size) + " is degenerate: every face of it has zero area");

  const double reach = options.reach * diagonal;
  const int k = options.per_vertex;
  std::vector<std::pair<int, int>> ties;
  auto tie = [&](int i, int j) { ties.emplace_back(std::min(i, j), std::max(i, j)); };

  // Contact: per vertex, its k nearest vertices within reach on each other part.
  std::vector<int> all(nv);
  std::iota(all.begin(), all.end(), 0);
  const PointTree tree(rest, all);
  std::vector<char> touches(out.parts, 0);
  std::vector<std::pair<double, int>> found;
  std::vector<std::tuple<int, double, int>> other;  // (part, squared distance, vertex)
  for (int i = 0; i < nv; ++i) {
    tree.within(rest.row(i), reach, found);
    other.clear();
    for (const auto& [d2, j] : found)
      if (out.part(j) != out.part(i)) other.emplace_back(out.part(j), d2, j);
    if (other.empty()) continue;
    std::sort(other.begin(), other.end());
    touches[out.part(i)] = 1;
    for (std::size_t a = 0, taken = 0; a < other.size(); ++a) {
      if (a > 0 && std::get<0>(other[a]) != std::get<0>(other[a - 1])) taken = 0;
      if (taken++ < static_cast<std::size_t>(k)) tie(i, std::get<2>(other[a]));
    }
  }
  for (int p = 0; p < out.parts; ++p) out.floating += touches[p] ? 0 : 1;

  // Groups of parts joined by ties; every group but the largest is tied to the nearest surface
  // outside it, until one is left (each round at least halves their number).
  std::vector<int> group_parent(out.parts);
  std::iota(group_parent.begin(), group_parent.end(), 0);
  auto join = [&](const std::pair<int, int>& t) {
    group_parent[find_root(group_parent, out.part(t.first))] = find_root(group_parent, out.part(t.second));
  };
  for (const auto& t : ties) join(t);
  for (;;) {
    std::vector<int> group(out.parts), members(out.parts, 0);
    for (int p = 0; p < out.parts; ++p) members[group[p] = find_root(group_parent, p)] += size[p];
    std::vector<int> roots;
    for (int p = 0; p < out.parts; ++p)
      if (group[p] == p) roots.push_back(p);
    if (roots.size() <= 1) break;
    const int largest = *std::max_element(roots.begin(), roots.end(), [&](int a, int b) { return members[a] < members[b]; });
    std::vector<std::pair<int, int>> added;
    for (int g : roots) {
      if (g == largest) continue;
      std::vector<int> inside, outside;
      for (int i = 0; i < nv; ++i) (group[out.part(i)] == g ? inside : outside).push_back(i);
      const PointTree rest_tree(rest, outside);
      std::vector<std::vector<std::pair<double, int>>> near(inside.size());
      double nearest = INFINITY;
      for (std::size_t a = 0; a < inside.size(); ++a) {
        rest_tree.nearest(rest.row(inside[a]), k, near[a]);
        nearest = std::min(nearest, near[a].front().first);
      }
      const double limit = std::sqrt(nearest) + reach;
      for (std::size_t a = 0; a < inside.size(); ++a)
        for (const auto& [d2, j] : near[a])
          if (std::sqrt(d2) <= limit) added.emplace_back(std::min(inside[a], j), std::max(inside[a], j));
    }
    for (const auto& t : added) {
      join(t);
      ties.push_back(t);
    }
  }

  std::sort(ties.begin(), ties.end());
  ties.erase(std::unique(ties.begin(), ties.end()), ties.end());
  out.edges.resize(static_cast<Eigen::Index>(ties.size()), 2);
  for (std::size_t t = 0; t < ties.size(); ++t) {
    out.edges(static_cast<Eigen::Index>(t), 0) = ties[t].first;
    out.edges(static_cast<Eigen::Index>(t), 1) = ties[t].second;
  }
  return out;
}

void keep_steady_ties(PartTies& ties, const MatrixX3d& rest, const std::vector<MatrixX3d>& examples, double max_stretch,
                      const std::string& what) {
  if (!(max_stretch >= 0.0)) throw UsageError("part ties: the largest stretch must be at least 0");
  const Eigen::Index nt = ties.edges.rows();
  if (max_stretch == 0.0 || examples.empty() || nt == 0) return;
  for (std::size_t k = 0; k < examples.size(); ++k)
    if (examples[k].rows() != rest.rows())
      throw Error(what + ": shape " + std::to_string(k) + " has " + std::to_string(examples[k].rows()) +
                  " vertices, its rest " + std::to_string(rest.rows()));
  const double diagonal = (rest.colwise().maxCoeff() - rest.colwise().minCoeff()).norm();
  std::vector<double> stretch(static_cast<std::size_t>(nt), 0.0);
  for (Eigen::Index t = 0; t < nt; ++t) {
    const int i = ties.edges(t, 0), j = ties.edges(t, 1);
    const double length = (rest.row(i) - rest.row(j)).norm();
    double& s = stretch[static_cast<std::size_t>(t)];
    for (const MatrixX3d& x : examples) s = std::max(s, std::abs((x.row(i) - x.row(j)).norm() - length));
    s /= diagonal;
  }
  std::vector<char> keep(static_cast<std::size_t>(nt), 0);
  std::vector<int> group(ties.parts);
  std::iota(group.begin(), group.end(), 0);
  auto part_of = [&](Eigen::Index t, int end) { return ties.part(ties.edges(t, end)); };
  for (Eigen::Index t = 0; t < nt; ++t) {
    if (stretch[static_cast<std::size_t>(t)] > max_stretch) continue;
    keep[static_cast<std::size_t>(t)] = 1;
    group[find_root(group, part_of(t, 0))] = find_root(group, part_of(t, 1));
  }
  // Joins what is left apart by the least stretching ties (Kruskal's order), ties of equal stretch in
  // their order in the list; then, per pair of parts joined so, its ties within twice the best's stretch.
  std::vector<Eigen::Index> order(static_cast<std::size_t>(nt));
  std::iota(order.begin(), order.end(), Eigen::Index{0});
  std::stable_sort(order.begin(), order.end(), [&](Eigen::Index a, Eigen::Index b) {
    return stretch[static_cast<std::size_t>(a)] < stretch[static_cast<std::size_t>(b)];
  });
  auto part_pair = [&](Eigen::Index t) {
    return std::make_pair(std::min(part_of(t, 0), part_of(t, 1)), std::max(part_of(t, 0), part_of(t, 1)));
  };
  std::map<std::pair<int, int>, double> joined;  // (lower part, higher part) -> its best tie's stretch
  for (const Eigen::Index t : order) {
    const int a = find_root(group, part_of(t, 0)), b = find_root(group, part_of(t, 1));
    if (a == b) continue;
    group[a] = b;
    joined.emplace(part_pair(t), stretch[static_cast<std::size_t>(t)]);
  }
  for (Eigen::Index t = 0; t < nt && !joined.empty(); ++t) {
    const auto found = joined.find(part_pair(t));
    if (found != joined.end() && stretch[static_cast<std::size_t>(t)] <= 2.0 * found->second) keep[static_cast<std::size_t>(t)] = 1;
  }
  const Eigen::Index kept = std::count(keep.begin(), keep.end(), char{1});
  TieEdges edges(kept, 2);
  for (Eigen::Index t = 0, r = 0; t < nt; ++t)
    if (keep[static_cast<std::size_t>(t)]) edges.row(r++) = ties.edges.row(t);
  ties.unsteady += static_cast<int>(nt - kept);
  ties.edges = std::move(edges);
}

void write_ties(const std::filesystem::path& path, const TieEdges& ties) {
  const std::vector<float> data(ties.data(), ties.data() + ties.size());
  write_npy(path, data, {static_cast<std::size_t>(ties.rows()), 2});
}

TieEdges read_ties(const std::filesystem::path& path, int vertex_count) {
  const NpyArray a = read_npy(path);
  if (a.shape.size() != 2 || a.shape[1] != 2) throw Error("ties file " + path.string() + " is not an array of pairs [#T, 2]");
  TieEdges ties(static_cast<Eigen::Index>(a.shape[0]), 2);
  for (std::size_t k = 0; k < a.data.size(); ++k) {
    const float x = a.data[k];
    if (!(x >= 0 && x < vertex_count) || x != std::floor(x))
      throw Error("ties file " + path.string() + ": entry " + std::to_string(k) + " is not a vertex (0.." +
                  std::to_string(vertex_count - 1) + ")");
    ties.data()[k] = static_cast<int>(x);
  }
  check_ties(ties, vertex_count, "ties file " + path.string());
  return ties;
}

std::string describe_parts(const PartTies& ties) {
  if (ties.parts <= 1) return "1 part";
  std::string s = std::to_string(ties.parts) + " parts, " + std::to_string(ties.edges.rows()) + " ties";
  if (ties.unsteady > 0) s += " (" + std::to_string(ties.unsteady) + " more stretch in the examples and are left out)";
  if (!ties.all_within_reach())
    s += "; " + std::to_string(ties.floating) + (ties.floating == 1 ? " part touches" : " parts touch") +
         " no other within reach and " + (ties.floating == 1 ? "is" : "are") + " tied to the nearest surface";
  return s;
}

}  // namespace autodt
