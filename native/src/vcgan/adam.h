// Adam (Kingma & Ba 2014) with the L2 term of the paper's losses folded in, one fused pass per
// parameter. torch::optim::Adam runs about ten whole-tensor passes per step; on the VAE's 9#V x 128
// fully connected weights (39 MB at #V = 8,431) those passes cost more than the layer itself on this
// memory-bound CPU. Elementwise, so the result does not depend on the thread count.
#pragma once

#include <torch/torch.h>

#include <vector>

namespace autodt::vcgan {

class FusedAdam {
public:
  // l2[k]: coefficient c of c * ||p_k||^2 in the loss (its gradient 2 c p_k is added here, which is
  // what the loss term would contribute); empty means 0 for every parameter.
  FusedAdam(std::vector<torch::Tensor> params, double lr, std::vector<double> l2 = {}, double beta1 = 0.9,
            double beta2 = 0.999, double eps = 1e-8);
  // Drops the gradients (the next backward pass writes fresh ones instead of adding to zeroed
  // memory: two passes fewer over the VAE's large weights). A parameter that had a gradient once
  // and gets none in a later step is updated as with a zero gradient, as torch's zero_grad() would.
  void zero_grad();
  void step();
  void set_lr(double lr) { lr_ = lr; }

private:
  std::vector<torch::Tensor> params_, m_, v_;
  std::vector<double> l2_;
  std::vector<bool> had_grad_;
  double lr_, beta1_, beta2_, eps_;
  long t_ = 0;
};

}  // namespace autodt::vcgan
