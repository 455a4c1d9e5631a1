// Scoring a deformation transfer against ground truth, as in Table 4 of Gao et al. 2018: both
// shapes scaled by the truth's bounding box so that the truth fits a unit cube, then the average
// per-vertex distance.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "autodt/mesh/mesh.h"

namespace autodt::eval {

// Errors of one predicted shape against its truth, both in the truth's unit-cube scale.
struct ShapeError {
  std::string name;           // the file name both share
  double error = 0;           // mean vertex distance after moving the prediction's centroid onto the truth's
  double error_rigid = 0;     // mean vertex distance after the least-squares rigid motion of the prediction (Kabsch; it minimises squared distances, so it can exceed `error` on the mean distance)
  // For a truth of several parts (autodt/mesh/part_ties.h mesh_parts): per part, the mean distance
  // of its vertices after the whole's rigid motion (a part drifting from the others shows here);
  // empty for one part.
  std::vector<double> part_error_rigid;
  // With the parts' neighbours given (part_neighbours): per part, the same mean distance over its
  // neighbours' vertices (empty otherwise).
  std::vector<double> part_neighbour_error_rigid;
};

struct Evaluation {
  std::vector<ShapeError> per_shape;  // in natural order of the names
  double mean_error = 0;
  double mean_error_rigid = 0;
  std::vector<double> part_mean_error_rigid;  // per part, the mean over shapes (empty for one part)
  // Per part, the mean over shapes of the rigid error of its neighbours: the kPartNeighbours vertices
  // of other parts nearest to it in the first truth shape (part_neighbours). A part whose error is
  // that of the surface it sits on moves with it, however far that surface is off (a hoof on a foot
  // at the end of a leg); one that drifts has a larger error than its neighbours. Empty for one part.
  std::vector<double> part_neighbour_error_rigid;
  std::vector<std::string> unmatched_predictions;  // prediction files with no truth (ignored)
};

// The factor that scales `truth` (#V by 3) to fit a unit cube: 1 / (largest side of its bounding
// box). Throws autodt::Error when the truth has no extent.
double unit_cube_scale(const MatrixX3d& truth);

// The rigid motion (rotation, no reflection, then translation) of `moving` that best fits `fixed`
// in the least-squares sense (Kabsch), applied: returns the moved points. Both #V by 3.
MatrixX3d rigid_align(const MatrixX3d& moving, const MatrixX3d& fixed);

// How many vertices of other parts make a part's neighbours (Evaluation::part_neighbour_error_rigid).
constexpr int kPartNeighbours = 100;

// Per part (labels 0..count-1 of `parts`, #V), the `count` vertices of other parts nearest to it in V
// (#V by 3; distance to the nearest of the part's vertices, at most 40 of them taken evenly), nearest
// first; fewer where the other parts have fewer vertices. Empty for one part.
std::vector<std::vector<int>> part_neighbours(const MatrixX3d& V, const Eigen::VectorXi& parts, int count);

// Errors of one prediction (#V by 3) against its truth (#V by 3, same vertex order); with `parts`
// (#V part labels 0..count-1, count > 1) also each part's, and with `neighbours` (part_neighbours of
// those parts) each part's neighbours'. Throws autodt::Error when the vertex counts differ.
ShapeError shape_error(const MatrixX3d& prediction, const MatrixX3d& truth, const std::string& name = {},
                       const Eigen::VectorXi* parts = nullptr, const std::vector<std::vector<int>>* neighbours = nullptr);

// Scores every mesh of `truth_folder` against the prediction of the same file name (without the
// extension, so 001.ply is compared with 001.obj) in `prediction_folder`. Throws autodt::Error naming
// the file for: a missing folder, a truth without any mesh, a truth file without a prediction, a
// prediction whose vertex count differs from its truth's, and any read_mesh error.
Evaluation evaluate_folders(const std::filesystem::path& prediction_folder,
                            const std::filesystem::path& truth_folder);

// The length of the diagonal of the bounding box of V (#V by 3).
double bounding_box_diagonal(const MatrixX3d& V);

// Jitter of an animation: the mean, over interior frames t and vertices v, of the length of the
// second difference x_{t-1}(v) - 2 x_t(v) + x_{t+1}(v), divided by `scale` (e.g. the character's
// rest bounding-box diagonal), so that characters of different size compare. frames: each #V by 3
// (one vertex count), in time order. Throws autodt::Error for fewer than 3 frames, differing vertex
// counts, or a scale that is not positive.
double sequence_jitter(const std::vector<MatrixX3d>& frames, double scale);

// A transferred animation's jitter against its source's (issue 12: a transfer must not jitter where
// the source is smooth).
struct SequenceJitter {
  int frames = 0;
  double source = 0;      // sequence_jitter of the source frames over the source rest's diagonal
  double prediction = 0;  // of the predicted frames over the target rest's diagonal
  double ratio = 0;       // prediction / source (infinite for a motionless source that moves)
};

// The source animation is every mesh of `source_folder` in natural order of the file names; its
// prediction the mesh of the same name (extension aside) in `prediction_folder`. Throws
// autodt::Error naming the file for: a missing folder, a source frame without a prediction, frames
// of differing vertex counts, a rest whose vertex count differs from its frames', fewer than 3
// frames, and any read_mesh error.
SequenceJitter evaluate_sequence(const std::filesystem::path& prediction_folder, const std::filesystem::path& source_folder,
                                 const MatrixX3d& source_rest, const MatrixX3d& target_rest);

}  // namespace autodt::eval
