// The pose correspondence of two sets (autodt/match/correspondence.h) with direct transfer's
// evidence added where direct transfer fits the pair: what `autodt match` writes and the retrieval
// anchors use.
//
// The relative light field views are the only cross-character term that owes nothing to the surface
// map, so they come first: their correspondence is what direct_fit measures the map against. Each
// source shape's direct transfer, compared with every target shape by rigid error, is a second view
// of the same question from the meshes' geometry, and the correspondence is solved again with the sum
// of both (summed_cross_terms: relative views double-centred, the rigid errors as they are). The sum
// is kept where the fit holds (its median rank, as a share of the target shapes, below max_rank), or
// where it keeps the sets' own pose distances as well as the views alone do: the distortion of its
// chosen partner map (Correspondence::score, by which alpha is chosen; it needs no ground truth) is
// no higher. The second test is there because the fit is measured against the views' partners: where the
// views pair poorly, direct transfer fails the fit whatever it does. On the generated elephant pair (a
// trunk and ears that swing with the gait, which the source lacks and which confuse the views) the
// views alone found the true pose at median rank 9 of 60, the fit failed (rank 12), and the sum,
// distorting 39% less, found it at rank 1; on every benchmark pair where the fit holds the sum
// distorts less too (scripts/bench-correspondence.sh, README). Otherwise the rigid errors are those
// of transfers that make no pose of the target's, and the relative views stay alone.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "autodt/core/cancel.h"
#include "autodt/direct/direct_transfer.h"
#include "autodt/match/correspondence.h"
#include "autodt/mesh/mesh.h"

namespace autodt {

struct DirectCorrespondence {
  Correspondence correspondence;  // the one to use
  DirectFit fit;                  // direct transfer against the relative views' correspondence
  bool direct_term = false;       // whether `correspondence` has the direct term
  // The distortion (Correspondence::score) of the relative views' correspondence, and of the sum's
  // (-1: not solved, max_rank 0).
  double views_distortion = 0, summed_distortion = -1;
};

// source_shapes  #S shapes of the transfer's source rest's vertex count; target_shapes  #T (>= 2) of
// the target's. Each set is taken against the transfer's rest shapes. max_rank in [0, 1]: 0 never
// adds the direct term (nor solves the sum). threads 0: all cores; progress gets the light field descriptors' stages, the
// solves' ("correspondence") and the direct errors' ("direct_errors"), unless options has its own;
// cancel is polled between shapes and within the solves (unless options has its own). Throws what correspond_shapes and direct_fit throw, and
// autodt::UsageError for max_rank out of range.
DirectCorrespondence correspond_with_direct(const DirectTransfer& transfer, const std::vector<MatrixX3d>& source_shapes,
                                            const std::vector<MatrixX3d>& target_shapes, double max_rank,
                                            int threads = 0, const ProgressCallback& progress = {},
                                            const CancelToken* cancel = nullptr,
                                            const CorrespondenceOptions& options = {});

// The same from its pieces: each set's ACAP features, the relative view distances (#S by #T,
// corrected with options.hubness), the direct transfers' rigid errors (direct_transfer_errors, #S by
// #T, taken as they are), the relative views' correspondence and the fit of direct transfer against
// it (direct_fit with views_alone's partners), and whether that fit holds. Solves the sum and keeps
// it as described above. Throws what correspond throws.
DirectCorrespondence add_direct_term(const std::vector<AcapFeatures>& source, const std::vector<AcapFeatures>& target,
                                     const Eigen::MatrixXd& relative_views, const Eigen::MatrixXd& direct_errors,
                                     Correspondence views_alone, const DirectFit& fit, bool fit_holds,
                                     const CorrespondenceOptions& options = {});

}  // namespace autodt
