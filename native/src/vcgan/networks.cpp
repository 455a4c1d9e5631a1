#include "vcgan/networks.h"

namespace autodt::vcgan {
namespace {

constexpr int64_t kChannels = 9;
constexpr double kLeak = 0.2;

torch::nn::Sequential mlp(const std::vector<int64_t>& widths, bool batch_norm) {
  torch::nn::Sequential s;
  for (size_t k = 0; k + 1 < widths.size(); ++k) {
    s->push_back(torch::nn::Linear(widths[k], widths[k + 1]));
    if (k + 2 < widths.size()) {
      if (batch_norm) s->push_back(torch::nn::BatchNorm1d(widths[k + 1]));
      s->push_back(torch::nn::LeakyReLU(torch::nn::LeakyReLUOptions().negative_slope(kLeak)));
    }
  }
  return s;
}

}  // namespace


VaeImpl::VaeImpl(std::shared_ptr<const NeighbourMean> mean, int64_t latent)
    : vertices_(mean->vertices), latent_(latent) {
  conv1_ = register_module("conv1", MeshConv(mean, kChannels, kChannels, true));
  conv2_ = register_module("conv2", MeshConv(mean, kChannels, kChannels, true));
  const int64_t flat = vertices_ * kChannels;
  fc_mean_ = register_module("fc_mean", torch::nn::Linear(flat, latent));
  fc_logvar_ = register_module("fc_logvar", torch::nn::Linear(flat, latent));
  // Start with small variances so early samples stay near the means.
  torch::NoGradGuard guard;
  fc_logvar_->weight.mul_(0.1);
  fc_logvar_->bias.fill_(-4.0);
  decoder_bias_ = register_parameter("decoder_bias", torch::zeros({flat}));
}

torch::Tensor VaeImpl::features(const torch::Tensor& x) {
  return conv2_->forward(torch::tanh(conv1_->forward(x))).reshape({x.size(0), -1});
}

VaeImpl::Encoded VaeImpl::encode(const torch::Tensor& x) {
  const torch::Tensor h = features(x);
  return {fc_mean_->forward(h), fc_logvar_->forward(h)};
}

torch::Tensor VaeImpl::encode_mean(const torch::Tensor& x) { return fc_mean_->forward(features(x)); }

torch::Tensor VaeImpl::decode(const torch::Tensor& z) {
  const torch::Tensor h = torch::addmm(decoder_bias_, z, fc_mean_->weight).reshape({z.size(0), vertices_, kChannels});
  return torch::tanh(conv1_->transposed(torch::tanh(conv2_->transposed(h))));
}

SimNetImpl::SimNetImpl(int64_t latent) {
  net_ = register_module("net", mlp({2 * latent, 2048, 1024, 512, 256, 1}, false));
}

torch::Tensor SimNetImpl::forward(const torch::Tensor& zs, const torch::Tensor& zt) {
  return net_->forward(torch::cat({zs, zt}, 1)).squeeze(1);
}

SemanticSimImpl::SemanticSimImpl(int64_t latent, int64_t embedding) {
  es_ = register_module("embed_source", mlp({latent, 512, 256, embedding}, false));
  et_ = register_module("embed_target", mlp({latent, 512, 256, embedding}, false));
}

torch::Tensor SemanticSimImpl::forward(const torch::Tensor& zs, const torch::Tensor& zt) {
  const torch::Tensor d = es_->forward(zs) - et_->forward(zt);
  // The small constant keeps the gradient of the norm finite at 0.
  return torch::sqrt(d.pow(2).sum(1) + 1e-8);
}

GeneratorImpl::GeneratorImpl(int64_t latent, bool residual) : residual_(residual) {
  net_ = register_module("net", mlp({latent, 512, 1024, 2048, 1024, latent}, true));
  in_mean_ = register_buffer("in_mean", torch::zeros({latent}));
  in_std_ = register_buffer("in_std", torch::ones({latent}));
  out_mean_ = register_buffer("out_mean", torch::zeros({latent}));
  out_std_ = register_buffer("out_std", torch::ones({latent}));
}

void GeneratorImpl::set_statistics(const torch::Tensor& in, const torch::Tensor& out) {
  torch::NoGradGuard guard;
  auto spread = [](const torch::Tensor& z) { return z.size(0) > 1 ? z.std(0).clamp_min(1e-3) : torch::ones({z.size(1)}); };
  in_mean_.copy_(in.mean(0));
  in_std_.copy_(spread(in));
  out_mean_.copy_(out.mean(0));
  out_std_.copy_(spread(out));
}

torch::Tensor GeneratorImpl::forward(const torch::Tensor& z) {
  const torch::Tensor u = (z - in_mean_) / in_std_;
  const torch::Tensor y = net_->forward(u);
  return out_mean_ + out_std_ * (residual_ ? u + torch::tanh(y) : y);
}

DiscriminatorImpl::DiscriminatorImpl(std::shared_ptr<const NeighbourMean> mean) {
  c1_ = register_module("conv1", MeshConv(mean, kChannels, kChannels));
  c2_ = register_module("conv2", MeshConv(mean, kChannels, kChannels));
  c3_ = register_module("conv3", MeshConv(mean, kChannels, kChannels));
  fc_ = register_module("fc", torch::nn::Linear(mean->vertices * kChannels, 1));
}

torch::Tensor DiscriminatorImpl::forward(const torch::Tensor& x) {
  torch::Tensor h = torch::tanh(c1_->forward(x));
  h = torch::tanh(c2_->forward(h));
  h = torch::tanh(c3_->forward(h));
  return fc_->forward(h.reshape({x.size(0), -1})).squeeze(1);
}

}  // namespace autodt::vcgan
