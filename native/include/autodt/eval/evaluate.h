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
};

struct Evaluation {
  std::vector<ShapeError> per_shape;  // in natural order of the names
  double mean_error = 0;
  double mean_error_rigid = 0;
  std::vector<std::string> unmatched_predictions;  // prediction files with no truth (ignored)
};

// The factor that scales `truth` (#V by 3) to fit a unit cube: 1 / (largest side of its bounding
// box). Throws autodt::Error when the truth has no extent.
double unit_cube_scale(const MatrixX3d& truth);

// The rigid motion (rotation, no reflection, then translation) of `moving` that best fits `fixed`
// in the least-squares sense (Kabsch), applied: returns the moved points. Both #V by 3.
MatrixX3d rigid_align(const MatrixX3d& moving, const MatrixX3d& fixed);

// Errors of one prediction (#V by 3) against its truth (#V by 3, same vertex order).
// Throws autodt::Error when the vertex counts differ.
ShapeError shape_error(const MatrixX3d& prediction, const MatrixX3d& truth, const std::string& name = {});

// Scores every mesh of `truth_folder` against the prediction of the same file name (without the
// extension, so 001.ply is compared with 001.obj) in `prediction_folder`. Throws autodt::Error naming
// the file for: a missing folder, a truth without any mesh, a truth file without a prediction, a
// prediction whose vertex count differs from its truth's, and any read_mesh error.
Evaluation evaluate_folders(const std::filesystem::path& prediction_folder,
                            const std::filesystem::path& truth_folder);

}  // namespace autodt::eval
