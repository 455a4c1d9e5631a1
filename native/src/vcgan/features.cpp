#include "vcgan/features.h"

#include <algorithm>
#include <cstring>

namespace autodt::vcgan {

void fit_scaling(const std::vector<AcapFeatures>& features, SetRecord& rec) {
  for (int c = 0; c < 9; ++c) {
    double lo = INFINITY, hi = -INFINITY;
    for (const auto& f : features) {
      lo = std::min(lo, f.col(c).minCoeff());
      hi = std::max(hi, f.col(c).maxCoeff());
    }
    if (hi - lo < 1e-6) {
      const double mid = 0.5 * (lo + hi);
      lo = mid - 1e-3;
      hi = mid + 1e-3;
    }
    rec.lo[c] = lo;
    rec.hi[c] = hi;
  }
}

torch::Tensor scale_features(const std::vector<AcapFeatures>& features, const SetRecord& rec) {
  const int64_t n = static_cast<int64_t>(features.size()), v = n ? features[0].rows() : 0;
  torch::Tensor x = torch::empty({n, v, 9});
  float* out = x.data_ptr<float>();
  for (int64_t s = 0; s < n; ++s) {
    const auto& f = features[s];
    for (int64_t i = 0; i < v; ++i)
      for (int c = 0; c < 9; ++c)
        *out++ = static_cast<float>((f(i, c) - rec.lo[c]) / (rec.hi[c] - rec.lo[c]) * 1.9 - 0.95);
  }
  return x;
}

void unscale_shape(const float* x, int64_t vertices, const SetRecord& rec, AcapFeatures& out) {
  out.resize(vertices, 9);
  double* o = out.data();
  for (int64_t i = 0; i < vertices; ++i)
    for (int c = 0; c < 9; ++c, ++x, ++o) *o = (static_cast<double>(*x) + 0.95) / 1.9 * (rec.hi[c] - rec.lo[c]) + rec.lo[c];
}

std::vector<AcapFeatures> unscale_features(const torch::Tensor& x_in, const SetRecord& rec) {
  const torch::Tensor x = x_in.contiguous();
  const int64_t n = x.size(0), v = x.size(1);
  std::vector<AcapFeatures> out(static_cast<size_t>(n));
  for (int64_t s = 0; s < n; ++s) unscale_shape(x.data_ptr<float>() + s * v * 9, v, rec, out[s]);
  return out;
}

std::uint64_t fingerprint(const ShapeSet& set) {
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&](const void* data, size_t bytes) {
    const auto* b = static_cast<const unsigned char*>(data);
    for (size_t k = 0; k < bytes; ++k) h = (h ^ b[k]) * 1099511628211ull;
  };
  mix(set.F.data(), sizeof(int) * set.F.size());
  for (const auto& s : set.shapes) {
    for (Eigen::Index k = 0; k < s.size(); ++k) {
      const float f = static_cast<float>(s.data()[k]);
      mix(&f, sizeof f);
    }
  }
  return h;
}

MatrixX3d rounded_rest(const MatrixX3d& V) { return V.cast<float>().cast<double>(); }

Eigen::RowVector3d centroid(const MatrixX3d& V) { return V.colwise().mean(); }

double rest_size(const MatrixX3d& V) { return (V.colwise().maxCoeff() - V.colwise().minCoeff()).norm(); }

}  // namespace autodt::vcgan
