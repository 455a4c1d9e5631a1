// The "quadrupeds" pair: a slender long-legged animal and a stout short-legged one on one skeleton;
// the "parts" pair: the same two with eyes, hooves and a collar as separate pieces.
#include "quadruped_body.h"

namespace autodt::synth {
namespace {

const detail::Proportions kSlender{"slender long-legged quadruped",
                                   1.1, 0.15, 0.16, 0.17,
                                   0.095, 0.46, 0.44, 0.062, 0.05, 0.045,
                                   0.45, 0.07, 0.30, 0.08, 0.05,
                                   0.45, 0.045, 0.035,
                                   0.05, 4600};
const detail::Proportions kStout{"stout short-legged quadruped",
                                 1.1, 0.21, 0.23, 0.22,
                                 0.13, 0.34, 0.32, 0.085, 0.07, 0.06,
                                 0.4, 0.13, 0.26, 0.13, 0.085,
                                 0.5, 0.065, 0.04,
                                 0.07, 6400};

}  // namespace

SyntheticPair make_quadrupeds_pair(const PairOptions& options) {
  return detail::make_gait_pair("quadrupeds", kSlender, kStout, options);
}

SyntheticPair make_parts_pair(const PairOptions& options) {
  detail::Proportions source = kSlender, target = kStout;
  source.name += " of 8 parts";
  target.name += " of 8 parts";
  source.separate_parts = target.separate_parts = true;
  return detail::make_gait_pair("parts", source, target, options);
}

}  // namespace autodt::synth
