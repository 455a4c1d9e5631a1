// The typed configuration of VC-GAN training (Gao et al. 2018, section 4.2; our additions are
// documented per field in native/src/vcgan/config.cpp's parameter table). One struct per stage, a
// field per hyperparameter; the three presets are values of TrainConfig. Resolved once where a
// setting enters (the CLI's --preset/--set, the Python module's options dict, the add-on's panel),
// then passed on typed; the model folder's manifest records it and TransferModel::load reads it back.
// No libtorch types here: included by the CLI, the Python module and the model-folder code.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace autodt {

enum class Preset {
  fast,   // ours: early stopping, short schedules (minutes on 2 cores)
  paper,  // section 4.2 of the paper (hours on a CPU)
  tiny,   // the test suite
};

// "fast" / "paper" / "tiny"; parse_preset throws autodt::UsageError for another name.
const char* preset_name(Preset preset);
Preset parse_preset(const std::string& name);

// Production-size meshes (issue 15; autodt/proxy/proxy.h): a set whose mesh has more vertices is
// trained on a proxy of this many, the rest mesh simplified; transfer carries the result back to the
// full mesh. 0: never (every set trained on its own mesh). 8000 (the 5-8k issue 15 asked for): on
// the 100k-vertex quadrupeds as accurate as 12000 (rigid 0.0019 both, bench-scale); crane -> samba
// (10k, 50 shapes each, through the networks) trains in 277 s instead of 724 on its own meshes.
// horse (8.4k), crane and samba (10k) train on proxies too.
struct ProxyConfig {
  int vertices = 8000;
};

struct AugmentConfig {
  int min_shapes = 50;  // a smaller set gets blends of shape pairs up to this count; 0: off
};

struct VaeConfig {
  int latent = 128;  // latent dimension of both VAEs (and so of SimNet and the generators)
  int iterations = 400;
  int batch = 128;
  double lr = 2e-4;
  double kl_weight = 0.01;
  double l2_weight = 0.01;
  double validation = 0.1;  // share of each set held out for early stopping (choice.validation 0 only)
  int check_every = 25;
  int patience = 4;  // 0: never stop early
};

struct SimNetConfig {
  int iterations = 200;
  int batch = 512;
  double lr = 1e-3;
  int iterations2 = 200;
  int batch2 = 128;
  double lr2 = 5e-5;
  double l2_weight = 1e-4;
  double validation = 0.1;
  bool decoded = false;  // learn the distances of the VAE reconstructions instead of the shapes
  std::optional<double> hubness;  // lambda of the hubness correction; nullopt: chosen per pair
  double lfd_low = 0.05;
  double lfd_high = 2.0;
};

struct SemanticConfig {
  int embedding = 64;
};

struct CycleGanConfig {
  int iterations = 200;
  int batch = 32;
  double lr = 1e-3;
  double d_lr = 1e-4;
  double sim_weight = 1;
  double cycle_weight = 2;
  double adv_weight = 2;
  double retrieval_weight = 10;
  int anchor_k = 3;
  bool residual = false;
  double prior_fraction = 0;
};

// The pose correspondence of autodt/match (autodt match): a fused Gromov-Wasserstein coupling of the
// two sets' ACAP pose distances and their relative light field views, its weight chosen per pair.
struct MatchConfig {
  bool anchors = true;  // the retrieval anchors come from it instead of the hubness-corrected LFD
  // Where direct transfer fits the pair, its rigid errors join the correspondence's cross term
  // (autodt/direct/direct_match.h), as in `autodt match`.
  bool direct = true;
};

// Every hyperparameter of training. The member initialisers are the fast preset.
struct DirectConfig {
  // Transfer directly (autodt/direct/direct_transfer.h) when the direct fit's median rank, as a share
  // of the target shapes, is below this; 0: always through the networks, as the paper.
  double max_rank = 0.1;
  // Rounds of the surface map's alignment of the two rest meshes (surface_map.h); 0: none.
  int align_rounds = 12;
  // Train the networks also when direct transfer fits the pair; false: only where it does not, so
  // such a pair trains in the minutes of preparing its sets (the choice by error then weighs direct
  // transfer and retrieval alone). A resumed training may change it (it chooses stages, not results).
  bool networks = true;
  // Direct transfer reads the source's deformation with the ties between its parts in the one-rings
  // (true, as before) or with each part's own (false): a tie's edge carries the motion of the part at
  // its other end, and the other character may be tied elsewhere (a finger's piece to another finger).
  bool source_ties = false;
};

// The choice of the transfer method by its measured error (issue 21): a share of the source shapes,
// each with its partner by the pose correspondence (relative light field views and the sets' own
// structure, a signal that owes nothing to any candidate), is held out of every fitted stage; each
// candidate (direct transfer, the networks, retrieval) transfers those source shapes and the one whose
// results lie nearest their partners (rigid error) is what transfer uses. No ground truth is read.
struct ChoiceConfig {
  // The share held out (at least 2 pairs, leaving at least 3 shapes of each set to fit on); 0: no
  // choice by error, transfer goes as the direct fit says (direct.max_rank), as before (the paper).
  // With a share, the held-out shapes are also the VAEs' early-stopping set (vae.validation unused).
  double validation = 0.15;
};

// Rigid pieces of a mesh of several parts (autodt/mesh/rigid_parts.h): eyes, bolts, a robot's plates
// follow a transfer as rigid bodies where the reconstruction put them. The thresholds' defaults are
// RigidPartOptions' (what autodt info counts).
struct PartsConfig {
  bool rigid = true;
  int rigid_vertices = 32;   // a part of at most this many vertices is rigid
  double rigid_bend = 0.005;  // a part that bends less in every example is rigid (share of its size)
  // A tie between parts that stretches more in some example is left out (share of the rest's
  // bounding-box diagonal; autodt/mesh/part_ties.h keep_steady_ties); 0: every tie of the rest.
  double tie_stretch = 0.005;
  // Tied parts that move as one rigid body (bending no more than this share of their size in every
  // example) are one group, and direct transfer's surface map pairs groups with groups
  // (autodt/mesh/rigid_parts.h rigid_groups); 0: each part alone.
  double group_bend = 0.005;
};

struct TrainConfig {
  Preset preset = Preset::fast;  // the preset the values started from (a record: overrides may follow)
  ProxyConfig proxy;
  AugmentConfig augment;
  VaeConfig vae;
  SimNetConfig simnet;
  SemanticConfig semantic;
  CycleGanConfig gan;
  MatchConfig match;
  DirectConfig direct;
  ChoiceConfig choice;
  PartsConfig parts;
};

// The values of a preset.
TrainConfig preset_config(Preset preset);

enum class ParameterType {
  integer,       // a whole number
  real,          // a finite number
  flag,          // 0 or 1 (also "true" / "false")
  real_or_auto,  // a finite number, or "auto": chosen during training
};

// One row of the parameter table: `autodt train --list-params`, the README's list, the Python
// module's parameters() and the add-on's key list all come from it.
struct Parameter {
  std::string key;  // e.g. "gan.d_lr"
  std::string meaning;
  ParameterType type;
  double min, max;  // the allowed range, inclusive
};

// The table, in a stable order.
const std::vector<Parameter>& parameters();

// What a parameter accepts, in words: "an integer in [1, 4096]", "0 or 1", "auto or a number in
// [0, 1]" (the text of the range errors and of --list-params).
std::string allowed_values(const Parameter& parameter);

// A parameter's value in `config`; nullopt for "auto". Flags read as 0 / 1. Throws
// autodt::UsageError for an unknown key.
std::optional<double> parameter_value(const TrainConfig& config, const std::string& key);

// The value as text: "auto", an integer, or the shortest decimal that reads back exactly.
std::string format_parameter(const TrainConfig& config, const std::string& key);

// Sets one parameter (nullopt: "auto"); throws autodt::UsageError naming the key and its allowed
// values for an unknown key, a value of the wrong type (2.5 for an integer, "auto" where no choice
// is made) or outside the range.
void set_parameter(TrainConfig& config, const std::string& key, std::optional<double> value);

// Sets one parameter from "KEY=VALUE" text (the CLI's --set, the panel's overrides); VALUE is a
// number, "auto", or "true"/"false" for a flag. Throws autodt::UsageError as set_parameter, and for
// text that is none of these.
void apply_override(TrainConfig& config, const std::string& key_equals_value);

// Checks every field against the table (for configurations built in code or read from a file);
// throws autodt::UsageError naming the first key out of range.
void validate(const TrainConfig& config);

}  // namespace autodt
