#include "topology.h"

#include "autodt/core/threads.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <mutex>
#include <numeric>
#include <thread>

#include "autodt/core/error.h"

namespace autodt {
namespace acap_detail {
namespace {

// The authors' guard: sqrt(sexp(c)), sexp(x) = exp(x) for x <= 0 and 1 + x above. Positive and
// smooth, it keeps obtuse (negative) and near-degenerate (huge) cotangents from destabilising the
// per-vertex fits; a weight that is not finite or above 1e5 comes from a degenerate triangle and
// gets 1.
double guarded_weight(double c) {
  if (!std::isfinite(c) || c > 1e5) return 1.0;
  return std::sqrt(c <= 0.0 ? std::exp(c) : 1.0 + c);
}

int find_root(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

}  // namespace

void parallel_for(int n, int threads, const std::function<void(int)>& fn, const std::string& stage,
                  const ProgressCallback& progress, const CancelToken* cancel) {
  const int workers = std::max(1, std::min(resolve_thread_count(threads), n));
  const auto start = std::chrono::steady_clock::now();
  std::atomic<int> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex mutex;  // guards error, finished and the progress callback
  long finished = 0;
  auto work = [&] {
    for (int i; !failed.load() && (i = next.fetch_add(1)) < n;) {
      try {
        if (cancel) cancel->throw_if_cancelled();
        fn(i);
        if (progress) {
          std::lock_guard<std::mutex> lock(mutex);
          ProgressEvent event;
          event.stage = stage;
          event.iteration = ++finished;
          event.total = n;
          event.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
          event.eta_s = event.elapsed_s / event.iteration * (n - event.iteration);
          progress(event);
        }
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!error) error = std::current_exception();
        failed = true;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < workers; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

Topology build_topology(const MatrixX3d& rest, const MatrixX3i& F, const TieEdges* ties) {
  autodt::check_rest_shape(rest, F);
  if (ties) check_ties(*ties, static_cast<int>(rest.rows()), "the ACAP rest shape's part ties");
  Topology topo;
  const int nv = static_cast<int>(rest.rows());
  topo.vertex_count = nv;

  // Half cotangent of each corner, keyed by the opposite edge; summed per edge below.
  std::vector<std::pair<long long, double>> corner;
  corner.reserve(static_cast<std::size_t>(F.rows()) * 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int a = F(f, k), b = F(f, (k + 1) % 3), c = F(f, (k + 2) % 3);
      if (b == c) continue;
      const Eigen::Vector3d u = (rest.row(b) - rest.row(a)).transpose();
      const Eigen::Vector3d v = (rest.row(c) - rest.row(a)).transpose();
      const double half_cot = 0.5 * u.dot(v) / u.cross(v).norm();
      corner.emplace_back(static_cast<long long>(std::min(b, c)) * nv + std::max(b, c), half_cot);
    }
  }
  std::sort(corner.begin(), corner.end(),
            [](const auto& x, const auto& y) { return x.first < y.first; });
  std::vector<std::pair<long long, double>> merged;
  for (const auto& [key, value] : corner) {
    if (!merged.empty() && merged.back().first == key)
      merged.back().second += value;
    else
      merged.emplace_back(key, value);
  }
  const int real = static_cast<int>(merged.size());
  const int ne = real + (ties ? static_cast<int>(ties->rows()) : 0);
  topo.real_edges = real;
  topo.edges.edges.resize(ne, 2);
  topo.edges.weights.resize(ne);
  std::vector<int> parent(nv);
  std::iota(parent.begin(), parent.end(), 0);
  std::vector<int> count(nv + 1, 0);
  for (int e = 0; e < real; ++e) {
    const int i = static_cast<int>(merged[e].first / nv), j = static_cast<int>(merged[e].first % nv);
    topo.edges.edges(e, 0) = i;
    topo.edges.edges(e, 1) = j;
    topo.edges.weights(e) = guarded_weight(merged[e].second);
    ++count[i + 1];
    ++count[j + 1];
    parent[find_root(parent, i)] = find_root(parent, j);
  }
  if (ne > real) {
    // Per vertex the sum of its real edges' weights and lengths, for the ties' weights.
    std::vector<double> weight_sum(nv, 0.0), length_sum(nv, 0.0);
    for (int e = 0; e < real; ++e) {
      const int i = topo.edges.edges(e, 0), j = topo.edges.edges(e, 1);
      const double length = (rest.row(i) - rest.row(j)).norm();
      for (int v : {i, j}) {
        weight_sum[v] += topo.edges.weights(e);
        length_sum[v] += length;
      }
    }
    for (int e = real; e < ne; ++e) {
      const int i = (*ties)(e - real, 0), j = (*ties)(e - real, 1);
      const double degrees = count[i + 1] + count[j + 1];
      double weight = 1.0;  // between two vertices of no face there is nothing to compare with
      if (degrees > 0) {
        weight = (weight_sum[i] + weight_sum[j]) / degrees;
        const double mean_length = (length_sum[i] + length_sum[j]) / degrees;
        const double length = (rest.row(i) - rest.row(j)).norm();
        if (length > mean_length) weight *= (mean_length / length) * (mean_length / length);
      }
      topo.edges.edges(e, 0) = i;
      topo.edges.edges(e, 1) = j;
      topo.edges.weights(e) = weight;
    }
    for (int e = real; e < ne; ++e) {
      const int i = topo.edges.edges(e, 0), j = topo.edges.edges(e, 1);
      ++count[i + 1];
      ++count[j + 1];
      parent[find_root(parent, i)] = find_root(parent, j);
    }
  }
  topo.ring_begin.assign(nv + 1, 0);
  for (int i = 0; i < nv; ++i) topo.ring_begin[i + 1] = topo.ring_begin[i] + count[i + 1];
  topo.neighbour.resize(2 * ne);
  topo.ring_edge.resize(2 * ne);
  std::vector<int> fill(topo.ring_begin.begin(), topo.ring_begin.end() - 1);
  for (int e = 0; e < ne; ++e) {
    const int i = topo.edges.edges(e, 0), j = topo.edges.edges(e, 1);
    topo.neighbour[fill[i]] = j;
    topo.ring_edge[fill[i]++] = e;
    topo.neighbour[fill[j]] = i;
    topo.ring_edge[fill[j]++] = e;
  }
  topo.component.assign(nv, -1);
  std::vector<int> root_component(nv, -1);
  for (int i = 0; i < nv; ++i) {
    const int r = find_root(parent, i);
    if (root_component[r] < 0) {
      root_component[r] = static_cast<int>(topo.seed.size());
      topo.seed.push_back(i);
    }
    topo.component[i] = root_component[r];
  }
  return topo;
}

TieEdges resolve_ties(const MatrixX3d& rest, const MatrixX3i& F, const std::optional<TieEdges>& given,
                      const PartTieOptions& options) {
  if (given) return *given;
  autodt::check_rest_shape(rest, F);
  return part_ties(rest, F, options, "the ACAP rest shape").edges;
}

MatrixX3d scaled_normals(const Topology& topo, const MatrixX3d& V, const MatrixX3i& F, double scale) {
  MatrixX3d N = MatrixX3d::Zero(V.rows(), 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const int a = F(f, 0), b = F(f, 1), c = F(f, 2);
    const Eigen::RowVector3d n = (V.row(b) - V.row(a)).cross(V.row(c) - V.row(a));
    N.row(a) += n;
    N.row(b) += n;
    N.row(c) += n;
  }
  for (int i = 0; i < topo.vertex_count; ++i) {
    const double norm = N.row(i).norm();
    double length = 0.0;
    int real = 0;
    for (int k = topo.ring_begin[i]; k < topo.ring_begin[i + 1]; ++k) {
      if (topo.ring_edge[k] >= topo.real_edges) continue;
      length += (V.row(i) - V.row(topo.neighbour[k])).norm();
      ++real;
    }
    if (norm == 0.0 || real == 0) {
      N.row(i).setZero();
      continue;
    }
    N.row(i) *= scale * length / real / norm;
  }
  return N;
}

}  // namespace acap_detail

void check_rest_shape(const MatrixX3d& rest, const MatrixX3i& F, const std::string& what) {
  if (!rest.allFinite()) throw Error(what + " has non-finite coordinates");
  if (F.size() > 0 && (F.minCoeff() < 0 || F.maxCoeff() >= rest.rows()))
    throw Error(what + ": faces refer to vertices outside its " + std::to_string(rest.rows()) + " vertices");
  if (rest.rows() == 0 || F.rows() == 0) throw Error(what + " has no vertices or no faces");
  const double diagonal = (rest.colwise().maxCoeff() - rest.colwise().minCoeff()).norm();
  double largest = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    largest = std::max(largest, (rest.row(F(f, 1)) - rest.row(F(f, 0))).cross(rest.row(F(f, 2)) - rest.row(F(f, 0))).norm());
  if (!(largest > 1e-12 * diagonal * diagonal))
    throw Error(what + " is degenerate: " +
                (diagonal == 0 ? std::string("all its vertices coincide") : std::string("every face has zero area")) +
                ", so it cannot be a rest shape");
}

AcapEdgeWeights acap_edge_weights(const MatrixX3d& rest, const MatrixX3i& F) {
  return acap_detail::build_topology(rest, F).edges;
}

}  // namespace autodt
