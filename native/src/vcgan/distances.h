// The maths on cross-set distance matrices that VC-GAN training uses (private to autodt_vcgan): the
// hubness correction and its chooser, SimNet's targets, the retrieval anchors.
#pragma once

#include <torch/torch.h>

#include <optional>
#include <vector>

namespace autodt::vcgan {

// Hubness correction of a cross-set distance matrix: d - lambda (row means + column means - overall
// mean); lambda 1 is double centring. Raw light field distances between two different characters
// can be dominated by how "central" each shape is: a few generic poses are near every shape of the
// other set and win most retrievals (on the synthetic quadrupeds lambda 1 halves the median rank of
// the true pose among retrieved targets, 4 -> 2 of 60). Where the row and column means carry pose
// (the bars: a straight bar is near everything because it is the middle of the pose space) the
// correction hurts, so choose_hubness picks lambda per pair of sets.
//   d  #S by #T distances
// Returns #S by #T.
torch::Tensor hubness_corrected(const torch::Tensor& d, double lambda);

// How far retrieval by `d` fails to come back: the mean squared latent distance from each source
// shape to the source shape retrieved from its retrieved target (argmin of its row, then of that
// column), over the mean squared distance between two source shapes; plus the same from the target
// side. 0 when retrieval is a bijection.
//   d  #S by #T, zs  #S by latent, zt  #T by latent
double round_trip_error(const torch::Tensor& d, const torch::Tensor& zs, const torch::Tensor& zt);

// The lambda of `candidates` (tried in order; a later one must improve by 1%) whose
// hubness-corrected distances give the smallest round_trip_error: an unsupervised check that needs
// no correspondences.
double choose_hubness(const torch::Tensor& d, const torch::Tensor& zs, const torch::Tensor& zt,
                      const std::vector<double>& candidates);

// The lambda training uses: `fixed` when given, else choose_hubness over 0, 0.25, ..., 1 on the
// encoder means zs, zt.
double hubness_lambda(const torch::Tensor& lfd, const torch::Tensor& zs, const torch::Tensor& zt,
                      const std::optional<double>& fixed);

// What SimNet learns and the anchors use, from the raw light field distances `lfd` (#S by #T):
//   corrected   hubness_corrected(lfd, lambda)
//   scaled      corrected mapped affinely from [min, max] onto [low, high] (section 4.2 of the paper
//               scales the raw distances so; the span is at least 1)
//   raw_scaled  the uncorrected distances scaled the same way from their own range, the reference
//               SimNet's relative error is measured against (the paper's figure whatever lambda)
//   raw_per_unit  units of raw_scaled per unit of scaled
struct SimilarityTargets {
  torch::Tensor corrected, scaled, raw_scaled;
  double raw_per_unit = 1.0;
  double min = 0, max = 0;  // range of `corrected` (recorded in the manifest)
};
SimilarityTargets similarity_targets(const torch::Tensor& lfd, double lambda, double low, double high);

// Retrieval anchors: for each row i of `d` (#from by #to), the mean of the rows of `to_codes`
// (#to by latent) at the k smallest entries of d's row i. Returns #from by latent.
torch::Tensor retrieval_anchors(const torch::Tensor& d, const torch::Tensor& to_codes, int64_t k);

}  // namespace autodt::vcgan
