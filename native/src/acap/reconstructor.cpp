// ACAP reconstruction (shared/specs/acap.md §7): positions from per-vertex deformation gradients by
// one sparse least-squares solve with the rest shape's weighted Laplacian, factored once.
#include <chrono>
#include <cmath>

#include <Eigen/Dense>
#include <Eigen/SparseCholesky>

#include "autodt/acap/acap.h"
#include "autodt/core/error.h"
#include "topology.h"

namespace autodt {
namespace {

using Solver = Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>>;
using Rhs = Eigen::Matrix<double, Eigen::Dynamic, 3>;

// solver.solve(b) for three right-hand sides in one pass over the factor per triangular solve.
// Eigen's sparse triangular solve passes over the factor once per column; at 100k vertices the
// factor is tens of megabytes and reading it is what the solve costs, so this takes about a third of
// the time. The same operations in the same order as Eigen's (P b, L y = ., D^-1, L' z = ., P^-1 z),
// so the same bits.
Rhs solve_three(const Solver& solver, const Rhs& b) {
  const Eigen::SparseMatrix<double>& L = solver.matrixL().nestedExpression();
  if (!L.isCompressed()) return solver.solve(b);
  using RowMajorRhs = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
  RowMajorRhs x = solver.permutationP() * b;
  const int n = static_cast<int>(L.cols());
  const int* column_start = L.outerIndexPtr();
  const int* row = L.innerIndexPtr();
  const double* value = L.valuePtr();
  double* X = x.data();
  for (int j = 0; j < n; ++j) {  // L y = x, L unit lower triangular by columns
    const double x0 = X[3 * j], x1 = X[3 * j + 1], x2 = X[3 * j + 2];
    if (x0 == 0 && x1 == 0 && x2 == 0) continue;
    for (int p = column_start[j]; p < column_start[j + 1]; ++p) {
      const int i = row[p];
      if (i <= j) continue;  // the unit diagonal is implicit
      X[3 * i] -= value[p] * x0;
      X[3 * i + 1] -= value[p] * x1;
      X[3 * i + 2] -= value[p] * x2;
    }
  }
  x.array().colwise() /= solver.vectorD().array();
  for (int j = n - 1; j >= 0; --j) {  // L' z = y
    double z0 = X[3 * j], z1 = X[3 * j + 1], z2 = X[3 * j + 2];
    for (int p = column_start[j]; p < column_start[j + 1]; ++p) {
      const int i = row[p];
      if (i <= j) continue;
      z0 -= value[p] * X[3 * i];
      z1 -= value[p] * X[3 * i + 1];
      z2 -= value[p] * X[3 * i + 2];
    }
    X[3 * j] = z0;
    X[3 * j + 1] = z1;
    X[3 * j + 2] = z2;
  }
  return solver.permutationPinv() * x;
}

}  // namespace

struct AcapReconstructor::Impl {
  MatrixX3d rest;
  MatrixX3i F;
  TieEdges ties;
  acap_detail::Topology topo;
  // Each component's seed is pinned (the Laplacian is singular along each component's translation;
  // with ties a mesh of several parts is one component);
  // reduced[i] is vertex i's unknown, -1 for a pinned vertex.
  std::vector<int> reduced;
  Solver solver;
  double factorization_seconds = 0.0;
  // Where each component's centroid sits relative to the whole rest centroid.
  Eigen::RowVector3d rest_centroid;
  std::vector<Eigen::RowVector3d> component_offset;
  std::vector<int> component_size;
};

AcapReconstructor::AcapReconstructor(const MatrixX3d& rest, const MatrixX3i& F, const AcapReconstructorOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.rest = rest;
  m.F = F;
  m.ties = acap_detail::resolve_ties(rest, F, options.ties, options.tie_options);
  m.topo = acap_detail::build_topology(rest, F, &m.ties);
  const int nv = m.topo.vertex_count;
  const int nc = static_cast<int>(m.topo.seed.size());
  m.reduced.assign(nv, 0);
  for (int s : m.topo.seed) m.reduced[s] = -1;
  int unknowns = 0;
  for (int i = 0; i < nv; ++i)
    if (m.reduced[i] >= 0) m.reduced[i] = unknowns++;

  const auto start = std::chrono::steady_clock::now();
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(static_cast<std::size_t>(m.topo.edges.weights.size()) * 3 + nv);
  for (Eigen::Index e = 0; e < m.topo.edges.weights.size(); ++e) {
    const int i = m.reduced[m.topo.edges.edges(e, 0)], j = m.reduced[m.topo.edges.edges(e, 1)];
    const double w = m.topo.edges.weights(e);
    if (i >= 0) entries.emplace_back(i, i, w);
    if (j >= 0) entries.emplace_back(j, j, w);
    if (i >= 0 && j >= 0) entries.emplace_back(std::max(i, j), std::min(i, j), -w);
  }
  Eigen::SparseMatrix<double> L(unknowns, unknowns);
  L.setFromTriplets(entries.begin(), entries.end());
  if (unknowns > 0) {
    m.solver.compute(L);
    if (m.solver.info() != Eigen::Success)
      throw Error("ACAP reconstruction: factorising the rest shape's Laplacian failed");
  }
  m.factorization_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  m.rest_centroid = rest.colwise().mean();
  m.component_offset.assign(nc, Eigen::RowVector3d::Zero());
  m.component_size.assign(nc, 0);
  for (int i = 0; i < nv; ++i) {
    m.component_offset[m.topo.component[i]] += rest.row(i);
    ++m.component_size[m.topo.component[i]];
  }
  for (int c = 0; c < nc; ++c) m.component_offset[c] = m.component_offset[c] / m.component_size[c] - m.rest_centroid;
}

AcapReconstructor::~AcapReconstructor() = default;
AcapReconstructor::AcapReconstructor(AcapReconstructor&&) noexcept = default;
AcapReconstructor& AcapReconstructor::operator=(AcapReconstructor&&) noexcept = default;

double AcapReconstructor::factorization_seconds() const { return impl_->factorization_seconds; }
int AcapReconstructor::vertex_count() const { return impl_->topo.vertex_count; }
const MatrixX3d& AcapReconstructor::rest() const { return impl_->rest; }
const MatrixX3i& AcapReconstructor::faces() const { return impl_->F; }
const TieEdges& AcapReconstructor::ties() const { return impl_->ties; }

MatrixX3d AcapReconstructor::reconstruct(const AcapFeatures& features, const Eigen::RowVector3d* centroid) const {
  const Impl& m = *impl_;
  const int nv = m.topo.vertex_count;
  if (features.rows() != nv)
    throw Error("ACAP reconstruction: features have " + std::to_string(features.rows()) + " rows, the rest shape " +
                std::to_string(nv) + " vertices");
  if (!features.allFinite()) throw Error("ACAP reconstruction: features contain NaN or infinite values");

  std::vector<Eigen::Matrix3d> T(nv);
  for (int i = 0; i < nv; ++i) T[i] = features_to_gradient(features.row(i).data());
  // Right-hand side of L p' = b, b_i = sum_j c_ij (T_i + T_j)/2 (p_i - p_j).
  Eigen::Matrix<double, Eigen::Dynamic, 3> b = Eigen::Matrix<double, Eigen::Dynamic, 3>::Zero(nv, 3);
  for (Eigen::Index e = 0; e < m.topo.edges.weights.size(); ++e) {
    const int i = m.topo.edges.edges(e, 0), j = m.topo.edges.edges(e, 1);
    const Eigen::Vector3d d =
        (0.5 * m.topo.edges.weights(e)) * ((T[i] + T[j]) * (m.rest.row(i) - m.rest.row(j)).transpose());
    b.row(i) += d.transpose();
    b.row(j) -= d.transpose();
  }
  Eigen::Matrix<double, Eigen::Dynamic, 3> rhs(m.solver.rows(), 3);
  for (int i = 0; i < nv; ++i)
    if (m.reduced[i] >= 0) rhs.row(m.reduced[i]) = b.row(i);
  Eigen::Matrix<double, Eigen::Dynamic, 3> x;
  if (rhs.rows() > 0) x = solve_three(m.solver, rhs);

  MatrixX3d P(nv, 3);
  for (int i = 0; i < nv; ++i) P.row(i) = m.reduced[i] >= 0 ? Eigen::RowVector3d(x.row(m.reduced[i])) : Eigen::RowVector3d::Zero();
  const int nc = static_cast<int>(m.topo.seed.size());
  std::vector<Eigen::RowVector3d> mean(nc, Eigen::RowVector3d::Zero());
  for (int i = 0; i < nv; ++i) mean[m.topo.component[i]] += P.row(i);
  const Eigen::RowVector3d target = centroid ? *centroid : m.rest_centroid;
  for (int c = 0; c < nc; ++c) mean[c] = target + m.component_offset[c] - mean[c] / m.component_size[c];
  for (int i = 0; i < nv; ++i) P.row(i) += mean[m.topo.component[i]];
  if (!P.allFinite()) throw Error("ACAP reconstruction: the solve produced non-finite positions");
  return P;
}

std::vector<MatrixX3d> AcapReconstructor::reconstruct(const std::vector<AcapFeatures>& features, int threads,
                                                      const ProgressCallback& progress,
                                                      const CancelToken* cancel) const {
  std::vector<MatrixX3d> out(features.size());
  acap_detail::parallel_for(
      static_cast<int>(features.size()), threads, [&](int s) { out[s] = reconstruct(features[s]); },
      "acap_reconstruct", progress, cancel);
  return out;
}

}  // namespace autodt
