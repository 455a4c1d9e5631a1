// train_model: prepares both sets (ACAP features, scaling, augmentation), runs the three stages
// (VAEs, SimNet on light field distances, CycleGAN) and saves each finished stage at once.
#include "autodt/vcgan/train.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <thread>

#include "autodt/acap/acap.h"
#include "autodt/core/error.h"
#include "autodt/io/npy.h"
#include "autodt/lfd/lfd.h"
#include "vcgan/allocator.h"
#include "vcgan/features.h"
#include "vcgan/model_files.h"
#include "vcgan/stages.h"

namespace fs = std::filesystem;

namespace autodt {
namespace vcgan {
namespace {

const std::vector<std::string> kStages = {"vae_source", "vae_target", "simnet", "cyclegan"};

int resolve_threads(int threads) {
  return threads > 0 ? threads : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

// One training set as the networks see it.
struct PreparedSet {
  std::string role;  // "source" / "target"
  MatrixX3d rest;
  MatrixX3i F;
  std::shared_ptr<const NeighbourMean> mean;
  SetRecord record;
  std::vector<AcapFeatures> features;  // the given shapes, then the blends
  torch::Tensor x;                     // all of them scaled, [N, #V, 9]
  torch::Tensor train_idx, val_idx;    // rows of x for VAE training / validation
};

PreparedSet prepare_set(const std::string& role, const ShapeSet& set, int rest_index, const Hyper& h,
                        unsigned long seed, int threads, StageReporter& reporter) {
  if (set.size() < 2) throw Error("the " + role + " set has " + std::to_string(set.size()) + " shape(s); training needs at least 2");
  if (rest_index < 0 || rest_index >= set.size()) {
    throw UsageError("rest shape index " + std::to_string(rest_index) + " is outside the " + role + " set (0.." +
                     std::to_string(set.size() - 1) + ")");
  }
  PreparedSet p;
  p.role = role;
  p.rest = rounded_rest(set.shapes[rest_index]);
  p.F = set.F;
  p.mean = std::make_shared<NeighbourMean>(NeighbourMean::from_faces(set.F, set.vertex_count()));
  p.record.rest_name = set.names.empty() ? std::to_string(rest_index) : set.names[rest_index];
  p.record.rest_index = rest_index;
  p.record.vertices = set.vertex_count();
  p.record.shapes = set.size();
  p.record.fingerprint = fingerprint(set);
  reporter.message("computing ACAP features of the " + role + " set (" + std::to_string(set.size()) + " shapes, " +
                   std::to_string(set.vertex_count()) + " vertices)");
  const AcapExtractor extractor(p.rest, set.F);
  p.features = extractor.features(set.shapes, threads);
  fit_scaling(p.features, p.record);

  // Held-out shapes for the VAE's early stopping, then blends of the remaining ones.
  const int n = set.size();
  torch::manual_seed(seed * 7919 + (role == "source" ? 11 : 13));
  int n_val = static_cast<int>(std::floor(h("vae.validation") * n));
  if (n - n_val < 2) n_val = 0;
  const torch::Tensor perm = torch::randperm(n);
  std::vector<int64_t> val(perm.data_ptr<int64_t>(), perm.data_ptr<int64_t>() + n_val);
  std::vector<int64_t> train(perm.data_ptr<int64_t>() + n_val, perm.data_ptr<int64_t>() + n);
  std::sort(val.begin(), val.end());
  std::sort(train.begin(), train.end());

  const int min_shapes = static_cast<int>(h.integer("augment.min_shapes"));
  if (n < min_shapes && train.size() >= 2) {
    const torch::Tensor xs = scale_features(p.features, p.record);
    const torch::Tensor flat = xs.index_select(0, torch::tensor(train)).reshape({static_cast<int64_t>(train.size()), -1});
    torch::Tensor d = torch::cdist(flat.unsqueeze(0), flat.unsqueeze(0)).squeeze(0);
    d.fill_diagonal_(INFINITY);
    const torch::Tensor nearest = d.argmin(1);
    const int want = min_shapes - n;
    const int per = (want + static_cast<int>(train.size()) - 1) / static_cast<int>(train.size());
    const torch::Tensor order = torch::randperm(static_cast<int64_t>(train.size()));
    int added = 0;
    for (int k = 1; k <= per && added < want; ++k) {
      const double w = static_cast<double>(k) / (per + 1);
      for (int64_t r = 0; r < order.size(0) && added < want; ++r) {
        const int64_t a = order[r].item<int64_t>(), b = nearest[a].item<int64_t>();
        p.features.push_back((1.0 - w) * p.features[train[a]] + w * p.features[train[b]]);
        train.push_back(static_cast<int64_t>(p.features.size()) - 1);
        ++added;
      }
    }
    p.record.augmented = added;
    reporter.message("the " + role + " set has " + std::to_string(n) + " shapes (< " + std::to_string(min_shapes) +
                     "): added " + std::to_string(added) +
                     " blends of shapes with their nearest neighbour in feature space");
  }
  p.x = scale_features(p.features, p.record);
  p.train_idx = torch::tensor(train, torch::kLong);
  p.val_idx = torch::tensor(val, torch::kLong);
  return p;
}

void check_resumable(const Manifest& saved, const Manifest& now, const fs::path& dir) {
  auto fail = [&](const std::string& what) {
    throw UsageError("cannot resume the model in " + dir.string() + ": " + what +
                     " differs from the saved model's (train into a new folder instead)");
  };
  if (saved.source.fingerprint != now.source.fingerprint) fail("the source set");
  if (saved.target.fingerprint != now.target.fingerprint) fail("the target set");
  if (saved.source.rest_index != now.source.rest_index || saved.target.rest_index != now.target.rest_index) fail("the rest shape");
  if (saved.seed != now.seed) fail("the seed");
  if (saved.semantic_pairs != now.semantic_pairs) fail("the semantic pairs");
  for (const auto& [k, v] : now.hyper) {
    auto it = saved.hyper.find(k);
    if (it == saved.hyper.end() || it->second != v) fail("hyperparameter " + k);
  }
}

// The hubness correction's lambda (see hubness_corrected): simnet.hubness when it is in [0, 1],
// else chosen from 0, 0.25, ..., 1 by round-trip retrieval on the encoder means.
double hubness_lambda(const torch::Tensor& lfd, const torch::Tensor& zs, const torch::Tensor& zt, const Hyper& h) {
  const double fixed = h("simnet.hubness");
  if (fixed >= 0 && fixed <= 1) return fixed;
  return choose_hubness(lfd, zs, zt, {0.0, 0.25, 0.5, 0.75, 1.0});
}

// The shapes whose light field distances SimNet learns: the VAE's reconstructions of the set's shapes
// (simnet.decoded 1), or the shapes themselves, the blends of augmentation rebuilt from their features.
std::vector<MatrixX3d> similarity_shapes(Vae& vae, const PreparedSet& p, const torch::Tensor& z, const Hyper& h,
                                         int threads, const CancelToken* cancel) {
  const AcapReconstructor rec(p.rest, p.F);
  if (h.integer("simnet.decoded") == 0) return rec.reconstruct(p.features, threads, {}, cancel);
  return rec.reconstruct(unscale_features(decode_all(vae, z), p.record), threads, {}, cancel);
}

}  // namespace
}  // namespace vcgan

TrainResult train_model(const ShapeSet& source, const ShapeSet& target, const fs::path& model_dir,
                        const TrainOptions& options_in, const ProgressCallback& progress, const CancelToken* cancel,
                        bool resume) {
  using namespace vcgan;
  install_caching_allocator();
  // Every key: the given ones over the preset's.
  TrainOptions options = preset_options(options_in.preset);
  for (const auto& [k, v] : options_in.hyper) {
    if (!options.hyper.count(k)) throw UsageError("unknown hyperparameter '" + k + "'");
    options.hyper[k] = v;
  }
  options.seed = options_in.seed;
  options.threads = options_in.threads;
  options.rest_source = options_in.rest_source;
  options.rest_target = options_in.rest_target;
  options.semantic_pairs = options_in.semantic_pairs;
  const Hyper h(options.hyper);
  const int threads = resolve_threads(options.threads);
  torch::set_num_threads(threads);
  const int64_t latent = h.integer("latent");

  // Semantic pairs name shapes of the sets.
  std::vector<std::pair<int, int>> pairs;
  for (const auto& [a, b] : options.semantic_pairs) {
    auto find = [](const ShapeSet& set, const std::string& name, const char* role) {
      for (int i = 0; i < set.size(); ++i)
        if (set.names[i] == name || fs::path(name).filename() == set.names[i]) return i;
      throw UsageError(std::string("semantic pair names '") + name + "', which is not a shape of the " + role + " set");
    };
    pairs.push_back({find(source, a, "source"), find(target, b, "target")});
  }

  Manifest m;
  m.preset = options.preset;
  m.seed = options.seed;
  m.threads = threads;
  m.hyper = options.hyper;
  m.semantic_pairs = options.semantic_pairs;

  const bool exists = fs::exists(model_dir / "manifest.json");
  if (exists && !resume) {
    throw UsageError("model folder " + model_dir.string() +
                     " already holds a model: pass --resume to continue it, or choose another folder");
  }
  if (!exists && fs::exists(model_dir) && !fs::is_empty(model_dir)) {
    throw UsageError("model folder " + model_dir.string() + " is not empty and holds no autodt model");
  }

  StageReporter prep("prepare", progress, cancel);
  PreparedSet S = prepare_set("source", source, options.rest_source, h, options.seed, threads, prep);
  PreparedSet T = prepare_set("target", target, options.rest_target, h, options.seed, threads, prep);
  m.source = S.record;
  m.target = T.record;
  if (cancel) cancel->throw_if_cancelled();

  if (exists) {
    const Manifest saved = read_manifest(model_dir);
    check_resumable(saved, m, model_dir);
    m.finished = saved.finished;
    m.stages = saved.stages;
    m.hubness = saved.hubness;
    m.lfd_min = saved.lfd_min;
    m.lfd_max = saved.lfd_max;
  } else {
    fs::create_directories(model_dir);
    write_obj(model_dir / "source_rest.obj", S.rest, S.F);
    write_obj(model_dir / "target_rest.obj", T.rest, T.F);
    write_manifest(model_dir, m);
  }

  TrainResult result;
  auto finish = [&](const std::string& stage, double seconds, const std::map<std::string, double>& values) {
    m.stages[stage] = StageRecord{seconds, values};
    m.finished.push_back(stage);
    write_manifest(model_dir, m);
    result.stages_run.push_back(stage);
    result.stage_seconds[stage] = seconds;
    for (const auto& [k, v] : values) result.final_losses[stage + "." + k] = v;
  };
  auto stage_seed = [&](int k) { torch::manual_seed(options.seed * 1000003ull + static_cast<unsigned long>(k)); };

  // Stage 1: one VAE per set.
  Vae vae_s(S.mean, latent), vae_t(T.mean, latent);
  for (int k = 0; k < 2; ++k) {
    PreparedSet& P = k == 0 ? S : T;
    Vae& vae = k == 0 ? vae_s : vae_t;
    const std::string stage = kStages[k];
    const fs::path file = model_dir / (stage + ".pt");
    if (m.has(stage)) {
      load_module(vae.ptr(), file);
      continue;
    }
    stage_seed(k);
    Vae fresh(P.mean, latent);
    vae = fresh;
    StageReporter rep(stage, progress, cancel);
    const VaeStageResult r = train_vae(vae, P.x.index_select(0, P.train_idx), P.x.index_select(0, P.val_idx), h, rep);
    save_module(vae.ptr(), file);
    std::map<std::string, double> values = {{"iterations", static_cast<double>(r.iterations)},
                                            {"best_iteration", static_cast<double>(r.best_iteration)},
                                            {"train_recon", r.train_recon}};
    if (r.val_recon >= 0) values["val_recon"] = r.val_recon;
    finish(stage, rep.elapsed(), values);
  }
  for (auto* v : {&vae_s, &vae_t}) (*v)->eval();
  const auto enc_s = encode_all(vae_s, S.x), enc_t = encode_all(vae_t, T.x);

  // Stage 2: SimNet on the light field distances of the decoded shapes (or the semantic variant).
  const bool semantic = !pairs.empty();
  // Seeded before the networks are made, so a resumed run initialises them as an uninterrupted one.
  stage_seed(2);
  SimNet simnet(latent);
  SemanticSim semsim(latent, h.integer("semantic.embedding"));
  const std::string sim_file = semantic ? "semantic.pt" : "simnet.pt";
  const std::shared_ptr<torch::nn::Module> sim_module =
      semantic ? std::static_pointer_cast<torch::nn::Module>(semsim.ptr()) : std::static_pointer_cast<torch::nn::Module>(simnet.ptr());
  // The raw light field distances of the training shapes [#S, #T], kept in the model folder for the
  // CycleGAN's retrieval anchor (and for a person to inspect).
  const fs::path lfd_file = model_dir / "lfd.npy";
  torch::Tensor lfd;
  if (m.has("simnet")) {
    load_module(sim_module, model_dir / sim_file);
    if (!semantic) {
      const NpyArray a = read_npy(lfd_file);
      if (a.shape.size() != 2 || static_cast<int64_t>(a.shape[0]) != S.x.size(0) || static_cast<int64_t>(a.shape[1]) != T.x.size(0)) {
        throw Error("model " + model_dir.string() + ": lfd.npy does not match the training sets (train into a new folder)");
      }
      lfd = torch::from_blob(const_cast<float*>(a.data.data()), {S.x.size(0), T.x.size(0)}, torch::kFloat).clone();
    }
  } else {
    StageReporter rep("simnet", progress, cancel);
    std::map<std::string, double> values;
    SimStageResult r;
    if (semantic) {
      rep.message("semantic transfer: " + std::to_string(pairs.size()) + " given pairs replace the light field distances");
      r = train_semantic(semsim, enc_s.mean, enc_t.mean, pairs, h("simnet.lfd_high"), h, rep);
    } else {
      rep.message("light field distances of " + std::to_string(S.x.size(0)) + " x " + std::to_string(T.x.size(0)) +
                  (h.integer("simnet.decoded") != 0 ? " decoded shapes" : " shapes"));
      const auto shapes_s = similarity_shapes(vae_s, S, enc_s.mean, h, threads, cancel);
      const auto shapes_t = similarity_shapes(vae_t, T, enc_t.mean, h, threads, cancel);
      const auto lfd_s = lfd_descriptors(shapes_s, S.F, threads, progress, cancel);
      const auto lfd_t = lfd_descriptors(shapes_t, T.F, threads, progress, cancel);
      const auto dist = lfd_distance_matrix(lfd_s, lfd_t, threads, cancel);
      std::vector<float> flat;
      for (const auto& row : dist) flat.insert(flat.end(), row.begin(), row.end());
      write_npy(lfd_file, flat, {dist.size(), dist[0].size()});
      lfd = torch::tensor(flat).reshape({static_cast<int64_t>(dist.size()), static_cast<int64_t>(dist[0].size())});
      m.hubness = hubness_lambda(lfd, enc_s.mean, enc_t.mean, h);
      rep.message("hubness correction of the light field distances: lambda " + std::to_string(m.hubness).substr(0, 4) +
                  (h("simnet.hubness") < 0 ? " (chosen by round-trip retrieval)" : ""));
      values["hubness"] = m.hubness;
      torch::Tensor d = hubness_corrected(lfd, m.hubness);
      m.lfd_min = d.min().item<double>();
      m.lfd_max = d.max().item<double>();
      const double lo = h("simnet.lfd_low"), hi = h("simnet.lfd_high");
      const double span = std::max(1.0, m.lfd_max - m.lfd_min);
      d = (d - m.lfd_min) / span * (hi - lo) + lo;
      values["lfd_seconds"] = rep.elapsed();
      const double raw_span = std::max(1.0, (lfd.max() - lfd.min()).item<double>());
      const torch::Tensor raw = (lfd - lfd.min()) / raw_span * (hi - lo) + lo;
      r = train_simnet(simnet, enc_s.mean, enc_t.mean, d, raw, span / raw_span, h, rep);
    }
    save_module(sim_module, model_dir / sim_file);
    values["iterations"] = static_cast<double>(r.iterations);
    values["loss"] = r.loss;
    values["train_rel_error"] = r.train_rel_error;
    if (r.val_rel_error >= 0) values["val_rel_error"] = r.val_rel_error;
    finish("simnet", rep.elapsed(), values);
  }
  sim_module->eval();
  for (auto& p : sim_module->parameters()) p.requires_grad_(false);

  // Stage 3: the latent CycleGAN.
  if (!m.has("cyclegan")) {
    stage_seed(3);
    StageReporter rep("cyclegan", progress, cancel);
    const bool residual = h.integer("gan.residual") != 0;
    Generator G(latent, residual), F(latent, residual);
    G->set_statistics(enc_s.mean, enc_t.mean);
    F->set_statistics(enc_t.mean, enc_s.mean);
    Discriminator Ds(S.mean), Dt(T.mean);
    GanDomain ds{vae_s, enc_s.mean, enc_s.logvar, decode_all(vae_s, enc_s.mean), {}};
    GanDomain dt{vae_t, enc_t.mean, enc_t.logvar, decode_all(vae_t, enc_t.mean), {}};
    if (lfd.defined()) {
      const torch::Tensor d = hubness_corrected(lfd, m.hubness);
      const int64_t k = h.integer("gan.anchor_k");
      ds.anchor = retrieval_anchors(d, enc_t.mean, k);
      dt.anchor = retrieval_anchors(d.t(), enc_s.mean, k);
    }
    const Similarity sim = [&](const torch::Tensor& zs, const torch::Tensor& zt) {
      return semantic ? semsim->forward(zs, zt) : simnet->forward(zs, zt);
    };
    const auto losses = train_cyclegan(G, F, Ds, Dt, ds, dt, sim, h, rep);
    save_module(G.ptr(), model_dir / "G.pt");
    save_module(F.ptr(), model_dir / "F.pt");
    save_module(Ds.ptr(), model_dir / "D_source.pt");
    save_module(Dt.ptr(), model_dir / "D_target.pt");
    finish("cyclegan", rep.elapsed(), losses);
  }
  return result;
}

}  // namespace autodt
