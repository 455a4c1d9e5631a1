// Deformation transfer without learning, through the surface map of the two rest meshes
// (surface_map.h): each target vertex takes the ACAP deformation of its partner source vertex (the
// rotation log and the stretch of its deformation gradient, relative to the source rest), and the
// target's own ACAP reconstruction rebuilds the positions. This is deformation transfer in the sense
// of Sumner & Popovic 2004 (per-element deformation gradients carried through a correspondence), with
// the correspondence found from the rest meshes alone and ACAP features, which carry rotations beyond
// pi and stay consistent over an animation.
//
// Where the map pairs the parts right it transfers any pose, including poses that neither set holds,
// which a learned transfer trained on a handful of examples cannot (cat <-> lion, 6 training poses:
// its error is a third of the best retrieval's); where the characters are not alike enough, or
// their rest shapes do not correspond, it makes no pose of the target's. direct_fit tells the two
// apart without ground truth, and training records the choice (config.h: direct.max_rank).
//
// Both rest shapes must be in corresponding poses (each set's rest shape plays the same part, as a
// bind pose does) and share an up axis and a facing.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <vector>

#include "autodt/acap/acap.h"
#include "autodt/core/cancel.h"
#include "autodt/direct/surface_map.h"
#include "autodt/mesh/mesh.h"
#include "autodt/mesh/part_ties.h"

namespace autodt {

// The ties between the parts of each rest mesh (autodt/mesh/part_ties.h) its ACAP extraction and
// reconstruction use; unset: part_ties of that rest with the default options.
struct DirectTransferTies {
  std::optional<TieEdges> source, target;
};

class DirectTransfer {
public:
  // source_rest  #V_S by 3 with faces source_F, target_rest  #V_T by 3 with faces target_F. Factors
  // the target's reconstruction once. Throws autodt::Error for what map_rest_surfaces,
  // AcapExtractor and AcapReconstructor refuse.
  DirectTransfer(const MatrixX3d& source_rest, const MatrixX3i& source_F, const MatrixX3d& target_rest,
                 const MatrixX3i& target_F, const SurfaceMapOptions& options = {});
  // The same with the map given (per target vertex its source vertex, #V_T, as map_rest_surfaces
  // makes it): a map made once is not made again; and the ties given (a trained model's). Throws
  // autodt::Error when the map does not have one entry per target vertex or names a vertex the source
  // does not have, or ties that check_ties refuses.
  DirectTransfer(const MatrixX3d& source_rest, const MatrixX3i& source_F, const MatrixX3d& target_rest,
                 const MatrixX3i& target_F, Eigen::VectorXi map, const DirectTransferTies& ties = {});
  ~DirectTransfer();
  DirectTransfer(DirectTransfer&&) noexcept;
  DirectTransfer& operator=(DirectTransfer&&) noexcept;

  // The target's features for source features (#V_S by 9, relative to the source rest): #V_T by 9.
  AcapFeatures target_features(const AcapFeatures& source_features) const;

  // The frames of one animation (each #V_S by 3, in time order) transferred: one #V_T by 3 shape per
  // frame, each centred on the target rest's centroid. threads 0: all cores; cancel is polled between
  // frames. Throws autodt::Error when a frame has another vertex count than the source rest or
  // non-finite coordinates, autodt::Cancelled when cancelled.
  std::vector<MatrixX3d> transfer(const std::vector<MatrixX3d>& frames, int threads = 0,
                                  const CancelToken* cancel = nullptr) const;

  // Per target vertex, its partner source vertex (#V_T).
  const Eigen::VectorXi& map() const;
  const Mesh& source_rest() const;
  const Mesh& target_rest() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Whether direct transfer fits a pair of characters, judged without ground truth against the pose
// correspondence (autodt/match/correspondence.h), a signal that owes nothing to the surface map: a
// source shape transferred directly should come out nearest to the target shape the correspondence
// pairs it with. For each source shape, the target shapes are ordered by the rigid error
// (autodt/eval/evaluate.h) of its direct transfer against them, and its partner's place in that order
// is its rank (0: the nearest). Where the map pairs the wrong parts, or the two rest shapes are not in
// corresponding poses or do not face the same way, the transfers are no pose of the target's and the
// ranks are those of chance (about half the target shapes).
struct DirectFit {
  double median_rank = 0;  // over the source shapes
  double top1 = 0;         // share of the source shapes whose partner is the nearest
  int target_shapes = 0;
  // The median rank as a share of the target shapes (0: every partner nearest; chance about 0.5).
  double rank_share() const { return target_shapes > 0 ? median_rank / target_shapes : 1.0; }
};

// The rigid error (autodt/eval/evaluate.h) of each source shape's direct transfer against each target
// shape: #S by #T. Shapes of more than 2,000 vertices are compared on 2,000 rows spread evenly over
// them (the errors estimate the whole shape's at a fraction of the cost). source_shapes: #V_S by 3
// each; target_shapes: #V_T by 3 each. threads 0: all cores. cancel is polled before each source
// shape (throws autodt::Cancelled); progress gets stage "direct_errors", the source shapes finished of
// #S, at most every 0.2 s and at the end (2000 by 2000 tiny bars took 75 s on one thread). Throws
// autodt::Error for an empty set or a shape of the wrong vertex count.
Eigen::MatrixXd direct_transfer_errors(const DirectTransfer& transfer, const std::vector<MatrixX3d>& source_shapes,
                                       const std::vector<MatrixX3d>& target_shapes, int threads = 0,
                                       const CancelToken* cancel = nullptr, const ProgressCallback& progress = {});

// The fit from those errors (#S by at least 2) and per source shape its partner's column. Throws
// autodt::Error for too few rows or columns or a partner out of range.
DirectFit direct_fit(const Eigen::MatrixXd& errors, const std::vector<int>& partners);

// source_shapes: #V_S by 3 each; target_shapes: at least 2 of #V_T by 3; partners: per source shape
// the index of its partner among target_shapes. threads 0: all cores. Throws autodt::Error for no
// source shapes, fewer than two target shapes, a partner out of range, or a shape of the wrong
// vertex count.
DirectFit direct_fit(const DirectTransfer& transfer, const std::vector<MatrixX3d>& source_shapes,
                     const std::vector<MatrixX3d>& target_shapes, const std::vector<int>& partners, int threads = 0,
                     const CancelToken* cancel = nullptr);

// The same with the partners of the pose correspondence of these shapes (correspond_shapes, each set
// against the transfer's rest shapes): what training and `autodt baseline direct` measure.
DirectFit direct_fit(const DirectTransfer& transfer, const std::vector<MatrixX3d>& source_shapes,
                     const std::vector<MatrixX3d>& target_shapes, int threads = 0, const CancelToken* cancel = nullptr);

}  // namespace autodt
