// Four-legged characters of round cones on one skeleton, and their gait poses (shared by the
// "quadrupeds", "builds", "parts" and "elephant" pairs).
#include "quadruped_body.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "autodt/core/error.h"

namespace autodt::synth::detail {
namespace {

constexpr int kBones = kQuadrupedBones;
enum Bone { SpineRear, SpineFront, Neck, Head, Tail, FLUpper, FLLower, FRUpper, FRLower, HLUpper, HLLower, HRUpper, HRLower,
            TrunkBase, TrunkTip, LeftEar, RightEar };
const char* const kBoneNames[kElephantBones] = {
    "spine_rear",      "spine_front",      "neck",       "head",      "tail", "front_left_upper", "front_left_lower",
    "front_right_upper", "front_right_lower", "hind_left_upper", "hind_left_lower", "hind_right_upper", "hind_right_lower",
    "trunk_base",      "trunk_tip",        "left_ear",   "right_ear"};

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

// A cone and the bone that moves it (a bone may own several cones: the head owns the trunk's).
struct Part {
  Cone cone;
  int bone;
};

double smooth_min(double a, double b, double k) {
  const double h = std::max(k - std::abs(a - b), 0.0) / k;
  return std::min(a, b) - h * h * k / 4;
}

Eigen::Vector3d direction(double degrees) {
  const double a = degrees * M_PI / 180;
  return {std::cos(a), std::sin(a), 0};
}

void build(const Proportions& p, Skeleton& s, std::vector<Part>& parts) {
  const double leg_top = p.foot_radius + p.lower_leg + p.upper_leg;
  const double spine = leg_top + 0.35 * p.mid_radius;
  const double hip = -p.body_length / 2, shoulder = p.body_length / 2;
  const Eigen::Vector3d mid(0, spine, 0), rear(hip, spine, 0), front(shoulder, spine, 0);
  const Eigen::Vector3d neck_top = front + p.neck_length * direction(p.neck_angle);
  const Eigen::Vector3d snout = neck_top + p.head_length * direction(p.head_angle);
  const Eigen::Vector3d tail_end = rear + p.tail_length * direction(180 + 40);
  s = Skeleton{};
  parts.clear();
  auto add_bone = [&](int parent, Eigen::Vector3d head, Eigen::Vector3d tail) {
    s.names.push_back(kBoneNames[s.size()]);
    s.parent.push_back(parent);
    s.head.push_back(head);
    s.tail.push_back(tail);
  };
  auto add = [&](int parent, Eigen::Vector3d head, Eigen::Vector3d tail, Cone cone) {
    parts.push_back({cone, s.size()});
    add_bone(parent, head, tail);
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
  const Eigen::Vector3d bend = snout + 0.6 * p.trunk_length * direction(-80);
  const Eigen::Vector3d tip = bend + 0.4 * p.trunk_length * direction(-105);
  if (p.trunk_length > 0) {
    const double bend_radius = 0.5 * (p.trunk_radius + p.trunk_tip_radius);
    parts.push_back({{snout, bend, p.trunk_radius, bend_radius}, p.trunk_and_ear_bones ? TrunkBase : Head});
    parts.push_back({{bend, tip, bend_radius, p.trunk_tip_radius}, p.trunk_and_ear_bones ? TrunkTip : Head});
  }
  if (!p.trunk_and_ear_bones) return;
  add_bone(Head, snout, bend);
  add_bone(TrunkBase, bend, tip);
  // The ears leave the head a fifth of the way from its back, at its side.
  const Eigen::Vector3d root_axis = neck_top + 0.2 * (snout - neck_top);
  const double head_r = p.head_radius + 0.2 * (p.snout_radius - p.head_radius);
  for (const double side : {-1.0, 1.0}) {
    const Eigen::Vector3d root = root_axis + Eigen::Vector3d(0, 0.2 * head_r, side * 0.8 * head_r);
    const Eigen::Vector3d rim = root + p.ear_length * Eigen::Vector3d(-0.35, -0.45, side * 0.8).normalized();
    if (p.ear_length > 0) parts.push_back({{root, rim, 0.35 * p.ear_radius, p.ear_radius}, s.size()});
    add_bone(Head, root, rim);
  }
}

// Appends `piece` to `mesh` (its own vertices and faces: a separate part).
void append(Mesh& mesh, const Mesh& piece) {
  const Eigen::Index nv = mesh.V.rows(), nf = mesh.F.rows();
  mesh.V.conservativeResize(nv + piece.V.rows(), 3);
  mesh.V.bottomRows(piece.V.rows()) = piece.V;
  mesh.F.conservativeResize(nf + piece.F.rows(), 3);
  mesh.F.bottomRows(piece.F.rows()) = piece.F.array() + static_cast<int>(nv);
}

// The pieces of Proportions::separate_parts on skeleton s, each polygonised at spacing h or finer
// (at least a few cells across its thinnest part, so a small eye is still a sphere).
void add_separate_parts(const Proportions& p, const Skeleton& s, double h, Mesh& mesh) {
  // Eyes: on the head cone (neck_top -> snout) a third of the way, facing out and a little up.
  const Eigen::Vector3d head_a = s.head[Head], head_b = s.tail[Head];
  const double t = 0.35, r = p.head_radius + t * (p.snout_radius - p.head_radius);
  const Eigen::Vector3d axis_point = head_a + t * (head_b - head_a);
  const double eye_radius = 0.4 * r;
  for (const double side : {-1.0, 1.0}) {
    const Eigen::Vector3d centre = axis_point + 0.95 * r * Eigen::Vector3d(0, 0.45, side).normalized();
    const ImplicitFunction eye = [centre, eye_radius](const Eigen::Vector3d& x) { return (x - centre).norm() - eye_radius; };
    const Eigen::Vector3d margin = Eigen::Vector3d::Constant(1.5 * eye_radius);
    append(mesh, polygonise(eye, centre - margin, centre + margin, std::min(h, eye_radius / 3), p.name + " eye"));
  }
  // Hooves: a round cone around the end of each lower leg, a little wider than the foot.
  for (int leg = 0; leg < 4; ++leg) {
    const Eigen::Vector3d foot = s.tail[FLLower + 2 * leg];
    const Cone hoof{foot + Eigen::Vector3d(0, 1.6 * p.foot_radius, 0), foot - Eigen::Vector3d(0, 0.2 * p.foot_radius, 0),
                    1.2 * p.foot_radius, 1.3 * p.foot_radius};
    const ImplicitFunction f = [hoof](const Eigen::Vector3d& x) { return hoof.value(x); };
    const Eigen::Vector3d margin = Eigen::Vector3d::Constant(2 * p.foot_radius);
    append(mesh, polygonise(f, hoof.b - margin, hoof.a + margin, std::min(h, p.foot_radius / 2), p.name + " hoof"));
  }
  // Collar: a torus around the neck a quarter of the way up, its inside just clear of the neck.
  const Eigen::Vector3d neck_a = s.head[Neck], neck_b = s.tail[Neck];
  const Eigen::Vector3d axis = (neck_b - neck_a).normalized();
  const double neck_r = 0.75 * p.front_radius + 0.25 * (p.neck_radius - 0.75 * p.front_radius);
  const Eigen::Vector3d centre = neck_a + 0.25 * (neck_b - neck_a);
  const double minor = 0.25 * neck_r, major = 1.15 * neck_r + minor;
  const ImplicitFunction collar = [=](const Eigen::Vector3d& x) {
    const Eigen::Vector3d q = x - centre;
    const double along = q.dot(axis), radial = (q - along * axis).norm();
    return std::hypot(radial - major, along) - minor;
  };
  const Eigen::Vector3d margin = Eigen::Vector3d::Constant(major + 2 * minor);
  append(mesh, polygonise(collar, centre - margin, centre + margin, std::min(h, minor / 1.6), p.name + " collar"));
}

}  // namespace

Character make_quadruped(const Proportions& p, double density) {
  Character c;
  c.name = p.name;
  std::vector<Part> parts;
  build(p, c.skeleton, parts);
  const ImplicitFunction body = [&parts, &p](const Eigen::Vector3d& x) {
    double f = parts.front().cone.value(x);
    for (std::size_t i = 1; i < parts.size(); ++i) f = smooth_min(f, parts[i].cone.value(x), p.blend);
    return f;
  };
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = Eigen::Vector3d::Constant(-1e9);
  for (const auto& part : parts)
    for (const auto& [point, radius] : {std::pair{part.cone.a, part.cone.ra}, std::pair{part.cone.b, part.cone.rb}}) {
      lo = lo.cwiseMin(point - Eigen::Vector3d::Constant(radius + p.blend));
      hi = hi.cwiseMax(point + Eigen::Vector3d::Constant(radius + p.blend));
    }
  // The vertex count goes with 1 / spacing^2: one trial polygonisation calibrates the spacing.
  const double trial_h = 0.04;
  const Mesh trial = polygonise(body, lo, hi, trial_h, p.name);
  const double h = trial_h * std::sqrt(static_cast<double>(trial.V.rows()) / (p.target_vertices * density));
  c.rest = polygonise(body, lo, hi, h, p.name);
  if (c.rest.V.rows() < 3000 * density || c.rest.V.rows() > 10000 * density)
    throw Error("the " + p.name + " came out with " + std::to_string(c.rest.V.rows()) + " vertices, outside " +
                std::to_string(static_cast<long>(3000 * density)) + ".." + std::to_string(static_cast<long>(10000 * density)));
  if (p.separate_parts) add_separate_parts(p, c.skeleton, h, c.rest);

  // Weights: Gaussian in the excess of the radius-relative distance to a bone (its nearest cone) over
  // the vertex's nearest bone.
  const double width = 0.3;
  const int bones = c.skeleton.size();
  c.weights = Eigen::MatrixXd::Zero(c.rest.V.rows(), bones);
  std::vector<double> relative(static_cast<size_t>(bones));
  for (Eigen::Index v = 0; v < c.rest.V.rows(); ++v) {
    const Eigen::Vector3d x = c.rest.V.row(v).transpose();
    std::fill(relative.begin(), relative.end(), 1e9);
    double nearest = 1e9;
    for (const auto& part : parts) {
      double d, r;
      part.cone.nearest(x, d, r);
      double& to_bone = relative[static_cast<size_t>(part.bone)];
      to_bone = std::min(to_bone, d / r);
      nearest = std::min(nearest, to_bone);
    }
    for (int b = 0; b < bones; ++b) {
      const double e = (relative[static_cast<size_t>(b)] - nearest) / width;
      c.weights(v, b) = e < 4 ? std::exp(-e * e) : 0.0;
    }
    c.weights.row(v) /= c.weights.row(v).sum();
  }
  return c;
}

Pose quadruped_rest_pose(int bones) {
  Pose p;
  p.rotations.assign(static_cast<size_t>(bones), Eigen::Vector3d::Zero());
  p.label = "rest";
  return p;
}

void swing_trunk_and_ears(Pose& pose) {
  if (pose.rotations.size() != static_cast<size_t>(kBones))
    throw Error("swing_trunk_and_ears: a gait pose of " + std::to_string(kBones) + " bones is needed");
  const double cycle = 2 * M_PI * pose.params.at("phase"), amplitude = pose.params.at("amplitude");
  Eigen::Vector3d trunk = Eigen::Vector3d::Zero(), tip = Eigen::Vector3d::Zero();
  trunk.z() = 0.45 * amplitude * std::sin(cycle) + 2 * pose.rotations[Neck].z();
  trunk.x() = 0.2 * amplitude * std::sin(cycle + 1.5);
  tip.z() = 1.4 * trunk.z();
  const double flap = 0.6 * amplitude * (0.5 + 0.5 * std::sin(cycle + 1));
  pose.rotations.push_back(trunk);
  pose.rotations.push_back(tip);
  pose.rotations.push_back({-flap, 0, 0});  // the left ear (at -z) up and out about the forward axis
  pose.rotations.push_back({flap, 0, 0});
}

namespace {

// The joint angles of a walk or gallop at `phase` (in cycles) and `amplitude`, unperturbed.
Pose gait(bool gallop, double phase, double amplitude) {
  Pose p = quadruped_rest_pose();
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
  return p;
}

// A random perturbation of every joint: rotation vectors, about 1 degree (half that at the root).
std::vector<Eigen::Vector3d> perturbation(Rng& rng) {
  std::vector<Eigen::Vector3d> delta(kBones);
  for (int b = 0; b < kBones; ++b)
    for (int axis = 0; axis < 3; ++axis) delta[b][axis] = (b == SpineRear ? 0.01 : 0.02) * rng.normal();
  return delta;
}

void perturb(Pose& p, const std::vector<Eigen::Vector3d>& delta) {
  for (int b = 0; b < kBones; ++b) p.rotations[b] += delta[b];
}

}  // namespace

Pose gait_pose(Rng& rng) {
  const bool gallop = rng.uniform() < 0.5;
  const double phase = rng.uniform(), amplitude = rng.uniform(0.7, 1.1);
  Pose p = gait(gallop, phase, amplitude);
  perturb(p, perturbation(rng));
  return p;
}

std::vector<Pose> walk_cycle(Rng& rng, int frames) {
  const double amplitude = rng.uniform(0.8, 1.0);
  const std::vector<Eigen::Vector3d> delta = perturbation(rng);
  std::vector<Pose> cycle;
  for (int k = 0; k < frames; ++k) {
    cycle.push_back(gait(false, static_cast<double>(k) / frames, amplitude));
    perturb(cycle.back(), delta);
  }
  return cycle;
}

SyntheticPair make_gait_pair(const std::string& name, const Proportions& source, const Proportions& target,
                             const PairOptions& options) {
  SyntheticPair pair;
  pair.name = name;
  pair.seed = options.seed;
  pair.density = options.density;
  if (source.trunk_and_ear_bones != target.trunk_and_ear_bones)
    throw Error("make_gait_pair: both characters need one skeleton");
  pair.source = make_quadruped(source, options.density);
  pair.target = make_quadruped(target, options.density);
  const int bones = pair.source.skeleton.size();
  Rng source_rng = stream(options.seed, name + "/source_train");
  Rng target_rng = stream(options.seed, name + "/target_train");
  Rng test_rng = stream(options.seed, name + "/test");
  Rng walk_rng = stream(options.seed, name + "/walk");
  pair.source_train.push_back(quadruped_rest_pose(bones));
  pair.target_train.push_back(quadruped_rest_pose(bones));
  for (int i = 1; i < options.train; ++i) {
    pair.source_train.push_back(gait_pose(source_rng));
    pair.target_train.push_back(gait_pose(target_rng));
  }
  for (int i = 0; i < options.test; ++i) pair.test.push_back(gait_pose(test_rng));
  pair.walk = walk_cycle(walk_rng, options.walk);
  if (source.trunk_and_ear_bones) {
    for (auto* poses : {&pair.source_train, &pair.target_train, &pair.test, &pair.walk})
      for (Pose& pose : *poses)
        if (pose.label != "rest") swing_trunk_and_ears(pose);
  }
  return pair;
}

}  // namespace autodt::synth::detail
