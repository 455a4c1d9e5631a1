#include "vcgan/adam.h"

#include <ATen/Parallel.h>
#include <cmath>

namespace autodt::vcgan {

FusedAdam::FusedAdam(std::vector<torch::Tensor> params, double lr, std::vector<double> l2, double beta1,
                     double beta2, double eps)
    : params_(std::move(params)), l2_(std::move(l2)), lr_(lr), beta1_(beta1), beta2_(beta2), eps_(eps) {
  l2_.resize(params_.size(), 0.0);
  for (const auto& p : params_) {
    TORCH_CHECK(p.is_contiguous() && p.scalar_type() == torch::kFloat32, "FusedAdam: contiguous float32 parameters");
    m_.push_back(torch::zeros_like(p));
    v_.push_back(torch::zeros_like(p));
  }
}

void FusedAdam::zero_grad() {
  for (auto& p : params_) {
    if (p.grad().defined()) p.mutable_grad().zero_();
  }
}

void FusedAdam::step() {
  ++t_;
  const float b1 = static_cast<float>(beta1_), b2 = static_cast<float>(beta2_);
  const float step_size = static_cast<float>(lr_ / (1.0 - std::pow(beta1_, t_)));
  const float bc2 = static_cast<float>(std::sqrt(1.0 - std::pow(beta2_, t_)));
  const float eps = static_cast<float>(eps_);
  for (size_t k = 0; k < params_.size(); ++k) {
    torch::Tensor& p = params_[k];
    if (!p.grad().defined()) continue;
    const torch::Tensor g = p.grad().contiguous();
    float* pp = p.data_ptr<float>();
    const float* gp = g.data_ptr<float>();
    float* mp = m_[k].data_ptr<float>();
    float* vp = v_[k].data_ptr<float>();
    const float c2 = static_cast<float>(2.0 * l2_[k]);
    at::parallel_for(0, p.numel(), 1 << 15, [&](int64_t begin, int64_t end) {
      for (int64_t i = begin; i < end; ++i) {
        const float gi = gp[i] + c2 * pp[i];
        const float mi = b1 * mp[i] + (1.0f - b1) * gi;
        const float vi = b2 * vp[i] + (1.0f - b2) * gi * gi;
        mp[i] = mi;
        vp[i] = vi;
        pp[i] -= step_size * mi / (std::sqrt(vi) / bc2 + eps);
      }
    });
  }
}

}  // namespace autodt::vcgan
