// Training a VC-GAN deformation-transfer model (Gao et al. 2018, sections 3-4; our notes in
// shared/specs/vcgan.md): one convolutional VAE per set, then SimNet on light field distances, then
// the latent CycleGAN, three separate stages. No libtorch types here: this header is included by the
// CLI and the Python module.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "autodt/core/cancel.h"
#include "autodt/mesh/shape_set.h"
#include "autodt/vcgan/config.h"

namespace autodt {

// What one training run is given besides the two sets: the configuration (resolved where the
// setting entered: see autodt/vcgan/config.h) and the run's own settings.
struct TrainOptions {
  TrainConfig config;
  unsigned long seed = 0;
  int threads = 0;  // 0: all cores
  int rest_source = 0;
  int rest_target = 0;
  // Optional semantic pairs (source file name, target file name): switches SimNet to the paper's
  // semantic variant (section 5.3).
  std::vector<std::pair<std::string, std::string>> semantic_pairs;
};

struct TrainResult {
  std::vector<std::string> stages_run;      // stages this call ran (not those resumed past)
  std::map<std::string, double> stage_seconds;
  std::map<std::string, double> final_losses;
  // Direct transfer fits and direct.networks is 0: the network stages were not trained (the model
  // transfers; --resume with direct.networks 1 adds them).
  bool networks_left_out = false;
  // What transfer uses by default ("vcgan", "direct" or "retrieval"), and the choice by error behind
  // it (choice.validation): each candidate's mean rigid error on the held-out pairs and its agreement
  // (see ModelInfo), and whether the agreement chose alone; empty and false without.
  std::string transfer_method;
  std::map<std::string, double> candidate_errors;
  std::map<std::string, double> candidate_agreement;
  bool choice_by_agreement = false;
  std::string choice_refines;  // as ModelInfo's
  int validation_pairs = 0;
};

// Trains a model of `source` -> `target` into `model_dir`. Each finished stage is saved at once (the
// manifest is rewritten atomically after it); with `resume`, stages already finished in model_dir
// (with matching meshes and options) are skipped. Cancellation through `cancel` throws
// autodt::Cancelled at the next iteration and leaves model_dir as it was after the last finished
// stage. Throws autodt::Error for unusable sets or an incompatible model_dir, autodt::UsageError for a
// configuration out of range (see validate).
TrainResult train_model(const ShapeSet& source, const ShapeSet& target, const std::filesystem::path& model_dir,
                        const TrainOptions& options, const ProgressCallback& progress = {},
                        const CancelToken* cancel = nullptr, bool resume = false);

}  // namespace autodt
