// train_model: prepares both sets, then runs the stages one after the other (the VAEs, SimNet on
// light field distances or the semantic variant, the CycleGAN), each saved in the model folder as
// soon as it finishes; a resumed run loads the finished ones instead.
#include "autodt/vcgan/train.h"

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "autodt/core/error.h"
#include "autodt/core/threads.h"
#include "autodt/direct/direct_match.h"
#include "autodt/direct/direct_transfer.h"
#include "autodt/eval/evaluate.h"
#include "autodt/io/npy.h"
#include "autodt/io/staged_output.h"
#include "autodt/lfd/lfd.h"
#include "autodt/match/correspondence.h"
#include "autodt/vcgan/model.h"
#include "vcgan/allocator.h"
#include "vcgan/choice.h"
#include "vcgan/distances.h"
#include "vcgan/features.h"
#include "vcgan/model_files.h"
#include "vcgan/prepare.h"
#include "vcgan/stages.h"
#include "vcgan/training_lock.h"

namespace fs = std::filesystem;

namespace autodt {
namespace vcgan {
namespace {

// Where a stage's progress goes and how its random numbers start.
struct StageContext {
  unsigned long seed;
  int threads;
  const ProgressCallback& progress;
  const CancelToken* cancel;

  // Seeded before a stage makes its networks, so a resumed run initialises them as an uninterrupted
  // one does.
  void seed_stage(int k) const { torch::manual_seed(seed * 1000003ull + static_cast<unsigned long>(k)); }
};

std::vector<std::pair<int, int>> semantic_indices(const ShapeSet& source, const ShapeSet& target,
                                                  const std::vector<std::pair<std::string, std::string>>& names) {
  auto find = [](const ShapeSet& set, const std::string& name, const char* role) {
    for (int i = 0; i < set.size(); ++i)
      if (set.names[i] == name || fs::path(name).filename() == set.names[i]) return i;
    throw UsageError(std::string("semantic pair names '") + name + "', which is not a shape of the " + role + " set");
  };
  std::vector<std::pair<int, int>> pairs;
  for (const auto& [a, b] : names) pairs.push_back({find(source, a, "source"), find(target, b, "target")});
  return pairs;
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
  for (const auto& p : parameters()) {
    // direct.networks chooses which stages run, not what any of them learns: a model trained without
    // its networks gets them by resuming with direct.networks 1.
    if (p.key == "direct.networks") continue;
    if (parameter_value(saved.config, p.key) != parameter_value(now.config, p.key)) fail("hyperparameter " + p.key);
  }
  // The same seed and thread count give the same model; another count would make one that matches
  // neither run, under a manifest that could name only one of them.
  if (saved.threads != now.threads) {
    throw UsageError("cannot resume the model in " + dir.string() + " with " + std::to_string(now.threads) +
                     " threads: it was trained with " + std::to_string(saved.threads) + " (pass --threads " +
                     std::to_string(saved.threads) + ")");
  }
}

// The stages that need `stage` (retraining it invalidates them).
std::vector<std::string> dependents(const std::string& stage) {
  if (stage == "vae_source" || stage == "vae_target") return {"simnet", "cyclegan", "choice"};
  if (stage == "simnet") return {"cyclegan", "choice"};
  if (stage == "cyclegan") return {"choice"};
  return {};
}

// The model folder being trained into. The manifest lists a stage only after the stage's files are
// written (and their CRC-32 recorded), so the folder always describes a consistent set of finished
// stages. A resume of a model that transfers trains beside it, in its resume folder (model_files.h's
// kResumeFolder: a copy of the model, hard links where the file system has them, made when the first
// stage finishes), and publish() moves what it added into the folder and switches the manifest: the
// model transfers as before until then, and after a cancelled or failed resume, whose finished stages
// a later resume that trains the networks continues.
class ModelFolder {
public:
  // Refuses a folder that holds a model (unless resuming) or other files, before any work is done.
  static void check_usable(const fs::path& dir, bool resume) {
    const bool exists = fs::exists(dir / "manifest.json");
    if (exists && !resume) {
      throw UsageError("model folder " + dir.string() +
                       " already holds a model: pass --resume to continue it, or choose another folder");
    }
    // What a killed run left in a new folder (its staging folder) does not make the folder used.
    if (!exists) remove_dead_temporaries(dir);
    if (!exists && fs::exists(dir) && !fs::is_empty(dir)) {
      throw UsageError("model folder " + dir.string() + " is not empty and holds no autodt model");
    }
  }

  // Continues the saved model in `dir` (checked against `m`) or starts a new one with the rest meshes.
  // A resumed folder loses what a killed run left (temporaries), and a stage whose files are missing
  // or damaged (their CRC-32 differs from the manifest's) is trained again, with those after it.
  // `networks`: whether this run trains the network stages (an unfinished resume is continued only
  // then: it is where they were being added).
  ModelFolder(fs::path dir, Manifest m, const PreparedSet& S, const PreparedSet& T, const Eigen::VectorXi& direct_map,
              const RetrievalTable& retrieval, bool networks, StageReporter& reporter)
      : dir_(std::move(dir)), resume_dir_(dir_ / kResumeFolder), active_(dir_), m_(std::move(m)) {
    if (fs::exists(dir_ / "manifest.json")) {
      if (const int stale = remove_stale_temporaries(dir_))
        reporter.message("removed " + std::to_string(stale) + " temporary file(s) an interrupted run left in " + dir_.string());
      Manifest saved = read_manifest(dir_);
      check_resumable(saved, m_, dir_);
      beside_ = model_transfers(dir_, saved);
      std::error_code ec;
      if (beside_ && networks && fs::exists(resume_dir_ / "manifest.json")) {
        try {
          Manifest unfinished = read_manifest(resume_dir_);
          check_resumable(unfinished, m_, resume_dir_);
          remove_stale_temporaries(resume_dir_);
          saved = std::move(unfinished);
          active_ = resume_dir_;
          reporter.message("continuing the unfinished resume in " + resume_dir_.string() + " (finished there: " +
                           join(saved.finished) + "); the model in " + dir_.string() + " transfers as before until it ends");
        } catch (const Error& e) {
          reporter.message("an unfinished resume in " + resume_dir_.string() + " cannot be continued (" + e.what() +
                           "): trained again");
          fs::remove_all(resume_dir_, ec);
        }
      } else if (beside_ && fs::exists(resume_dir_ / "manifest.json")) {
        reporter.message("the unfinished resume in " + resume_dir_.string() + " is kept for a resume that trains the "
                         "networks (--set direct.networks=1)");
      } else if (fs::exists(resume_dir_, ec)) {
        fs::remove_all(resume_dir_, ec);  // half made, or beside a model that is itself being repaired
      }
      m_.finished = saved.finished;
      m_.stages = saved.stages;
      m_.hubness = saved.hubness;
      m_.lfd_min = saved.lfd_min;
      m_.lfd_max = saved.lfd_max;
      m_.files = saved.files;
      m_.transfer_method = saved.transfer_method;
      m_.candidate_errors = saved.candidate_errors;
      m_.candidate_agreement = saved.candidate_agreement;
      m_.choice_by_agreement = saved.choice_by_agreement;
      m_.choice_refines = saved.choice_refines;
      repair(saved, S, T, direct_map, retrieval, reporter);
    } else {
      // The folder appears with its rest meshes, proxies and manifest, or not at all (a full disk, say).
      StagedDirectory staged(dir_);
      write_obj(staged.file("source_rest.obj"), S.full_rest, S.full_F);
      write_obj(staged.file("target_rest.obj"), T.full_rest, T.full_F);
      for (const PreparedSet* set : {&S, &T}) {
        if (!set->proxy.is_identity()) write_proxy_files(staged.staging(), set->role, set->proxy, set->full_rest);
        write_part_files(staged.staging(), *set);
      }
      write_direct_map(staged.staging(), direct_map);
      write_retrieval_table(staged.staging(), retrieval);
      for (const auto& name : rest_files(m_)) record_file(m_, staged.staging(), name);
      write_manifest(staged.staging(), m_);
      staged.commit();
    }
  }

  // Where a finished stage's file is read from.
  fs::path file(const std::string& name) const { return active_ / name; }
  // Where a running stage writes a file: beside its place, moved in by finish().
  fs::path output(const std::string& name) { return pending_.add(writable() / name); }
  bool finished(const std::string& stage) const { return m_.has(stage); }
  Manifest& manifest() { return m_; }
  const TrainResult& result() const { return result_; }

  // Records a finished stage whose files were written to output(): moves them into place together,
  // records their checksums, then the manifest.
  void finish(const std::string& stage, double seconds, const std::map<std::string, double>& values) {
    const fs::path& dir = writable();
    pending_.commit();
    for (const auto& name : stage_files(m_, stage)) record_file(m_, dir, name);
    m_.stages[stage] = StageRecord{seconds, values};
    m_.finished.push_back(stage);
    write_manifest(dir, m_);
    result_.stages_run.push_back(stage);
    result_.stage_seconds[stage] = seconds;
    for (const auto& [k, v] : values) result_.final_losses[stage + "." + k] = v;
  }

  // Forgets a finished stage that has no files (the choice, to be made again with other candidates).
  void forget(const std::string& stage) {
    m_.finished.erase(std::remove(m_.finished.begin(), m_.finished.end(), stage), m_.finished.end());
    m_.stages.erase(stage);
  }
  // The model as trained so far (the resume folder once a resume beside the model wrote there).
  const fs::path& dir() const { return active_; }

  // Ends a resume beside the model: moves the files it added into the model folder (files the model
  // has are the same: linked or copied), then the manifest over the model's (an atomic rename: the
  // switch), and removes the resume folder. Nothing to do for a training in place.
  void publish() {
    if (active_ == dir_) return;
    std::vector<std::string> names = rest_files(m_);
    for (const auto& stage : m_.finished)
      for (const auto& name : stage_files(m_, stage)) names.push_back(name);
    std::error_code ec;
    for (const auto& name : names) {
      if (fs::equivalent(active_ / name, dir_ / name, ec)) continue;
      fs::rename(active_ / name, dir_ / name, ec);
      if (ec) throw Error("cannot move " + (active_ / name).string() + " into the model folder: " + ec.message());
    }
    fs::rename(active_ / "manifest.json", dir_ / "manifest.json", ec);
    if (ec) throw Error("cannot move " + (active_ / "manifest.json").string() + " into the model folder: " + ec.message());
    active_ = dir_;
    fs::remove_all(resume_dir_, ec);
  }

private:
  static std::string join(const std::vector<std::string>& names) {
    std::string list;
    for (const auto& name : names) list += (list.empty() ? "" : ", ") + name;
    return list.empty() ? "nothing" : list;
  }

  // Whether the saved model in `dir` transfers: it has the stages transfer needs and no damaged file.
  static bool model_transfers(const fs::path& dir, const Manifest& saved) {
    if (!has_transfer_stages(saved)) return false;
    try {
      verify_model_files(dir, saved);
    } catch (const Error&) {
      return false;
    }
    return true;
  }

  // Where the next stage writes: the model folder, or for a resume beside a model that transfers its
  // resume folder, made on first use from the model's files (the manifest last, so a folder cut short
  // has none and is made again).
  const fs::path& writable() {
    if (!beside_ || active_ == resume_dir_) return active_;
    std::error_code ec;
    fs::remove_all(resume_dir_, ec);
    fs::create_directory(resume_dir_, ec);
    if (ec) throw Error("cannot create " + resume_dir_.string() + " to resume the model in: " + ec.message());
    std::vector<std::string> names = rest_files(m_);
    for (const auto& stage : m_.finished)
      for (const auto& name : stage_files(m_, stage)) names.push_back(name);
    for (const auto& name : names) {
      fs::create_hard_link(dir_ / name, resume_dir_ / name, ec);
      if (ec) fs::copy_file(dir_ / name, resume_dir_ / name, fs::copy_options::overwrite_existing, ec);
      if (ec) throw Error("cannot copy " + (dir_ / name).string() + " into " + resume_dir_.string() + ": " + ec.message());
    }
    write_manifest(resume_dir_, m_);
    active_ = resume_dir_;
    return active_;
  }

  void repair(const Manifest& saved, const PreparedSet& S, const PreparedSet& T, const Eigen::VectorXi& direct_map,
              const RetrievalTable& retrieval, StageReporter& reporter) {
    if (saved.format_version < 3) return;  // no checksums to compare
    bool changed = false;
    const std::string rest = first_damaged_file(active_, m_, rest_files(m_));
    if (!rest.empty()) {
      reporter.message(rest + " is missing or damaged: written again from the set");
      write_obj(active_ / "source_rest.obj", S.full_rest, S.full_F);
      write_obj(active_ / "target_rest.obj", T.full_rest, T.full_F);
      for (const PreparedSet* set : {&S, &T}) {
        if (!set->proxy.is_identity()) write_proxy_files(active_, set->role, set->proxy, set->full_rest);
        if (m_.format_version >= 9) write_part_files(active_, *set);
      }
      if (m_.format_version >= 5) write_direct_map(active_, direct_map);
      if (m_.format_version >= 8) write_retrieval_table(active_, retrieval);
      for (const auto& name : rest_files(m_)) record_file(m_, active_, name);
      changed = true;
    }
    for (const auto& stage : stage_names()) {
      if (!m_.has(stage)) continue;
      const std::string damaged = first_damaged_file(active_, m_, stage_files(m_, stage));
      if (damaged.empty()) continue;
      std::vector<std::string> redo = {stage};
      for (const auto& d : dependents(stage))
        if (m_.has(d)) redo.push_back(d);
      std::string list;
      for (const auto& r : redo) {
        list += (list.empty() ? "" : ", ") + r;
        m_.finished.erase(std::remove(m_.finished.begin(), m_.finished.end(), r), m_.finished.end());
        m_.stages.erase(r);
        for (const auto& name : stage_files(m_, r)) m_.files.erase(name);
      }
      reporter.message(damaged + " is missing or damaged (its CRC-32 differs from the manifest's): training " + list +
                       " again");
      changed = true;
    }
    if (changed) write_manifest(active_, m_);
  }

  fs::path dir_;
  fs::path resume_dir_;
  // Whether this resume trains beside the model (it transfers), and where the model being trained is:
  // dir_, or resume_dir_ once that holds it.
  bool beside_ = false;
  fs::path active_;
  Manifest m_;
  StagedFiles pending_;
  TrainResult result_;
};

Manifest new_manifest(const TrainOptions& options, int threads, const PreparedSet& S, const PreparedSet& T) {
  Manifest m;
  m.config = options.config;
  m.seed = options.seed;
  m.threads = threads;
  m.semantic_pairs = options.semantic_pairs;
  m.source = S.record;
  m.target = T.record;
  return m;
}

// The ties direct transfer reads the source and reconstructs the target with (direct.source_ties).
DirectTransferTies direct_transfer_ties(const PreparedSet& S, const PreparedSet& T, const DirectConfig& config) {
  return {config.source_ties ? S.ties : TieEdges(), T.ties};
}

// The surface map of direct transfer between the proxies' rest meshes (surface_map.h), kept in the
// model folder: per target proxy vertex its source proxy vertex.
Eigen::VectorXi direct_surface_map(const PreparedSet& S, const PreparedSet& T, const DirectConfig& config,
                                   StageReporter& reporter) {
  const auto start = std::chrono::steady_clock::now();
  SurfaceMapOptions options;
  options.alignment_rounds = config.align_rounds;
  Eigen::VectorXi map = map_rest_surfaces(T.rest, T.F, S.rest, S.F, options, {T.ties, T.groups, S.groups});
  char line[200];
  std::snprintf(line, sizeof line, "direct transfer: the target's rest mesh aligned onto the source's (%d rounds) and "
                "mapped in %.1f s", config.align_rounds,
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  reporter.message(line);
  return map;
}

// The pose correspondence of the given shapes, at most 100 of each set evenly spread (its cost grows
// with the product of the counts), on the proxies: relative light field views and each set's own
// structure, a signal that owes nothing to the surface map or the networks, so that the direct fit and
// the held-out pairs of the choice are judged by it.
struct SetPairing {
  std::vector<int> source_rows, target_rows;            // the shapes sampled, as rows of their sets
  std::vector<MatrixX3d> source_shapes, target_shapes;  // those shapes on the proxies
  Correspondence correspondence;                        // sample by sample
};

SetPairing pair_sets(const ShapeSet& source, const ShapeSet& target, const PreparedSet& S, const PreparedSet& T,
                     const StageContext& ctx, StageReporter& reporter) {
  SetPairing out;
  const auto sample = [](const PreparedSet& p, const ShapeSet& set, std::vector<int>& rows, std::vector<MatrixX3d>& shapes) {
    constexpr int kMost = 100;
    const int n = set.size(), count = std::min(n, kMost);
    for (int k = 0; k < count; ++k) {
      rows.push_back(static_cast<int>(static_cast<size_t>(k) * n / count));
      shapes.push_back(proxy_shape(p.proxy, set.shapes[static_cast<size_t>(rows.back())]));
    }
  };
  sample(S, source, out.source_rows, out.source_shapes);
  sample(T, target, out.target_rows, out.target_shapes);
  reporter.message("pose correspondence of " + std::to_string(out.source_rows.size()) + " x " +
                   std::to_string(out.target_rows.size()) + " shapes (relative light field views and each set's "
                   "structure)");
  out.correspondence = correspond_shapes(out.source_shapes, S.rest, S.F, out.target_shapes, T.rest, T.F, ctx.threads,
                                         ctx.progress, ctx.cancel);
  return out;
}

// Whether direct transfer fits the pair (autodt/direct/direct_transfer.h), measured on the sampled
// shapes against their partners. Nothing when direct.max_rank is 0.
void measure_direct_fit(const PreparedSet& S, const PreparedSet& T, const Eigen::VectorXi& map, const SetPairing& pairing,
                        const TrainConfig& config, Manifest& m, const StageContext& ctx, StageReporter& reporter) {
  if (config.direct.max_rank <= 0) return;
  const DirectTransfer direct(S.rest, S.F, T.rest, T.F, map, direct_transfer_ties(S, T, config.direct));
  const DirectFit fit = direct_fit(direct, pairing.source_shapes, pairing.target_shapes, pairing.correspondence.partner,
                                   ctx.threads, ctx.cancel);
  m.direct_median_rank = fit.median_rank;
  m.direct_top1 = fit.top1;
  m.direct_fits = fit.rank_share() < config.direct.max_rank;
  m.transfer_method = m.direct_fits ? "direct" : "vcgan";
  const bool choice = config.choice.validation > 0;
  char line[500];
  std::snprintf(line, sizeof line,
                "direct transfer: each source shape carried onto the target comes out nearest to its partner by the "
                "pose correspondence for %.0f%% of them (median rank %.1f of %d, %s direct.max_rank %.2f of them): %s",
                100 * fit.top1, fit.median_rank, fit.target_shapes, m.direct_fits ? "below" : "not below",
                config.direct.max_rank,
                !m.direct_fits             ? (choice ? "the networks are trained, and the choice by error weighs them"
                                                     : "transfer goes through the networks")
                : config.direct.networks ? (choice ? "the networks are trained too, and the choice by error weighs both"
                                                   : "transfer goes direct (the networks are trained too: transfer --method vcgan)")
                                         : "the networks are left out (direct.networks 0; --resume --set "
                                           "direct.networks=1 adds them)");
  reporter.message(line);
}

// The pairs held out for the choice by error: a choice.validation share of the sampled source shapes
// (at least 2), drawn at random, each with its partner by the pose correspondence; each set keeps at
// least 3 shapes to fit on. Rows of the sets, sorted; empty when the sets are too small.
struct HeldOutPairs {
  std::vector<std::pair<int, int>> pairs;   // (source row, target row)
  std::vector<int64_t> source, target;      // distinct rows, sorted
};

HeldOutPairs held_out_pairs(const SetPairing& pairing, double share, int source_shapes, int target_shapes,
                            unsigned long seed) {
  HeldOutPairs out;
  const int n = static_cast<int>(pairing.source_rows.size());
  const int want = std::max(2, static_cast<int>(std::lround(share * n)));
  if (share <= 0 || source_shapes - want < 3) return out;
  seed_set_draws("source", seed);
  const torch::Tensor order = torch::randperm(n);
  for (int64_t r = 0; r < n && static_cast<int>(out.pairs.size()) < want; ++r) {
    const int k = static_cast<int>(order[r].item<int64_t>());
    const int s = pairing.source_rows[static_cast<size_t>(k)];
    const int t = pairing.target_rows[static_cast<size_t>(pairing.correspondence.partner[static_cast<size_t>(k)])];
    const bool new_target = std::find(out.target.begin(), out.target.end(), t) == out.target.end();
    if (new_target && target_shapes - static_cast<int>(out.target.size()) - 1 < 3) continue;
    out.pairs.push_back({s, t});
    out.source.push_back(s);
    if (new_target) out.target.push_back(t);
  }
  if (out.pairs.size() < 2) return {};
  std::sort(out.source.begin(), out.source.end());
  std::sort(out.target.begin(), out.target.end());
  return out;
}

// The retrieval candidate's table: each sampled source shape that is fitted on, with its nearest
// fitted target shape by the correspondence.
RetrievalTable retrieval_table(const PreparedSet& S, const PreparedSet& T, const SetPairing& pairing,
                               const HeldOutPairs& held) {
  const auto is_held = [](const std::vector<int64_t>& rows, int row) {
    return std::binary_search(rows.begin(), rows.end(), static_cast<int64_t>(row));
  };
  RetrievalTable table;
  const Eigen::MatrixXd& d = pairing.correspondence.distance;
  for (size_t a = 0; a < pairing.source_rows.size(); ++a) {
    if (is_held(held.source, pairing.source_rows[a])) continue;
    int best = -1;
    for (size_t b = 0; b < pairing.target_rows.size(); ++b)
      if (!is_held(held.target, pairing.target_rows[b]) && (best < 0 || d(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b)) < d(static_cast<Eigen::Index>(a), best)))
        best = static_cast<int>(b);
    table.source.push_back(S.features[static_cast<size_t>(pairing.source_rows[a])]);
    table.target.push_back(T.features[static_cast<size_t>(pairing.target_rows[static_cast<size_t>(best)])]);
  }
  return table;
}

// Stage 1 (k = 0 source, 1 target): one VAE, trained or loaded.
Vae vae_stage(int k, const PreparedSet& P, const VaeConfig& config, ModelFolder& folder, const StageContext& ctx) {
  const std::string stage = k == 0 ? "vae_source" : "vae_target";
  Vae vae(P.mean, config.latent);
  if (folder.finished(stage)) {
    load_module(vae.ptr(), folder.file(stage + ".pt"));
  } else {
    ctx.seed_stage(k);
    vae = Vae(P.mean, config.latent);
    StageReporter rep(stage, ctx.progress, ctx.cancel);
    const VaeStageResult r = train_vae(vae, P.x.index_select(0, P.train_idx), P.x.index_select(0, P.val_idx), config, rep);
    save_module(vae.ptr(), folder.output(stage + ".pt"));
    std::map<std::string, double> values = {{"iterations", static_cast<double>(r.iterations)},
                                            {"best_iteration", static_cast<double>(r.best_iteration)},
                                            {"train_recon", r.train_recon}};
    if (r.val_recon >= 0) values["val_recon"] = r.val_recon;
    folder.finish(stage, rep.elapsed(), values);
  }
  vae->eval();
  return vae;
}

// The reconstruction of a prepared set's features on its (proxy) mesh, with the ties they were
// extracted with.
AcapReconstructor set_reconstructor(const PreparedSet& p) {
  AcapReconstructorOptions options;
  options.ties = p.ties;
  return AcapReconstructor(p.rest, p.F, options);
}

// The training shapes themselves (on the set's mesh), the blends of augmentation rebuilt from their
// features.
std::vector<MatrixX3d> training_shapes(const PreparedSet& p, const StageContext& ctx) {
  return set_reconstructor(p).reconstruct(p.features, ctx.threads, {}, ctx.cancel);
}

// The shapes whose light field distances SimNet learns: the VAE's reconstructions of the set's shapes
// (simnet.decoded), or the training shapes themselves.
std::vector<MatrixX3d> similarity_shapes(Vae& vae, const PreparedSet& p, const torch::Tensor& z, bool decoded,
                                         const StageContext& ctx) {
  if (!decoded) return training_shapes(p, ctx);
  return set_reconstructor(p).reconstruct(unscale_features(decode_all(vae, z), p.record), ctx.threads, {}, ctx.cancel);
}

// The raw light field distances of the similarity shapes [#S, #T], kept in the model folder as
// lfd.npy for the CycleGAN's retrieval anchors (and for a person to inspect). With `relative`, also
// their relative view distances (autodt/match/correspondence.h), each set against its rest shape.
torch::Tensor training_lfd(const std::vector<MatrixX3d>& shapes_s, const std::vector<MatrixX3d>& shapes_t,
                           const PreparedSet& S, const PreparedSet& T, const fs::path& file, const StageContext& ctx,
                           Eigen::MatrixXd* relative) {
  const auto lfd_s = lfd_descriptors(shapes_s, S.F, ctx.threads, ctx.progress, ctx.cancel);
  const auto lfd_t = lfd_descriptors(shapes_t, T.F, ctx.threads, ctx.progress, ctx.cancel);
  const auto dist = lfd_distance_matrix(lfd_s, lfd_t, ctx.threads, ctx.cancel, ctx.progress);
  if (relative)
    *relative = relative_view_distances(lfd_s, lfd_s[S.record.rest_index], lfd_t, lfd_t[T.record.rest_index],
                                        ctx.threads, ctx.cancel);
  std::vector<float> flat;
  for (const auto& row : dist) flat.insert(flat.end(), row.begin(), row.end());
  write_npy(file, flat, {dist.size(), dist[0].size()});
  return torch::tensor(flat).reshape({static_cast<int64_t>(dist.size()), static_cast<int64_t>(dist[0].size())});
}

torch::Tensor read_training_lfd(const fs::path& file, int64_t ns, int64_t nt) {
  const NpyArray a = read_npy(file);
  if (a.shape.size() != 2 || static_cast<int64_t>(a.shape[0]) != ns || static_cast<int64_t>(a.shape[1]) != nt) {
    throw Error("model " + file.parent_path().string() + ": " + file.filename().string() +
                " does not match the training sets (train into a new folder)");
  }
  return torch::from_blob(const_cast<float*>(a.data.data()), {ns, nt}, torch::kFloat).clone();
}

// The rigid errors of each source training shape's direct transfer against every target training
// shape (training_shapes of each set): the direct term of the anchors' correspondence.
Eigen::MatrixXd training_direct_errors(const PreparedSet& S, const PreparedSet& T, const Eigen::VectorXi& direct_map,
                                       const std::vector<MatrixX3d>& shapes_s, const std::vector<MatrixX3d>& shapes_t,
                                       const DirectConfig& config, const StageContext& ctx) {
  const DirectTransfer direct(S.rest, S.F, T.rest, T.F, direct_map, direct_transfer_ties(S, T, config));
  return direct_transfer_errors(direct, shapes_s, shapes_t, ctx.threads, ctx.cancel, ctx.progress);
}

// The rows of a prepared set that SimNet and the CycleGAN fit on: all of them (the paper's way), or,
// where pairs were held out for the choice by error (the manifest lists them), all but those, which
// the VAEs left out too.
torch::Tensor fitted_rows(const PreparedSet& p, const Manifest& m) {
  if (!m.validation_pairs.empty()) return p.train_idx;
  return torch::arange(p.x.size(0), torch::kLong);
}

// What the CycleGAN stage needs of the similarity stage.
struct SimilarityModel {
  SimNet simnet{nullptr};
  SemanticSim semantic{nullptr};
  // What the retrieval anchors use: the hubness-corrected light field distances, or with
  // match.anchors the pose correspondence's matrix; undefined in semantic transfer.
  torch::Tensor distances;

  torch::Tensor operator()(const torch::Tensor& zs, const torch::Tensor& zt) const {
    return semantic ? semantic.ptr()->forward(zs, zt) : simnet.ptr()->forward(zs, zt);
  }
};

// Stage 2: SimNet on the (hubness-corrected) light field distances of the training shapes, or the
// semantic variant on given pairs; trained or loaded, then frozen.
SimilarityModel similarity_stage(Vae& vae_s, Vae& vae_t, const PreparedSet& S, const PreparedSet& T,
                            const VaeImpl::Encoded& enc_s, const VaeImpl::Encoded& enc_t,
                            const std::vector<std::pair<int, int>>& pairs, const Eigen::VectorXi& direct_map,
                            const TrainConfig& config, ModelFolder& folder, const StageContext& ctx) {
  const SimNetConfig& sc = config.simnet;
  const bool semantic = !pairs.empty();
  ctx.seed_stage(2);
  SimilarityModel sim{SimNet(config.vae.latent), SemanticSim(config.vae.latent, config.semantic.embedding), {}};
  if (!semantic) sim.semantic = nullptr;
  const std::shared_ptr<torch::nn::Module> module =
      semantic ? std::static_pointer_cast<torch::nn::Module>(sim.semantic.ptr()) : std::static_pointer_cast<torch::nn::Module>(sim.simnet.ptr());
  const std::string weights_name = semantic ? "semantic.pt" : "simnet.pt";
  Manifest& m = folder.manifest();
  const bool match = !semantic && config.match.anchors;
  if (folder.finished("simnet")) {
    load_module(module, folder.file(weights_name));
    if (!semantic) sim.distances = hubness_corrected(read_training_lfd(folder.file("lfd.npy"), S.x.size(0), T.x.size(0)), m.hubness);
    if (match) sim.distances = read_training_lfd(folder.file("match.npy"), S.x.size(0), T.x.size(0));
  } else {
    StageReporter rep("simnet", ctx.progress, ctx.cancel);
    std::map<std::string, double> values;
    SimStageResult r;
    if (semantic) {
      rep.message("semantic transfer: " + std::to_string(pairs.size()) + " given pairs replace the light field distances");
      r = train_semantic(sim.semantic, enc_s.mean, enc_t.mean, pairs, sc.lfd_high, sc, rep);
    } else {
      rep.message("light field distances of " + std::to_string(S.x.size(0)) + " x " + std::to_string(T.x.size(0)) +
                  (sc.decoded ? " decoded shapes" : " shapes"));
      Eigen::MatrixXd relative;
      const auto shapes_s = similarity_shapes(vae_s, S, enc_s.mean, sc.decoded, ctx);
      const auto shapes_t = similarity_shapes(vae_t, T, enc_t.mean, sc.decoded, ctx);
      const torch::Tensor lfd =
          training_lfd(shapes_s, shapes_t, S, T, folder.output("lfd.npy"), ctx, match ? &relative : nullptr);
      m.hubness = hubness_lambda(lfd, enc_s.mean, enc_t.mean, sc.hubness);
      rep.message("hubness correction of the light field distances: lambda " + std::to_string(m.hubness).substr(0, 4) +
                  (sc.hubness ? "" : " (chosen by round-trip retrieval)"));
      values["hubness"] = m.hubness;
      const SimilarityTargets t = similarity_targets(lfd, m.hubness, sc.lfd_low, sc.lfd_high);
      m.lfd_min = t.min;
      m.lfd_max = t.max;
      values["lfd_seconds"] = rep.elapsed();
      // Only the pairs of shapes fitted on: the held-out pairs of the choice stay out of every stage.
      const torch::Tensor rs = fitted_rows(S, m), rt = fitted_rows(T, m);
      const auto pick = [&](const torch::Tensor& d) { return d.index_select(0, rs).index_select(1, rt); };
      r = train_simnet(sim.simnet, enc_s.mean.index_select(0, rs), enc_t.mean.index_select(0, rt), pick(t.scaled),
                       pick(t.raw_scaled), t.raw_per_unit, sc, rep);
      sim.distances = t.corrected;
      if (match) {
        // The anchors' matrix, kept as match.npy (source rows by target columns) for --resume. The
        // direct transfers' rigid errors join its cross term where direct transfer fits the pair or
        // the sum keeps the sets' pose distances better (direct_match.h); m.match_direct says which.
        const bool try_direct = config.match.direct && config.direct.max_rank > 0;
        // Said before it starts: on sets of thousands of shapes it takes minutes (its solves report
        // their progress; stage "correspondence").
        rep.message("pose correspondence for the retrieval anchors of " + std::to_string(S.x.size(0)) + " x " +
                    std::to_string(T.x.size(0)) + " shapes" +
                    (try_direct ? " (then each source shape's direct transfer against every target shape)" : ""));
        CorrespondenceOptions solve;
        solve.progress = ctx.progress;
        solve.cancel = ctx.cancel;
        Correspondence c = correspond(S.features, T.features, relative, solve);
        m.match_direct = false;
        if (try_direct) {
          // The similarity shapes are the training shapes unless SimNet saw their VAE reconstructions.
          const Eigen::MatrixXd errors =
              sc.decoded ? training_direct_errors(S, T, direct_map, training_shapes(S, ctx), training_shapes(T, ctx),
                                                  config.direct, ctx)
                         : training_direct_errors(S, T, direct_map, shapes_s, shapes_t, config.direct, ctx);
          const DirectFit fit = direct_fit(errors, c.partner);
          DirectCorrespondence dc = add_direct_term(S.features, T.features, relative, errors, std::move(c), fit, m.direct_fits, solve);
          char line[300];
          std::snprintf(line, sizeof line,
                        "the direct transfers' rigid errors %s the cross term (%s; the distortion of the sets' pose "
                        "distances %.5f with them, %.5f by the relative views alone)",
                        dc.direct_term ? "join" : "stay out of",
                        m.direct_fits ? "direct transfer fits the pair" : "direct transfer does not fit the pair",
                        dc.summed_distortion, dc.views_distortion);
          rep.message(line);
          m.match_direct = dc.direct_term;
          c = std::move(dc.correspondence);
        }
        m.match_alpha = c.alpha;
        values["match_alpha"] = c.alpha;
        rep.message("pose correspondence for the retrieval anchors: alpha " + std::to_string(c.alpha).substr(0, 4) +
                    " (chosen by the distortion of the within-set distances), cross term: relative views" +
                    (m.match_direct ? " and direct transfer" : ""));
        const Eigen::Matrix<float, -1, -1, Eigen::RowMajor> f = c.distance.cast<float>();
        write_npy(folder.output("match.npy"), std::vector<float>(f.data(), f.data() + f.size()),
                  {static_cast<std::size_t>(f.rows()), static_cast<std::size_t>(f.cols())});
        sim.distances = torch::from_blob(const_cast<float*>(f.data()), {f.rows(), f.cols()}, torch::kFloat).clone();
      }
    }
    save_module(module, folder.output(weights_name));
    values["iterations"] = static_cast<double>(r.iterations);
    values["loss"] = r.loss;
    values["train_rel_error"] = r.train_rel_error;
    if (r.val_rel_error >= 0) values["val_rel_error"] = r.val_rel_error;
    folder.finish("simnet", rep.elapsed(), values);
  }
  module->eval();
  for (auto& p : module->parameters()) p.requires_grad_(false);
  return sim;
}

// Stage 3: the latent CycleGAN, when not finished.
void cyclegan_stage(Vae& vae_s, Vae& vae_t, const PreparedSet& S, const PreparedSet& T, const VaeImpl::Encoded& enc_s,
                    const VaeImpl::Encoded& enc_t, const SimilarityModel& sim, const TrainConfig& train_config,
                    ModelFolder& folder, const StageContext& ctx) {
  if (folder.finished("cyclegan")) return;
  const CycleGanConfig& config = train_config.gan;
  ctx.seed_stage(3);
  StageReporter rep("cyclegan", ctx.progress, ctx.cancel);
  Generator G(train_config.vae.latent, config.residual), F(train_config.vae.latent, config.residual);
  const torch::Tensor rs = fitted_rows(S, folder.manifest()), rt = fitted_rows(T, folder.manifest());
  const torch::Tensor mean_s = enc_s.mean.index_select(0, rs), mean_t = enc_t.mean.index_select(0, rt);
  G->set_statistics(mean_s, mean_t);
  F->set_statistics(mean_t, mean_s);
  Discriminator Ds(S.mean), Dt(T.mean);
  GanDomain ds{vae_s, mean_s, enc_s.logvar.index_select(0, rs), decode_all(vae_s, mean_s), {}};
  GanDomain dt{vae_t, mean_t, enc_t.logvar.index_select(0, rt), decode_all(vae_t, mean_t), {}};
  if (sim.distances.defined()) {
    const torch::Tensor d = sim.distances.index_select(0, rs).index_select(1, rt);
    ds.anchor = retrieval_anchors(d, mean_t, config.anchor_k);
    dt.anchor = retrieval_anchors(d.t(), mean_s, config.anchor_k);
  }
  const auto losses = train_cyclegan(G, F, Ds, Dt, ds, dt, std::cref(sim), config, rep);
  save_module(G.ptr(), folder.output("G.pt"));
  save_module(F.ptr(), folder.output("F.pt"));
  save_module(Ds.ptr(), folder.output("D_source.pt"));
  save_module(Dt.ptr(), folder.output("D_target.pt"));
  folder.finish("cyclegan", rep.elapsed(), losses);
}


// Why the choice chose, in words for the log.
std::string choice_reason(const TransferChoice& choice) {
  if (!choice.partners_judge)
    return "the partners agree with their sources far less than the best results do (the sets share few poses): the "
           "agreement judges";
  std::string reason = "the best agreement by more than chance: the agreement judges";
  if (choice.tied.size() >= 2) {
    std::string names;
    for (const auto& name : choice.tied) names += (names.empty() ? "" : ", ") + name;
    reason = "the agreements of " + names + " differ by no more than chance: " +
             (choice.unfitted_preferred ? "of those fitted to no partner (the error against the partners favours what is "
                                          "fitted to them), the least error"
                                        : "the least error among them");
  }
  if (choice.refined.empty()) return reason;
  return reason + " (" + choice.refined + "); " + choice.chosen + ", which refines it where it misses the examples' "
         "motion, has less error by more than chance";
}

// The choice by measured figures (vcgan/choice.h): each candidate the model has (direct transfer,
// retrieval, and when trained the networks and their blend with direct transfer) transfers the
// held-out source shapes one by one, at full resolution as a user's frames are, through
// TransferModel, so that what is measured is what transfer does; the agreement of the results with
// their sources judges, the error against their partners among those chance cannot tell apart. A
// choice made with other candidates (without the networks, which direct.networks 1 adds later, or
// before the blend existed) is made again on --resume.
void choice_stage(const ShapeSet& source, const ShapeSet& target, const HeldOutPairs& held, ModelFolder& folder,
                  const StageContext& ctx) {
  if (held.pairs.empty()) return;
  Manifest& m = folder.manifest();
  // Not the examples' transfer (transfer --method examples): fitted to the partners, it wins their
  // error on the builds and cat -> lion and loses against the truth on every pair (README).
  std::vector<ChoiceCandidate> candidates = {{"direct", TransferMethod::direct, "", false},
                                             {"retrieval", TransferMethod::retrieval, "", true}};
  if (m.has("cyclegan")) {
    candidates.push_back({"vcgan", TransferMethod::vcgan, "", true});
    candidates.push_back({"blend", TransferMethod::blend, "direct", true});
  }
  if (folder.finished("choice")) {
    const bool same = m.candidate_errors.size() == candidates.size() &&
                      std::all_of(candidates.begin(), candidates.end(),
                                  [&](const ChoiceCandidate& c) { return m.candidate_errors.count(c.name) == 1; });
    if (same) return;
    folder.forget("choice");  // made without the networks, or before a candidate was added
  }
  StageReporter rep("choice", ctx.progress, ctx.cancel);
  const TransferModel model = TransferModel::load(folder.dir());
  std::vector<MatrixX3d> sources, partners;
  for (const auto& [s, t] : held.pairs) {
    sources.push_back(source.shapes[static_cast<size_t>(s)]);
    partners.push_back(target.shapes[static_cast<size_t>(t)]);
  }
  const TransferChoice choice = choose_transfer(model, sources, partners, candidates, ctx.threads,
                                                [&](int done, int total) { rep.step(done, total, {}); }, ctx.cancel);
  std::string table;
  std::map<std::string, double> values;
  m.candidate_errors.clear();
  m.candidate_agreement.clear();
  for (const auto& [name, score] : choice.candidates) {
    char cell[96];
    std::snprintf(cell, sizeof cell, "%s%s %.4f (agreement %.2f)", table.empty() ? "" : ", ", name.c_str(), score.error,
                  score.agreement);
    table += cell;
    m.candidate_errors[name] = values[name] = score.error;
    m.candidate_agreement[name] = values[name + "_agreement"] = score.agreement;
  }
  rep.message("choice on " + std::to_string(held.pairs.size()) + " held-out pairs (mean rigid error against each " +
              "source shape's partner; agreement of the results' views with the sources', the partners' 1): " +
              table + "; " + choice_reason(choice) + "; transfer uses " + choice.chosen);
  m.choice_by_agreement = (choice.tied.size() < 2 || choice.unfitted_preferred) && choice.refined.empty();
  m.choice_refines = choice.refined;
  m.transfer_method = choice.chosen;
  values["pairs"] = static_cast<double>(held.pairs.size());
  values["by_agreement"] = m.choice_by_agreement ? 1 : 0;
  folder.finish("choice", rep.elapsed(), values);
}

}  // namespace
}  // namespace vcgan

TrainResult train_model(const ShapeSet& source, const ShapeSet& target, const fs::path& model_dir,
                        const TrainOptions& options, const ProgressCallback& progress, const CancelToken* cancel,
                        bool resume) {
  using namespace vcgan;
  validate(options.config);
  const TrainConfig& config = options.config;
  install_caching_allocator();
  const TrainingLock lock(model_dir);
  const StageContext ctx{options.seed, resolve_thread_count(options.threads), progress, cancel};
  torch::set_num_threads(ctx.threads);
  const auto pairs = semantic_indices(source, target, options.semantic_pairs);
  check_manifest_names(source.names, source.paths);
  check_manifest_names(target.names, target.paths);
  ModelFolder::check_usable(model_dir, resume);

  StageReporter prep("prepare", progress, cancel);
  PreparedSet S = prepare_set("source", source, options.rest_source, config.proxy, config.parts, ctx.threads, prep);
  PreparedSet T = prepare_set("target", target, options.rest_target, config.proxy, config.parts, ctx.threads, prep);
  Manifest manifest = new_manifest(options, ctx.threads, S, T);
  const Eigen::VectorXi direct_map = direct_surface_map(S, T, config.direct, prep);
  const bool choice = config.choice.validation > 0;
  SetPairing pairing;
  if (choice || config.direct.max_rank > 0) pairing = pair_sets(source, target, S, T, ctx, prep);
  measure_direct_fit(S, T, direct_map, pairing, config, manifest, ctx, prep);
  const HeldOutPairs held =
      choice ? held_out_pairs(pairing, config.choice.validation, source.size(), target.size(), options.seed) : HeldOutPairs{};
  if (!held.pairs.empty()) {
    hold_out(S, held.source, config.augment, prep);  // its blends continue held_out_pairs' draws
    seed_set_draws("target", options.seed);
    hold_out(T, held.target, config.augment, prep);
    for (const auto& [a, b] : held.pairs) manifest.validation_pairs.push_back({source.names[static_cast<size_t>(a)], target.names[static_cast<size_t>(b)]});
    prep.message("held out for the choice by error: " + std::to_string(held.pairs.size()) +
                 " source shapes and their partners by the pose correspondence (" + std::to_string(held.target.size()) +
                 " target shapes), from every stage");
  } else {
    if (choice) {
      prep.message("the sets are too small to hold out pairs for the choice by error (" + std::to_string(source.size()) +
                   " and " + std::to_string(target.size()) + " shapes; at least 5 source shapes are needed): transfer "
                   "goes " + manifest.transfer_method + " as the direct fit says");
    }
    for (PreparedSet* p : {&S, &T}) {
      seed_set_draws(p->role, options.seed);
      hold_out(*p, random_held_out(*p, config.vae.validation), config.augment, prep);
    }
  }
  const RetrievalTable retrieval = pairing.source_rows.empty() ? RetrievalTable{} : retrieval_table(S, T, pairing, held);
  prep.check_cancelled();
  const bool networks = !(manifest.direct_fits && !config.direct.networks);
  ModelFolder folder(model_dir, std::move(manifest), S, T, direct_map, retrieval, networks, prep);
  if (networks) {
    Vae vae_s = vae_stage(0, S, config.vae, folder, ctx);
    Vae vae_t = vae_stage(1, T, config.vae, folder, ctx);
    const auto enc_s = encode_all(vae_s, S.x), enc_t = encode_all(vae_t, T.x);
    const SimilarityModel sim = similarity_stage(vae_s, vae_t, S, T, enc_s, enc_t, pairs, direct_map, config, folder, ctx);
    cyclegan_stage(vae_s, vae_t, S, T, enc_s, enc_t, sim, config, folder, ctx);
  }
  choice_stage(source, target, held, folder, ctx);
  folder.publish();
  TrainResult result = folder.result();
  result.networks_left_out = !networks;
  result.transfer_method = folder.manifest().transfer_method;
  result.candidate_errors = folder.manifest().candidate_errors;
  result.candidate_agreement = folder.manifest().candidate_agreement;
  result.choice_by_agreement = folder.manifest().choice_by_agreement;
  result.choice_refines = folder.manifest().choice_refines;
  result.validation_pairs = static_cast<int>(folder.manifest().validation_pairs.size());
  return result;
}

}  // namespace autodt
