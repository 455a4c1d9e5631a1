// A trained VC-GAN model loaded from its folder, and transfer of source shapes onto the target.
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "autodt/core/cancel.h"
#include "autodt/mesh/mesh.h"

namespace autodt {

// How a model transfers: as training chose it (manifest's transfer_method: by the measured error of
// each on held-out pairs, see config.h's ChoiceConfig), or one way regardless.
//   vcgan      through the networks: the source VAE's code, G, the target VAE's decoder
//   direct     each target vertex takes the deformation of the source vertex its rest lies on
//              (autodt/direct/direct_transfer.h), on the proxies the networks see
//   retrieval  the target shape paired by the pose correspondence with the training source shape
//              nearest the frame (only poses the target set holds)
//   examples   direct transfer corrected by the fitted pairs of the pose correspondence: what each
//              partner holds beyond direct transfer of its source shape, weighted by how much of the
//              frame that source shape explains (ridge regression; after Semantic Deformation
//              Transfer, Baran et al. 2009); direct transfer where the examples explain nothing
//   blend      direct transfer where it carries the motion the target's examples show, the networks
//              where it does not (a part the source lacks), region by region of the target
enum class TransferMethod { chosen, vcgan, direct, retrieval, examples, blend };

// "chosen", "vcgan", "direct", "retrieval", "examples", "blend"; parse_transfer_method throws
// autodt::UsageError for another name.
const char* transfer_method_name(TransferMethod method);
TransferMethod parse_transfer_method(const std::string& name);

struct TransferOptions {
  // Output centroids follow the input's centroid path relative to the source rest, scaled by the
  // ratio of the two rest sizes; false places every output at the target rest centroid.
  bool root_motion = true;
  int threads = 0;
  TransferMethod method = TransferMethod::chosen;
  // The target's rigid pieces (parts.rigid; autodt/mesh/rigid_parts.h) put back as rigid bodies after
  // the reconstruction; false leaves them as reconstructed (to see what they change).
  bool rigid_parts = true;
  // Called after each piece of frames (16; the frames finished of all, stage "transfer", with an
  // estimate of the time left), from the calling thread; cancel is polled between pieces (transfer
  // throws autodt::Cancelled).
  ProgressCallback progress;
  const CancelToken* cancel = nullptr;
};

// Which of a model's two characters.
enum class ModelSide { source, target };

struct ModelInfo {
  int format_version = 0;
  int source_vertices = 0;
  int target_vertices = 0;
  std::vector<std::string> finished_stages;
  // The transfer training chose (never chosen): by the choice stage, the candidate of least error on
  // the held-out pairs (candidate_errors: name -> mean rigid error, over validation_pairs pairs; empty
  // without the choice); before it or without it, direct where direct transfer fits, else vcgan.
  TransferMethod transfer_method = TransferMethod::vcgan;
  std::map<std::string, double> candidate_errors;
  // Each candidate's agreement of its results with their sources (the partners' 1: the units of
  // vcgan/choice.h), and whether it chose (no other candidate agreed as well up to chance, the
  // partners agreed too little to judge, or of those that agreed as well the one fitted to no partner
  // was taken); false: the least error among the best agreements.
  // Empty and false for a model without it.
  std::map<std::string, double> candidate_agreement;
  bool choice_by_agreement = false;
  // Where the chosen method refines another (the blend refines direct) and took its place by less
  // error on the held-out pairs (the agreement cannot judge a part the source lacks): that other's
  // name; else empty.
  std::string choice_refines;
  int validation_pairs = 0;
  // The direct fit (autodt/direct/direct_transfer.h): its median rank and top-1 share on the training
  // shapes (-1 when not measured) and whether the median rank was below direct.max_rank of them.
  bool direct_fits = false;
  double direct_median_rank = -1, direct_top1 = -1;
  bool has_networks = false;   // the network stages are finished (vcgan, autoencode)
  // Each full mesh's parts (autodt/mesh/part_ties.h), the ties between them and how many are rigid
  // pieces (autodt/mesh/rigid_parts.h); 0 parts for a model trained before format 10.
  int source_parts = 0, source_ties = 0, source_rigid_parts = 0;
  int target_parts = 0, target_ties = 0, target_rigid_parts = 0;
};

// Reads what a model folder holds without loading its weights: works on a folder whose training was
// cancelled or is still running (finished_stages lists the stages saved so far). Throws autodt::Error
// naming the folder when it is missing, not an autodt model, or of an unknown format version.
// Removes the folder's training lock file when no live training holds it (a training killed with
// kill -9 leaves it), as TransferModel::load does.
ModelInfo read_model_info(const std::filesystem::path& model_dir);

class TransferModel {
public:
  // Loads a model folder written by train_model. Throws autodt::Error naming the folder when it is
  // missing, of an unknown format version, or lacks the finished stages transfer needs, and naming
  // the file when one is missing or its bytes differ from the CRC-32 the manifest recorded for it
  // (damaged or changed after training).
  static TransferModel load(const std::filesystem::path& model_dir);
  ~TransferModel();
  TransferModel(TransferModel&&) noexcept;
  TransferModel& operator=(TransferModel&&) noexcept;

  const ModelInfo& info() const;
  const MatrixX3d& source_rest() const;
  const MatrixX3i& source_faces() const;
  const MatrixX3d& target_rest() const;
  const MatrixX3i& target_faces() const;

  // Transfers the frames of one animation (each #V_S by 3, the source's connectivity, in time order)
  // to the target: returns one #V_T by 3 array per frame. Throws autodt::Error when a frame's vertex
  // count differs from the source rest's, or the method needs what the model lacks (networks left
  // out, no retrieval table in a model trained before format 8 or without the correspondence).
  std::vector<MatrixX3d> transfer(const std::vector<MatrixX3d>& frames, const TransferOptions& options = {}) const;

  // What one side's VAE keeps of shapes of that character (each #V by 3, that side's connectivity):
  // ACAP features relative to its rest, scaled as in training, encoded (the encoder's mean), decoded
  // and reconstructed, each placed at its input's centroid. On the target side with ground-truth
  // shapes, the error of the result is the floor of any transfer through the latent space: the best
  // a perfect mapping between the codes could do (issue 12). The shapes are taken as one animation,
  // like transfer's frames, the side's rigid pieces put back as in transfer. threads 0: all cores. Throws autodt::Error when a shape's vertex count
  // differs from that side's rest.
  std::vector<MatrixX3d> autoencode(const std::vector<MatrixX3d>& shapes, ModelSide side = ModelSide::target,
                                    int threads = 0) const;

private:
  TransferModel();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace autodt
