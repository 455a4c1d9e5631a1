// Rigid pieces of a mesh of several parts (issue 22): eyes, teeth, buttons, bolts, a robot's plates.
//
// A small piece has too few vertices to carry a deformation of its own (a proxy keeps a handful of
// them), and a piece that never bends in the examples should not bend in a transfer either. Such
// parts follow as rigid bodies: after a reconstruction, whose ties (autodt/mesh/part_ties.h) keep
// each part with the surface it sits on, each rigid part is put back as its rest shape moved by the
// rigid motion that best fits (least squares) its reconstructed vertices. Which parts are rigid is
// decided once, from the rest shape and the examples, and kept with a model (the part numbers of
// PartTies::part). Fitting to the surface a piece is tied to as well, as Blender's Surface Deform
// carries it, was measured worse (README, issue 22).
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "autodt/mesh/mesh.h"
#include "autodt/mesh/part_ties.h"

namespace autodt {

struct RigidPartOptions {
  // A part of at most this many vertices is rigid whatever its examples do; 0: none by size.
  int max_vertices = 32;
  // A part is rigid when in every example its vertices lie within this share of its own bounding-box
  // diagonal (root mean square) of its rest shape moved rigidly onto them; 0: none by the examples.
  double max_bend = 0.005;
};

// How far the part `vertices` (rows of rest and of each example) bends in the examples: the largest
// over them of the root-mean-square distance of its vertices from its rest shape moved rigidly onto
// them (least squares), over the part's rest bounding-box diagonal. 0 for no example or a part whose
// rest diagonal is 0.
double part_bend(const MatrixX3d& rest, const std::vector<MatrixX3d>& examples, const std::vector<int>& vertices);

// The rigid parts of a mesh of several parts (ties.parts > 1; none for one part: the whole character
// is never a rigid piece): ascending part numbers of ties.part. `examples` are shapes of the rest's
// connectivity (the rest among them or not). Throws autodt::UsageError for options out of range
// (max_vertices < 0, max_bend outside [0, 1]), autodt::Error when an example's vertex count differs
// from the rest's.
std::vector<int> find_rigid_parts(const MatrixX3d& rest, const std::vector<MatrixX3d>& examples, const PartTies& ties,
                                  const RigidPartOptions& options = {});

// The parts of a mesh grouped by the rigid body they move as in its examples: tied parts (ties.edges)
// join one group while the group's vertices taken together bend no more than max_bend (part_bend) in
// every example, the least bending pairs first: a finger's segment and the joint piece it carries, a
// robot's plates on one bone. The surface map pairs groups with groups (surface_map.h), since two
// characters rigged alike may still split one bone's pieces differently. Per vertex of rest, its group
// (0 .. count-1, numbered by their lowest vertex); each part a group of its own for one part, no
// example or max_bend 0. Deterministic. Throws autodt::UsageError for max_bend outside [0, 1],
// autodt::Error when an example's vertex count differs from the rest's.
Eigen::VectorXi rigid_groups(const MatrixX3d& rest, const std::vector<MatrixX3d>& examples, const PartTies& ties,
                             double max_bend);

// Puts rigid parts back as rigid bodies after a reconstruction. Built once per rest mesh.
class RigidPartCarrier {
public:
  RigidPartCarrier() = default;
  // rest #V by 3; part: #V labels (mesh_parts); rigid: part numbers (ascending, within the labels).
  // Throws autodt::Error when the labels or part numbers do not fit rest.
  RigidPartCarrier(const MatrixX3d& rest, const Eigen::VectorXi& part, const std::vector<int>& rigid);

  bool empty() const { return pieces_.empty(); }
  int size() const { return static_cast<int>(pieces_.size()); }

  // V (#V by 3, a deformed rest, e.g. a reconstruction): each rigid part replaced by its rest moved by
  // the rigid motion that best fits its vertices in V; the other parts are left as they are. Does
  // nothing without rigid parts (a default carrier); throws autodt::Error when V has not the rest's
  // vertex count.
  void carry(MatrixX3d& V) const;

private:
  MatrixX3d rest_;
  std::vector<std::vector<int>> pieces_;  // the vertices of each rigid part
};

// Rigid part numbers as a file: float32 [#R] (.npy), written beside its place and renamed. Throws
// autodt::Error on an I/O failure.
void write_rigid_parts(const std::filesystem::path& path, const std::vector<int>& rigid);
// Reads them back for a mesh of `part_count` parts; throws autodt::Error naming the file when it is
// missing, damaged, or holds what is not an ascending list of distinct part numbers below part_count.
std::vector<int> read_rigid_parts(const std::filesystem::path& path, int part_count);

// For people: "no rigid pieces", "3 rigid pieces of 41 vertices".
std::string describe_rigid_parts(const std::vector<int>& rigid, const Eigen::VectorXi& part);

}  // namespace autodt
