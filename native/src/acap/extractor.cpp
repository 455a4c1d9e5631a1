// ACAP feature extraction: per-vertex deformation gradients, polar decomposition, rotation
// logarithms, and the consistent choice of axis signs and angle cycles (shared/specs/acap.md §1-6).
#include <algorithm>
#include <cmath>
#include <deque>

#include <Eigen/Dense>
#include <Eigen/SparseCholesky>

#include "autodt/acap/acap.h"
#include "autodt/core/error.h"
#include "topology.h"

namespace autodt {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using acap_detail::Topology;

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;
// Below this angle a rotation's axis is numerically meaningless: such vertices take their
// neighbours' axis and stay out of the axis-sign energy.
constexpr double kNearZeroAngle = 1e-4;

// The principal logarithm of a rotation: R = exp(theta [omega]x), theta in [0, pi], |omega| = 1.
// Near 0 the axis comes from the skew part (whose length is sin theta), near pi from the symmetric
// part (R + R^T)/2 - cos theta I = (1 - cos theta) omega omega^T, so neither end divides by ~0.
void rotation_log(const Matrix3d& R, double& theta, Vector3d& omega) {
  const Vector3d v(0.5 * (R(2, 1) - R(1, 2)), 0.5 * (R(0, 2) - R(2, 0)), 0.5 * (R(1, 0) - R(0, 1)));
  const double s = v.norm();
  const double c = std::clamp(0.5 * (R.trace() - 1.0), -1.0, 1.0);
  theta = std::atan2(s, c);
  if (c >= 0.0) {
    omega = s > 0.0 ? Vector3d(v / s) : Vector3d::UnitX();
    return;
  }
  Matrix3d B = 0.5 * (R + R.transpose());
  B.diagonal().array() -= c;
  int k = 0;
  B.diagonal().maxCoeff(&k);
  omega = B.col(k).normalized();
  if (omega.dot(v) < 0.0) omega = -omega;
}

// The SVD route of polar() below, for any T.
// GCC 12 wrongly sees Eigen's 3x3 JacobiSVD read uninitialised singular values once inlined.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
__attribute__((noinline)) void polar_svd(const Matrix3d& T, Matrix3d& R, Matrix3d& S) {
  Eigen::JacobiSVD<Matrix3d> svd(T, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Matrix3d U = svd.matrixU();
  Vector3d sigma = svd.singularValues();
  const Matrix3d& W = svd.matrixV();
  if ((U * W.transpose()).determinant() < 0.0) {
    U.col(2) = -U.col(2);
    sigma(2) = -sigma(2);
  }
  R = U * W.transpose();
  S = W * sigma.asDiagonal() * W.transpose();
}
#pragma GCC diagnostic pop

// Polar decomposition T = R S, R a proper rotation and S symmetric (shared/specs/acap.md §3).
// Well-conditioned T with det T > 0 (nearly every vertex) take Higham's scaled Newton iteration
// X <- (g X + X^-T / g) / 2, g = (|X^-1|_F / |X|_F)^(1/2), which converges quadratically to the
// rotation in a handful of 3x3 inverses, several times faster than an SVD. The rest go through the
// SVD T = U Sigma W^T: R = U W^T, S = W Sigma W^T, a reflection turned into a rotation by negating
// the smallest singular value and its column of U.
void polar(const Matrix3d& T, Matrix3d& R, Matrix3d& S) {
  const double scale = T.squaredNorm();
  if (T.determinant() > 1e-6 * scale * std::sqrt(scale)) {
    Matrix3d X = T;
    for (int k = 0; k < 40; ++k) {
      const Matrix3d inverse = X.inverse();
      const double g = std::sqrt(std::sqrt(inverse.squaredNorm() / X.squaredNorm()));
      const Matrix3d next = 0.5 * (g * X + inverse.transpose() / g);
      const double change = (next - X).squaredNorm();
      X = next;
      if (change < 1e-20) break;
    }
    R = X;
    const Matrix3d RtT = R.transpose() * T;
    S = 0.5 * (RtT + RtT.transpose());
    return;
  }
  polar_svd(T, R, S);
}

// One frame between the fit and the choice of rotation representatives: the stretch columns of f
// are final, the rotations are the principal logarithms theta_i omega_i.
struct Frame {
  AcapFeatures f;
  std::vector<double> theta;
  std::vector<Vector3d> omega;
};

void set_rotation(AcapFeatures& f, int i, const Vector3d& r) {
  f(i, 0) = -r.z();
  f(i, 1) = r.y();
  f(i, 2) = -r.x();
}

Vector3d get_rotation(const AcapFeatures& f, int i) { return Vector3d(-f(i, 2), f(i, 1), -f(i, 0)); }

}  // namespace

struct AcapExtractor::Impl {
  MatrixX3d rest;
  MatrixX3i F;
  AcapOptions options;
  TieEdges ties;
  Topology topo;
  std::vector<Matrix3d> rest_inverse;  // A_i^-1, A_i = sum c e e^T + n n^T per vertex
  MatrixX3d rest_normal;               // the normal edges n_i

  void check_shape(const MatrixX3d& deformed, const std::string& what) const {
    if (deformed.rows() != rest.rows())
      throw Error("ACAP: " + what + " has " + std::to_string(deformed.rows()) + " vertices, the rest shape " +
                  std::to_string(rest.rows()));
    if (!deformed.allFinite()) throw Error("ACAP: " + what + " has non-finite coordinates");
  }

  // refine_integrable: the Gram matrix D D^T of the map D from gradients to the reconstruction's
  // right-hand side (one row per vertex and coordinate; each component's seed pinned), factored.
  std::vector<Vector3d> half_edge;  // (w_e / 2) (p_i - p_j) per edge: b_i += (T_i + T_j) half_edge
  std::vector<int> reduced;         // vertex -> unknown of the Gram system, -1 for a seed
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> gram;
  std::vector<int> order;   // breadth-first order from each component's seed, parents first
  std::vector<int> parent;  // -1 for seeds

  Frame fit(const MatrixX3d& deformed) const;
  void make_integrable(const MatrixX3d& deformed, std::vector<Matrix3d>& T) const;
  void factor_gram();
  // Fills the rotation columns of frame.f (see AcapConsistency); `reference` the previous frame.
  void choose_rotations(Frame& frame, const AcapFeatures* reference) const;
  void rotation_vectors(const Frame& frame, const std::vector<Vector3d>& seed_target, const AcapFeatures* reference,
                        std::vector<Vector3d>& r) const;
  void axes_then_cycles(const Frame& frame, const std::vector<Vector3d>& seed_target, std::vector<Vector3d>& r) const;
};

AcapExtractor::AcapExtractor(const MatrixX3d& rest, const MatrixX3i& F, const AcapOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.rest = rest;
  m.F = F;
  m.options = options;
  m.ties = acap_detail::resolve_ties(rest, F, options.ties, options.tie_options);
  m.topo = acap_detail::build_topology(rest, F, &m.ties);
  if (!(options.normal_edge_scale > 0.0) || !std::isfinite(options.normal_edge_scale))
    throw UsageError("ACAP normal_edge_scale must be a positive number");
  m.rest_normal = acap_detail::scaled_normals(m.topo, rest, F, options.normal_edge_scale);
  const int nv = m.topo.vertex_count;
  m.rest_inverse.resize(nv);
  for (int i = 0; i < nv; ++i) {
    Matrix3d A = m.rest_normal.row(i).transpose() * m.rest_normal.row(i);
    for (int k = m.topo.ring_begin[i]; k < m.topo.ring_begin[i + 1]; ++k) {
      const Vector3d e = (rest.row(i) - rest.row(m.topo.neighbour[k])).transpose();
      A += m.topo.edges.weights(m.topo.ring_edge[k]) * e * e.transpose();
    }
    // A is symmetric positive semi-definite; a vertex without a full-rank one-ring (isolated, or a
    // degenerate fan) gets the pseudo-inverse, which leaves the missing directions undeformed below.
    Eigen::SelfAdjointEigenSolver<Matrix3d> eig(A);
    const Vector3d lambda = eig.eigenvalues();
    Vector3d inv = Vector3d::Zero();
    for (int k = 0; k < 3; ++k)
      if (lambda(k) > 1e-12 * lambda.cwiseAbs().maxCoeff()) inv(k) = 1.0 / lambda(k);
    m.rest_inverse[i] = eig.eigenvectors() * inv.asDiagonal() * eig.eigenvectors().transpose();
  }
  if (options.refine_integrable) m.factor_gram();
  m.parent.assign(nv, -1);
  m.order.reserve(nv);
  std::vector<char> seen(nv, 0);
  for (int seed : m.topo.seed) {
    seen[seed] = 1;
    m.order.push_back(seed);
    for (std::size_t q = m.order.size() - 1; q < m.order.size(); ++q) {
      const int i = m.order[q];
      for (int k = m.topo.ring_begin[i]; k < m.topo.ring_begin[i + 1]; ++k) {
        const int j = m.topo.neighbour[k];
        if (seen[j]) continue;
        seen[j] = 1;
        m.parent[j] = i;
        m.order.push_back(j);
      }
    }
  }
}

AcapExtractor::~AcapExtractor() = default;
AcapExtractor::AcapExtractor(AcapExtractor&&) noexcept = default;
AcapExtractor& AcapExtractor::operator=(AcapExtractor&&) noexcept = default;

int AcapExtractor::vertex_count() const { return impl_->topo.vertex_count; }
const MatrixX3d& AcapExtractor::rest() const { return impl_->rest; }
const MatrixX3i& AcapExtractor::faces() const { return impl_->F; }
const TieEdges& AcapExtractor::ties() const { return impl_->ties; }

void AcapExtractor::Impl::factor_gram() {
  const int nv = topo.vertex_count;
  const Eigen::Index ne = topo.edges.weights.size();
  half_edge.resize(ne);
  reduced.assign(nv, 0);
  for (int s : topo.seed) reduced[s] = -1;
  int unknowns = 0;
  for (int i = 0; i < nv; ++i)
    if (reduced[i] >= 0) reduced[i] = unknowns++;
  // D: row of vertex i (reduced), columns 3k + a for component a of row c of T_k (the same for
  // every c). b_i = sum over edges (i, j) of (T_i + T_j) g_e, b_j the negative.
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(static_cast<std::size_t>(ne) * 12);
  for (Eigen::Index e = 0; e < ne; ++e) {
    const int i = topo.edges.edges(e, 0), j = topo.edges.edges(e, 1);
    half_edge[e] = 0.5 * topo.edges.weights(e) * (rest.row(i) - rest.row(j)).transpose();
    for (int a = 0; a < 3; ++a) {
      if (reduced[i] >= 0) {
        entries.emplace_back(reduced[i], 3 * i + a, half_edge[e](a));
        entries.emplace_back(reduced[i], 3 * j + a, half_edge[e](a));
      }
      if (reduced[j] >= 0) {
        entries.emplace_back(reduced[j], 3 * i + a, -half_edge[e](a));
        entries.emplace_back(reduced[j], 3 * j + a, -half_edge[e](a));
      }
    }
  }
  Eigen::SparseMatrix<double> D(unknowns, 3 * nv);
  D.setFromTriplets(entries.begin(), entries.end());
  const Eigen::SparseMatrix<double> G = D * D.transpose();
  if (unknowns > 0) {
    gram.compute(G);
    if (gram.info() != Eigen::Success) throw Error("ACAP refinement: factorising the rest shape's Gram matrix failed");
  }
}

// The smallest dT (sum of squared Frobenius norms) with D(T + dT) = L p, i.e. dT = D^T lambda with
// (D D^T) lambda = L p - D T: then the reconstruction's normal equations L p' = D(T + dT) have the
// deformed shape as their solution.
void AcapExtractor::Impl::make_integrable(const MatrixX3d& deformed, std::vector<Matrix3d>& T) const {
  const int nv = topo.vertex_count;
  Eigen::Matrix<double, Eigen::Dynamic, 3> residual = Eigen::Matrix<double, Eigen::Dynamic, 3>::Zero(nv, 3);
  for (Eigen::Index e = 0; e < topo.edges.weights.size(); ++e) {
    const int i = topo.edges.edges(e, 0), j = topo.edges.edges(e, 1);
    const Eigen::RowVector3d s = topo.edges.weights(e) * (deformed.row(i) - deformed.row(j)) -
                                 ((T[i] + T[j]) * half_edge[e]).transpose();
    residual.row(i) += s;
    residual.row(j) -= s;
  }
  Eigen::Matrix<double, Eigen::Dynamic, 3> rhs(gram.rows(), 3);
  for (int i = 0; i < nv; ++i)
    if (reduced[i] >= 0) rhs.row(reduced[i]) = residual.row(i);
  if (rhs.rows() == 0) return;
  const Eigen::Matrix<double, Eigen::Dynamic, 3> x = gram.solve(rhs);
  auto lambda = [&](int i) { return reduced[i] < 0 ? Vector3d::Zero().eval() : Vector3d(x.row(reduced[i]).transpose()); };
  for (Eigen::Index e = 0; e < topo.edges.weights.size(); ++e) {
    const int i = topo.edges.edges(e, 0), j = topo.edges.edges(e, 1);
    const Matrix3d d = (lambda(i) - lambda(j)) * half_edge[e].transpose();
    T[i] += d;
    T[j] += d;
  }
}

Frame AcapExtractor::Impl::fit(const MatrixX3d& deformed) const {
  const int nv = topo.vertex_count;
  const MatrixX3d normal = acap_detail::scaled_normals(topo, deformed, F, options.normal_edge_scale);
  Frame frame{AcapFeatures(nv, 9), std::vector<double>(nv), std::vector<Vector3d>(nv)};
  std::vector<Matrix3d> gradient(nv);
  for (int i = 0; i < nv; ++i) {
    Matrix3d& T = gradient[i];
    if (topo.degree(i) == 0) {
      T.setIdentity();
    } else {
      Matrix3d B = normal.row(i).transpose() * rest_normal.row(i);
      for (int k = topo.ring_begin[i]; k < topo.ring_begin[i + 1]; ++k) {
        const int j = topo.neighbour[k];
        const double w = topo.edges.weights(topo.ring_edge[k]);
        B.noalias() += (w * (deformed.row(i) - deformed.row(j))).transpose() * (rest.row(i) - rest.row(j));
      }
      T.noalias() = B * rest_inverse[i];
    }
  }
  if (options.refine_integrable) make_integrable(deformed, gradient);
  for (int i = 0; i < nv; ++i) {
    Matrix3d R, S;
    polar(gradient[i], R, S);
    rotation_log(R, frame.theta[i], frame.omega[i]);
    frame.f(i, 3) = S(0, 0);
    frame.f(i, 4) = S(0, 1);
    frame.f(i, 5) = S(0, 2);
    frame.f(i, 6) = S(1, 1);
    frame.f(i, 7) = S(1, 2);
    frame.f(i, 8) = S(2, 2);
  }
  return frame;
}

// AcapConsistency::kRotationVectors: every representative (theta_i + 2 pi k) omega_i, k any integer
// (which covers both the axis sign and the cycle), chosen to minimise
//   E = sum over edges of |r_i - r_j|^2,
// the roughness of the very numbers the networks see. Breadth-first from each seed (the seed nearest
// to its target, every later vertex nearest to the mean of its already placed neighbours), then
// Gauss-Seidel sweeps that move a vertex to the representative nearest to its neighbours' mean
// (the exact minimiser of its terms) while that strictly lowers E. A near-zero rotation has no
// usable axis; its representatives are taken as base + 2 pi k u with u the direction of the target
// (every full turn is the identity), which is off by at most its tiny angle.
void AcapExtractor::Impl::rotation_vectors(const Frame& frame, const std::vector<Vector3d>& seed_target,
                                           const AcapFeatures* reference, std::vector<Vector3d>& r) const {
  const int nv = topo.vertex_count;
  const double lambda = reference ? options.temporal_weight : 0.0;
  auto nearest = [&](int i, const Vector3d& target) -> Vector3d {
    const Vector3d base = frame.theta[i] * frame.omega[i];
    if (frame.theta[i] >= kNearZeroAngle) {
      const double k = std::round((target.dot(frame.omega[i]) - frame.theta[i]) / kTwoPi);
      return base + kTwoPi * k * frame.omega[i];
    }
    const double n = target.norm();
    const double k = std::round(n / kTwoPi);
    return k == 0.0 ? base : Vector3d(base + (kTwoPi * k / n) * target);
  };
  // The minimiser's target for vertex i: the mean of its (placed) neighbours and, with weight lambda,
  // its own rotation in the previous frame.
  auto neighbour_mean = [&](int i, const std::vector<char>* placed) {
    Vector3d sum = lambda > 0.0 ? Vector3d(lambda * get_rotation(*reference, i)) : Vector3d::Zero();
    double count = lambda;
    for (int k = topo.ring_begin[i]; k < topo.ring_begin[i + 1]; ++k) {
      const int j = topo.neighbour[k];
      if (placed && !(*placed)[j]) continue;
      sum += r[j];
      count += 1.0;
    }
    return Vector3d(count > 0.0 ? Vector3d(sum / count) : sum);
  };
  r.assign(nv, Vector3d::Zero());
  std::vector<char> placed(nv, 0);
  for (int i : order) {
    r[i] = nearest(i, parent[i] < 0 ? seed_target[topo.component[i]] : neighbour_mean(i, &placed));
    placed[i] = 1;
  }
  for (int sweep = 0; sweep < options.max_refinement_sweeps; ++sweep) {
    bool changed = false;
    for (int i = 0; i < nv; ++i) {
      if (topo.degree(i) == 0) continue;
      const Vector3d mean = neighbour_mean(i, nullptr);
      const Vector3d candidate = nearest(i, mean);
      if ((candidate - mean).squaredNorm() < (r[i] - mean).squaredNorm() - 1e-12) {
        r[i] = candidate;
        changed = true;
      }
    }
    if (!changed) break;
  }
}

// AcapConsistency::kAxesThenCycles, the authors' scheme (shared/specs/acap.md §5): axis signs, then
// angle cycles, each by breadth-first propagation from every component's seed, then Gauss-Seidel
// sweeps that change one vertex while that strictly lowers
//   E_axis  = - sum over edges of a_i . a_j   (a_i = s_i omega_i; edges with a near-zero angle skipped)
//   E_cycle =   sum over edges of (phi_i - phi_j)^2,   phi_i = s_i theta_i + 2 pi t_i,   r_i = phi_i a_i.
// Both energies are unchanged when every cycle of a component moves by one turn; that shift is chosen
// so the seed is nearest to its target.
void AcapExtractor::Impl::axes_then_cycles(const Frame& frame, const std::vector<Vector3d>& seed_target,
                                           std::vector<Vector3d>& r) const {
  const int nv = topo.vertex_count;
  const std::vector<double>& theta = frame.theta;
  const std::vector<Vector3d>& omega = frame.omega;
  std::vector<char> zero(nv);
  for (int i = 0; i < nv; ++i) zero[i] = theta[i] < kNearZeroAngle;
  std::vector<Vector3d> axis(nv);
  // Axis signs: a child turns its axis towards its parent's; a near-zero rotation takes the parent's.
  for (int i : order) {
    const int p = parent[i];
    if (zero[i])
      axis[i] = p < 0 ? omega[i] : axis[p];
    else
      axis[i] = (p >= 0 && omega[i].dot(axis[p]) < 0.0) ? Vector3d(-omega[i]) : omega[i];
  }
  for (int sweep = 0; sweep < options.max_refinement_sweeps; ++sweep) {
    bool changed = false;
    for (int i = 0; i < nv; ++i) {
      if (zero[i]) continue;
      Vector3d sum = Vector3d::Zero();
      for (int k = topo.ring_begin[i]; k < topo.ring_begin[i + 1]; ++k)
        if (!zero[topo.neighbour[k]]) sum += axis[topo.neighbour[k]];
      if (axis[i].dot(sum) < -1e-12) {
        axis[i] = -axis[i];
        changed = true;
      }
    }
    if (!changed) break;
  }
  // Near-zero rotations take the axis of the nearest rotation that has one, so that a full turn moves
  // them along with their neighbours.
  {
    std::deque<int> queue;
    std::vector<char> done(nv, 0);
    for (int i = 0; i < nv; ++i)
      if (!zero[i]) {
        done[i] = 1;
        queue.push_back(i);
      }
    while (!queue.empty()) {
      const int i = queue.front();
      queue.pop_front();
      for (int k = topo.ring_begin[i]; k < topo.ring_begin[i + 1]; ++k) {
        const int j = topo.neighbour[k];
        if (done[j]) continue;
        done[j] = 1;
        axis[j] = axis[i];
        queue.push_back(j);
      }
    }
  }
  // Angle cycles: phi0_i the signed principal angle, the child inherits its parent's cycle count,
  // adjusted by one when the angles differ by more than pi.
  std::vector<double> phi0(nv), phi(nv);
  std::vector<int> t(nv, 0);
  for (int i = 0; i < nv; ++i) phi0[i] = theta[i] * omega[i].dot(axis[i]);
  for (int i : order) {
    const int p = parent[i];
    t[i] = p < 0 ? 0 : static_cast<int>(std::lround((phi[p] - phi0[i]) / kTwoPi));
    phi[i] = phi0[i] + kTwoPi * t[i];
  }
  auto local_energy = [&](int i, double value) {
    double e = 0.0;
    for (int k = topo.ring_begin[i]; k < topo.ring_begin[i + 1]; ++k) {
      const double d = value - phi[topo.neighbour[k]];
      e += d * d;
    }
    return e;
  };
  for (int sweep = 0; sweep < options.max_refinement_sweeps; ++sweep) {
    bool changed = false;
    for (int i = 0; i < nv; ++i) {
      const int degree = topo.degree(i);
      if (degree == 0) continue;
      double mean = 0.0;
      for (int k = topo.ring_begin[i]; k < topo.ring_begin[i + 1]; ++k) mean += phi[topo.neighbour[k]];
      mean /= degree;
      const int best = static_cast<int>(std::lround((mean - phi0[i]) / kTwoPi));
      if (best == t[i]) continue;
      const double candidate = phi0[i] + kTwoPi * best;
      if (local_energy(i, candidate) < local_energy(i, phi[i]) - 1e-12) {
        t[i] = best;
        phi[i] = candidate;
        changed = true;
      }
    }
    if (!changed) break;
  }
  // r_i = theta_i omega_i + 2 pi t_i a_i (exactly phi_i a_i unless the angle is near zero).
  r.resize(nv);
  for (int i = 0; i < nv; ++i) r[i] = theta[i] * omega[i] + kTwoPi * t[i] * axis[i];
  const int nc = static_cast<int>(topo.seed.size());
  std::vector<long> shift(nc);
  for (int c = 0; c < nc; ++c) {
    const int s = topo.seed[c];
    shift[c] = std::lround(axis[s].dot(seed_target[c] - r[s]) / kTwoPi);
  }
  for (int i = 0; i < nv; ++i) r[i] += kTwoPi * shift[topo.component[i]] * axis[i];
}

void AcapExtractor::Impl::choose_rotations(Frame& frame, const AcapFeatures* reference) const {
  std::vector<Vector3d> seed_target(topo.seed.size(), Vector3d::Zero());
  if (reference)
    for (std::size_t c = 0; c < topo.seed.size(); ++c) seed_target[c] = get_rotation(*reference, topo.seed[c]);
  std::vector<Vector3d> r;
  if (options.consistency == AcapConsistency::kAxesThenCycles)
    axes_then_cycles(frame, seed_target, r);
  else
    rotation_vectors(frame, seed_target, reference, r);
  for (int i = 0; i < topo.vertex_count; ++i) set_rotation(frame.f, i, r[i]);
}

AcapFeatures AcapExtractor::features(const MatrixX3d& deformed, const AcapFeatures* previous) const {
  impl_->check_shape(deformed, "deformed shape");
  if (previous && previous->rows() != deformed.rows())
    throw Error("ACAP: previous features have " + std::to_string(previous->rows()) + " rows, expected " +
                std::to_string(deformed.rows()));
  Frame frame = impl_->fit(deformed);
  impl_->choose_rotations(frame, previous);
  return std::move(frame.f);
}

std::vector<AcapFeatures> AcapExtractor::features(const std::vector<MatrixX3d>& shapes, int threads,
                                                  const ProgressCallback& progress, const CancelToken* cancel,
                                                  const AcapFeatures* previous) const {
  for (std::size_t s = 0; s < shapes.size(); ++s) impl_->check_shape(shapes[s], "shape " + std::to_string(s));
  if (previous && previous->rows() != impl_->rest.rows())
    throw Error("ACAP: previous features have " + std::to_string(previous->rows()) + " rows, expected " +
                std::to_string(impl_->rest.rows()));
  std::vector<Frame> frames(shapes.size());
  acap_detail::parallel_for(
      static_cast<int>(shapes.size()), threads, [&](int s) { frames[s] = impl_->fit(shapes[s]); }, "acap_features",
      progress, cancel);
  // Each frame's representatives depend on the previous frame's, so this part runs in order.
  std::vector<AcapFeatures> out(shapes.size());
  for (std::size_t s = 0; s < shapes.size(); ++s) {
    impl_->choose_rotations(frames[s], s == 0 ? previous : &out[s - 1]);
    out[s] = std::move(frames[s].f);
  }
  return out;
}

}  // namespace autodt
