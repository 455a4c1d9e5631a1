// Ties between the parts of a mesh made of several pieces (issue 22).
//
// A production character is seldom one closed surface: eyes, boots, belts, a robot's plates are
// separate connected components ("parts") of one mesh. Every stage that works on the mesh's graph
// (ACAP's one-rings and reconstruction, the mesh convolutions) would see each part alone and could
// not say where a part sits relative to the others. Ties are virtual edges between parts, decided
// once from the rest shape, that make the graph one piece:
// - contact: every vertex within `reach` of another part is tied to its nearest vertices on that
//   part (`per_vertex` of them, those within reach);
// - a group of parts touching nothing else within reach (a floating hat, an eyeball inside the head)
//   is tied to the nearest surface of the rest: its vertices within (its nearest distance + reach) of
//   the other parts, each to its `per_vertex` nearest vertices there. Repeated until one group is left.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>

#include "autodt/mesh/mesh.h"

namespace autodt {

// Virtual edges: #T by 2 vertex pairs (i < j), rows sorted, no duplicates.
using TieEdges = Eigen::Matrix<int, Eigen::Dynamic, 2, Eigen::RowMajor>;

struct PartTieOptions {
  // The contact distance, as a share of the rest shape's bounding-box diagonal.
  double reach = 0.02;
  // Ties made by each vertex near another part, to its nearest vertices there.
  int per_vertex = 3;
};

struct PartTies {
  TieEdges edges;       // empty for a mesh of one part
  Eigen::VectorXi part; // #V, the part of each vertex (0 .. parts-1, numbered by their lowest vertex)
  int parts = 0;
  // Parts with no vertex within reach of another part (tied to the nearest surface instead).
  int floating = 0;
  // Ties dropped by keep_steady_ties: they stretched in the examples.
  int unsteady = 0;

  bool all_within_reach() const { return floating == 0; }
};

// The parts (connected components by faces) of a mesh of `vertex_count` vertices with faces F: #V
// labels 0 .. count-1, numbered by their lowest vertex; a vertex of no face is a part of its own.
// Throws autodt::Error when F refers to vertices outside 0..vertex_count-1.
Eigen::VectorXi mesh_parts(const MatrixX3i& F, int vertex_count);

// The parts of rest (#V by 3) with faces F (#F by 3) and the ties between them. Deterministic: the
// same mesh and options give the same ties, on any thread count. One part gives no ties, at the cost
// of one pass over the faces. Throws autodt::UsageError for a reach outside (0, 1] or per_vertex
// outside 1..16; autodt::Error, its message starting with `what` (a file name, say), when F refers
// to vertices outside rest, a vertex belongs to no face (a part of one vertex), or a part of several
// is degenerate (all its faces have zero area: it has no surface to be tied by).
PartTies part_ties(const MatrixX3d& rest, const MatrixX3i& F, const PartTieOptions& options = {},
                   const std::string& what = "the rest shape");

// Drops the ties whose length changes in some example by more than `max_stretch` times the rest's
// bounding-box diagonal (a tie across a joint's gap rather than at the joint: between the two thighs
// of a character standing with its legs together, which part as soon as it steps), so that the
// reconstruction does not pull apart what the examples show moving apart. Where dropping them would
// leave the parts in more than one group, the least stretching ties that join the groups are kept
// (per pair of parts joined so, every tie between them within twice the stretch of its best), so the
// graph stays one piece. rest  #V by 3 (ties' rest); examples  each #V by 3, the set's shapes (the
// rest among them or not). max_stretch 0 or no examples: ties unchanged. Deterministic. Sets
// ties.unsteady to the number dropped. Throws autodt::Error, its message starting with `what`, when an
// example has another vertex count than rest; autodt::UsageError for a negative max_stretch.
void keep_steady_ties(PartTies& ties, const MatrixX3d& rest, const std::vector<MatrixX3d>& examples, double max_stretch,
                      const std::string& what = "the set");

// Checks ties against a mesh of `vertex_count` vertices: every index inside it, i < j, rows sorted
// and distinct. Throws autodt::Error starting with `what` otherwise.
void check_ties(const TieEdges& ties, int vertex_count, const std::string& what);

// Ties as a file: float32 [#T, 2] (.npy; exact for indices below 2^24), written beside its place and
// renamed. Throws autodt::Error on an I/O failure.
void write_ties(const std::filesystem::path& path, const TieEdges& ties);
// Reads them back for a mesh of `vertex_count` vertices; throws autodt::Error naming the file when it
// is missing, damaged, not of that shape, or check_ties refuses what it holds.
TieEdges read_ties(const std::filesystem::path& path, int vertex_count);

// One line about the parts of a mesh for people: "1 part", or "8 parts, 412 ties", with the ties
// keep_steady_ties dropped ("412 ties (96 more stretch in the examples and are left out)") and, when
// some part is out of reach, "; 2 parts touch no other within reach and are tied to the nearest
// surface".
std::string describe_parts(const PartTies& ties);

}  // namespace autodt
