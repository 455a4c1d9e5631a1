// The networks of VC-GAN (Gao et al. 2018, section 4.1, Figs. 4, 7, 8, 9). Private to autodt_vcgan.
// Feature tensors are float32 [B, #V, 9] in the scaled range [-0.95, 0.95]; latent codes [B, latent].
#pragma once

#include <torch/torch.h>

#include <memory>

#include "vcgan/mesh_conv.h"

namespace autodt::vcgan {

// Convolutional VAE (Fig. 4): encoder conv(9->9) tanh, conv(9->9), flatten, FC to the mean and to
// the log-variance; decoder tied to the encoder: FC_mean^T, conv2^T, tanh, conv1^T, tanh (each with
// its own bias).
class VaeImpl : public torch::nn::Module {
public:
  VaeImpl(std::shared_ptr<const NeighbourMean> mean, int64_t latent);
  struct Encoded {
    torch::Tensor mean, logvar;
  };
  Encoded encode(const torch::Tensor& x);
  // The mean alone (transfer needs no variance: one 9#V x latent product fewer).
  torch::Tensor encode_mean(const torch::Tensor& x);
  torch::Tensor decode(const torch::Tensor& z);
  int64_t vertices() const { return vertices_; }
  int64_t latent() const { return latent_; }

private:
  int64_t vertices_, latent_;
  MeshConv conv1_{nullptr}, conv2_{nullptr};
  torch::Tensor features(const torch::Tensor& x);  // the flattened conv output, [B, 9#V]
  torch::nn::Linear fc_mean_{nullptr}, fc_logvar_{nullptr};
  torch::Tensor decoder_bias_;  // [#V * 9], the bias of FC_mean^T
};
TORCH_MODULE(Vae);

// SimNet (Fig. 7): concat(z_s, z_t) -> FC 2048, 1024, 512, 256 (LeakyReLU) -> 1, the predicted
// (scaled) light field distance of the two decoded shapes.
class SimNetImpl : public torch::nn::Module {
public:
  explicit SimNetImpl(int64_t latent);
  torch::Tensor forward(const torch::Tensor& zs, const torch::Tensor& zt);  // [B]

private:
  torch::nn::Sequential net_{nullptr};
};
TORCH_MODULE(SimNet);

// The semantic variant of section 5.3: one embedding MLP per latent space; the similarity is the
// Euclidean distance of the embeddings, trained to be 0 on user-given pairs and the largest scaled
// distance on all others.
class SemanticSimImpl : public torch::nn::Module {
public:
  SemanticSimImpl(int64_t latent, int64_t embedding);
  torch::Tensor forward(const torch::Tensor& zs, const torch::Tensor& zt);  // [B]

private:
  torch::nn::Sequential es_{nullptr}, et_{nullptr};
};
TORCH_MODULE(SemanticSim);

// Generator (Fig. 8): latent -> 512 -> 1024 -> 2048 -> 1024 -> latent; hidden layers batch norm +
// LeakyReLU. It works on standardised codes: u = (z - in_mean) / in_std, then v = u + tanh(net(u))
// (residual, as in the authors' code) or v = net(u), and returns out_mean + out_std v. The four
// buffers hold the per-dimension mean and spread of the two sets' encoder means (set_statistics),
// so the tanh-bounded residual can reach every part of the target latent space whatever its scale.
class GeneratorImpl : public torch::nn::Module {
public:
  GeneratorImpl(int64_t latent, bool residual);
  torch::Tensor forward(const torch::Tensor& z);
  // in / out: encoder means [N, latent] of the input and output sets.
  void set_statistics(const torch::Tensor& in, const torch::Tensor& out);

private:
  bool residual_;
  torch::nn::Sequential net_{nullptr};
  torch::Tensor in_mean_, in_std_, out_mean_, out_std_;
};
TORCH_MODULE(Generator);

// Discriminator (Fig. 9): three mesh-conv layers (9->9, tanh) and one FC layer to a logit, on
// decoded features.
class DiscriminatorImpl : public torch::nn::Module {
public:
  explicit DiscriminatorImpl(std::shared_ptr<const NeighbourMean> mean);
  torch::Tensor forward(const torch::Tensor& x);  // [B]

private:
  MeshConv c1_{nullptr}, c2_{nullptr}, c3_{nullptr};
  torch::nn::Linear fc_{nullptr};
};
TORCH_MODULE(Discriminator);

}  // namespace autodt::vcgan
