#include "vcgan/transfer_methods.h"

#include "autodt/direct/surface_map.h"
#include "vcgan/features.h"

namespace autodt::vcgan {

std::vector<AcapFeatures> DirectFeatureTransfer::map(const std::vector<AcapFeatures>& source) const {
  std::vector<AcapFeatures> out;
  out.reserve(source.size());
  for (const auto& f : source) out.push_back(pull_features(map_, f));
  return out;
}

std::vector<AcapFeatures> NetworkFeatureTransfer::map(const std::vector<AcapFeatures>& source) const {
  torch::NoGradGuard guard;
  // Forward passes change no state, but the module handles are not const.
  Vae& vae_s = const_cast<Vae&>(vae_s_);
  Vae& vae_t = const_cast<Vae&>(vae_t_);
  Generator& G = const_cast<Generator&>(G_);
  const torch::Tensor decoded = vae_t->decode(G->forward(vae_s->encode_mean(scale_features(source, source_)))).contiguous();
  const int64_t vt = decoded.size(1);
  const float* x = decoded.data_ptr<float>();
  std::vector<AcapFeatures> out(source.size());
  for (size_t k = 0; k < source.size(); ++k) unscale_shape(x + static_cast<int64_t>(k) * vt * 9, vt, target_, out[k]);
  return out;
}

std::vector<AcapFeatures> RetrievalFeatureTransfer::map(const std::vector<AcapFeatures>& source) const {
  std::vector<AcapFeatures> out;
  out.reserve(source.size());
  for (const auto& f : source) {
    size_t best = 0;
    double best_distance = -1;
    for (size_t k = 0; k < table_.source.size(); ++k) {
      const double d = (table_.source[k] - f).squaredNorm();
      if (best_distance < 0 || d < best_distance) best = k, best_distance = d;
    }
    out.push_back(table_.target[best]);
  }
  return out;
}

}  // namespace autodt::vcgan
