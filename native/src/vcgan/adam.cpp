#include "vcgan/adam.h"

#include <ATen/Parallel.h>
#include <cmath>

#include "vcgan/multiversion.h"

namespace autodt::vcgan {
namespace {

struct AdamStep {
  float b1, b2, step_size, bc2, eps, c2;
};

// One Adam update of n elements; g null stands for a zero gradient.
AUTODT_VCGAN_MULTIVERSION void adam_update(float* p, const float* g, float* m, float* v, int64_t n, AdamStep s) {
  for (int64_t i = 0; i < n; ++i) {
    const float gi = (g ? g[i] : 0.0f) + s.c2 * p[i];
    const float mi = s.b1 * m[i] + (1.0f - s.b1) * gi;
    const float vi = s.b2 * v[i] + (1.0f - s.b2) * gi * gi;
    m[i] = mi;
    v[i] = vi;
    p[i] -= s.step_size * mi / (std::sqrt(vi) / s.bc2 + s.eps);
  }
}

}  // namespace

FusedAdam::FusedAdam(std::vector<torch::Tensor> params, double lr, std::vector<double> l2, double beta1,
                     double beta2, double eps)
    : params_(std::move(params)), l2_(std::move(l2)), lr_(lr), beta1_(beta1), beta2_(beta2), eps_(eps) {
  l2_.resize(params_.size(), 0.0);
  had_grad_.assign(params_.size(), false);
  for (const auto& p : params_) {
    TORCH_CHECK(p.is_contiguous() && p.scalar_type() == torch::kFloat32, "FusedAdam: contiguous float32 parameters");
    m_.push_back(torch::zeros_like(p));
    v_.push_back(torch::zeros_like(p));
  }
}

void FusedAdam::zero_grad() {
  for (size_t k = 0; k < params_.size(); ++k) {
    torch::Tensor& p = params_[k];
    if (p.grad().defined()) {
      had_grad_[k] = true;
      p.mutable_grad() = torch::Tensor();
    }
  }
}

void FusedAdam::step() {
  ++t_;
  AdamStep s;
  s.b1 = static_cast<float>(beta1_);
  s.b2 = static_cast<float>(beta2_);
  s.step_size = static_cast<float>(lr_ / (1.0 - std::pow(beta1_, t_)));
  s.bc2 = static_cast<float>(std::sqrt(1.0 - std::pow(beta2_, t_)));
  s.eps = static_cast<float>(eps_);
  for (size_t k = 0; k < params_.size(); ++k) {
    torch::Tensor& p = params_[k];
    const bool has = p.grad().defined();
    if (has) had_grad_[k] = true;
    if (!had_grad_[k]) continue;
    const torch::Tensor g = has ? p.grad().contiguous() : torch::Tensor();
    float* pp = p.data_ptr<float>();
    const float* gp = has ? g.data_ptr<float>() : nullptr;
    float* mp = m_[k].data_ptr<float>();
    float* vp = v_[k].data_ptr<float>();
    AdamStep sk = s;
    sk.c2 = static_cast<float>(2.0 * l2_[k]);
    at::parallel_for(0, p.numel(), 1 << 15, [&](int64_t begin, int64_t end) {
      adam_update(pp + begin, gp ? gp + begin : nullptr, mp + begin, vp + begin, end - begin, sk);
    });
  }
}

}  // namespace autodt::vcgan
