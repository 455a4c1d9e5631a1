// Pose correspondence between two shape sets of different characters, with no correspondences,
// landmarks or paired data: which target shape plays the part of which source shape.
//
// The signal is a fused Gromov-Wasserstein coupling (see gromov_wasserstein.h) between the two sets'
// within-set pose distances (ACAP features, Gao et al. 2018 sec. 3.2: comparable inside one
// character, whatever its build) and a cross-character term corrected for hubness (d - lambda (row
// means + column means - overall mean)): by default relative view distances, the change of each
// shape's light field descriptor from its own character's rest shape compared at the same cameras
// (the light field distance between the shapes themselves can be passed instead). Structure alone
// cannot tell a set from its mirror image or a gait from its time reversal; the cross term breaks
// those ties. Its weight alpha (and the entropic epsilon) are chosen per pair of sets from candidates
// by an unsupervised criterion, the structural distortion of the resulting map (no ground truth; see
// CorrespondenceOptions). Our notes and the
// measurements behind the defaults: shared/specs/correspondence.md, scripts/bench-correspondence.sh.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "autodt/acap/acap.h"
#include "autodt/core/cancel.h"
#include "autodt/mesh/mesh.h"
#include "autodt/lfd/lfd.h"

namespace autodt {

// What a within-set distance between two shapes of one character compares.
enum class PoseDistance {
  kAcapFeatures,   // all 9 ACAP channels (rotation log and stretch)
  kAcapRotations,  // the rotation logs only (K01, K02, K12)
};

// Within-set distances of a set's ACAP features (all with one vertex count):
//   D(a, b) = sqrt(mean over vertices of |f_a(v) - f_b(v)|^2) over the channels of `kind`.
// Returns #N by #N, symmetric, zero diagonal. Throws autodt::UsageError when the set is empty or the
// shapes' vertex counts differ. 2000 shapes take seconds: cancel is polled between rows (throws
// autodt::Cancelled) and progress gets stage "pose_distances", the pairs done of #N (#N - 1) / 2, at
// most every 0.2 s and at the end.
Eigen::MatrixXd pose_distance_matrix(const std::vector<AcapFeatures>& features,
                                     PoseDistance kind = PoseDistance::kAcapFeatures, const CancelToken* cancel = nullptr,
                                     const ProgressCallback& progress = {});

// Hubness correction of a cross-set distance matrix: d - lambda (row means + column means - overall
// mean); lambda 1 is double centring. d  #S by #T.
Eigen::MatrixXd hubness_corrected(const Eigen::MatrixXd& d, double lambda);

// Relative view distances: each shape's light field descriptor (Chen et al. 2003, see lfd.h) less
// its own character's rest descriptor, byte by byte, compared between the sets view by view at the
// same cameras (light field k, view m against light field k, view m: no rotation search, since both
// characters stand in the same frame) as the L1 sum with lfd_view_cost's weights (ART 1, Fourier 2,
// circularity 2, eccentricity 1). What compares is how each character's silhouettes changed from its
// rest, not how the two characters look, which differs with their build.
//   source  #S descriptors, source_rest the source character's rest descriptor; likewise the target.
// Returns #S by #T (>= 0), computed in parallel (threads 0 = all cores). Throws autodt::UsageError
// when a set is empty, autodt::Cancelled when cancelled (between rows).
Eigen::MatrixXd relative_view_distances(const std::vector<LfdDescriptor>& source, const LfdDescriptor& source_rest,
                                        const std::vector<LfdDescriptor>& target, const LfdDescriptor& target_rest,
                                        int threads = 0, const CancelToken* cancel = nullptr);

// Two cross-character signals on one footing (each #S by #T, lower is more alike): each corrected
// for hubness with its own lambda and scaled to [0, 1], then summed. The sum is a cross term for
// correspondence_from_distances with hubness 0. Throws autodt::UsageError when the sizes differ, a
// matrix is empty or not finite, or a lambda lies outside [0, 1].
Eigen::MatrixXd summed_cross_terms(const Eigen::MatrixXd& a, double lambda_a, const Eigen::MatrixXd& b, double lambda_b);

struct CorrespondenceOptions {
  PoseDistance within = PoseDistance::kAcapFeatures;
  // The cross term: the given cross distances corrected with this lambda (in [0, 1]), then scaled
  // to [0, 1].
  double hubness = 1.0;
  // Candidate weights of the cross term and entropic regularisations (in the units of the scaled
  // costs: within-set distances scaled to max 1, the cross term to [0, 1]). Every combination is
  // solved and the one whose partner map distorts the within-set distances least is chosen,
  //   score = mean over source pairs (a, b) of (Cs(a, b) - Ct(partner(a), partner(b)))^2
  // (each matrix scaled to max 1), which needs no ground truth; among the candidates within 5% of
  // the least score (`tolerance`), the largest alpha (a sample's distortion is noisy, and where
  // structure is indifferent the cross term is what breaks its symmetries; the 5% was set on the
  // benchmark pairs).
  // alpha 0 is no candidate by default: structure alone cannot tell a pose from its mirror image,
  // and at epsilon 0.02 its entropic solution is a blur (scripts/bench-correspondence.sh). One value
  // each fixes them.
  std::vector<double> alphas = {0.02, 0.05, 0.1, 0.2, 0.35, 0.5};
  std::vector<double> epsilons = {0.02};
  double tolerance = 0.05;  // in [0, 1]
  int starts = 5;  // per candidate (best by the fused objective)
  std::uint64_t seed = 1;  // of the random starts and the samples below
  // A set of more than `sample` shapes (at least 2) is solved on `sample` of them, one drawn at random
  // (by `seed`) from each of `sample` runs of consecutive shapes: spread over the set's order, often an
  // animation's, without the aliasing an even stride has on a periodic motion. A solve's outer
  // iteration costs the cube of the shapes (2000 by 2000 shapes took 95 minutes for the 30 solves), a
  // sample's stays fixed. Each candidate's sample coupling is then carried to the whole sets by one
  // more step of the solver's mirror descent: the entropic transport between all the shapes of the
  // cost linearised around the sample's coupling, so that a shape off the sample is placed by how
  // its distances to the sampled shapes agree with a target shape's to their partners, plus the
  // cross term. Sets of at most `sample` shapes are solved whole, as before the sample existed.
  int sample = 300;
  // Progress of the solves (stage "correspondence", one iteration per finished start of a candidate,
  // of candidates x starts, plus one per candidate for carrying a sample's coupling to the whole sets;
  // the coupling's change as a loss; at most every 0.2 s) and their cancellation (autodt::Cancelled,
  // within an outer iteration): a sample's solves take a minute.
  ProgressCallback progress;
  const CancelToken* cancel = nullptr;
};

// One candidate's solve: its values, the fused objective of its coupling, the two terms (the sample's
// coupling's where the sets were sampled), the unsupervised score the choice minimises (the partner
// map's distortion over the whole sets, see above), and its distance matrix and partners (as below).
struct CorrespondenceCandidate {
  double alpha = 0, epsilon = 0;
  double objective = 0, gw_term = 0, linear_term = 0;
  double score = 0;
  Eigen::MatrixXd distance;
  std::vector<int> partner;
};

// distance   #S by #T, lower is more alike: -epsilon log of the chosen coupling, shifted to min 0
//            (the transport cost of the pair less the two sets' Sinkhorn potentials, so a shape near
//            everything is not everyone's match)
// partner    #S, each source shape's chosen target shape (argmin of its row)
// alpha, epsilon  the chosen values; score  the chosen candidate's (the distortion of the
// within-set distances by its partner map); candidates  every candidate tried, in the order tried
struct Correspondence {
  Eigen::MatrixXd distance;
  std::vector<int> partner;
  double alpha = 0, epsilon = 0, score = 0;
  std::vector<CorrespondenceCandidate> candidates;
};

// The correspondence from within-set distances Cs (#S by #S), Ct (#T by #T) and cross-character
// distances cross (#S by #T, lower is more alike). Throws autodt::UsageError on sizes that disagree,
// non-finite or asymmetric matrices, a set of fewer than 2 shapes, empty candidate lists or values
// out of range (a sample of fewer than 2 shapes among them).
Correspondence correspondence_from_distances(const Eigen::MatrixXd& Cs, const Eigen::MatrixXd& Ct,
                                             const Eigen::MatrixXd& cross, const CorrespondenceOptions& options = {});

// The same from the two sets' ACAP features (source #S shapes, target #T shapes, each set with its
// own vertex count) and cross distances, usually relative_view_distances of their descriptors: the
// matrix `autodt match` writes. The within-set distances take options.cancel and options.progress.
Correspondence correspond(const std::vector<AcapFeatures>& source, const std::vector<AcapFeatures>& target,
                          const Eigen::MatrixXd& cross, const CorrespondenceOptions& options = {});

// What the correspondence of two sets of shapes compares, computed once: each set's ACAP features
// against its rest shape and the relative view distances of their light field descriptors. Arguments
// and throws as correspond_shapes.
struct PoseSignals {
  std::vector<AcapFeatures> source, target;
  Eigen::MatrixXd relative_views;  // #S by #T
};
PoseSignals pose_signals(const std::vector<MatrixX3d>& source, const MatrixX3d& source_rest, const MatrixX3i& source_F,
                         const std::vector<MatrixX3d>& target, const MatrixX3d& target_rest, const MatrixX3i& target_F,
                         int threads = 0, const ProgressCallback& progress = {}, const CancelToken* cancel = nullptr);

// The same from the shapes themselves: each set's ACAP features against its rest shape (the shapes
// taken in order, as a set), light field descriptors and relative_view_distances, then correspond.
// source  #S shapes of #V_S by 3 with faces source_F and rest source_rest; target likewise. threads
// 0: all cores; progress gets the descriptors' stages; cancel is polled between shapes. Throws what
// those steps throw (autodt::Error on a wrong vertex count or non-finite coordinates).
Correspondence correspond_shapes(const std::vector<MatrixX3d>& source, const MatrixX3d& source_rest,
                                 const MatrixX3i& source_F, const std::vector<MatrixX3d>& target,
                                 const MatrixX3d& target_rest, const MatrixX3i& target_F, int threads = 0,
                                 const ProgressCallback& progress = {}, const CancelToken* cancel = nullptr,
                                 const CorrespondenceOptions& options = {});

}  // namespace autodt
