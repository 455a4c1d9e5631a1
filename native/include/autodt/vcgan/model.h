// A trained VC-GAN model loaded from its folder, and transfer of source shapes onto the target.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "autodt/mesh/mesh.h"

namespace autodt {

// How a model transfers: as training chose it (manifest's transfer_method), or one way regardless.
//   vcgan   through the networks: the source VAE's code, G, the target VAE's decoder
//   direct  each target vertex takes the deformation of the source vertex its rest lies on
//           (autodt/direct/direct_transfer.h), on the proxies the networks see
enum class TransferMethod { chosen, vcgan, direct };

struct TransferOptions {
  // Output centroids follow the input's centroid path relative to the source rest, scaled by the
  // ratio of the two rest sizes; false places every output at the target rest centroid.
  bool root_motion = true;
  int threads = 0;
  TransferMethod method = TransferMethod::chosen;
};

// Which of a model's two characters.
enum class ModelSide { source, target };

struct ModelInfo {
  int format_version = 0;
  int source_vertices = 0;
  int target_vertices = 0;
  std::vector<std::string> finished_stages;
  // The transfer training chose: direct when the direct fit's median rank (measured on the training
  // shapes, autodt/direct/direct_transfer.h; -1 when not measured) was below direct.max_rank of the
  // target shapes.
  bool direct = false;
  double direct_median_rank = -1, direct_top1 = -1;
};

// Reads what a model folder holds without loading its weights: works on a folder whose training was
// cancelled or is still running (finished_stages lists the stages saved so far). Throws autodt::Error
// naming the folder when it is missing, not an autodt model, or of an unknown format version.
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
  // count differs from the source rest's.
  std::vector<MatrixX3d> transfer(const std::vector<MatrixX3d>& frames, const TransferOptions& options = {}) const;

  // What one side's VAE keeps of shapes of that character (each #V by 3, that side's connectivity):
  // ACAP features relative to its rest, scaled as in training, encoded (the encoder's mean), decoded
  // and reconstructed, each placed at its input's centroid. On the target side with ground-truth
  // shapes, the error of the result is the floor of any transfer through the latent space: the best
  // a perfect mapping between the codes could do (issue 12). The shapes are taken as one animation,
  // like transfer's frames. threads 0: all cores. Throws autodt::Error when a shape's vertex count
  // differs from that side's rest.
  std::vector<MatrixX3d> autoencode(const std::vector<MatrixX3d>& shapes, ModelSide side = ModelSide::target,
                                    int threads = 0) const;

private:
  TransferModel();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace autodt
