// The feature layout: conversions between the 9 numbers per vertex and matrices, and packing.
#include <cmath>

#include <Eigen/Dense>

#include "autodt/acap/acap.h"
#include "autodt/core/error.h"

namespace autodt {

AcapFeatures identity_features(int vertex_count) {
  AcapFeatures f = AcapFeatures::Zero(vertex_count, 9);
  f.col(3).setOnes();
  f.col(6).setOnes();
  f.col(8).setOnes();
  return f;
}

Eigen::Matrix3d features_to_gradient(const double* f) {
  // K = [r]x with r = (-K12, K02, -K01); Rodrigues' formula, with its Taylor series near zero so
  // that tiny rotations lose no precision.
  Eigen::Matrix3d K;
  K << 0, f[0], f[1], -f[0], 0, f[2], -f[1], -f[2], 0;
  const double theta2 = f[0] * f[0] + f[1] * f[1] + f[2] * f[2];
  const double theta = std::sqrt(theta2);
  double a, b;  // R = I + a K + b K^2
  if (theta < 1e-4) {
    a = 1.0 - theta2 / 6.0;
    b = 0.5 - theta2 / 24.0;
  } else {
    a = std::sin(theta) / theta;
    b = (1.0 - std::cos(theta)) / theta2;
  }
  const Eigen::Matrix3d R = Eigen::Matrix3d::Identity() + a * K + b * (K * K);
  Eigen::Matrix3d S;
  S << f[3], f[4], f[5], f[4], f[6], f[7], f[5], f[7], f[8];
  return R * S;
}

std::vector<float> pack_features(const std::vector<AcapFeatures>& features) {
  std::size_t total = 0;
  for (const auto& f : features) total += static_cast<std::size_t>(f.size());
  std::vector<float> out;
  out.reserve(total);
  for (const auto& f : features) {
    if (!features.empty() && f.rows() != features.front().rows())
      throw Error("pack_features: shapes have different vertex counts (" + std::to_string(f.rows()) + " vs " +
                  std::to_string(features.front().rows()) + ")");
    for (Eigen::Index k = 0; k < f.size(); ++k) out.push_back(static_cast<float>(f.data()[k]));
  }
  return out;
}

std::vector<AcapFeatures> unpack_features(const std::vector<float>& data, std::size_t n, std::size_t v) {
  if (data.size() != n * v * 9)
    throw Error("feature buffer holds " + std::to_string(data.size()) + " values, expected " +
                std::to_string(n) + " x " + std::to_string(v) + " x 9");
  std::vector<AcapFeatures> out(n, AcapFeatures(static_cast<Eigen::Index>(v), 9));
  for (std::size_t s = 0; s < n; ++s)
    for (std::size_t k = 0; k < v * 9; ++k) out[s].data()[k] = data[s * v * 9 + k];
  return out;
}

}  // namespace autodt
