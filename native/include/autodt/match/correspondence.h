// Pose correspondence between two shape sets of different characters, with no correspondences,
// landmarks or paired data: which target shape plays the part of which source shape.
//
// The signal is a fused Gromov-Wasserstein coupling (see gromov_wasserstein.h) between the two sets'
// within-set pose distances (ACAP features, Gao et al. 2018 sec. 3.2: comparable inside one
// character, whatever its build) and a cross-character term, the light field distance between the
// sets corrected for hubness (d - lambda (row means + column means - overall mean)). Structure alone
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

namespace autodt {

// What a within-set distance between two shapes of one character compares.
enum class PoseDistance {
  kAcapFeatures,   // all 9 ACAP channels (rotation log and stretch)
  kAcapRotations,  // the rotation logs only (K01, K02, K12)
};

// Within-set distances of a set's ACAP features (all with one vertex count):
//   D(a, b) = sqrt(mean over vertices of |f_a(v) - f_b(v)|^2) over the channels of `kind`.
// Returns #N by #N, symmetric, zero diagonal. Throws autodt::UsageError when the set is empty or the
// shapes' vertex counts differ.
Eigen::MatrixXd pose_distance_matrix(const std::vector<AcapFeatures>& features,
                                     PoseDistance kind = PoseDistance::kAcapFeatures);

// Hubness correction of a cross-set distance matrix: d - lambda (row means + column means - overall
// mean); lambda 1 is double centring. d  #S by #T.
Eigen::MatrixXd hubness_corrected(const Eigen::MatrixXd& d, double lambda);

struct CorrespondenceOptions {
  PoseDistance within = PoseDistance::kAcapFeatures;
  // The cross term: the light field distances corrected with this lambda (in [0, 1]), then scaled
  // to [0, 1].
  double hubness = 1.0;
  // Candidate weights of the cross term and entropic regularisations (in the units of the scaled
  // costs: within-set distances scaled to max 1, the cross term to [0, 1]). Every combination is
  // solved and the one whose partner map distorts the within-set distances least is chosen:
  //   score = mean over source pairs (a, b) of (Cs(a, b) - Ct(partner(a), partner(b)))^2
  // (each matrix scaled to max 1), which needs no ground truth. alpha 0 is no candidate by default:
  // structure alone cannot tell a pose from its mirror image, and at epsilon 0.02 its entropic
  // solution is a blur (scripts/bench-correspondence.sh). One value each fixes them.
  std::vector<double> alphas = {0.02, 0.05, 0.1, 0.2, 0.35, 0.5};
  std::vector<double> epsilons = {0.02};
  int starts = 5;  // per candidate (best by the fused objective)
  std::uint64_t seed = 1;
};

// One candidate's solve: its values, the fused objective of its coupling, the two terms, the
// unsupervised score the choice minimises (the partner map's distortion, see above), and its distance
// matrix and partners (as below).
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
// alpha, epsilon  the chosen values; candidates  every candidate tried, in the order tried
struct Correspondence {
  Eigen::MatrixXd distance;
  std::vector<int> partner;
  double alpha = 0, epsilon = 0;
  std::vector<CorrespondenceCandidate> candidates;
};

// The correspondence from within-set distances Cs (#S by #S), Ct (#T by #T) and cross light field
// distances lfd (#S by #T). Throws autodt::UsageError on sizes that disagree, non-finite or
// asymmetric matrices, a set of fewer than 2 shapes, empty candidate lists or values out of range.
Correspondence correspondence_from_distances(const Eigen::MatrixXd& Cs, const Eigen::MatrixXd& Ct,
                                             const Eigen::MatrixXd& lfd, const CorrespondenceOptions& options = {});

// The same from the two sets' ACAP features (source #S shapes, target #T shapes, each set with its
// own vertex count): the matrix training uses and `autodt match` writes.
Correspondence correspond(const std::vector<AcapFeatures>& source, const std::vector<AcapFeatures>& target,
                          const Eigen::MatrixXd& lfd, const CorrespondenceOptions& options = {});

}  // namespace autodt
