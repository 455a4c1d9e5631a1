// The hyperparameters of training and the presets. "paper" is section 4.2 of Gao et al. 2018;
// "fast" is ours, chosen from measurements on this project's 2-core benchmark machine
// (scripts/bench-train.sh): early stopping on held-out shapes replaces fixed VAE schedules and the
// later stages run far fewer iterations; "tiny" keeps the test suite quick.
#include <cmath>
#include <cstdlib>

#include "autodt/core/error.h"
#include "autodt/vcgan/train.h"

namespace autodt {

const std::vector<HyperParameterDoc>& hyperparameter_docs() {
  //                 key                     meaning                                                   fast    paper   tiny
  static const std::vector<HyperParameterDoc> docs = {
      {"latent", "latent dimension of both VAEs", 128, 128, 32},
      {"augment.min_shapes", "a set with fewer shapes is augmented with blends of each shape and its nearest "
                             "neighbour (in ACAP feature space) up to this count; 0 disables", 50, 50, 0},
      {"vae.iterations", "VAE training iterations (upper bound with early stopping)", 400, 5000, 150},
      {"vae.batch", "VAE batch size (the whole set when smaller)", 128, 128, 16},
      {"vae.lr", "VAE Adam learning rate (fast: 2e-4; at 1e-3 VAEs of 8-10k vertices often diverged)", 2e-4, 1e-3,
       1e-3},
      {"vae.kl_weight", "alpha1: weight of the KL divergence (eq. 3)", 0.01, 1, 0.01},
      {"vae.l2_weight", "alpha2: weight of the squared L2 norm of the VAE weights (eq. 3)", 0.01, 0.01, 0.01},
      {"vae.validation", "fraction of each set's shapes held out to measure reconstruction of unseen shapes "
                         "(early stopping); they are still used by the later stages", 0.1, 0, 0},
      {"vae.check_every", "iterations between reconstruction checks", 25, 100, 25},
      {"vae.patience", "checks without 0.5% improvement before the VAE stops early (0: never)", 4, 0, 0},
      {"simnet.iterations", "SimNet iterations of the first phase", 200, 2000, 100},
      {"simnet.batch", "SimNet batch size, first phase (pairs)", 512, 512, 128},
      {"simnet.lr", "SimNet learning rate, first phase", 1e-3, 1e-3, 1e-3},
      {"simnet.iterations2", "SimNet iterations of the second phase", 200, 10000, 50},
      {"simnet.batch2", "SimNet batch size, second phase", 128, 128, 64},
      {"simnet.lr2", "SimNet learning rate, second phase", 5e-5, 5e-5, 1e-4},
      {"simnet.l2_weight", "beta: weight of the squared L2 norm of the SimNet weights (eq. 7)", 1e-4, 0.01, 1e-4},
      {"simnet.validation", "fraction of the (source, target) pairs held out to report SimNet's error on "
                            "unseen pairs", 0.1, 0.1, 0.1},
      {"simnet.decoded", "1: SimNet learns the light field distances of the VAE reconstructions of the shapes; 0: of "
                         "the shapes themselves (fast: 0; on the quadrupeds the VAE's blur in the distances cost 0.0011 of "
                         "transfer error)", 0, 0, 0},
      {"simnet.hubness", "lambda of the hubness correction of the light field distances SimNet learns and the "
                         "retrieval anchors use (distances less lambda times their row and column means); outside "
                         "[0, 1]: chosen by round-trip retrieval", -1, 0, -1},
      {"simnet.lfd_low", "the smallest light field distance is scaled to this value", 0.05, 0.05, 0.05},
      {"simnet.lfd_high", "the largest light field distance is scaled to this value", 2, 2, 2},
      {"semantic.embedding", "embedding dimension of the semantic variant (with --pairs)", 64, 64, 16},
      {"gan.iterations", "CycleGAN iterations", 200, 7000, 60},
      {"gan.batch", "CycleGAN batch size", 32, 128, 16},
      {"gan.lr", "learning rate of the generators G and F", 1e-3, 1e-3, 1e-3},
      {"gan.d_lr", "learning rate of the discriminators (fast: 1e-4; at 1e-3 the discriminators won and the "
                   "generators' images left the anchors: quadrupeds error 0.0255 instead of 0.0077)", 1e-4, 1e-3, 1e-4},
      {"gan.sim_weight", "weight of the visual similarity loss L_Sim (eq. 9)", 1, 1, 1},
      {"gan.cycle_weight", "gamma1: weight of the cycle-consistency loss (eq. 9)", 2, 2, 2},
      {"gan.adv_weight", "gamma2: weight of the adversarial loss (eq. 9)", 2, 2, 2},
      {"gan.retrieval_weight", "weight of our retrieval anchor: the L1 distance of G's (F's) image of a training "
                               "shape's code to its anchor, the mean code of the other set's gan.anchor_k shapes nearest to it by "
                               "light field distance (0: the paper's losses only; ignored with --pairs)", 10, 0, 10},
      {"gan.anchor_k", "a retrieval anchor is the mean code of this many nearest shapes of the other set", 3, 1, 3},
      {"gan.residual", "1: the generators add their input back (z + tanh(net(z))), as the authors' code; 0: plain "
                       "MLP (the tanh bounds the residual to one standard deviation per dimension, too little to "
                       "reach the retrieval anchors)", 0, 1, 0},
      {"gan.prior_fraction", "share of each latent batch drawn from N(0, I); the rest are posterior samples "
                             "of the sets' shapes", 0, 1, 0},
  };
  return docs;
}

TrainOptions preset_options(const std::string& preset) {
  if (preset != "fast" && preset != "paper" && preset != "tiny") {
    throw UsageError("unknown preset '" + preset + "' (choose fast, paper or tiny)");
  }
  TrainOptions o;
  o.preset = preset;
  for (const auto& d : hyperparameter_docs()) o.hyper[d.key] = preset == "fast" ? d.fast : preset == "paper" ? d.paper : d.tiny;
  return o;
}

void set_hyperparameter(TrainOptions& options, const std::string& key_equals_value) {
  const auto eq = key_equals_value.find('=');
  if (eq == std::string::npos) throw UsageError("--set expects KEY=VALUE, got '" + key_equals_value + "'");
  const std::string key = key_equals_value.substr(0, eq), text = key_equals_value.substr(eq + 1);
  bool known = false;
  for (const auto& d : hyperparameter_docs()) known = known || d.key == key;
  if (!known) throw UsageError("unknown hyperparameter '" + key + "' (see autodt train --list-params)");
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !std::isfinite(value)) {
    throw UsageError("hyperparameter '" + key + "' needs a number, got '" + text + "'");
  }
  options.hyper[key] = value;
}

}  // namespace autodt
