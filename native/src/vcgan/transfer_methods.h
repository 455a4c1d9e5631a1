// The ways a trained model carries a source frame to the target, as peers: each turns the ACAP
// features of a piece of frames (on the source proxy, relative to its rest) into the target's (on
// the target proxy), and TransferModel rebuilds the target's positions from them the same way for all.
// Training measures each on held-out pairs and records the one with the least error (issue 21;
// train.cpp's choice stage); transfer --method picks any the model holds. Adding a method is a class
// here, a name in TransferMethod and a row in the choice stage's candidates. Private to autodt_vcgan.
#pragma once

#include <torch/torch.h>

#include <Eigen/Cholesky>
#include <vector>

#include "autodt/acap/acap.h"
#include "vcgan/model_files.h"
#include "vcgan/networks.h"

namespace autodt::vcgan {

class FeatureTransfer {
public:
  virtual ~FeatureTransfer() = default;
  // source: #V_S by 9 each; returns #V_T by 9 each, one per frame.
  virtual std::vector<AcapFeatures> map(const std::vector<AcapFeatures>& source) const = 0;
};

// Direct transfer (autodt/direct/direct_transfer.h): each target vertex takes the features of the
// source vertex its rest lies on. map: per target proxy vertex its source proxy vertex.
class DirectFeatureTransfer : public FeatureTransfer {
public:
  explicit DirectFeatureTransfer(const Eigen::VectorXi& map) : map_(map) {}
  std::vector<AcapFeatures> map(const std::vector<AcapFeatures>& source) const override;

private:
  const Eigen::VectorXi& map_;
};

// The networks (Gao et al. 2018): the source VAE's code of the scaled features, G, the target VAE's
// decoder, unscaled.
class NetworkFeatureTransfer : public FeatureTransfer {
public:
  NetworkFeatureTransfer(Vae vae_s, Generator G, Vae vae_t, const SetRecord& source, const SetRecord& target)
      : vae_s_(std::move(vae_s)), G_(std::move(G)), vae_t_(std::move(vae_t)), source_(source), target_(target) {}
  std::vector<AcapFeatures> map(const std::vector<AcapFeatures>& source) const override;

private:
  Vae vae_s_;
  Generator G_;
  Vae vae_t_;
  const SetRecord &source_, &target_;
};

// Retrieval by the pose correspondence: the training source shape nearest the frame (root mean square
// difference of all 9 feature channels over the vertices, as the correspondence's within-set distance)
// gives its partner target shape's features. Makes only poses the target set holds.
class RetrievalFeatureTransfer : public FeatureTransfer {
public:
  explicit RetrievalFeatureTransfer(const RetrievalTable& table) : table_(table) {}
  std::vector<AcapFeatures> map(const std::vector<AcapFeatures>& source) const override;

private:
  const RetrievalTable& table_;
};

// Direct transfer corrected by the examples (after Semantic Deformation Transfer, Baran et al. 2009,
// with the pairs found by the pose correspondence instead of given): each fitted pair k of the
// retrieval table has a correction c_k = t_k - D(s_k), what its partner's features hold beyond direct
// transfer D of the source shape. A frame f gets D(f) + sum_k w_k c_k, the weights those of kernel
// ridge regression on the source features (linear kernel: w = (G + lambda I)^-1 A f, A the K source
// shapes' features as rows, G = A A^T), so that a frame the examples span takes their corrections and
// one they do not span (or the rest, f = 0) stays with direct transfer. Per region of the target
// (about 150 vertices each, farthest-point seeds on its rest), lambda is chosen from trace(G) / K
// times 1e-3 .. 10 by the leave-one-out error of that region's corrections (closed form), and the
// region keeps direct transfer where no lambda predicts a tenth of its held-out corrections: a part
// the source lacks (a trunk swinging with the gait) is corrected, a part where the corrections are
// only each partner's mismatch with its source is not.
//   map  per target proxy vertex its source proxy vertex; target_rest  the target proxy's rest
// Throws autodt::Error on an empty table or a rest of another vertex count.
class ExampleFeatureTransfer : public FeatureTransfer {
public:
  ExampleFeatureTransfer(const RetrievalTable& table, const Eigen::VectorXi& map, const MatrixX3d& target_rest);
  std::vector<AcapFeatures> map(const std::vector<AcapFeatures>& source) const override;
  // The share of target vertices whose region is corrected (0: direct transfer itself).
  double corrected_share() const;

private:
  const Eigen::VectorXi& map_;
  Eigen::MatrixXd sources_;      // K by #V_S * 9
  Eigen::MatrixXd corrections_;  // K by #V_T * 9
  Eigen::VectorXi region_;       // per target vertex
  std::vector<int> region_lambda_;  // per region, an index into lambdas_; -1: not corrected
  std::vector<double> lambdas_;
  std::vector<Eigen::LDLT<Eigen::MatrixXd>> solvers_;  // of G + lambda I, per lambda
};

// Direct transfer where it carries the motion the target's examples show, the networks where it
// does not: a part the source lacks (an elephant's trunk and ears, swinging with the gait) is left
// hanging by direct transfer, since the source vertices it lies on (the head) barely move, while the
// networks learnt it from the examples; where direct transfer does carry the motion (the legs, the
// body) it is the more faithful (README: horse -> elephant, issue 21). Per region of the target
// (rest_regions, as the examples' transfer), how far direct transfer falls short of the examples'
// deformation there,
//   w_r = max(0, 1 - 3 (sum over r's vertices of D(v)) / (sum of E(v))),
// E(v) the mean over the fitted pairs' target shapes of |f(v) - f_rest|^2 (all 9 channels), D(v)
// the same of direct transfer of their source shapes: 0 where direct transfer shows a third of the
// examples' motion or more (characters of the same parts show half of it and more everywhere), 1
// where it shows none. A frame's features are (1 - w) direct + w networks, vertex by vertex. Both
// read the frame with one extractor (the networks', with the ties).
//   table  the fitted pairs; map  per target proxy vertex its source proxy vertex; target_rest  the
// target proxy's rest. Throws autodt::Error on an empty table or a rest of another vertex count.
class BlendedFeatureTransfer : public FeatureTransfer {
public:
  BlendedFeatureTransfer(const FeatureTransfer& direct, const FeatureTransfer& networks, const RetrievalTable& table,
                         const Eigen::VectorXi& map, const MatrixX3d& target_rest);
  std::vector<AcapFeatures> map(const std::vector<AcapFeatures>& source) const override;
  // The mean over target vertices of the networks' weight (0: direct transfer itself).
  double networks_share() const { return weight_.mean(); }

private:
  const FeatureTransfer &direct_, &networks_;
  Eigen::VectorXd weight_;  // per target vertex, the networks' share
};

}  // namespace autodt::vcgan
