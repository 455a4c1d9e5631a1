// Entropic (fused) Gromov-Wasserstein couplings between two finite metric spaces.
//
// Implements Peyre, Cuturi, Solomon 2016, "Gromov-Wasserstein Averaging of Kernel and Distance
// Matrices" (entropic GW by iterated Sinkhorn projections, square loss), with the linear term of
// Vayer, Chapel, Flamary, Tavenard, Courty 2019, "Optimal Transport for structured data with
// application on graphs" (fused GW). Our notes: shared/specs/correspondence.md.
//
// For uniform weights p = 1/#S, q = 1/#T the fused objective of a coupling P (#S by #T, rows summing
// to p, columns to q) is
//   E(P) = (1 - alpha) sum_{i,j,k,l} (Cs(i,k) - Ct(j,l))^2 P(i,j) P(k,l) + alpha sum_{i,j} M(i,j) P(i,j),
// alpha 0 being pure GW (structure only: a space and any isometric copy of it are equally good) and 1
// a plain optimal transport on M. Each iteration solves the entropic transport of the linearised cost
// (1 - alpha) 2 (L x P) + alpha M with Sinkhorn's algorithm (stabilised by absorbing the scalings into
// log-domain potentials), the mirror-descent step of Peyre et al. with step 1 / epsilon.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <vector>

#include "autodt/core/cancel.h"

namespace autodt {

struct GromovWassersteinOptions {
  double alpha = 0.0;     // weight of the linear term M, in [0, 1]
  double epsilon = 0.02;  // entropic regularisation, in the units of the costs (> 0)
  int starts = 5;         // start 0: the independent coupling p q^T; the others random couplings
  int max_iterations = 200;            // outer (linearisation) iterations per start
  int max_sinkhorn_iterations = 2000;  // per outer iteration
  double tolerance = 1e-7;             // outer: stop when the coupling moves less (L1, total mass 1)
  double sinkhorn_tolerance = 1e-9;    // Sinkhorn: stop when the row marginals are this close (L1)
  std::uint64_t seed = 1;              // of the random starts
  // Polled between the products and every 10 Sinkhorn iterations (large sets take seconds per outer
  // iteration): throws autodt::Cancelled.
  const CancelToken* cancel = nullptr;
  // Called after each outer iteration: the start (0-based), the iteration (1-based) and how far the
  // coupling moved (L1).
  std::function<void(int start, int iteration, double change)> on_iteration;
};

// coupling      #S by #T, the best start's coupling (rows sum to 1/#S, columns to 1/#T)
// log_coupling  #S by #T, log of coupling, exact where the coupling underflows (-cost/epsilon + f + g)
// objective     E(coupling) (no entropy), gw_term and linear_term its two sums before weighting
// start_objectives  E of every start's result, in start order; best_start the index of the smallest
struct GromovWassersteinResult {
  Eigen::MatrixXd coupling, log_coupling;
  double objective = 0, gw_term = 0, linear_term = 0;
  std::vector<double> start_objectives;
  int best_start = 0;
  int iterations = 0;  // outer iterations of the best start
};

// Cs  #S by #S and Ct  #T by #T symmetric within-set distances (any scale; callers usually scale each
// to max 1), M  #S by #T cross costs (ignored, and may be empty, when alpha is 0).
// Throws autodt::UsageError when a matrix is not square / symmetric / finite, the sizes disagree,
// a set has fewer than 2 elements, alpha lies outside [0, 1], epsilon <= 0 or starts < 1.
GromovWassersteinResult fused_gromov_wasserstein(const Eigen::MatrixXd& Cs, const Eigen::MatrixXd& Ct,
                                                 const Eigen::MatrixXd& M, const GromovWassersteinOptions& options);

// The entropic optimal transport between uniform weights for cost C (#S by #T): the coupling
// exp((f_i + g_j - C_ij) / epsilon) with rows summing to 1/#S and columns to 1/#T, returned as its
// logarithm. `f`, `g` (#S, #T) are the potentials: a warm start on input (resized to zero when their
// sizes do not match), the solution's on output. Returns the Sinkhorn iterations used.
// Polls `cancel` every 10 iterations (throws autodt::Cancelled).
int sinkhorn_log(const Eigen::MatrixXd& C, double epsilon, Eigen::VectorXd& f, Eigen::VectorXd& g,
                 Eigen::MatrixXd& log_coupling, int max_iterations = 2000, double tolerance = 1e-9,
                 const CancelToken* cancel = nullptr);

}  // namespace autodt
