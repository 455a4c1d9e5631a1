// The "quadrupeds" pair: a slender long-legged animal and a stout short-legged one on one skeleton.
//
// Each body is the smooth union of one round cone per bone, polygonised by surface nets; each vertex
// is weighted to the bones whose cones it lies nearest to, measured in units of the cone's local
// radius, so that a thin leg does not claim the belly of a thick torso above it.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "autodt/core/error.h"
#include "internal.h"

namespace autodt::synth {
namespace {

constexpr int kBones = 13;
enum Bone { SpineRear, SpineFront, Neck, Head, Tail, FLUpper, FLLower, FRUpper, FRLower, HLUpper, HLLower, HRUpper, HRLower };
const char* const kBoneNames[kBones] = {"spine_rear", "spine_front", "neck",       "head",     "tail",
                                        "front_left_upper", "front_left_lower", "front_right_upper", "front_right_lower",
                                        "hind_left_upper",  "hind_left_lower",  "hind_right_upper",  "hind_right_lower"};

struct Proportions {
  std::string name;
  double body_length, rear_radius, mid_radius, front_radius;
  double leg_spread, upper_leg, lower_leg, leg_top_radius, knee_radius, foot_radius;
  double neck_length, neck_radius, head_length, head_radius, snout_radius;
  double tail_length, tail_radius, tail_tip_radius;
  double blend;            // smooth-union width
  int target_vertices;
};

// A round cone: the segment a -> b swept by a sphere whose radius goes linearly from ra to rb.
struct Cone {
  Eigen::Vector3d a, b;
  double ra, rb;
  // Distance to the axis segment and the radius at the nearest axis point.
  void nearest(const Eigen::Vector3d& p, double& distance, double& radius) const {
    const Eigen::Vector3d ab = b - a;
    const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    distance = (p - (a + t * ab)).norm();
    radius = ra + t * (rb - ra);
  }
  double value(const Eigen::Vector3d& p) const {
    double d, r;
    nearest(p, d, r);
    return d - r;
  }
};

double smooth_min(double a, double b, double k) {
  const double h = std::max(k - std::abs(a - b), 0.0) / k;
  return std::min(a, b) - h * h * k / 4;
}

Eigen::Vector3d direction(double degrees) {
  const double a = degrees * M_PI / 180;
  return {std::cos(a), std::sin(a), 0};
}

// x forward, y up, z to the right; feet on y = 0.
void build(const Proportions& p, Skeleton& s, std::vector<Cone>& cones) {
  const double leg_top = p.foot_radius + p.lower_leg + p.upper_leg;
  const double spine = leg_top + 0.35 * p.mid_radius;
  const double hip = -p.body_length / 2, shoulder = p.body_length / 2;
  const Eigen::Vector3d mid(0, spine, 0), rear(hip, spine, 0), front(shoulder, spine, 0);
  const Eigen::Vector3d neck_top = front + p.neck_length * direction(55);
  const Eigen::Vector3d snout = neck_top + p.head_length * direction(-25);
  const Eigen::Vector3d tail_end = rear + p.tail_length * direction(180 + 40);
  s = Skeleton{};
  cones.clear();
  auto add = [&](int parent, Eigen::Vector3d head, Eigen::Vector3d tail, Cone cone) {
    s.names.push_back(kBoneNames[s.size()]);
    s.parent.push_back(parent);
    s.head.push_back(head);
    s.tail.push_back(tail);
    cones.push_back(cone);
  };
  add(-1, mid, rear, {mid, rear - Eigen::Vector3d(0.08 * p.body_length, 0, 0), p.mid_radius, p.rear_radius});
  add(SpineRear, mid, front, {mid, front + Eigen::Vector3d(0.04 * p.body_length, 0, 0), p.mid_radius, p.front_radius});
  add(SpineFront, front, neck_top, {front, neck_top, 0.75 * p.front_radius, p.neck_radius});
  add(Neck, neck_top, snout, {neck_top, snout, p.head_radius, p.snout_radius});
  add(SpineRear, rear, tail_end, {rear, tail_end, p.tail_radius, p.tail_tip_radius});
  for (int leg = 0; leg < 4; ++leg) {
    const bool front_leg = leg < 2, left = leg % 2 == 0;
    const double x = front_leg ? shoulder - 0.1 * p.body_length : hip + 0.1 * p.body_length;
    const double z = left ? -p.leg_spread : p.leg_spread;
    const Eigen::Vector3d top(x, leg_top, z), knee(x, p.foot_radius + p.lower_leg, z), foot(x, p.foot_radius, z);
    add(front_leg ? SpineFront : SpineRear, top, knee, {top, knee, p.leg_top_radius, p.knee_radius});
    add(static_cast<int>(s.size()) - 1, knee, foot, {knee, foot, p.knee_radius, p.foot_radius});
  }
}

Character quadruped(const Proportions& p, double density) {
  Character c;
  c.name = p.name;
  std::vector<Cone> cones;
  build(p, c.skeleton, cones);
  const detail::ImplicitFunction body = [&cones, &p](const Eigen::Vector3d& x) {
    double f = cones.front().value(x);
    for (std::size_t i = 1; i < cones.size(); ++i) f = smooth_min(f, cones[i].value(x), p.blend);
    return f;
  };
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = Eigen::Vector3d::Constant(-1e9);
  for (const auto& cone : cones)
    for (const auto& [point, radius] : {std::pair{cone.a, cone.ra}, std::pair{cone.b, cone.rb}}) {
      lo = lo.cwiseMin(point - Eigen::Vector3d::Constant(radius + p.blend));
      hi = hi.cwiseMax(point + Eigen::Vector3d::Constant(radius + p.blend));
    }
  // The vertex count goes with 1 / spacing^2: one trial polygonisation calibrates the spacing.
  const double trial_h = 0.04;
  const Mesh trial = detail::polygonise(body, lo, hi, trial_h, p.name);
  const double h = trial_h * std::sqrt(static_cast<double>(trial.V.rows()) / (p.target_vertices * density));
  c.rest = detail::polygonise(body, lo, hi, h, p.name);
  if (c.rest.V.rows() < 3000 * density || c.rest.V.rows() > 10000 * density)
    throw Error("the " + p.name + " came out with " + std::to_string(c.rest.V.rows()) + " vertices, outside " +
                std::to_string(static_cast<long>(3000 * density)) + ".." + std::to_string(static_cast<long>(10000 * density)));

  // Weights: Gaussian in the excess of the radius-relative distance over the vertex's nearest cone.
  const double width = 0.3;
  c.weights = Eigen::MatrixXd::Zero(c.rest.V.rows(), kBones);
  for (Eigen::Index v = 0; v < c.rest.V.rows(); ++v) {
    const Eigen::Vector3d x = c.rest.V.row(v).transpose();
    double relative[kBones];
    double nearest = 1e9;
    for (int b = 0; b < kBones; ++b) {
      double d, r;
      cones[b].nearest(x, d, r);
      relative[b] = d / r;
      nearest = std::min(nearest, relative[b]);
    }
    for (int b = 0; b < kBones; ++b) {
      const double e = (relative[b] - nearest) / width;
      c.weights(v, b) = e < 4 ? std::exp(-e * e) : 0.0;
    }
    c.weights.row(v) /= c.weights.row(v).sum();
  }
  return c;
}

const Proportions kSlender{"slender long-legged quadruped",
                           1.1, 0.15, 0.16, 0.17,
                           0.095, 0.46, 0.44, 0.062, 0.05, 0.045,
                           0.45, 0.07, 0.30, 0.08, 0.05,
                           0.45, 0.045, 0.035,
                           0.05, 4600};
const Proportions kStout{"stout short-legged quadruped",
                         1.1, 0.21, 0.23, 0.22,
                         0.13, 0.34, 0.32, 0.085, 0.07, 0.06,
                         0.4, 0.13, 0.26, 0.13, 0.085,
                         0.5, 0.065, 0.04,
                         0.07, 6400};

Pose rest_pose() {
  Pose p;
  p.rotations.assign(kBones, Eigen::Vector3d::Zero());
  p.label = "rest";
  return p;
}

// A walk (legs a quarter cycle apart) or a transverse gallop (pairs of legs nearly together, the
// spine flexing), at a random phase and amplitude, then every joint perturbed at random.
Pose gait_pose(detail::Rng& rng) {
  Pose p = rest_pose();
  const bool gallop = rng.uniform() < 0.5;
  const double phase = rng.uniform(), amplitude = rng.uniform(0.7, 1.1);
  p.label = gallop ? "gallop" : "walk";
  p.params = {{"phase", phase}, {"amplitude", amplitude}};
  const double cycle = 2 * M_PI * phase;
  // Leg order: front left, front right, hind left, hind right.
  const double walk_offsets[4] = {0.25, 0.75, 0.0, 0.5}, gallop_offsets[4] = {0.45, 0.55, 0.0, 0.1};
  // Small enough that a front and a hind leg swinging towards each other do not cross.
  const double upper_amplitude = gallop ? 0.36 : 0.3, lower_amplitude = gallop ? 0.8 : 0.55;
  for (int leg = 0; leg < 4; ++leg) {
    const double psi = cycle + 2 * M_PI * (gallop ? gallop_offsets[leg] : walk_offsets[leg]);
    const double swing = 0.5 + 0.5 * std::cos(psi);  // 1 mid-swing, when the leg moves forward
    p.rotations[FLUpper + 2 * leg].z() = amplitude * upper_amplitude * std::sin(psi);
    p.rotations[FLLower + 2 * leg].z() = -amplitude * lower_amplitude * swing * swing;
  }
  if (gallop) {
    p.rotations[SpineRear].z() = 0.06 * amplitude * std::sin(cycle + 2);
    p.rotations[SpineFront].z() = 0.16 * amplitude * std::sin(cycle);
    p.rotations[Neck].z() = 0.2 * amplitude * std::sin(cycle + 1);
  } else {
    p.rotations[SpineFront].z() = 0.03 * amplitude * std::sin(2 * cycle);
    p.rotations[SpineFront].y() = 0.06 * amplitude * std::sin(cycle);
    p.rotations[Neck].z() = 0.08 * amplitude * std::sin(2 * cycle);
  }
  p.rotations[Head].z() = -0.6 * p.rotations[Neck].z();
  p.rotations[Tail].z() = 0.2 + 0.1 * std::sin(cycle);
  p.rotations[Tail].y() = 0.25 * amplitude * std::sin(cycle + 0.5);
  for (int b = 0; b < kBones; ++b)
    for (int axis = 0; axis < 3; ++axis) p.rotations[b][axis] += (b == SpineRear ? 0.01 : 0.02) * rng.normal();
  return p;
}

}  // namespace

SyntheticPair make_quadrupeds_pair(const PairOptions& options) {
  SyntheticPair pair;
  pair.name = "quadrupeds";
  pair.seed = options.seed;
  pair.density = options.density;
  pair.source = quadruped(kSlender, options.density);
  pair.target = quadruped(kStout, options.density);
  detail::Rng source_rng = detail::stream(options.seed, "quadrupeds/source_train");
  detail::Rng target_rng = detail::stream(options.seed, "quadrupeds/target_train");
  detail::Rng test_rng = detail::stream(options.seed, "quadrupeds/test");
  pair.source_train.push_back(rest_pose());
  pair.target_train.push_back(rest_pose());
  for (int i = 1; i < options.train; ++i) {
    pair.source_train.push_back(gait_pose(source_rng));
    pair.target_train.push_back(gait_pose(target_rng));
  }
  for (int i = 0; i < options.test; ++i) pair.test.push_back(gait_pose(test_rng));
  return pair;
}

}  // namespace autodt::synth
