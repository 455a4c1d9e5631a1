#include "vcgan/transfer_methods.h"

#include "autodt/core/error.h"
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

namespace {

// A shape's features as one row (AcapFeatures are row-major: the 9 channels of a vertex together).
Eigen::Map<const Eigen::RowVectorXd> flat(const AcapFeatures& f) { return {f.data(), f.size()}; }

}  // namespace

ExampleFeatureTransfer::ExampleFeatureTransfer(const RetrievalTable& table, const Eigen::VectorXi& map) : map_(map) {
  const Eigen::Index k = static_cast<Eigen::Index>(table.source.size());
  if (k == 0 || table.target.size() != table.source.size())
    throw Error("the examples' transfer needs the model's retrieval table of fitted pairs");
  sources_.resize(k, table.source.front().size());
  corrections_.resize(k, table.target.front().size());
  for (Eigen::Index i = 0; i < k; ++i) {
    sources_.row(i) = flat(table.source[static_cast<size_t>(i)]);
    const AcapFeatures direct = pull_features(map_, table.source[static_cast<size_t>(i)]);
    corrections_.row(i) = flat(table.target[static_cast<size_t>(i)]) - flat(direct);
  }
  const Eigen::MatrixXd G = sources_ * sources_.transpose();
  const double unit = std::max(G.trace() / static_cast<double>(k), 1e-300);
  const Eigen::MatrixXd CC = corrections_ * corrections_.transpose();  // K by K: all the residuals need
  // Leave-one-out: with H = G (G + lambda I)^-1 the fitted corrections are H C and the held-out
  // residual of pair i is ((I - H) C)_i / (1 - H_ii); its squared norm from CC without forming C again.
  // No correction at all, less a tenth: a correction must predict at least that share of what the
  // held-out pairs need, or chance agreement of a few pairs would switch noise on.
  double best_error = 0.9 * CC.trace();
  for (const double relative : {1e-3, 1e-2, 1e-1, 1.0, 10.0}) {
    const Eigen::MatrixXd H = G * (G + relative * unit * Eigen::MatrixXd::Identity(k, k)).ldlt().solve(
                                      Eigen::MatrixXd::Identity(k, k));
    const Eigen::MatrixXd R = Eigen::MatrixXd::Identity(k, k) - H;  // residuals = R C
    const Eigen::MatrixXd RCC = R * CC * R.transpose();
    double error = 0;
    for (Eigen::Index i = 0; i < k; ++i) error += RCC(i, i) / std::pow(std::max(1 - H(i, i), 1e-6), 2);
    if (error < best_error) best_error = error, lambda_ = relative;
  }
  if (lambda_ > 0) solver_.compute(G + lambda_ * unit * Eigen::MatrixXd::Identity(k, k));
}

std::vector<AcapFeatures> ExampleFeatureTransfer::map(const std::vector<AcapFeatures>& source) const {
  std::vector<AcapFeatures> out;
  out.reserve(source.size());
  for (const auto& f : source) {
    AcapFeatures direct = pull_features(map_, f);
    if (lambda_ > 0) {
      const Eigen::VectorXd w = solver_.solve(sources_ * flat(f).transpose());
      const Eigen::RowVectorXd correction = w.transpose() * corrections_;
      direct += Eigen::Map<const AcapFeatures>(correction.data(), direct.rows(), 9);
    }
    out.push_back(std::move(direct));
  }
  return out;
}

}  // namespace autodt::vcgan
