#include "vcgan/choice.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "autodt/core/error.h"
#include "autodt/eval/evaluate.h"
#include "autodt/lfd/lfd.h"
#include "autodt/match/correspondence.h"

namespace autodt::vcgan {
namespace {

// The partners stop judging when a candidate's results agree with their sources this many times
// better than the partners do. Measured agreements of the best candidate (fast preset, seed 1): 0.96
// (quadrupeds), 0.98 (builds), 0.96 (cat -> lion), 1.02 (lion -> cat), all sets sampling the same
// poses; 0.47 for the robots, whose two sets are different dances (scripts/bench-quality.sh).
constexpr double kPartnerTrust = 1.5;

// Two candidates' agreements differ by more than chance when the mean of their per-pair differences
// exceeds this many standard errors of it.
constexpr double kAgreementStandardErrors = 2.0;

// Per i, the relative view distance of source descriptor i to result descriptor i.
Eigen::VectorXd paired_distances(const std::vector<LfdDescriptor>& sources, const LfdDescriptor& source_rest,
                                 const std::vector<LfdDescriptor>& results, const LfdDescriptor& target_rest) {
  return relative_view_distances(sources, source_rest, results, target_rest).diagonal();
}

// Whether the agreements a (per pair) are worse than the best's b by more than chance.
bool clearly_worse(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  const Eigen::ArrayXd d = (a - b).array();
  const double n = static_cast<double>(d.size()), mean = d.mean();
  if (n < 2) return mean > 0;
  const double standard_error = std::sqrt((d - mean).square().sum() / (n - 1) / n);
  return mean > kAgreementStandardErrors * standard_error;
}

}  // namespace

TransferChoice choose_transfer(const TransferModel& model, const std::vector<MatrixX3d>& held_sources,
                               const std::vector<MatrixX3d>& partners,
                               const std::vector<std::pair<std::string, TransferMethod>>& candidates, int threads,
                               const std::function<void(int, int)>& step, const CancelToken* cancel) {
  const int n = static_cast<int>(held_sources.size());
  if (n < 1 || partners.size() != held_sources.size() || candidates.empty())
    throw UsageError("choose_transfer needs held-out shapes, as many partners and a candidate");
  const int total = static_cast<int>(candidates.size()) * 2 * n + 2 * n + 2;
  int done = 0;
  const auto count = [&](const ProgressEvent&) { step(++done, total); };
  const auto descriptors = [&](const std::vector<MatrixX3d>& shapes, const MatrixX3i& F) {
    return lfd_descriptors(shapes, F, threads, count, cancel);
  };
  const LfdDescriptor source_rest = descriptors({model.source_rest()}, model.source_faces()).front();
  const LfdDescriptor target_rest = descriptors({model.target_rest()}, model.target_faces()).front();
  const std::vector<LfdDescriptor> sources = descriptors(held_sources, model.source_faces());
  const double partner_distance =
      paired_distances(sources, source_rest, descriptors(partners, model.target_faces()), target_rest).mean();
  const double unit = std::max(partner_distance, std::numeric_limits<double>::min());
  std::map<std::string, Eigen::VectorXd> per_pair;

  TransferChoice out;
  for (const auto& [name, method] : candidates) {
    TransferOptions options;
    options.method = method;
    options.threads = threads;
    std::vector<MatrixX3d> results;
    CandidateScore score;
    for (int i = 0; i < n; ++i) {
      if (cancel) cancel->throw_if_cancelled();
      results.push_back(model.transfer({held_sources[static_cast<size_t>(i)]}, options).front());
      score.error += eval::shape_error(results.back(), partners[static_cast<size_t>(i)]).error_rigid;
      step(++done, total);
    }
    score.error /= n;
    per_pair[name] = paired_distances(sources, source_rest, descriptors(results, model.target_faces()), target_rest) / unit;
    score.agreement = per_pair[name].mean();
    out.candidates[name] = score;
  }
  const auto best_agreement = std::min_element(out.candidates.begin(), out.candidates.end(), [](const auto& a, const auto& b) {
                                return a.second.agreement < b.second.agreement;
                              })->first;
  out.chosen = best_agreement;
  out.partners_judge = out.candidates.at(best_agreement).agreement * kPartnerTrust >= 1.0;
  if (!out.partners_judge) return out;
  for (const auto& [name, score] : out.candidates) {
    if (clearly_worse(per_pair.at(name), per_pair.at(best_agreement))) continue;
    out.tied.push_back(name);
    if (score.error < out.candidates.at(out.chosen).error) out.chosen = name;
  }
  return out;
}

}  // namespace autodt::vcgan
