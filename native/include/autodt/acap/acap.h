// ACAP (as-consistent-as-possible) deformation features and their reconstruction.
//
// Implements section 3.2 of Gao et al. 2018, "Automatic Unpaired Shape Deformation Transfer", after
// Gao et al. 2017, "Sparse Data Driven Mesh Deformation"; our notes: shared/specs/acap.md.
// (This header is the contract the rest of autodt codes against; see the .cpp files for the method.)
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "autodt/mesh/mesh.h"

namespace autodt {

// Features of one shape: #V by 9, per vertex [K01, K02, K12, S00, S01, S02, S11, S12, S22] where
// K = log R (skew-symmetric) and S the symmetric stretch of the deformation gradient T = R S
// relative to the rest shape. The rest shape itself gives [0,0,0, 1,0,0, 1,0, 1] everywhere.
using AcapFeatures = Eigen::Matrix<double, Eigen::Dynamic, 9, Eigen::RowMajor>;

struct AcapOptions {
  // Upper bound on local refinement sweeps after the breadth-first propagation (each sweep flips an
  // axis sign or shifts an angle cycle wherever that lowers the consistency energy).
  int max_refinement_sweeps = 100;
};

// Computes features of deformed shapes relative to one rest shape. Factors what depends only on
// the rest shape (edge weights, rest one-rings) once. Thread-safe for concurrent const calls.
class AcapExtractor {
public:
  // rest  #V by 3, F  #F by 3 (the set's connectivity). Throws autodt::Error when F refers to
  // vertices outside rest.
  AcapExtractor(const MatrixX3d& rest, const MatrixX3i& F, const AcapOptions& options = {});
  ~AcapExtractor();
  AcapExtractor(AcapExtractor&&) noexcept;
  AcapExtractor& operator=(AcapExtractor&&) noexcept;

  // Features of one deformed shape (#V by 3, same connectivity). When `previous` is given (the
  // features of the previous frame of an animation), the seed vertex's rotation representative is
  // chosen nearest to it, so features vary smoothly over time.
  // Throws autodt::Error when deformed has the wrong vertex count or non-finite coordinates.
  AcapFeatures features(const MatrixX3d& deformed, const AcapFeatures* previous = nullptr) const;

  // Features of a sequence of shapes (a set or an animation), each frame's representatives chosen
  // consistently with the frame before. `threads` 0 means all cores.
  std::vector<AcapFeatures> features(const std::vector<MatrixX3d>& shapes, int threads = 0) const;

  int vertex_count() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct AcapReconstructorOptions {};

// Rebuilds positions from features by the sparse least-squares solve of shared/specs/acap.md §7,
// with the rest shape's weighted Laplacian factored once in the constructor.
class AcapReconstructor {
public:
  AcapReconstructor(const MatrixX3d& rest, const MatrixX3i& F, const AcapReconstructorOptions& options = {});
  ~AcapReconstructor();
  AcapReconstructor(AcapReconstructor&&) noexcept;
  AcapReconstructor& operator=(AcapReconstructor&&) noexcept;

  // features  #V by 9. Returns #V by 3 positions whose centroid (mean of vertices) is `centroid`,
  // or the rest shape's centroid when centroid is null. Throws autodt::Error on a wrong row count
  // or non-finite features.
  MatrixX3d reconstruct(const AcapFeatures& features, const Eigen::RowVector3d* centroid = nullptr) const;

  // Seconds the factorisation took (for benchmarks).
  double factorization_seconds() const;
  const MatrixX3d& rest() const;
  const MatrixX3i& faces() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Packs N feature arrays into one float32 buffer of shape [N, V, 9] (C order), and back.
std::vector<float> pack_features(const std::vector<AcapFeatures>& features);
std::vector<AcapFeatures> unpack_features(const std::vector<float>& data, std::size_t n, std::size_t v);

}  // namespace autodt
