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
//   lfd.npy           the light field distances SimNet learned (not with semantic pairs)
//   source_ties.npy target_ties.npy   since format 9: the ties between the parts of each full rest
//                     mesh (autodt/mesh/part_ties.h; empty for a mesh of one part), and with a proxy
//                     source_proxy_ties.npy / target_proxy_ties.npy, those of the proxy's rest: what
//                     the ACAP stages and mesh convolutions of every transfer use, as in training
//   source_rigid.npy target_rigid.npy   since format 10: the rigid pieces of each full rest mesh
//                     (autodt/mesh/rigid_parts.h; part numbers, empty for none or with parts.rigid 0),
//                     put back as rigid bodies after every reconstruction of that side
//   direct_map.npy    since format 5: per target (proxy) vertex its source (proxy) vertex, the surface
//                     map of direct transfer (autodt/direct/surface_map.h, direct.align_rounds), made
//                     once in training (its alignment takes seconds) and read by every transfer
//
// Every file is written to a temporary sibling and renamed; the manifest is rewritten after a stage's
// weight files, so a folder always describes a consistent set of finished stages. Since format
// version 3 the manifest lists the CRC-32 (zlib) of every file of a finished stage and of the rest
// meshes, so a file damaged or changed afterwards is found when the model loads (TransferModel) or
// resumes (its stage is trained again), instead of giving other transfers without a word.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "autodt/acap/acap.h"
#include "autodt/vcgan/config.h"

namespace torch::nn {
class Module;
}

namespace autodt::vcgan {

// Version 3 adds proxies (proxy.vertices, SetRecord::proxy_vertices, the proxy files) and lists the
// CRC-32 of every file ("files"); version 2 records "auto" as text (version 1 wrote -1 for
// simnet.hubness). Version 4 adds direct transfer (direct.max_rank, direct_median_rank,
// direct_top1, transfer_method). Versions 1 and 2 are still read, without proxies or checksums to
// verify; versions 1 to 3 with direct.max_rank 0 (they always transferred through the networks).
// Version 5 adds direct_map.npy (direct.align_rounds); versions 1 to 4 read with direct.align_rounds
// 0, their map made on the first direct transfer as they were trained to transfer. Version 6 adds
// direct.networks (a model whose transfer goes direct may have no network stages); versions 1 to 5
// read with direct.networks 1 (they trained every stage). Version 7 adds match.direct and
// match_direct (whether the anchors' correspondence had direct transfer's term); versions 1 to 6 read
// with match.direct 0 (relative views alone). Version 8 adds the choice by measured error
// (choice.validation, the "choice" stage, validation_pairs, candidate_errors, direct_fits apart from
// transfer_method, which may now be "retrieval" too, and retrieval.npy); versions 1 to 7 read with
// choice.validation 0, direct_fits as their transfer_method said.
// Version 9 adds the ties files; versions 1 to 8 read without ties (every part of a mesh on its own,
// as they were trained). Version 10 adds the rigid pieces (parts.rigid, parts.rigid_vertices,
// parts.rigid_bend and the rigid files); versions 1 to 9 read with parts.rigid 0 (every part as
// reconstructed). Version 11 adds parts.tie_stretch (ties that stretch in the examples left out of
// the ties files); versions 1 to 10 read with parts.tie_stretch 0 (every tie of the rest). Version 12
// adds parts.group_bend (the surface map pairs rigid groups of parts, the alignment moves a mesh by
// its ties); versions 1 to 11 read with parts.group_bend 0 (their map was made part by part).
// Version 13 adds direct.source_ties (direct transfer reads the source with each part's own
// one-rings); versions 1 to 12 read with direct.source_ties 1 (with the ties, as they were chosen).
constexpr int kFormatVersion = 13;

struct SetRecord {
  std::string rest_name;  // file name of the rest shape in the training set
  int rest_index = 0;
  int vertices = 0;        // of the full mesh
  int proxy_vertices = 0;  // of the proxy the networks saw; 0: no proxy (the full mesh itself)
  int shapes = 0;         // shapes given
  int augmented = 0;      // blends added
  std::uint64_t fingerprint = 0;
  std::array<double, 9> lo{}, hi{};  // per-channel feature range mapped to [-0.95, 0.95]
  // The full mesh's parts, the ties between them and how many are rigid pieces (since format 10; 0
  // parts: not recorded).
  int parts = 0, ties = 0, rigid_parts = 0;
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
  bool match_direct = false;        // whether its cross term had direct transfer's (match.direct)
  // The direct transfer's fit (autodt/direct/direct_transfer.h), measured on the training shapes when
  // direct.max_rank > 0 (-1: not measured), and whether it fits (its rank share below
  // direct.max_rank): then the anchors' correspondence may take its term (match.direct) and
  // direct.networks 0 leaves the networks out.
  double direct_median_rank = -1, direct_top1 = -1;
  bool direct_fits = false;
  // What transfer uses unless told otherwise: "vcgan", "direct" or "retrieval". By the choice stage
  // where choice.validation > 0; before it (and without it) "direct" where direct fits, else "vcgan".
  std::string transfer_method = "vcgan";
  // The choice by error: the held-out pairs (source file name, target file name; the pose
  // correspondence's) and each candidate's mean rigid error on them (candidate name -> error).
  std::vector<std::pair<std::string, std::string>> validation_pairs;
  std::map<std::string, double> candidate_errors;
  // Each candidate's agreement with the held-out sources (vcgan/choice.h; the partners' is 1), and
  // whether it chose alone (else the error among the best agreements). Optional in the file (absent
  // before the agreement: the error judged).
  std::map<std::string, double> candidate_agreement;
  bool choice_by_agreement = false;
  // The candidate the chosen one refines (vcgan/choice.h: the blend refines direct) where the
  // refinement took its place by less error; else empty. Optional in the file.
  std::string choice_refines;
  std::vector<std::string> finished;  // in order: vae_source, vae_target, simnet, cyclegan, choice
  std::map<std::string, StageRecord> stages;
  std::map<std::string, std::uint32_t> files;  // file name in the folder -> CRC-32 of its bytes

  bool has(const std::string& stage) const;
};

// The stages in training order, and the files each writes into the model folder (simnet: simnet.pt
// and lfd.npy, with match.anchors also match.npy; or semantic.pt with semantic pairs; choice: none,
// its figures are the manifest's). The rest meshes belong to no stage.
const std::vector<std::string>& stage_names();
std::vector<std::string> stage_files(const Manifest& m, const std::string& stage);
// The files of a model that belong to no stage: source_rest.obj, target_rest.obj and, since format 4
// (checksums of proxies), the proxy files of each set trained on a proxy; since format 5
// direct_map.npy; since format 8 retrieval.npy; since format 9 the ties files; since format 10 the
// rigid files.
std::vector<std::string> rest_files(const Manifest& m);

// dir/direct_map.npy: the map (per target proxy vertex its source proxy vertex), atomically.
void write_direct_map(const std::filesystem::path& dir, const Eigen::VectorXi& map);
// Reads it back; throws autodt::Error naming the file when it is missing, damaged, has not one entry
// per target vertex or names a vertex outside 0..source_vertices-1.
Eigen::VectorXi read_direct_map(const std::filesystem::path& dir, int target_vertices, int source_vertices);

// Retrieval by the pose correspondence (transfer --method retrieval): per source shape training
// fitted on (at most 100, the held-out pairs excluded), its ACAP features on the source proxy and
// those of its partner among the target shapes fitted on. Kept as dir/retrieval.npy since format 8:
// float32 [K, (#V_S + #V_T) * 9], each row the source features then the target's.
struct RetrievalTable {
  std::vector<AcapFeatures> source, target;  // K each, #V_S by 9 and #V_T by 9
};
void write_retrieval_table(const std::filesystem::path& dir, const RetrievalTable& table);
// Empty for a model trained without the pose correspondence (direct.max_rank and choice.validation 0).
// Throws autodt::Error naming the file when it is missing, damaged or not of these vertex counts.
RetrievalTable read_retrieval_table(const std::filesystem::path& dir, int source_vertices, int target_vertices);

// Throws autodt::Error naming the file when it is missing, unreadable, not an autodt model, of
// another format version, records a configuration out of range, or has a missing, mistyped or
// impossible field.
Manifest read_manifest(const std::filesystem::path& dir);
// The same for the manifest's text; `path` only names it in messages (also the fuzz target's entry).
Manifest parse_manifest(const std::string& text, const std::filesystem::path& path);
// Writes dir/manifest.json atomically. Every file of a finished stage and the rest meshes must have
// their checksum in m.files (record_file); one that does not is checksummed from the disk now.
void write_manifest(const std::filesystem::path& dir, const Manifest& m);

// CRC-32 (zlib's) of bytes in memory.
std::uint32_t bytes_crc32(const std::string& bytes);
// CRC-32 of a file's bytes; throws autodt::Error naming it when it cannot be read.
std::uint32_t file_crc32(const std::filesystem::path& path);
// m.files[name] = the CRC-32 of dir/name as it is now.
void record_file(Manifest& m, const std::filesystem::path& dir, const std::string& name);
// The first of `names` that is missing from dir or whose bytes do not match m.files (a name without
// a recorded checksum counts as damaged); empty when all match.
std::string first_damaged_file(const std::filesystem::path& dir, const Manifest& m, const std::vector<std::string>& names);
// Throws autodt::Error naming the first damaged file of the rest meshes and every finished stage.
void verify_model_files(const std::filesystem::path& dir, const Manifest& m);

// Whether a model of this manifest has the stages transfer needs: the networks' (vae_source,
// vae_target, cyclegan), or none where direct transfer fits and direct.networks is 0.
bool has_transfer_stages(const Manifest& m);

// The folder inside a model folder where a resume of a model that transfers trains the stages it adds
// (a model folder of its own, its unchanged files hard links to the model's where the file system has
// them): they join the model, the manifest last, only when the resume finishes, so the model transfers
// as before during the resume and after a cancelled one; a later resume that trains the networks
// continues it. Older autodt versions ignore it.
inline constexpr const char* kResumeFolder = "resume.partial";

// Removes temporaries ("NAME.tmp-PID-N", and staging folders) a killed or failed training left in
// dir; returns how many were removed.
int remove_stale_temporaries(const std::filesystem::path& dir);

// Throws autodt::Error naming the first file of `names` whose name is not UTF-8, which the manifest
// (JSON) cannot record: training refuses such a set before any work.
//   names  a set's file names, paths  their paths (for the message; may be empty)
void check_manifest_names(const std::vector<std::string>& names, const std::vector<std::filesystem::path>& paths);

// One module's weights through a temporary sibling (module_io.cpp, the only part that needs libtorch). The archive is made in memory first, so a full
// disk or an unwritable folder is an autodt::Error naming the file (libtorch's own writer aborts the
// process when its file fails), and nothing is left behind. Returns the CRC-32 of the bytes written.
std::uint32_t save_module(const std::shared_ptr<torch::nn::Module>& module, const std::filesystem::path& path);
// Loads weights; throws autodt::Error naming the file when it is missing or libtorch cannot read it.
// The checksum is verified by verify_model_files / first_damaged_file, not here.
void load_module(const std::shared_ptr<torch::nn::Module>& module, const std::filesystem::path& path);

}  // namespace autodt::vcgan
