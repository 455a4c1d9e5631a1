// The four-legged characters shared by the "quadrupeds", "builds", "parts" and "elephant" pairs (not
// part of the public API): a body of round cones on one 13-bone skeleton (17 with the elephant's
// trunk and ear bones), its skinning weights, and the gait poses.
#pragma once

#include <string>
#include <vector>

#include "autodt/synth/synthetic.h"
#include "internal.h"

namespace autodt::synth::detail {

constexpr int kQuadrupedBones = 13;
constexpr int kElephantBones = 17;  // + trunk base, trunk tip, left ear, right ear

// The build of one character, in scene units (x forward, y up, z to the right; feet on y = 0).
// The body runs between hip and shoulder; each leg is an upper and a lower round cone; the neck
// rises from the shoulder at neck_angle degrees above horizontal, the head points head_angle degrees
// from horizontal (negative: down), and the tail leaves the hip backwards, 40 degrees down.
struct Proportions {
  std::string name;
  double body_length, rear_radius, mid_radius, front_radius;
  double leg_spread, upper_leg, lower_leg, leg_top_radius, knee_radius, foot_radius;
  double neck_length, neck_radius, head_length, head_radius, snout_radius;
  double tail_length, tail_radius, tail_tip_radius;
  double blend;  // smooth-union width
  int target_vertices;
  double neck_angle = 55, head_angle = -25;
  // A trunk hanging from the snout (two round cones, the lower curling back towards the legs),
  // bound to the head bone; none when trunk_length is 0.
  double trunk_length = 0, trunk_radius = 0, trunk_tip_radius = 0;
  // The skeleton has four more bones (kElephantBones): the trunk's two, children of the head, and an
  // ear on each side of the head, whose rotations follow the gait (swing_trunk_and_ears). The trunk
  // then hangs on its own bones, and ear_length > 0 gives large ears (a round cone out of each side
  // of the head, sideways, back and down, ear_radius at its rim). A character without a trunk or ears
  // keeps the bones, bound to nothing, so that both characters of a pair share one skeleton.
  bool trunk_and_ear_bones = false;
  double ear_length = 0, ear_radius = 0;
  // Separate pieces besides the body, as a production character has them: two eyes set into the head
  // (spheres that poke out of it), a hoof around each foot (a shell enclosing the foot's end) and a
  // collar around the neck's base (a torus just clear of it): 8 parts in all. Each piece is its own
  // closed surface, skinned by the same rule as the body, so every pose still has its truth.
  bool separate_parts = false;
};

// The character: one closed manifold surface of 3k-10k vertices times `density` (the smooth union of
// the cones, polygonised by surface nets at a spacing calibrated to target_vertices), skinned to the skeleton
// (each vertex weighted to the bones whose cones it lies nearest to, in units of the cone's local
// radius, so that a thin leg does not claim the belly of a thick torso above it); with
// separate_parts the pieces' vertices and faces follow the body's, piece by piece. Throws
// autodt::Error when the vertex count falls outside that range or no closed surface comes out.
Character make_quadruped(const Proportions& proportions, double density);

// All joints at rest.
Pose quadruped_rest_pose(int bones = kQuadrupedBones);

// Appends the trunk and ear bones' rotations to a gait pose of kQuadrupedBones (its phase and
// amplitude in params): the trunk swings forward and back with the gait and bends with the neck, its
// tip further; the ears flap out, mirror images of each other. A function of the gait's joints, so
// that the source's shapes say all there is to know about the target's trunk and ears.
void swing_trunk_and_ears(Pose& pose);

// A walk (legs a quarter cycle apart) or a transverse gallop (pairs of legs nearly together, the
// spine flexing), at a random phase and amplitude, then every joint perturbed at random (about 1
// degree).
Pose gait_pose(Rng& rng);

// One walk cycle of `frames` evenly spaced phases (0, 1/frames, ...), at one amplitude and one joint
// perturbation drawn from `rng` for the whole cycle, so that consecutive frames change smoothly.
std::vector<Pose> walk_cycle(Rng& rng, int frames);

// A pair of two such characters: both training sets start with the rest pose, then gait poses
// drawn from independent streams per side ("NAME/source_train", "NAME/target_train"); test poses
// from "NAME/test", the walk cycle from "NAME/walk".
SyntheticPair make_gait_pair(const std::string& name, const Proportions& source, const Proportions& target,
                             const PairOptions& options);

}  // namespace autodt::synth::detail
