// ACAP (as-consistent-as-possible) deformation features and their reconstruction.
//
// Implements section 3.2 of Gao et al. 2018, "Automatic Unpaired Shape Deformation Transfer", after
// Gao et al. 2017, "Sparse Data Driven Mesh Deformation"; our notes: shared/specs/acap.md.
// (This header is the contract the rest of autodt codes against; see the .cpp files for the method.)
//
// Conventions shared by everything below:
// - Edge weights are the rest shape's cotangent weights c = (cot a + cot b) / 2 mapped through the
//   authors' guard c -> sqrt(sexp(c)) (sexp(x) = exp(x) for x <= 0, 1 + x above), 1 where the value is
//   not finite or above 1e5: always positive, so obtuse and degenerate triangles stay well posed.
// - The rotation of vertex i is stored as the vector r_i = phi_i a_i (K = [r]x), a_i a unit axis and
//   phi_i an angle that may leave [-pi, pi]: axis signs and angle cycles are chosen so that neighbours
//   agree (breadth-first propagation from the first vertex of each connected component, the seed, then
//   local sweeps that change one vertex's representative while that lowers the energy; see
//   AcapConsistency).
// - The seed's representative is the one nearest to a reference: the same vertex in the previous
//   frame of a sequence, or zero rotation for a single shape or a sequence's first frame; with
//   kRotationVectors every vertex also leans towards its previous frame (AcapOptions::temporal_weight).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <vector>

#include "autodt/core/cancel.h"
#include "autodt/mesh/mesh.h"
#include "autodt/mesh/part_ties.h"

namespace autodt {

// Features of one shape: #V by 9, per vertex [K01, K02, K12, S00, S01, S02, S11, S12, S22] where
// K = log R (skew-symmetric) and S the symmetric stretch of the deformation gradient T = R S
// relative to the rest shape. The rest shape itself gives [0,0,0, 1,0,0, 1,0, 1] everywhere.
using AcapFeatures = Eigen::Matrix<double, Eigen::Dynamic, 9, Eigen::RowMajor>;

// The identity features (#V rows of [0,0,0, 1,0,0, 1,0, 1]).
AcapFeatures identity_features(int vertex_count);

// Edges of the rest shape with their guarded cotangent weights (see the conventions above).
// edges  #E by 2 (i < j), weights  #E, every weight finite and > 0.
struct AcapEdgeWeights {
  Eigen::Matrix<int, Eigen::Dynamic, 2, Eigen::RowMajor> edges;
  Eigen::VectorXd weights;
};
// Checks that rest (#V by 3) with F (#F by 3) can be a rest shape: finite coordinates, faces within
// the vertices, and not degenerate (some face with an area above 1e-12 of the squared bounding-box
// diagonal: when all vertices coincide or lie on one line no edge describes a deformation, and every
// feature would be NaN). Throws autodt::Error whose message starts with `what` (a file name, say).
// AcapExtractor and AcapReconstructor call it on their rest shape.
void check_rest_shape(const MatrixX3d& rest, const MatrixX3i& F, const std::string& what = "the ACAP rest shape");

// Throws autodt::Error when F refers to vertices outside rest.
AcapEdgeWeights acap_edge_weights(const MatrixX3d& rest, const MatrixX3i& F);

// How rotation representatives are made consistent between neighbouring vertices.
enum class AcapConsistency {
  // Ours (default): each vertex's representative (theta + 2 pi k) omega, over all integers k (which
  // covers the axis sign too), chosen to minimise sum over edges |r_i - r_j|^2 -- the smoothness of
  // the stored numbers themselves. Measured on the real sets it leaves far fewer neighbour jumps than
  // the authors' scheme, whose axis step lets small, noisy rotations flip a large one's axis.
  kRotationVectors,
  // The authors' scheme: axis signs maximising sum s_i s_j omega_i . omega_j, then angle cycles
  // minimising sum (phi_i - phi_j)^2.
  kAxesThenCycles,
};

struct AcapOptions {
  AcapConsistency consistency = AcapConsistency::kRotationVectors;
  // kRotationVectors with a previous frame: the energy also counts lambda |r_i - r_i(previous)|^2, so
  // a vertex's representative leans towards its own one frame before, as lambda extra neighbours
  // (horse-gallop: vertices jumping more than pi between frames 1.2 -> 0.2 per frame at lambda 1).
  double temporal_weight = 1.0;
  // Length of the normal edge relative to the mean one-ring edge (the authors' 0.3). Smaller values
  // let the fit follow the one-ring edges more closely (lower round-trip error) at the price of a
  // less regularised normal direction: on horse-gallop 0.05 lowers the mean round-trip error by 28%
  // but makes the features 2-3x rougher between neighbours.
  double normal_edge_scale = 0.3;
  // Refinement step: add to the fitted gradients T_i the smallest correction (least squares over all
  // vertices) that makes AcapReconstructor reproduce the shape exactly, so mesh -> features -> mesh is
  // the identity up to rounding. The features stay deformation gradients (identity, rigid motions
  // and uniform scales are unchanged: their fits are already exact). Costs one extra factorisation in
  // the constructor and one back-substitution per shape. The corrections are not small where the fit
  // is not integrable (horse-gallop: median |dT|_F 0.04 against median |T - I|_F 0.27), so features
  // become rougher; off by default, the features then being the paper's.
  bool refine_integrable = false;
  // Upper bound on local sweeps after the breadth-first propagation (each sweep changes a vertex's
  // rotation representative wherever that lowers the consistency energy; they stop when none does).
  int max_refinement_sweeps = 100;
  // Ties between the rest shape's parts (autodt/mesh/part_ties.h), edges of the one-rings like the
  // mesh's own (weights: acap_detail::Topology), so that a mesh of several parts is one graph: one
  // seed, consistent rotations across parts, and a fit that sees how parts move relative to each
  // other. Unset: part_ties(rest, F, tie_options), which has none for a mesh of one part (whose
  // features are then exactly those without ties). An empty list: every part on its own.
  std::optional<TieEdges> ties;
  PartTieOptions tie_options;
};

// Computes features of deformed shapes relative to one rest shape. Factors what depends only on
// the rest shape (edge weights, rest one-rings) once. Thread-safe for concurrent const calls.
//
// Per vertex, T_i = argmin sum_j c_ij |e'_ij - T e_ij|^2 + |n'_i - T n_i|^2 over the one-ring edges
// e = p_i - p_j, with one extra unweighted edge along the vertex normal (n_i, n'_i scaled to
// normal_edge_scale x the mean one-ring edge length of their own shape) so that flat one-rings are well posed; then the polar
// decomposition T = R S (R a proper rotation) and the consistent rotation representatives above.
class AcapExtractor {
public:
  // rest  #V by 3, F  #F by 3 (the set's connectivity). Throws autodt::Error when check_rest_shape
  // refuses rest (faces outside it, non-finite or degenerate), part_ties refuses it (a vertex of no
  // face, a degenerate part) or a given tie is not a pair of its vertices.
  AcapExtractor(const MatrixX3d& rest, const MatrixX3i& F, const AcapOptions& options = {});
  ~AcapExtractor();
  AcapExtractor(AcapExtractor&&) noexcept;
  AcapExtractor& operator=(AcapExtractor&&) noexcept;

  // Features of one deformed shape (#V by 3, same connectivity). When `previous` is given (the
  // features of the previous frame of an animation), each component's seed takes the representative
  // nearest to it (otherwise nearest to zero rotation), so features vary smoothly over time. Throws autodt::Error when deformed has the wrong vertex count or non-finite coordinates, or
  // previous has the wrong row count.
  AcapFeatures features(const MatrixX3d& deformed, const AcapFeatures* previous = nullptr) const;

  // Features of a sequence of shapes (a set or an animation), each frame's representatives chosen
  // consistently with the frame before (the first nearest to zero rotation, or to `previous` when
  // given: the features of the frame before the sequence, so a long animation can be taken in
  // pieces). `threads` 0 means all cores. `progress` gets stage "acap_features" after each fitted
  // shape (called from the worker threads, one call at a time); `cancel` is polled between shapes
  // (throws autodt::Cancelled). Same errors as above, naming the frame index.
  std::vector<AcapFeatures> features(const std::vector<MatrixX3d>& shapes, int threads = 0,
                                     const ProgressCallback& progress = {}, const CancelToken* cancel = nullptr,
                                     const AcapFeatures* previous = nullptr) const;

  int vertex_count() const;
  const MatrixX3d& rest() const;
  const MatrixX3i& faces() const;
  // The ties in use (AcapOptions::ties, or those computed), #T by 2.
  const TieEdges& ties() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct AcapReconstructorOptions {
  // As AcapOptions::ties: also edges of the Laplacian, so that one pin fixes the whole character and
  // each part's placement follows from the features of its neighbours. Use the same ties as the
  // features' extractor.
  std::optional<TieEdges> ties;
  PartTieOptions tie_options;
};

// Rebuilds positions from features by the sparse least-squares solve of shared/specs/acap.md §7:
//   min over p' of sum over edges c_ij |(p'_i - p'_j) - (T_i + T_j)/2 (p_i - p_j)|^2,  T = exp(K) S,
// with the rest shape's weighted Laplacian (its edges and part ties; one vertex pinned per connected
// component of that graph) factored once in the constructor (sparse LDLT); each reconstruction is then
// one back-substitution.
class AcapReconstructor {
public:
  // rest  #V by 3, F  #F by 3. Throws autodt::Error when check_rest_shape or part_ties refuse rest,
  // a given tie is not a pair of its vertices, or the factorisation fails.
  AcapReconstructor(const MatrixX3d& rest, const MatrixX3i& F, const AcapReconstructorOptions& options = {});
  ~AcapReconstructor();
  AcapReconstructor(AcapReconstructor&&) noexcept;
  AcapReconstructor& operator=(AcapReconstructor&&) noexcept;

  // features  #V by 9. Returns #V by 3 positions whose centroid (mean of vertices) is `centroid`,
  // or the rest shape's centroid when centroid is null. A graph of several connected components (a
  // mesh of several parts without ties) keeps each component's rest centroid relative to the whole
  // (the features do not say where such pieces sit).
  // Throws autodt::Error on a wrong row count or non-finite features.
  MatrixX3d reconstruct(const AcapFeatures& features, const Eigen::RowVector3d* centroid = nullptr) const;

  // Reconstructs many shapes (each at the rest centroid), `threads` 0 meaning all cores; progress
  // (stage "acap_reconstruct") and cancellation as for AcapExtractor::features.
  std::vector<MatrixX3d> reconstruct(const std::vector<AcapFeatures>& features, int threads = 0,
                                     const ProgressCallback& progress = {}, const CancelToken* cancel = nullptr) const;

  // Seconds the factorisation took (for benchmarks).
  double factorization_seconds() const;
  int vertex_count() const;
  const MatrixX3d& rest() const;
  const MatrixX3i& faces() const;
  // The ties in use, #T by 2.
  const TieEdges& ties() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The deformation gradient T = exp(K) S of one vertex's features (9 numbers, the order above).
Eigen::Matrix3d features_to_gradient(const double* f9);

// Packs N feature arrays into one float32 buffer of shape [N, V, 9] (C order), and back.
// unpack_features throws autodt::Error when data.size() != n * v * 9.
std::vector<float> pack_features(const std::vector<AcapFeatures>& features);
std::vector<AcapFeatures> unpack_features(const std::vector<float>& data, std::size_t n, std::size_t v);

}  // namespace autodt
