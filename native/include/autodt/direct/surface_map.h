// Where each vertex of one character's rest mesh lies on another character's, from the two meshes
// alone (no landmarks, no correspondences given).
//
// Both rest meshes are normalised as the light field distance normalises them (bounding-box centre at
// the origin, largest side 1), so the characters must share an up axis and a facing, as the
// generated pairs and the real sets here do. The mesh mapped is then aligned onto the other:
//   1. scaled per axis onto the other's bounding box (a long-legged character's height onto a
//      short-legged one's), then
//   2. moved by a smooth displacement field in rounds of non-rigid ICP (as Amberg et al. 2007, with a
//      graph-Laplacian smoothness in place of their affine stiffness): each round pairs the vertices
//      of both meshes with their nearest of the other (both ways, so that a part of either mesh pulls
//      the other's onto it) and moves every vertex by the pairs' displacements smoothed over the mesh,
//      the smoothing relaxed from round to round (the whole body first, then the limbs, then detail).
// Each vertex of the aligned mesh is paired with the vertex of the other nearest to it in position
// and unit normal together:
//   |p_a - p_b|^2 + normal_weight^2 |n_a - n_b|^2,
// the normal term keeping a paw's inside off the other leg's outside and the belly off the back.
// When both meshes are made of several parts (connected components: eyes, hooves, plates), the mesh
// mapped is aligned as one body through its ties, and parts go with parts (a mesh of one part is
// mapped as before): each rigid group of parts (the pieces that move as one in the set's examples) is
// paired with the group of the other that shares most of both by nearest positions, both ways; each
// part with the part of that group most of its vertices find by position, and its vertices with
// their nearest there by position and normal. Against the part most of its vertices found by position
// and normal (the map before): pieces of the robots' hands paired with a piece that turns otherwise
// (mean 24 -> 1.1 degrees Xbot -> Ybot, 9.3 -> 0.4 Ybot -> Xbot; README, issue 22).
// The alignment is what lets the map pair the parts of characters of different build (legs half as
// long, a heavier head); where the characters are not alike enough it still pairs wrong parts, which
// is why the transfer built on it is only chosen where a check without ground truth says it fits
// (direct_transfer.h).
#pragma once

#include <Eigen/Core>

#include "autodt/acap/acap.h"
#include "autodt/mesh/mesh.h"
#include "autodt/mesh/part_ties.h"

namespace autodt {

struct SurfaceMapOptions {
  // Weight of the unit normals against the normalised positions (0: positions only). 0.15 was the
  // best of 0, 0.05, 0.1, 0.15, 0.2, 0.4 for transfer between cat-poses and lion-poses.
  double normal_weight = 0.15;
  // Rounds of alignment (steps 1 and 2 above); 0: the normalised meshes as they are (models before
  // format 5 were made so). 12 against 0, direct transfer's rigid mean error: cat -> lion 0.0377 ->
  // 0.0265, lion -> cat 0.0349 -> 0.0209 (3 folds), the generated builds 0.0073 -> 0.0045,
  // quadrupeds 0.0037 -> 0.0018, bars 0.0017 -> 0.0016 (scripts/bench-quality.sh, rows direct and
  // direct-unaligned).
  int alignment_rounds = 12;
};

// What the sets say of two meshes of several parts (each optional).
struct SurfaceMapParts {
  // The ties of the mesh mapped (part_ties.h): its alignment moves it as one body, each part pulled
  // along by those it is tied to, not alone onto whatever lies nearest.
  TieEdges from_ties;
  // Per vertex, each mesh's rigid groups (rigid_groups in rigid_parts.h), or empty: each part alone.
  Eigen::VectorXi from_groups, onto_groups;
};

// For every vertex of (from, from_F), the index of its partner vertex in (onto, onto_F): #from by 1.
// Brute force over all pairs in blocks (#from x #onto distance evaluations per pairing, two pairings
// per round of alignment; 12k x 12k with 12 rounds takes a few seconds). Throws autodt::Error when
// either mesh has no vertices, a face refers to a vertex outside its mesh, a coordinate is not
// finite, a mesh has no extent, the ties refer to vertices outside `from` (check_ties), or a mesh's
// groups have not one label per vertex or split a part; autodt::UsageError for a negative or
// non-finite normal weight or a negative number of rounds.
Eigen::VectorXi map_rest_surfaces(const MatrixX3d& from, const MatrixX3i& from_F, const MatrixX3d& onto,
                                  const MatrixX3i& onto_F, const SurfaceMapOptions& options = {},
                                  const SurfaceMapParts& parts = {});

// Per-vertex features of the `onto` mesh carried to the `from` mesh by a map of map_rest_surfaces:
// row v of the result is row map(v) of onto_features (#onto by 9); returns #from by 9. Throws
// autodt::Error when the map refers to a row onto_features does not have.
AcapFeatures pull_features(const Eigen::VectorXi& map, const AcapFeatures& onto_features);

}  // namespace autodt
