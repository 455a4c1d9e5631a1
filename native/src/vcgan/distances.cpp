#include "vcgan/distances.h"

#include <algorithm>
#include <cmath>

namespace autodt::vcgan {

torch::Tensor hubness_corrected(const torch::Tensor& d, double lambda) {
  return d - lambda * (d.mean(1, true) + d.mean(0, true) - d.mean());
}

double round_trip_error(const torch::Tensor& d, const torch::Tensor& zs, const torch::Tensor& zt) {
  const torch::Tensor forward = d.argmin(1), backward = d.argmin(0);
  auto relative = [](const torch::Tensor& z, const torch::Tensor& back) {
    const double spread = torch::cdist(z, z).pow(2).mean().item<double>();
    const double miss = (z - z.index_select(0, back)).pow(2).sum(1).mean().item<double>();
    return spread > 0 ? miss / spread : 0.0;
  };
  return relative(zs, backward.index_select(0, forward)) + relative(zt, forward.index_select(0, backward));
}

double choose_hubness(const torch::Tensor& d, const torch::Tensor& zs, const torch::Tensor& zt,
                      const std::vector<double>& candidates) {
  double best_lambda = candidates.empty() ? 0.0 : candidates.front(), best = INFINITY;
  for (double lambda : candidates) {
    const double e = round_trip_error(hubness_corrected(d, lambda), zs, zt);
    if (e < best * 0.99) {
      best = e;
      best_lambda = lambda;
    }
  }
  return best_lambda;
}

double hubness_lambda(const torch::Tensor& lfd, const torch::Tensor& zs, const torch::Tensor& zt,
                      const std::optional<double>& fixed) {
  if (fixed) return *fixed;
  return choose_hubness(lfd, zs, zt, {0.0, 0.25, 0.5, 0.75, 1.0});
}

SimilarityTargets similarity_targets(const torch::Tensor& lfd, double lambda, double low, double high) {
  SimilarityTargets t;
  t.corrected = hubness_corrected(lfd, lambda);
  t.min = t.corrected.min().item<double>();
  t.max = t.corrected.max().item<double>();
  const double span = std::max(1.0, t.max - t.min);
  t.scaled = (t.corrected - t.min) / span * (high - low) + low;
  const double raw_span = std::max(1.0, (lfd.max() - lfd.min()).item<double>());
  t.raw_scaled = (lfd - lfd.min()) / raw_span * (high - low) + low;
  t.raw_per_unit = span / raw_span;
  return t;
}

torch::Tensor retrieval_anchors(const torch::Tensor& d, const torch::Tensor& to_codes, int64_t k) {
  k = std::clamp<int64_t>(k, 1, d.size(1));
  const torch::Tensor nearest = std::get<1>(d.topk(k, 1, /*largest=*/false));  // [#from, k]
  return to_codes.index_select(0, nearest.reshape({-1})).reshape({d.size(0), k, to_codes.size(1)}).mean(1);
}

}  // namespace autodt::vcgan
