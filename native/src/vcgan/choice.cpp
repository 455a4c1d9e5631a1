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
                               const std::vector<MatrixX3d>& partners, const std::vector<ChoiceCandidate>& candidates,
                               int threads, const std::function<void(int, int)>& step, const CancelToken* cancel) {
  const int n = static_cast<int>(held_sources.size());
  if (n < 1 || partners.size() != held_sources.size() || candidates.empty() || !candidates.front().refines.empty())
    throw UsageError("choose_transfer needs held-out shapes, as many partners and a candidate judged by the agreement");
  for (size_t k = 0; k < candidates.size(); ++k) {
    const auto& c = candidates[k];
    if (!c.refines.empty() && std::none_of(candidates.begin(), candidates.begin() + static_cast<std::ptrdiff_t>(k),
                                           [&](const ChoiceCandidate& b) { return b.name == c.refines; }))
      throw UsageError("choose_transfer: candidate " + c.name + " refines " + c.refines + ", which is no candidate before it");
  }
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
  std::map<std::string, Eigen::VectorXd> per_pair, per_pair_error;

  TransferChoice out;
  for (const auto& candidate : candidates) {
    TransferOptions options;
    options.method = candidate.method;
    options.threads = threads;
    std::vector<MatrixX3d> results;
    Eigen::VectorXd& errors = per_pair_error[candidate.name] = Eigen::VectorXd::Zero(n);
    for (int i = 0; i < n; ++i) {
      if (cancel) cancel->throw_if_cancelled();
      results.push_back(model.transfer({held_sources[static_cast<size_t>(i)]}, options).front());
      errors[i] = eval::shape_error(results.back(), partners[static_cast<size_t>(i)]).error_rigid;
      step(++done, total);
    }
    const Eigen::VectorXd& agreements = per_pair[candidate.name] =
        paired_distances(sources, source_rest, descriptors(results, model.target_faces()), target_rest) / unit;
    out.candidates[candidate.name] = CandidateScore{errors.mean(), agreements.mean()};
  }
  const auto judged = [&](const std::string& name) {
    return std::any_of(candidates.begin(), candidates.end(),
                       [&](const ChoiceCandidate& c) { return c.name == name && c.refines.empty(); });
  };
  std::string best_agreement;
  for (const auto& [name, score] : out.candidates)
    if (judged(name) && (best_agreement.empty() || score.agreement < out.candidates.at(best_agreement).agreement))
      best_agreement = name;
  out.chosen = best_agreement;
  out.partners_judge = out.candidates.at(best_agreement).agreement * kPartnerTrust >= 1.0;
  if (!out.partners_judge) return out;
  const auto fitted = [&](const std::string& name) {
    return std::any_of(candidates.begin(), candidates.end(),
                       [&](const ChoiceCandidate& c) { return c.name == name && c.fitted_to_partners; });
  };
  for (const auto& [name, score] : out.candidates)
    if (judged(name) && !clearly_worse(per_pair.at(name), per_pair.at(best_agreement))) out.tied.push_back(name);
  out.unfitted_preferred = std::any_of(out.tied.begin(), out.tied.end(), [&](const std::string& name) { return !fitted(name); }) &&
                           std::any_of(out.tied.begin(), out.tied.end(), fitted);
  out.chosen.clear();
  for (const auto& name : out.tied) {
    if (out.unfitted_preferred && fitted(name)) continue;
    if (out.chosen.empty() || out.candidates.at(name).error < out.candidates.at(out.chosen).error) out.chosen = name;
  }
  for (const auto& c : candidates) {
    if (c.refines != out.chosen || !clearly_worse(per_pair_error.at(c.refines), per_pair_error.at(c.name))) continue;
    out.refined = c.refines;
    out.chosen = c.name;
    break;
  }
  return out;
}

}  // namespace autodt::vcgan
