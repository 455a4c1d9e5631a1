#include "autodt/match/correspondence.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <exception>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "autodt/core/error.h"
#include "autodt/core/threads.h"
#include "autodt/match/gromov_wasserstein.h"

namespace autodt {
namespace {

// Scaled to [0, 1] (a constant matrix becomes 0).
Eigen::MatrixXd unit_range(const Eigen::MatrixXd& m) {
  const double lo = m.minCoeff(), span = m.maxCoeff() - lo;
  return span > 0 ? Eigen::MatrixXd((m.array() - lo) / span) : Eigen::MatrixXd::Zero(m.rows(), m.cols());
}

// Scaled to max 1 (within-set distances are >= 0 with a zero diagonal).
Eigen::MatrixXd unit_max(const Eigen::MatrixXd& m) {
  const double hi = m.maxCoeff();
  return hi > 0 ? Eigen::MatrixXd(m / hi) : m;
}

std::vector<int> row_argmax(const Eigen::MatrixXd& m) {
  std::vector<int> out(m.rows());
  for (Eigen::Index i = 0; i < m.rows(); ++i) m.row(i).maxCoeff(&out[i]);
  return out;
}

void check_candidates(const CorrespondenceOptions& o) {
  if (o.alphas.empty() || o.epsilons.empty()) throw UsageError("correspondence: no candidate alpha or epsilon");
  for (double a : o.alphas)
    if (!(a >= 0 && a <= 1)) throw UsageError("correspondence: alpha " + std::to_string(a) + " lies outside [0, 1]");
  for (double e : o.epsilons)
    if (!(e > 0) || !std::isfinite(e)) throw UsageError("correspondence: epsilon must be > 0");
  if (!(o.hubness >= 0 && o.hubness <= 1)) throw UsageError("correspondence: hubness lambda lies outside [0, 1]");
  if (o.starts < 1) throw UsageError("correspondence: starts must be at least 1");
  if (!(o.tolerance >= 0 && o.tolerance <= 1)) throw UsageError("correspondence: tolerance lies outside [0, 1]");
  if (o.sample < 2) throw UsageError("correspondence: the sample must hold at least 2 shapes");
}

// The rows a set of n shapes is solved on (see CorrespondenceOptions::sample): all of them when n <=
// sample, else one drawn from each of `sample` runs of consecutive rows. mt19937_64's stream is fixed
// by the standard (its distributions are not), so the sample is the same everywhere.
std::vector<int> sample_rows(int n, int sample, std::mt19937_64& rng) {
  std::vector<int> rows;
  if (n <= sample) {
    for (int i = 0; i < n; ++i) rows.push_back(i);
    return rows;
  }
  for (int k = 0; k < sample; ++k) {
    const auto begin = static_cast<std::uint64_t>(k) * n / sample, end = static_cast<std::uint64_t>(k + 1) * n / sample;
    rows.push_back(static_cast<int>(begin + rng() % (end - begin)));
  }
  return rows;
}

// The log coupling of the whole sets from a sample's coupling P (rows_s by rows_t of the scaled
// distances cs, ct; cross the whole sets' cross term): one more step of fused_gromov_wasserstein's
// mirror descent, from P taken as a coupling of the whole sets that leaves the other shapes out. The
// linearised square loss of shapes i, j is sum_kl (cs(i, k) - ct(j, l))^2 P(k, l) over the sample,
// how i's distances to the sampled source shapes agree with j's to their partners, so every shape,
// sampled or not, is placed by the structure and cross term that placed the sample.
Eigen::MatrixXd whole_log_coupling(const Eigen::MatrixXd& cs, const Eigen::MatrixXd& ct, const Eigen::MatrixXd& cross,
                                   const std::vector<int>& rows_s, const std::vector<int>& rows_t,
                                   const Eigen::MatrixXd& P, double alpha, double epsilon, const CancelToken* cancel) {
  const Eigen::MatrixXd A = cs(Eigen::all, rows_s), B = ct(rows_t, Eigen::all);
  const Eigen::VectorXd p = P.rowwise().sum();
  const Eigen::RowVectorXd q = P.colwise().sum();
  const Eigen::MatrixXd loss = (A.cwiseProduct(A) * p).replicate(1, ct.rows()) +
                               (q * B.cwiseProduct(B)).replicate(cs.rows(), 1) - 2.0 * (A * P) * B;
  const Eigen::MatrixXd cost = (1.0 - alpha) * 2.0 * loss + alpha * cross;
  const GromovWassersteinOptions defaults;
  Eigen::VectorXd f, g;
  Eigen::MatrixXd log_coupling;
  sinkhorn_log(cost, epsilon, f, g, log_coupling, defaults.max_sinkhorn_iterations, defaults.sinkhorn_tolerance, cancel);
  return log_coupling;
}

void check_features(const std::vector<AcapFeatures>& features) {
  if (features.empty()) throw UsageError("pose distances: the set is empty");
  const Eigen::Index V = features.front().rows();
  for (std::size_t i = 0; i < features.size(); ++i) {
    if (features[i].rows() != V) {
      throw UsageError("pose distances: shape " + std::to_string(i) + " has " + std::to_string(features[i].rows()) +
                       " vertices, shape 0 has " + std::to_string(V));
    }
  }
}

// row(i) for i in [0, n) on up to `threads` threads (0: all cores; the caller's is one), rows taken in
// turn; stops early when cancelled or a row throws, then throws autodt::Cancelled or that error.
template <class Row>
void parallel_rows(std::size_t n, int threads, const CancelToken* cancel, const Row& row) {
  std::atomic<std::size_t> next{0};
  std::atomic<bool> stop{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  const auto work = [&] {
    try {
      for (std::size_t i; !stop && !(cancel && cancel->cancelled()) && (i = next++) < n;) row(i);
    } catch (...) {
      const std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
      stop = true;
    }
  };
  const int t = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(resolve_thread_count(threads)), std::max<std::size_t>(n, 1)));
  std::vector<std::thread> pool;
  for (int k = 1; k < t; ++k) pool.emplace_back(work);
  work();
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
  if (cancel) cancel->throw_if_cancelled();
}

}  // namespace

Eigen::MatrixXd pose_distance_matrix(const std::vector<AcapFeatures>& features, PoseDistance kind,
                                     const CancelToken* cancel, const ProgressCallback& progress) {
  check_features(features);
  const Eigen::Index V = features.front().rows();
  const int channels = kind == PoseDistance::kAcapRotations ? 3 : 9;
  const int n = static_cast<int>(features.size());
  const long pairs = static_cast<long>(n) * (n - 1) / 2;
  const auto started = std::chrono::steady_clock::now();
  double reported = -1;
  long done = 0;
  Eigen::MatrixXd d = Eigen::MatrixXd::Zero(n, n);
  for (int a = 0; a < n; ++a) {
    if (cancel) cancel->throw_if_cancelled();
    for (int b = a + 1; b < n; ++b) {
      const double sq = (features[a].leftCols(channels) - features[b].leftCols(channels)).squaredNorm();
      d(a, b) = d(b, a) = std::sqrt(sq / std::max<Eigen::Index>(V, 1));
    }
    done += n - 1 - a;
    if (!progress) continue;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    if (a + 1 < n && elapsed - reported < 0.2) continue;
    reported = elapsed;
    ProgressEvent e;
    e.stage = "pose_distances";
    e.iteration = done;
    e.total = pairs;
    e.elapsed_s = elapsed;
    if (done > 0) e.eta_s = elapsed / static_cast<double>(done) * static_cast<double>(pairs - done);
    progress(e);
  }
  return d;
}

Eigen::MatrixXd relative_view_distances(const std::vector<LfdDescriptor>& source, const LfdDescriptor& source_rest,
                                        const std::vector<LfdDescriptor>& target, const LfdDescriptor& target_rest,
                                        int threads, const CancelToken* cancel) {
  if (source.empty() || target.empty()) throw UsageError("relative view distances: a set is empty");
  // Per byte weight of lfd_view_cost: ART 1, Fourier 2, circularity 2, eccentricity 1.
  std::array<std::int16_t, kLfdDescriptorBytes> weight;
  for (int b = 0; b < kLfdDescriptorBytes; ++b) {
    const int k = b % kLfdBytesPerView;
    weight[b] = k < kLfdArtBytes ? 1 : k < kLfdArtBytes + kLfdFourierBytes ? 2 : k == kLfdArtBytes + kLfdFourierBytes ? 2 : 1;
  }
  // Each weighted change lies in [-510, 510] and a pair's sum below 2^23: whole numbers in 16 and 32
  // bits, contiguous per shape, the same sums as in doubles (all exact) at a fraction of the time (2000
  // by 2000 shapes took minutes of strided double rows).
  using Changes = std::vector<std::array<std::int16_t, kLfdDescriptorBytes>>;
  const auto change = [&](const std::vector<LfdDescriptor>& d, const LfdDescriptor& rest) {
    Changes m(d.size());
    for (std::size_t i = 0; i < d.size(); ++i)
      for (int b = 0; b < kLfdDescriptorBytes; ++b)
        m[i][b] = static_cast<std::int16_t>(weight[b] * (int(d[i].bytes[b]) - int(rest.bytes[b])));
    return m;
  };
  const Changes a = change(source, source_rest), b = change(target, target_rest);
  Eigen::MatrixXd out(static_cast<Eigen::Index>(a.size()), static_cast<Eigen::Index>(b.size()));
  parallel_rows(a.size(), threads, cancel, [&](std::size_t i) {
    for (std::size_t j = 0; j < b.size(); ++j) {
      std::int32_t sum = 0;
      for (int k = 0; k < kLfdDescriptorBytes; ++k) sum += std::abs(a[i][k] - b[j][k]);
      out(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = sum;
    }
  });
  return out;
}

Eigen::MatrixXd hubness_corrected(const Eigen::MatrixXd& d, double lambda) {
  const Eigen::VectorXd rows = d.rowwise().mean();
  const Eigen::RowVectorXd cols = d.colwise().mean();
  return d - lambda * (rows.replicate(1, d.cols()) + cols.replicate(d.rows(), 1) -
                       Eigen::MatrixXd::Constant(d.rows(), d.cols(), d.mean()));
}

Eigen::MatrixXd summed_cross_terms(const Eigen::MatrixXd& a, double lambda_a, const Eigen::MatrixXd& b, double lambda_b) {
  if (a.size() == 0 || a.rows() != b.rows() || a.cols() != b.cols())
    throw UsageError("cross terms: " + std::to_string(a.rows()) + " by " + std::to_string(a.cols()) + " and " +
                     std::to_string(b.rows()) + " by " + std::to_string(b.cols()) + " cannot be summed");
  if (!a.allFinite() || !b.allFinite()) throw UsageError("cross terms: non-finite entries");
  for (double lambda : {lambda_a, lambda_b})
    if (!(lambda >= 0 && lambda <= 1)) throw UsageError("cross terms: hubness lambda lies outside [0, 1]");
  return unit_range(hubness_corrected(a, lambda_a)) + unit_range(hubness_corrected(b, lambda_b));
}

Correspondence correspondence_from_distances(const Eigen::MatrixXd& Cs, const Eigen::MatrixXd& Ct,
                                             const Eigen::MatrixXd& cross_distances, const CorrespondenceOptions& o) {
  check_candidates(o);
  if (cross_distances.rows() != Cs.rows() || cross_distances.cols() != Ct.rows()) {
    throw UsageError("correspondence: the cross distances are " + std::to_string(cross_distances.rows()) + " by " +
                     std::to_string(cross_distances.cols()) + ", the sets have " + std::to_string(Cs.rows()) + " and " +
                     std::to_string(Ct.rows()) + " shapes");
  }
  if (!cross_distances.allFinite()) throw UsageError("correspondence: the cross distances have non-finite entries");
  const Eigen::MatrixXd cs = unit_max(Cs), ct = unit_max(Ct);
  const Eigen::MatrixXd cross = unit_range(hubness_corrected(cross_distances, o.hubness));

  // Large sets are solved on a sample of each (CorrespondenceOptions::sample); at most `sample` shapes,
  // the whole set as it is.
  std::mt19937_64 rng(o.seed);
  const std::vector<int> rows_s = sample_rows(static_cast<int>(cs.rows()), o.sample, rng);
  const std::vector<int> rows_t = sample_rows(static_cast<int>(ct.rows()), o.sample, rng);
  const bool sampled = static_cast<Eigen::Index>(rows_s.size()) < cs.rows() || static_cast<Eigen::Index>(rows_t.size()) < ct.rows();
  Eigen::MatrixXd sample_cs, sample_ct, sample_cross;
  if (sampled) {
    sample_cs = cs(rows_s, rows_s);
    sample_ct = ct(rows_t, rows_t);
    sample_cross = cross(rows_s, rows_t);
  }
  const Eigen::MatrixXd& solve_cs = sampled ? sample_cs : cs;
  const Eigen::MatrixXd& solve_ct = sampled ? sample_ct : ct;
  const Eigen::MatrixXd& solve_cross = sampled ? sample_cross : cross;

  Correspondence out;
  const long steps = o.starts + (sampled ? 1 : 0);  // per candidate
  const long solves = static_cast<long>(o.epsilons.size() * o.alphas.size()) * steps;
  const auto started = std::chrono::steady_clock::now();
  double reported = -1;
  const auto report = [&](long iteration, double alpha, int outer_iteration, double change, bool now) {
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    if (!o.progress || (!now && elapsed - reported < 0.2)) return;
    reported = elapsed;
    ProgressEvent e;
    e.stage = "correspondence";
    e.iteration = iteration;
    e.total = solves;
    e.losses = {{"alpha", alpha}, {"outer_iteration", outer_iteration}, {"change", change}};
    e.elapsed_s = elapsed;
    if (e.iteration > 0) e.eta_s = elapsed / static_cast<double>(e.iteration) * static_cast<double>(solves - e.iteration);
    o.progress(e);
  };
  if (sampled && o.progress) {
    ProgressEvent e;
    e.stage = "correspondence";
    e.message = "solved on a sample of " + std::to_string(rows_s.size()) + " x " + std::to_string(rows_t.size()) +
                " of the " + std::to_string(cs.rows()) + " x " + std::to_string(ct.rows()) +
                " shapes, the others placed by the sample's coupling";
    o.progress(e);
  }
  for (double epsilon : o.epsilons) {
    for (double alpha : o.alphas) {
      GromovWassersteinOptions g;
      g.alpha = alpha;
      g.epsilon = epsilon;
      g.starts = o.starts;
      g.seed = o.seed;
      g.cancel = o.cancel;
      const long before = static_cast<long>(out.candidates.size()) * steps;
      if (o.progress) {
        g.on_iteration = [&](int start, int iteration, double change) { report(before + start, alpha, iteration, change, false); };
      }
      const GromovWassersteinResult r = fused_gromov_wasserstein(solve_cs, solve_ct, solve_cross, g);
      CorrespondenceCandidate c;
      c.alpha = alpha;
      c.epsilon = epsilon;
      c.objective = r.objective;
      c.gw_term = r.gw_term;
      c.linear_term = r.linear_term;
      if (sampled) {
        // Said at once: the whole sets' transport is the longest single step (seconds at 2000 shapes).
        report(before + o.starts, alpha, 0, 0, true);
        const Eigen::MatrixXd log_coupling =
            whole_log_coupling(cs, ct, cross, rows_s, rows_t, r.coupling, alpha, epsilon, o.cancel);
        c.partner = row_argmax(log_coupling);
        c.distance = -epsilon * log_coupling;
      } else {
        c.partner = row_argmax(r.coupling);
        c.distance = -epsilon * r.log_coupling;
      }
      c.distance.array() -= c.distance.minCoeff();
      out.candidates.push_back(c);
    }
  }
  // Unsupervised choice: the candidate whose partner map keeps the within-set distances best; among
  // those within the tolerance of the best, the largest alpha (the distortion of a finite sample is
  // noisy, and where structure is indifferent the cross term is what breaks its symmetries).
  double best_score = INFINITY;
  for (auto& c : out.candidates) {
    double sum = 0;
    for (Eigen::Index a = 0; a < cs.rows(); ++a)
      for (Eigen::Index b = 0; b < cs.rows(); ++b) sum += std::pow(cs(a, b) - ct(c.partner[a], c.partner[b]), 2);
    c.score = sum / static_cast<double>(cs.rows() * cs.rows());
    best_score = std::min(best_score, c.score);
  }
  std::size_t chosen = 0;
  bool found = false;
  for (std::size_t k = 0; k < out.candidates.size(); ++k) {
    const auto& c = out.candidates[k];
    if (c.score > best_score * (1 + o.tolerance)) continue;
    const auto& o = out.candidates[chosen];
    if (!found || c.alpha > o.alpha || (c.alpha == o.alpha && c.score < o.score)) chosen = k, found = true;
  }
  const auto& c = out.candidates[chosen];
  out.alpha = c.alpha;
  out.epsilon = c.epsilon;
  out.score = c.score;
  out.partner = c.partner;
  out.distance = c.distance;
  return out;
}

Correspondence correspond(const std::vector<AcapFeatures>& source, const std::vector<AcapFeatures>& target,
                          const Eigen::MatrixXd& cross, const CorrespondenceOptions& options) {
  return correspondence_from_distances(pose_distance_matrix(source, options.within, options.cancel, options.progress),
                                       pose_distance_matrix(target, options.within, options.cancel, options.progress),
                                       cross, options);
}

PoseSignals pose_signals(const std::vector<MatrixX3d>& source, const MatrixX3d& source_rest, const MatrixX3i& source_F,
                         const std::vector<MatrixX3d>& target, const MatrixX3d& target_rest, const MatrixX3i& target_F,
                         int threads, const ProgressCallback& progress, const CancelToken* cancel) {
  const auto ds = lfd_descriptors(source, source_F, threads, progress, cancel);
  const auto dt = lfd_descriptors(target, target_F, threads, progress, cancel);
  const auto rest_ds = lfd_descriptors({source_rest}, source_F, 1, {}, cancel).front();
  const auto rest_dt = lfd_descriptors({target_rest}, target_F, 1, {}, cancel).front();
  PoseSignals out;
  out.source = AcapExtractor(source_rest, source_F).features(source, threads, {}, cancel);
  out.target = AcapExtractor(target_rest, target_F).features(target, threads, {}, cancel);
  out.relative_views = relative_view_distances(ds, rest_ds, dt, rest_dt, threads, cancel);
  return out;
}

Correspondence correspond_shapes(const std::vector<MatrixX3d>& source, const MatrixX3d& source_rest,
                                 const MatrixX3i& source_F, const std::vector<MatrixX3d>& target,
                                 const MatrixX3d& target_rest, const MatrixX3i& target_F, int threads,
                                 const ProgressCallback& progress, const CancelToken* cancel,
                                 const CorrespondenceOptions& options) {
  const PoseSignals p = pose_signals(source, source_rest, source_F, target, target_rest, target_F, threads, progress, cancel);
  CorrespondenceOptions solve = options;
  if (!solve.progress) solve.progress = progress;
  if (!solve.cancel) solve.cancel = cancel;
  return correspond(p.source, p.target, p.relative_views, solve);
}

}  // namespace autodt
