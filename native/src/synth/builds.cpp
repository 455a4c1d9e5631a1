// The "builds" pair: two four-legged characters as far apart in build as a giraffe and an elephant,
// on the quadrupeds' skeleton and pose space; the "elephant" pair: the same two, the heavy one with
// large ears, and its trunk and ears moving on bones of their own.
#include "quadruped_body.h"

namespace autodt::synth {
namespace {

// Long thin legs (1.1 tall), a long steep neck, a small head and a long thin tail.
detail::Proportions lanky() {
  detail::Proportions p{"lanky long-necked quadruped",
                        1.25, 0.13, 0.15, 0.16,
                        0.09, 0.56, 0.54, 0.055, 0.042, 0.04,
                        0.8, 0.06, 0.28, 0.07, 0.045,
                        0.7, 0.035, 0.025,
                        0.045, 5200};
  p.neck_angle = 65;
  return p;
}

// A heavy body (twice the lanky one's girth) on short thick legs (0.6 to the shoulder against 1.2),
// a short thick neck (mostly inside the body and the head), a big head with a trunk, and a tail
// that shows less than half the lanky one's.
detail::Proportions heavy() {
  detail::Proportions p{"heavy trunked quadruped",
                        1.2, 0.3, 0.33, 0.32,
                        0.2, 0.26, 0.24, 0.12, 0.105, 0.1,
                        0.55, 0.17, 0.35, 0.2, 0.12,
                        0.65, 0.045, 0.025,
                        0.08, 7000};
  p.neck_angle = 30;
  p.head_angle = -40;
  p.trunk_length = 0.45;
  p.trunk_radius = 0.09;
  p.trunk_tip_radius = 0.04;
  return p;
}

}  // namespace

SyntheticPair make_builds_pair(const PairOptions& options) {
  return detail::make_gait_pair("builds", lanky(), heavy(), options);
}

SyntheticPair make_elephant_pair(const PairOptions& options) {
  detail::Proportions source = lanky(), target = heavy();
  source.trunk_and_ear_bones = target.trunk_and_ear_bones = true;
  target.name = "heavy quadruped with a swinging trunk and large ears";
  target.ear_length = 0.3;
  target.ear_radius = 0.11;
  return detail::make_gait_pair("elephant", source, target, options);
}

}  // namespace autodt::synth
