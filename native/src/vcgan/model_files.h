// The model folder: manifest.json, the two rest meshes and one weight file per module.
//
//   manifest.json     format "autodt-vcgan", format_version, preset, seed, threads, every
//                     hyperparameter ("hyper": key -> number, or "auto" where training chose the
//                     value; see autodt/vcgan/config.h), semantic pairs, per set (rest file, rest index, vertex and shape
//                     counts, augmentation, per-channel feature range, a fingerprint of the shapes),
//                     the LFD scaling, and per finished stage its seconds and final losses
//   source_rest.obj   target_rest.obj   the full-resolution rest meshes
//   source_proxy.obj  source_proxy_vertices.npy  source_proxy_map.npy   (and the same for target)
//                     only for a set whose proxy is smaller than its mesh (SetRecord::proxy_vertices;
//                     format in autodt/proxy/proxy.h): the proxy the networks and the ACAP features
//                     work on (features are relative to the proxy's rest, the rows of the full rest it
//                     kept), which vertices of the full mesh it kept, and the map of every full vertex
//                     onto it that carries decoded target features back to the full mesh
//   vae_source.pt vae_target.pt simnet.pt (or semantic.pt) G.pt F.pt D_source.pt D_target.pt
//
// Every file is written to a temporary sibling and renamed; the manifest is rewritten after a stage's
// weight files, so a folder always describes a consistent set of finished stages.
#pragma once

#include <torch/torch.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "autodt/vcgan/config.h"

namespace autodt::vcgan {

// Version 2 records "auto" as text (version 1, still read, wrote -1 for simnet.hubness); version 3
// adds proxies (proxy.vertices, SetRecord::proxy_vertices, the proxy files; versions 1 and 2, still
// read, had none).
constexpr int kFormatVersion = 3;

struct SetRecord {
  std::string rest_name;  // file name of the rest shape in the training set
  int rest_index = 0;
  int vertices = 0;        // of the full mesh
  int proxy_vertices = 0;  // of the proxy the networks saw; 0: no proxy (the full mesh itself)
  int shapes = 0;         // shapes given
  int augmented = 0;      // blends added
  std::uint64_t fingerprint = 0;
  std::array<double, 9> lo{}, hi{};  // per-channel feature range mapped to [-0.95, 0.95]
};

struct StageRecord {
  double seconds = 0;
  std::map<std::string, double> values;  // final losses and metrics
};

struct Manifest {
  int format_version = kFormatVersion;
  TrainConfig config;
  unsigned long seed = 0;
  int threads = 0;
  std::vector<std::pair<std::string, std::string>> semantic_pairs;
  SetRecord source, target;
  double hubness = 0;               // lambda of the hubness correction SimNet's distances had
  double lfd_min = 0, lfd_max = 0;  // range of those corrected distances (SimNet scaling)
  double match_alpha = -1;          // the correspondence's chosen weight (match.anchors); -1: not used
  std::vector<std::string> finished;  // in order: vae_source, vae_target, simnet, cyclegan
  std::map<std::string, StageRecord> stages;

  bool has(const std::string& stage) const;
};

// Throws autodt::Error naming the file when it is missing, unreadable, not an autodt model, of
// another format version, or records a configuration out of range.
Manifest read_manifest(const std::filesystem::path& dir);
void write_manifest(const std::filesystem::path& dir, const Manifest& m);

// torch::save / torch::load of one module through a temporary sibling; load throws autodt::Error
// naming the file.
void save_module(const std::shared_ptr<torch::nn::Module>& module, const std::filesystem::path& path);
void load_module(const std::shared_ptr<torch::nn::Module>& module, const std::filesystem::path& path);

}  // namespace autodt::vcgan
