// The three training stages of VC-GAN on prepared tensors (section 4.2 of Gao et al. 2018).
// Private to autodt_vcgan; train.cpp prepares data, saves results and reports them.
#pragma once

#include <torch/torch.h>

#include <chrono>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "autodt/core/cancel.h"
#include "vcgan/networks.h"

namespace autodt::vcgan {

// Read access to the hyperparameter map with a clear error for a missing key.
class Hyper {
public:
  explicit Hyper(const std::map<std::string, double>& values) : values_(values) {}
  double operator()(const std::string& key) const;
  long integer(const std::string& key) const;

private:
  const std::map<std::string, double>& values_;
};

// Progress and cancellation of one stage: events at most every 0.1 s (and always the last one).
class StageReporter {
public:
  StageReporter(std::string stage, const ProgressCallback& progress, const CancelToken* cancel);
  // Throws autodt::Cancelled when cancelled.
  void step(long iteration, long total, const std::map<std::string, double>& losses, bool force = false);
  void message(const std::string& text);
  double elapsed() const;
  const std::string& stage() const { return stage_; }

private:
  std::string stage_;
  const ProgressCallback& progress_;
  const CancelToken* cancel_;
  std::chrono::steady_clock::time_point start_;
  double last_emit_ = -1.0;
};

// Encoder means and log-variances of x [N, #V, 9], and decoding of z [N, latent], in chunks, without
// gradients.
VaeImpl::Encoded encode_all(Vae& vae, const torch::Tensor& x);
torch::Tensor decode_all(Vae& vae, const torch::Tensor& z);
// Mean over shapes of the summed squared error of reconstructing x from its encoder means.
double reconstruction_error(Vae& vae, const torch::Tensor& x);

struct VaeStageResult {
  long iterations = 0;       // iterations run
  long best_iteration = 0;   // the iteration whose weights were kept
  double train_recon = 0.0;  // reconstruction_error on the training shapes
  double val_recon = -1.0;   // on the validation shapes; negative without any
};

// Eq. 3: summed squared error + vae.kl_weight KL + vae.l2_weight ||W||^2, Adam, batches of vae.batch
// (the whole set when smaller). Every vae.check_every iterations the reconstruction error of x_val
// (of x_train when x_val is empty) is measured; after vae.patience checks without a 0.5% relative
// improvement training stops and the best weights are kept (vae.patience 0: run all iterations).
VaeStageResult train_vae(Vae& vae, const torch::Tensor& x_train, const torch::Tensor& x_val, const Hyper& h,
                         StageReporter& reporter);

struct SimStageResult {
  long iterations = 0;
  double loss = 0.0;          // L1 of the last iteration
  double train_rel_error = 0; // mean relative error of the implied raw distance over the training pairs
  double val_rel_error = -1;  // over the held-out pairs; negative without any
};

// Eq. 7 on all pairs (i, j) of zs [Ns, L] x zt [Nt, L] with targets d [Ns, Nt] (scaled, possibly
// hubness-corrected LFD): simnet.iterations at simnet.batch / simnet.lr, then simnet.iterations2 at
// simnet.batch2 / simnet.lr2; a simnet.validation fraction of the pairs is held out to report the
// error on unseen pairs. The errors are relative to `raw` [Ns, Nt], the uncorrected distances scaled
// as the paper scales them (so that they match the paper's figure whatever the correction):
// |prediction - d| * raw_per_unit / raw, raw_per_unit being units of `raw` per unit of d.
SimStageResult train_simnet(SimNet& sim, const torch::Tensor& zs, const torch::Tensor& zt, const torch::Tensor& d,
                            const torch::Tensor& raw, double raw_per_unit, const Hyper& h, StageReporter& reporter);

// Section 5.3: the embedding distance is trained to 0 on `pairs` (source index, target index) and to
// `far` on every other pair, with the SimNet schedule.
SimStageResult train_semantic(SemanticSim& sim, const torch::Tensor& zs, const torch::Tensor& zt,
                              const std::vector<std::pair<int, int>>& pairs, double far, const Hyper& h,
                              StageReporter& reporter);

// The frozen parts CycleGAN training works with, per set: the VAE, encoder means and log-variances of
// the set's shapes (for posterior samples), the "real" examples for its discriminator (the VAE
// reconstructions of the set's shapes), and for each shape its retrieval anchor in the other set's
// latent space (Float [N, latent], see retrieval_anchors; undefined when there are no distances, as in
// semantic transfer).
struct GanDomain {
  Vae vae{nullptr};
  torch::Tensor mean, logvar, real, anchor;
};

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

// Retrieval anchors: for each row i of `d` (#from by #to), the mean of the rows of `to_codes`
// (#to by latent) at the k smallest entries of d's row i. Returns #from by latent.
torch::Tensor retrieval_anchors(const torch::Tensor& d, const torch::Tensor& to_codes, int64_t k);

using Similarity = std::function<torch::Tensor(const torch::Tensor& zs, const torch::Tensor& zt)>;

// Eqs. 4-10 with a least-squares GAN: L_Sim + gan.cycle_weight L_Cycle + gan.adv_weight L_GAN for
// G and F, the discriminators trained against them, gan.iterations at gan.batch. Latent batches are
// drawn from N(0, I) (the VAE prior), a 1 - gan.prior_fraction share from the posteriors of the
// sets' shapes instead. Our addition, weighted by gan.retrieval_weight (0 in the paper preset):
// L_Retrieval, the L1 distance of G's image of a posterior sample of source shape i to the source
// domain's anchor of i (and likewise for F), anchors the
// generators to what the exact distances say on the training shapes, where SimNet is only an
// approximation of them. Returns the last iteration's losses.
std::map<std::string, double> train_cyclegan(Generator& G, Generator& F, Discriminator& Ds, Discriminator& Dt,
                                             GanDomain& source, GanDomain& target, const Similarity& sim,
                                             const Hyper& h, StageReporter& reporter);

}  // namespace autodt::vcgan
