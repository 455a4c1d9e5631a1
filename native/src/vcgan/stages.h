// The three training stages of VC-GAN on prepared tensors (section 4.2 of Gao et al. 2018).
// Private to autodt_vcgan; train.cpp prepares data, saves results and reports them. Each takes its
// own stage's part of the configuration.
#pragma once

#include <torch/torch.h>

#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "autodt/vcgan/config.h"
#include "vcgan/networks.h"
#include "vcgan/stage_reporter.h"

namespace autodt::vcgan {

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

// Eq. 3: summed squared error + kl_weight KL + l2_weight ||W||^2, Adam, batches of `batch` (the
// whole set when smaller). Every check_every iterations the reconstruction error of x_val (of
// x_train when x_val is empty) is measured; after `patience` checks without a 0.5% relative
// improvement training stops and the best weights are kept (patience 0: run all iterations).
VaeStageResult train_vae(Vae& vae, const torch::Tensor& x_train, const torch::Tensor& x_val, const VaeConfig& config,
                         StageReporter& reporter);

struct SimStageResult {
  long iterations = 0;
  double loss = 0.0;          // L1 of the last iteration
  double train_rel_error = 0; // mean relative error of the implied raw distance over the training pairs
  double val_rel_error = -1;  // over the held-out pairs; negative without any
};

// Eq. 7 on all pairs (i, j) of zs [Ns, L] x zt [Nt, L] with targets d [Ns, Nt] (scaled, possibly
// hubness-corrected LFD): `iterations` at `batch` / `lr`, then `iterations2` at `batch2` / `lr2`; a
// `validation` fraction of the pairs is held out to report the error on unseen pairs. The errors are relative to `raw` [Ns, Nt], the uncorrected distances scaled
// as the paper scales them (so that they match the paper's figure whatever the correction):
// |prediction - d| * raw_per_unit / raw, raw_per_unit being units of `raw` per unit of d.
SimStageResult train_simnet(SimNet& sim, const torch::Tensor& zs, const torch::Tensor& zt, const torch::Tensor& d,
                            const torch::Tensor& raw, double raw_per_unit, const SimNetConfig& config,
                            StageReporter& reporter);

// Section 5.3: the embedding distance is trained to 0 on `pairs` (source index, target index) and to
// `far` on every other pair, with the SimNet schedule.
SimStageResult train_semantic(SemanticSim& sim, const torch::Tensor& zs, const torch::Tensor& zt,
                              const std::vector<std::pair<int, int>>& pairs, double far, const SimNetConfig& config,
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

using Similarity = std::function<torch::Tensor(const torch::Tensor& zs, const torch::Tensor& zt)>;

// Eqs. 4-10 with a least-squares GAN: L_Sim + cycle_weight L_Cycle + adv_weight L_GAN for G and F,
// the discriminators trained against them, `iterations` at `batch`. Latent batches are drawn from
// N(0, I) (the VAE prior), a 1 - prior_fraction share from the posteriors of the sets' shapes
// instead. Our addition, weighted by retrieval_weight (0 in the paper preset):
// L_Retrieval, the L1 distance of G's image of a posterior sample of source shape i to the source
// domain's anchor of i (and likewise for F), anchors the
// generators to what the exact distances say on the training shapes, where SimNet is only an
// approximation of them. Returns the last iteration's losses.
std::map<std::string, double> train_cyclegan(Generator& G, Generator& F, Discriminator& Ds, Discriminator& Dt,
                                             GanDomain& source, GanDomain& target, const Similarity& sim,
                                             const CycleGanConfig& config, StageReporter& reporter);

}  // namespace autodt::vcgan
