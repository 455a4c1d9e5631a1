#include "autodt/acap/roundtrip.h"

#include <algorithm>
#include <chrono>
#include <ctime>

namespace autodt {
namespace {

double ms_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

double cpu_ms() { return 1e3 * static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

}  // namespace

AcapRoundTrip acap_round_trip(const std::vector<MatrixX3d>& shapes, const MatrixX3i& F, const MatrixX3d& rest,
                              int threads, const AcapOptions& options) {
  AcapRoundTrip r;
  r.shapes = static_cast<int>(shapes.size());
  r.vertices = static_cast<int>(rest.rows());
  auto start = std::chrono::steady_clock::now();
  const AcapExtractor extractor(rest, F, options);
  r.ms_setup = ms_since(start);
  const AcapReconstructor reconstructor(rest, F);
  r.ms_factorization = 1e3 * reconstructor.factorization_seconds();

  const int n = std::max(1, r.shapes);
  start = std::chrono::steady_clock::now();
  double cpu = cpu_ms();
  const std::vector<AcapFeatures> features = extractor.features(shapes, threads);
  r.ms_features_per_shape = ms_since(start) / n;
  r.cpu_ms_features_per_shape = (cpu_ms() - cpu) / n;
  start = std::chrono::steady_clock::now();
  cpu = cpu_ms();
  const std::vector<MatrixX3d> rebuilt = reconstructor.reconstruct(features, threads);
  r.ms_reconstruct_per_shape = ms_since(start) / n;
  r.cpu_ms_reconstruct_per_shape = (cpu_ms() - cpu) / n;

  const double diagonal = (rest.colwise().maxCoeff() - rest.colwise().minCoeff()).norm();
  double sum = 0.0;
  for (int s = 0; s < r.shapes; ++s) {
    const Eigen::RowVector3d shift = shapes[s].colwise().mean() - rebuilt[s].colwise().mean();
    const Eigen::VectorXd d = (rebuilt[s].rowwise() + shift - shapes[s]).rowwise().norm() / diagonal;
    r.shape_mean_error.push_back(d.size() ? d.mean() : 0.0);
    r.shape_max_error.push_back(d.size() ? d.maxCoeff() : 0.0);
    sum += d.sum();
    r.max_error = std::max(r.max_error, r.shape_max_error.back());
  }
  r.mean_error = r.shapes && r.vertices ? sum / (static_cast<double>(r.shapes) * r.vertices) : 0.0;
  return r;
}

}  // namespace autodt
