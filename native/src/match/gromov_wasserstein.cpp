#include "autodt/match/gromov_wasserstein.h"

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <string>

#include "autodt/core/error.h"

namespace autodt {
namespace {

// splitmix64: a fixed, portable stream (std distributions are implementation-defined).
struct SplitMix {
  std::uint64_t state;
  double uniform() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) * 0x1.0p-53;
  }
};

void check_distances(const Eigen::MatrixXd& C, const char* name) {
  if (C.rows() != C.cols()) throw UsageError(std::string("Gromov-Wasserstein: ") + name + " is not square");
  if (C.rows() < 2) throw UsageError(std::string("Gromov-Wasserstein: ") + name + " has fewer than 2 elements");
  if (!C.allFinite()) throw UsageError(std::string("Gromov-Wasserstein: ") + name + " has non-finite entries");
  const double scale = std::max(1.0, C.cwiseAbs().maxCoeff());
  if ((C - C.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale) {
    throw UsageError(std::string("Gromov-Wasserstein: ") + name + " is not symmetric");
  }
}

// Log-domain half steps: f_i = eps log p_i - eps LSE_j((g_j - C_ij) / eps), and the same for g.
void update_rows(const Eigen::MatrixXd& C, double epsilon, const Eigen::VectorXd& g, Eigen::VectorXd& f) {
  const double log_p = -std::log(static_cast<double>(C.rows()));
  for (Eigen::Index i = 0; i < C.rows(); ++i) {
    const Eigen::RowVectorXd a = (g.transpose() - C.row(i)) / epsilon;
    const double m = a.maxCoeff();
    f(i) = epsilon * (log_p - m - std::log((a.array() - m).exp().sum()));
  }
}
void update_cols(const Eigen::MatrixXd& C, double epsilon, const Eigen::VectorXd& f, Eigen::VectorXd& g) {
  const double log_q = -std::log(static_cast<double>(C.cols()));
  for (Eigen::Index j = 0; j < C.cols(); ++j) {
    const Eigen::VectorXd a = (f - C.col(j)) / epsilon;
    const double m = a.maxCoeff();
    g(j) = epsilon * (log_q - m - std::log((a.array() - m).exp().sum()));
  }
}

}  // namespace

int sinkhorn_log(const Eigen::MatrixXd& C, double epsilon, Eigen::VectorXd& f, Eigen::VectorXd& g,
                 Eigen::MatrixXd& log_coupling, int max_iterations, double tolerance, const CancelToken* cancel) {
  const Eigen::Index S = C.rows(), T = C.cols();
  if (f.size() != S) f = Eigen::VectorXd::Zero(S);
  if (g.size() != T) g = Eigen::VectorXd::Zero(T);
  const Eigen::VectorXd p = Eigen::VectorXd::Constant(S, 1.0 / S);
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(T, 1.0 / T);
  // Stabilised scaling iterations (Schmitzer 2019): the kernel carries the potentials, the scalings
  // u, v stay near 1 and are absorbed into the potentials before they over- or underflow.
  constexpr double kAbsorb = 1e30;
  int it = 0;
  while (it < max_iterations) {
    // One exact log-domain step first, so every row of the kernel sums to its weight (no underflow).
    update_cols(C, epsilon, f, g);
    update_rows(C, epsilon, g, f);
    ++it;
    const Eigen::MatrixXd K = ((f.replicate(1, T) + g.transpose().replicate(S, 1) - C) / epsilon).array().exp().matrix();
    Eigen::VectorXd u = Eigen::VectorXd::Ones(S), v = Eigen::VectorXd::Ones(T);
    bool converged = false, absorb = false;
    while (it < max_iterations) {
      v = q.cwiseQuotient(K.transpose() * u);
      const Eigen::VectorXd Kv = K * v;
      ++it;
      if (it % 10 == 0 && cancel) cancel->throw_if_cancelled();
      if (it % 10 == 0 && (u.cwiseProduct(Kv) - p).cwiseAbs().sum() < tolerance) {
        converged = true;
        break;
      }
      u = p.cwiseQuotient(Kv);
      if (!u.allFinite() || !v.allFinite() || u.maxCoeff() > kAbsorb || v.maxCoeff() > kAbsorb ||
          u.minCoeff() < 1 / kAbsorb || v.minCoeff() < 1 / kAbsorb) {
        absorb = true;
        break;
      }
    }
    if (u.allFinite() && v.allFinite() && u.minCoeff() > 0 && v.minCoeff() > 0) {
      f += epsilon * u.array().log().matrix();
      g += epsilon * v.array().log().matrix();
    }
    if (converged || !absorb) break;
  }
  log_coupling = (f.replicate(1, T) + g.transpose().replicate(S, 1) - C) / epsilon;
  return it;
}

GromovWassersteinResult fused_gromov_wasserstein(const Eigen::MatrixXd& Cs, const Eigen::MatrixXd& Ct,
                                                 const Eigen::MatrixXd& M, const GromovWassersteinOptions& o) {
  check_distances(Cs, "the source distance matrix");
  check_distances(Ct, "the target distance matrix");
  if (!(o.alpha >= 0 && o.alpha <= 1)) throw UsageError("Gromov-Wasserstein: alpha must lie in [0, 1]");
  if (!(o.epsilon > 0) || !std::isfinite(o.epsilon)) throw UsageError("Gromov-Wasserstein: epsilon must be > 0");
  if (o.starts < 1) throw UsageError("Gromov-Wasserstein: starts must be at least 1");
  const Eigen::Index S = Cs.rows(), T = Ct.rows();
  if (o.alpha > 0) {
    if (M.rows() != S || M.cols() != T) {
      throw UsageError("Gromov-Wasserstein: the cross cost matrix is " + std::to_string(M.rows()) + " by " +
                       std::to_string(M.cols()) + ", expected " + std::to_string(S) + " by " + std::to_string(T));
    }
    if (!M.allFinite()) throw UsageError("Gromov-Wasserstein: the cross cost matrix has non-finite entries");
  }
  const Eigen::MatrixXd linear = o.alpha > 0 ? M : Eigen::MatrixXd::Zero(S, T);

  // Square loss (Peyre et al. 2016, prop. 1): L x P = constC - 2 Cs P Ct, constC = Cs.^2 p 1' + 1 q' Ct.^2.
  const Eigen::VectorXd p = Eigen::VectorXd::Constant(S, 1.0 / S), q = Eigen::VectorXd::Constant(T, 1.0 / T);
  const Eigen::MatrixXd constC = (Cs.cwiseProduct(Cs) * p).replicate(1, T) +
                                 (Ct.cwiseProduct(Ct) * q).transpose().replicate(S, 1);
  auto tensor = [&](const Eigen::MatrixXd& P) -> Eigen::MatrixXd { return constC - 2.0 * Cs * P * Ct; };

  GromovWassersteinResult best;
  best.objective = std::numeric_limits<double>::infinity();
  SplitMix rng{o.seed * 0x2545F4914F6CDD1Dull + 17};
  for (int start = 0; start < o.starts; ++start) {
    Eigen::MatrixXd P = Eigen::MatrixXd::Constant(S, T, 1.0 / (S * T)), logP;
    Eigen::VectorXd f, g;
    if (start > 0) {  // a random, fairly peaked coupling
      Eigen::MatrixXd R(S, T);
      for (Eigen::Index i = 0; i < S; ++i)
        for (Eigen::Index j = 0; j < T; ++j) R(i, j) = rng.uniform();
      sinkhorn_log(R, o.epsilon, f, g, logP, o.max_sinkhorn_iterations, o.sinkhorn_tolerance, o.cancel);
      P = logP.array().exp().matrix();
      f.resize(0);
      g.resize(0);
    }
    int it = 0;
    for (; it < o.max_iterations; ++it) {
      if (o.cancel) o.cancel->throw_if_cancelled();
      const Eigen::MatrixXd cost = (1.0 - o.alpha) * 2.0 * tensor(P) + o.alpha * linear;
      sinkhorn_log(cost, o.epsilon, f, g, logP, o.max_sinkhorn_iterations, o.sinkhorn_tolerance, o.cancel);
      const Eigen::MatrixXd next = logP.array().exp().matrix();
      const double change = (next - P).cwiseAbs().sum();
      P = next;
      if (o.on_iteration) o.on_iteration(start, it + 1, change);
      if (change < o.tolerance) break;
    }
    const double gw = tensor(P).cwiseProduct(P).sum(), lin = linear.cwiseProduct(P).sum();
    const double objective = (1.0 - o.alpha) * gw + o.alpha * lin;
    best.start_objectives.push_back(objective);
    if (objective < best.objective) {
      best.objective = objective;
      best.gw_term = gw;
      best.linear_term = lin;
      best.coupling = P;
      best.log_coupling = logP;
      best.best_start = start;
      best.iterations = std::min(it + 1, o.max_iterations);
    }
  }
  return best;
}

}  // namespace autodt
