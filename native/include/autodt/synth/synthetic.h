// Synthetic character pairs with known answers: two skinned characters that share a skeleton and a
// pose space but not their meshes (different proportions, vertex counts and connectivity, no vertex
// correspondence). Posing the target with exactly the joint angles of a source pose gives the ground
// truth that a deformation transfer should produce (the yardstick of `autodt evaluate`).
//
// Everything is deterministic for a seed: the same seed gives bit-identical meshes and parameters on
// every run (our own random number generator, not the implementation-defined std distributions).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "autodt/mesh/mesh.h"

namespace autodt::synth {

// Bumped whenever the meshes or poses a seed produces change.
constexpr int kGeneratorVersion = 6;  // 5: the builds pair, walk cycles; 6: the elephant pair

// A tree of bones. Bone b rotates about its head (a point in rest coordinates) in the frame of its
// parent (already posed); parent[b] < b, and parent[0] == -1 (the root).
struct Skeleton {
  std::vector<std::string> names;
  std::vector<int> parent;
  std::vector<Eigen::Vector3d> head;  // rest position of the joint
  std::vector<Eigen::Vector3d> tail;  // rest position of the bone's end (for weights and drawing)
  int size() const { return static_cast<int>(parent.size()); }
};

// A pose: one rotation vector (axis times angle, radians, rest-frame axes: x along the character's
// length (forward), y up, z to its right) per bone, plus the generator's parameters that produced it.
struct Pose {
  std::vector<Eigen::Vector3d> rotations;
  std::string label;                     // "rest", "swim", "walk", "gallop"
  std::map<std::string, double> params;  // e.g. {"phase": 0.25, "amplitude": 0.9}
};

// A closed manifold rest mesh bound to a skeleton by linear blend skinning.
// weights  #V by #bones, rows sum to 1, non-negative, smooth over the surface.
struct Character {
  std::string name;
  Mesh rest;
  Skeleton skeleton;
  Eigen::MatrixXd weights;
};

// Linear blend skinning: the posed vertex positions (#V by 3) of `character` in `pose`.
// Throws autodt::Error when the pose has another bone count than the skeleton.
MatrixX3d pose_character(const Character& character, const Pose& pose);

struct PairOptions {
  std::uint64_t seed = 1;
  int train = 60;  // shapes per training set (the first is the rest pose)
  int test = 20;   // test source poses (and their ground-truth targets)
  int walk = 48;   // frames of the walk cycle, for the pairs that have one (all but bars); 0: none
  // Vertex count of both characters relative to the default (about proportional to it): the
  // quadrupeds reach about 100k vertices each between 16 and 22. The poses and the skeletons do not
  // depend on it, so a pair at another density has the same truth, only sampled more finely.
  double density = 1.0;
};

// source_train / target_train: poses drawn independently for each side (shape 0 of each is the rest
// pose, the reference for ACAP); test: poses applied to both characters (source_test, target_truth);
// walk: one smooth walk cycle applied to both (source_walk, target_walk_truth), to measure whether a
// transferred animation jitters; empty for the bars.
struct SyntheticPair {
  std::string name;  // "bars", "quadrupeds", "builds", "parts" or "elephant"
  std::uint64_t seed = 0;
  double density = 1.0;
  Character source;
  Character target;
  std::vector<Pose> source_train;
  std::vector<Pose> target_train;
  std::vector<Pose> test;
  std::vector<Pose> walk;
};

// The names of the pairs make_pair knows.
std::vector<std::string> pair_names();

// "bars": a round tube (source) and a shorter square bar (target), both tapering to half their
// thickness along x, a few hundred to about a thousand vertices each at density 1 (the rings and the
// vertices around them both grow with its square root), on a chain of six bones along x;
// poses are a swimming cycle: an upward bend wave (about z) travelling along the chain at a random
// phase and amplitude, a small twist riding on it, and a small random perturbation of every joint.
// The taper and the one-sided bends keep poses apart that a rotation would otherwise make look alike
// (the light field distance is rotation-invariant by design, and rigid scoring keeps vertex
// correspondence, so a symmetric bar's reversed or mirrored pose would count as a large error).
SyntheticPair make_bars_pair(const PairOptions& options);

// "quadrupeds": a slender long-legged animal (source) and a stout short-legged one (target), each a
// single closed manifold surface of 3k-10k vertices at density 1 (a smooth union of one round cone per bone,
// polygonised by surface nets), on one 13-bone skeleton (two spine bones, neck, head, tail, two bones
// per leg); poses from a walk or gallop cycle at a random phase and amplitude, plus a small random
// perturbation of every joint (about 1 degree). The stout one's legs are about 70% as long and its body
// 1.4 times as thick, about as different as the paper's camel and horse: with legs half as long (and
// 4-degree perturbations, generator version 2) the light field distance across the two characters
// found no pose nearer than the rest pose. Takes about a second (polygonisation). `walk`: one walk
// cycle of options.walk evenly spaced phases at one amplitude and one joint perturbation.
SyntheticPair make_quadrupeds_pair(const PairOptions& options);

// "builds": a harder pair on the quadrupeds' skeleton and pose space (walk, gallop, perturbations,
// drawn independently per side, and a walk cycle): a lanky long-legged, long-necked animal (source,
// about 5k vertices: legs 1.1 tall, a neck of 0.8 rising at 65 degrees, a small head, a long thin
// tail) and a heavy one (target, about 7k vertices: twice the girth on legs 0.5 tall, a short thick
// neck, a big head with a trunk hanging from it, bound to the head bone, and a tail showing less than
// half as much), as far apart in build as a giraffe and an elephant.
SyntheticPair make_builds_pair(const PairOptions& options);

// "parts": the quadrupeds pair with separate pieces (issue 22): each character is its body plus two
// eyes set into the head, a hoof around each foot and a collar around the neck, 8 closed surfaces
// in one mesh, every piece skinned to the skeleton by the body's rule; the same poses and streams.
SyntheticPair make_parts_pair(const PairOptions& options);

// "elephant": the builds pair where a nearest-vertex map cannot be right (issue 21): the heavy
// character (target) also has large ears, and its trunk and ears move on four bones of their own
// (17 in all; the lanky source has them too, bound to nothing), their rotations a function of the
// gait's (the trunk swings with the phase and bends with the neck, the ears flap out): the source's
// shapes determine the target's whole pose, but no source vertex moves as the trunk or an ear does.
SyntheticPair make_elephant_pair(const PairOptions& options);

// make_bars_pair, make_quadrupeds_pair, make_builds_pair, make_parts_pair or make_elephant_pair by name; throws autodt::UsageError for
// another name, for train < 2, test < 1, walk < 0 or a density outside [0.1, 100].
SyntheticPair make_pair(const std::string& name, const PairOptions& options);

// Writes the pair under `folder`:
//   source_train/NNN.obj  target_train/NNN.obj  source_test/NNN.obj  target_truth/NNN.obj
//   source_walk/NNN.obj   target_walk_truth/NNN.obj   (when the pair has a walk cycle)
//   synthetic.json        (generator version, seed, both characters, skeletons, every pose's
//                          rotations and parameters, keyed by folder and file name)
// The folder is replaced whole and atomically (written beside it, then swapped in), so a failure
// leaves what was there. Throws autodt::Error when `folder` exists and is neither empty nor an
// earlier output of this generator (it has no synthetic.json), so no unrelated folder is replaced.
void write_pair(const SyntheticPair& pair, const std::filesystem::path& folder);

}  // namespace autodt::synth
