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

// Ridge weights relative to trace(G) / K.
constexpr double kRelativeLambdas[] = {1e-3, 1e-2, 1e-1, 1.0, 10.0};

// A region of the target whose examples move more than this many times what direct transfer of their
// source shapes shows misses a part of their motion. Between characters that have the same parts,
// direct transfer shows at least 0.47 of it in every region (the generated quadrupeds: 0.47-1.6, a
// median of 0.71; the builds 0.34-1.6: the heavy one's body deforms more), while the elephant's trunk
// and ears show 0.03-0.3 (full-resolution features of each training set, regions as below).
constexpr double kMissingMotion = 1.0 / 3.0;

// Regions of about kRegionVertices vertices, at least 1: farthest-point seeds on the rest, each
// vertex in the region of its nearest seed.
constexpr Eigen::Index kRegionVertices = 150;

Eigen::VectorXi rest_regions(const MatrixX3d& rest) {
  const Eigen::Index n = rest.rows(), count = std::max<Eigen::Index>(1, n / kRegionVertices);
  Eigen::VectorXi region = Eigen::VectorXi::Zero(n);
  Eigen::VectorXd nearest = (rest.rowwise() - rest.row(0)).rowwise().squaredNorm();
  for (Eigen::Index r = 1; r < count; ++r) {
    Eigen::Index seed;
    nearest.maxCoeff(&seed);
    const Eigen::VectorXd d = (rest.rowwise() - rest.row(seed)).rowwise().squaredNorm();
    for (Eigen::Index v = 0; v < n; ++v)
      if (d[v] < nearest[v]) nearest[v] = d[v], region[v] = static_cast<int>(r);
  }
  return region;
}

}  // namespace

ExampleFeatureTransfer::ExampleFeatureTransfer(const RetrievalTable& table, const Eigen::VectorXi& map,
                                               const MatrixX3d& target_rest)
    : map_(map) {
  const Eigen::Index k = static_cast<Eigen::Index>(table.source.size());
  if (k == 0 || table.target.size() != table.source.size())
    throw Error("the examples' transfer needs the model's retrieval table of fitted pairs");
  const Eigen::Index vt = table.target.front().rows();
  if (target_rest.rows() != vt) throw Error("the examples' transfer: the target rest has another vertex count");
  sources_.resize(k, table.source.front().size());
  corrections_.resize(k, table.target.front().size());
  for (Eigen::Index i = 0; i < k; ++i) {
    sources_.row(i) = flat(table.source[static_cast<size_t>(i)]);
    const AcapFeatures direct = pull_features(map_, table.source[static_cast<size_t>(i)]);
    corrections_.row(i) = flat(table.target[static_cast<size_t>(i)]) - flat(direct);
  }
  const Eigen::MatrixXd G = sources_ * sources_.transpose();
  const double unit = std::max(G.trace() / static_cast<double>(k), 1e-300);
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(k, k);
  // Per region, the corrections' Gram matrix C_r C_r^T over its vertices' columns.
  region_ = rest_regions(target_rest);
  const int regions = region_.maxCoeff() + 1;
  std::vector<Eigen::MatrixXd> CC(static_cast<size_t>(regions), Eigen::MatrixXd::Zero(k, k));
  for (Eigen::Index v = 0; v < vt; ++v) {
    const auto c = corrections_.middleCols(9 * v, 9);
    CC[static_cast<size_t>(region_[v])].noalias() += c * c.transpose();
  }
  // Leave-one-out per region: with H = G (G + lambda I)^-1 the fitted corrections are H C and the
  // held-out residual of pair i is ((I - H) C)_i / (1 - H_ii). No correction at all, less a tenth,
  // is the bar: a correction must predict at least that share of what the held-out pairs need, or
  // chance agreement of a few pairs would switch noise on.
  std::vector<double> best(static_cast<size_t>(regions));
  region_lambda_.assign(static_cast<size_t>(regions), -1);
  for (int r = 0; r < regions; ++r) best[static_cast<size_t>(r)] = 0.9 * CC[static_cast<size_t>(r)].trace();
  for (const double relative : kRelativeLambdas) {
    const Eigen::MatrixXd H = G * (G + relative * unit * I).ldlt().solve(I);
    const Eigen::MatrixXd R = I - H;
    for (int r = 0; r < regions; ++r) {
      const Eigen::MatrixXd RCC = R * CC[static_cast<size_t>(r)] * R.transpose();
      double error = 0;
      for (Eigen::Index i = 0; i < k; ++i) error += RCC(i, i) / std::pow(std::max(1 - H(i, i), 1e-6), 2);
      if (error < best[static_cast<size_t>(r)]) {
        best[static_cast<size_t>(r)] = error;
        region_lambda_[static_cast<size_t>(r)] = static_cast<int>(lambdas_.size());
      }
    }
    lambdas_.push_back(relative);
    solvers_.emplace_back(G + relative * unit * I);
  }
}

double ExampleFeatureTransfer::corrected_share() const {
  Eigen::Index corrected = 0;
  for (Eigen::Index v = 0; v < region_.size(); ++v) corrected += region_lambda_[static_cast<size_t>(region_[v])] >= 0;
  return static_cast<double>(corrected) / static_cast<double>(std::max<Eigen::Index>(1, region_.size()));
}

std::vector<AcapFeatures> ExampleFeatureTransfer::map(const std::vector<AcapFeatures>& source) const {
  std::vector<AcapFeatures> out;
  out.reserve(source.size());
  for (const auto& f : source) {
    AcapFeatures result = pull_features(map_, f);
    const Eigen::VectorXd a = sources_ * flat(f).transpose();
    std::vector<Eigen::VectorXd> weights(solvers_.size());
    for (Eigen::Index v = 0; v < region_.size(); ++v) {
      const int j = region_lambda_[static_cast<size_t>(region_[v])];
      if (j < 0) continue;
      if (weights[static_cast<size_t>(j)].size() == 0) weights[static_cast<size_t>(j)] = solvers_[static_cast<size_t>(j)].solve(a);
      result.row(v) += weights[static_cast<size_t>(j)].transpose() * corrections_.middleCols(9 * v, 9);
    }
    out.push_back(std::move(result));
  }
  return out;
}

BlendedFeatureTransfer::BlendedFeatureTransfer(const FeatureTransfer& direct, const FeatureTransfer& networks,
                                               const RetrievalTable& table, const Eigen::VectorXi& map,
                                               const MatrixX3d& target_rest)
    : direct_(direct), networks_(networks) {
  if (table.source.empty() || table.target.size() != table.source.size())
    throw Error("the blend of direct transfer and the networks needs the model's retrieval table of fitted pairs");
  const Eigen::Index vt = table.target.front().rows();
  if (target_rest.rows() != vt) throw Error("the blend: the target rest has another vertex count");
  const AcapFeatures rest = identity_features(1);
  Eigen::VectorXd examples = Eigen::VectorXd::Zero(vt), carried = Eigen::VectorXd::Zero(vt);
  for (size_t k = 0; k < table.source.size(); ++k) {
    examples += (table.target[k].rowwise() - rest.row(0)).rowwise().squaredNorm();
    carried += (pull_features(map, table.source[k]).rowwise() - rest.row(0)).rowwise().squaredNorm();
  }
  const Eigen::VectorXi region = rest_regions(target_rest);
  const int regions = region.maxCoeff() + 1;
  Eigen::VectorXd region_examples = Eigen::VectorXd::Zero(regions), region_carried = Eigen::VectorXd::Zero(regions);
  for (Eigen::Index v = 0; v < vt; ++v) region_examples[region[v]] += examples[v], region_carried[region[v]] += carried[v];
  weight_.resize(vt);
  for (Eigen::Index v = 0; v < vt; ++v) {
    const double e = region_examples[region[v]];
    weight_[v] = e > 0 ? std::max(0.0, 1.0 - region_carried[region[v]] / e / kMissingMotion) : 0.0;
  }
}

std::vector<AcapFeatures> BlendedFeatureTransfer::map(const std::vector<AcapFeatures>& source) const {
  std::vector<AcapFeatures> out = direct_.map(source);
  if (weight_.maxCoeff() <= 0) return out;  // no region misses motion: direct transfer itself
  const std::vector<AcapFeatures> learnt = networks_.map(source);
  for (size_t k = 0; k < out.size(); ++k)
    out[k] += weight_.asDiagonal() * (learnt[k] - out[k]);
  return out;
}

}  // namespace autodt::vcgan
