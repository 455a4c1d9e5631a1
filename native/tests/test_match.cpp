// Fused Gromov-Wasserstein and the pose correspondence built on it: cases with known answers, the
// unsupervised choice, bad input, and the `autodt match` command.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numeric>
#include <random>
#include <sstream>

#include "autodt/core/error.h"
#include "autodt/match/correspondence.h"
#include "autodt/match/gromov_wasserstein.h"
#include "autodt/synth/synthetic.h"
#include "test_data.h"

namespace fs = std::filesystem;
using autodt::test::run_cli;
using autodt::test::TempDir;

namespace {

Eigen::MatrixXd pairwise(const Eigen::MatrixXd& X) {
  Eigen::MatrixXd d(X.rows(), X.rows());
  for (int i = 0; i < X.rows(); ++i)
    for (int j = 0; j < X.rows(); ++j) d(i, j) = (X.row(i) - X.row(j)).norm();
  return d;
}

std::vector<int> row_argmax(const Eigen::MatrixXd& m) {
  std::vector<int> out(m.rows());
  for (int i = 0; i < m.rows(); ++i) m.row(i).maxCoeff(&out[i]);
  return out;
}

// A generic point set (no isometry but the identity maps it to itself), seeded.
Eigen::MatrixXd points(int n, int dim, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::MatrixXd X(n, dim);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < dim; ++k) X(i, k) = u(rng);
  return X;
}

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

}  // namespace

TEST(GromovWasserstein, RecoversAPermutationFromStructureAlone) {
  const int n = 14;
  const Eigen::MatrixXd X = points(n, 3, 5);
  std::vector<int> perm(n);
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), std::mt19937(9));
  // Target point a is source point perm[a]: the answer for source i is the a with perm[a] == i.
  Eigen::MatrixXd Y(n, 3);
  for (int a = 0; a < n; ++a) Y.row(a) = X.row(perm[a]);
  const Eigen::MatrixXd Cs = pairwise(X), Ct = pairwise(Y);
  autodt::GromovWassersteinOptions o;
  o.alpha = 0;
  o.epsilon = 0.005;
  o.starts = 8;
  const auto r = autodt::fused_gromov_wasserstein(Cs / Cs.maxCoeff(), Ct / Ct.maxCoeff(), {}, o);
  const auto partner = row_argmax(r.coupling);
  for (int a = 0; a < n; ++a) EXPECT_EQ(partner[perm[a]], a) << "target " << a;
  // A coupling: rows sum to 1/#S, columns to 1/#T (within Sinkhorn's tolerance).
  EXPECT_NEAR((r.coupling.rowwise().sum().array() - 1.0 / n).abs().maxCoeff(), 0, 1e-6);
  EXPECT_NEAR((r.coupling.colwise().sum().array() - 1.0 / n).abs().maxCoeff(), 0, 1e-6);
  EXPECT_EQ(static_cast<int>(r.start_objectives.size()), 8);
  EXPECT_LE(r.objective, *std::min_element(r.start_objectives.begin(), r.start_objectives.end()) + 1e-15);
}

TEST(GromovWasserstein, LinearTermBreaksAMirrorSymmetry) {
  // A set symmetric about x = 0: point k and point k + h are mirror images. Structure alone cannot
  // tell the identity from the mirror map; a noisy cross term that only knows the sign of x can.
  const int h = 8, n = 2 * h;
  Eigen::MatrixXd X = points(h, 2, 3);
  X.col(0) = X.col(0).cwiseAbs().array() + 0.2;
  Eigen::MatrixXd Xm(n, 2);
  Xm.topRows(h) = X;
  Xm.bottomRows(h) = X;
  Xm.bottomRows(h).col(0) *= -1;
  const Eigen::MatrixXd C = pairwise(Xm) / pairwise(Xm).maxCoeff();
  // Cross cost: 0 for points on the same side, 1 across, plus noise: on its own the cross term picks
  // a partner at random among the points of the right side, so it is wrong for most points.
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(0, 0.3);
  Eigen::MatrixXd M(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) M(i, j) = ((Xm(i, 0) > 0) != (Xm(j, 0) > 0) ? 1.0 : 0.0) + u(rng);
  int cross_alone = 0;
  for (int i = 0; i < n; ++i) {
    Eigen::Index j;
    M.row(i).minCoeff(&j);
    cross_alone += j == i;
  }
  EXPECT_LT(cross_alone, n / 2);

  autodt::GromovWassersteinOptions o;
  o.epsilon = 0.005;
  o.starts = 6;
  o.alpha = 0;
  const auto gw = autodt::fused_gromov_wasserstein(C, C, M, o);
  // Identity and mirror are equally good for structure alone.
  Eigen::MatrixXd identity = Eigen::MatrixXd::Identity(n, n) / n, mirror = Eigen::MatrixXd::Zero(n, n);
  for (int k = 0; k < h; ++k) mirror(k, k + h) = mirror(k + h, k) = 1.0 / n;
  auto gw_value = [&](const Eigen::MatrixXd& P) {
    double sum = 0;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k)
          for (int l = 0; l < n; ++l) sum += std::pow(C(i, k) - C(j, l), 2) * P(i, j) * P(k, l);
    return sum;
  };
  EXPECT_NEAR(gw_value(identity), gw_value(mirror), 1e-12);
  EXPECT_NEAR(gw.gw_term, gw_value(gw.coupling), 1e-9);

  o.alpha = 0.02;
  const auto fused = autodt::fused_gromov_wasserstein(C, C, M, o);
  const auto partner = row_argmax(fused.coupling);
  for (int i = 0; i < n; ++i) EXPECT_EQ(partner[i], i) << "point " << i;
  EXPECT_LT(fused.linear_term, M.cwiseProduct(mirror).sum());
}

TEST(GromovWasserstein, BadInputIsRefused) {
  const Eigen::MatrixXd C = pairwise(points(5, 2, 1));
  autodt::GromovWassersteinOptions o;
  EXPECT_THROW(autodt::fused_gromov_wasserstein(Eigen::MatrixXd::Zero(3, 4), C, {}, o), autodt::UsageError);
  Eigen::MatrixXd asym = C;
  asym(0, 1) += 0.5;
  EXPECT_THROW(autodt::fused_gromov_wasserstein(asym, C, {}, o), autodt::UsageError);
  Eigen::MatrixXd nan = C;
  nan(1, 2) = nan(2, 1) = std::nan("");
  EXPECT_THROW(autodt::fused_gromov_wasserstein(nan, C, {}, o), autodt::UsageError);
  EXPECT_THROW(autodt::fused_gromov_wasserstein(Eigen::MatrixXd::Zero(1, 1), C, {}, o), autodt::UsageError);
  o.alpha = 0.5;
  EXPECT_THROW(autodt::fused_gromov_wasserstein(C, C, Eigen::MatrixXd::Zero(5, 4), o), autodt::UsageError);
  o.alpha = 1.5;
  EXPECT_THROW(autodt::fused_gromov_wasserstein(C, C, Eigen::MatrixXd::Zero(5, 5), o), autodt::UsageError);
  o.alpha = 0.5;
  o.epsilon = 0;
  EXPECT_THROW(autodt::fused_gromov_wasserstein(C, C, Eigen::MatrixXd::Zero(5, 5), o), autodt::UsageError);

  autodt::CorrespondenceOptions co;
  EXPECT_THROW(autodt::correspondence_from_distances(C, C, Eigen::MatrixXd::Zero(5, 4), co), autodt::UsageError);
  co.alphas = {};
  EXPECT_THROW(autodt::correspondence_from_distances(C, C, Eigen::MatrixXd::Zero(5, 5), co), autodt::UsageError);
  std::vector<autodt::AcapFeatures> ragged = {autodt::identity_features(4), autodt::identity_features(5)};
  EXPECT_THROW(autodt::pose_distance_matrix(ragged), autodt::UsageError);
  EXPECT_THROW(autodt::pose_distance_matrix({}), autodt::UsageError);
}

TEST(Correspondence, ChoosesOneOfItsCandidatesAndRecordsIt) {
  // The mirror case through the whole correspondence: the chosen partner of every point is itself.
  const int h = 6, n = 2 * h;
  Eigen::MatrixXd X = points(h, 2, 8);
  X.col(0) = X.col(0).cwiseAbs().array() + 0.2;
  Eigen::MatrixXd Xm(n, 2);
  Xm.topRows(h) = X;
  Xm.bottomRows(h) = X;
  Xm.bottomRows(h).col(0) *= -1;
  const Eigen::MatrixXd C = pairwise(Xm);
  // A "light field distance": large across sides, in raw units.
  Eigen::MatrixXd lfd(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) lfd(i, j) = 1000 + 4000 * ((Xm(i, 0) > 0) != (Xm(j, 0) > 0)) + 300 * (Xm.row(i) - Xm.row(j)).norm();
  autodt::CorrespondenceOptions o;
  o.alphas = {0.05, 0.2, 0.5};
  const auto c = autodt::correspondence_from_distances(C, C, lfd, o);
  ASSERT_EQ(c.candidates.size(), 3u);
  bool found = false;
  for (const auto& k : c.candidates) found |= k.alpha == c.alpha && k.epsilon == c.epsilon;
  EXPECT_TRUE(found);
  ASSERT_EQ(c.distance.rows(), n);
  ASSERT_EQ(c.distance.cols(), n);
  EXPECT_DOUBLE_EQ(c.distance.minCoeff(), 0.0);
  for (int i = 0; i < n; ++i) {
    Eigen::Index j;
    c.distance.row(i).minCoeff(&j);
    EXPECT_EQ(c.partner[i], j);
    EXPECT_EQ(c.partner[i], i);
  }
}

TEST(Correspondence, RelativeViewsCompareChangesFromEachRest) {
  // Two "characters" whose every descriptor differs by one fixed pattern (their build): the raw
  // descriptors differ, the changes from each rest agree, so shape i's nearest is shape i.
  std::mt19937 rng(2);
  std::uniform_int_distribution<int> byte(60, 190), offset(-50, 50);
  autodt::LfdDescriptor rest_a, build;
  for (auto& b : rest_a.bytes) b = static_cast<std::uint8_t>(byte(rng));
  std::vector<int> pattern(autodt::kLfdDescriptorBytes);
  for (auto& o : pattern) o = offset(rng);
  auto with_build = [&](const autodt::LfdDescriptor& d) {
    autodt::LfdDescriptor out;
    for (int b = 0; b < autodt::kLfdDescriptorBytes; ++b) out.bytes[b] = static_cast<std::uint8_t>(d.bytes[b] + pattern[b]);
    return out;
  };
  std::vector<autodt::LfdDescriptor> a, b;
  for (int i = 0; i < 5; ++i) {
    autodt::LfdDescriptor d = rest_a;
    for (int k = 0; k < 200; ++k) d.bytes[(i * 977 + k * 13) % autodt::kLfdDescriptorBytes] += 7;
    a.push_back(d);
    b.push_back(with_build(d));
  }
  const Eigen::MatrixXd d = autodt::relative_view_distances(a, rest_a, b, with_build(rest_a));
  ASSERT_EQ(d.rows(), 5);
  ASSERT_EQ(d.cols(), 5);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(d(i, i), 0.0);
    for (int j = 0; j < 5; ++j)
      if (j != i) EXPECT_GT(d(i, j), 0.0);
  }
  EXPECT_GT(autodt::lfd_view_cost(a[0].bytes.data(), b[0].bytes.data()), 0);
  EXPECT_THROW(autodt::relative_view_distances({}, rest_a, b, rest_a), autodt::UsageError);
}

// The steps of large sets (issue 25: 2000 shapes per set ran for minutes without a word, and
// after Ctrl-C for 99 s more) report progress and obey a cancel: relative views on any thread count
// the same sums as the definition in doubles, the light field matrix and the correspondence's solves
// say where they are, and each throws autodt::Cancelled when cancelled.
TEST(Correspondence, LongStepsReportProgressAndObeyCancel) {
  std::mt19937 rng(4);
  std::uniform_int_distribution<int> byte(0, 255);
  std::vector<autodt::LfdDescriptor> a(7), b(5);
  for (auto* set : {&a, &b})
    for (auto& d : *set)
      for (auto& x : d.bytes) x = static_cast<std::uint8_t>(byte(rng));
  const Eigen::MatrixXd d1 = autodt::relative_view_distances(a, a[0], b, b[0], 1), d3 = autodt::relative_view_distances(a, a[0], b, b[0], 3);
  EXPECT_EQ(d1, d3);
  for (int i = 0; i < 7; ++i)
    for (int j = 0; j < 5; ++j) {
      double sum = 0;
      for (int k = 0; k < autodt::kLfdDescriptorBytes; ++k) {
        const int v = k % autodt::kLfdBytesPerView;
        const double w = v < autodt::kLfdArtBytes ? 1 : v <= autodt::kLfdArtBytes + autodt::kLfdFourierBytes ? 2 : 1;
        sum += std::abs(w * (a[i].bytes[k] - a[0].bytes[k]) - w * (b[j].bytes[k] - b[0].bytes[k]));
      }
      EXPECT_EQ(d1(i, j), sum) << i << " " << j;
    }
  autodt::CancelToken cancelled;
  cancelled.cancel();
  EXPECT_THROW(autodt::relative_view_distances(a, a[0], b, b[0], 2, &cancelled), autodt::Cancelled);

  std::vector<autodt::ProgressEvent> events;
  autodt::lfd_distance_matrix(a, b, 2, nullptr, [&](const autodt::ProgressEvent& e) { events.push_back(e); });
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.back().stage, "lfd_distances");
  EXPECT_EQ(events.back().iteration, 7);
  EXPECT_EQ(events.back().total, 7);

  const Eigen::MatrixXd Cs = pairwise(points(12, 3, 1)), Ct = pairwise(points(12, 3, 2));
  autodt::GromovWassersteinOptions g;
  g.alpha = 0;
  int iterations = 0;
  g.on_iteration = [&](int start, int iteration, double change) {
    EXPECT_GE(start, 0);
    EXPECT_EQ(iteration, ++iterations);
    EXPECT_GE(change, 0);
  };
  g.starts = 1;
  autodt::fused_gromov_wasserstein(Cs, Ct, {}, g);
  EXPECT_GT(iterations, 0);
  g.cancel = &cancelled;
  EXPECT_THROW(autodt::fused_gromov_wasserstein(Cs, Ct, {}, g), autodt::Cancelled);
  autodt::CorrespondenceOptions o;
  o.cancel = &cancelled;
  EXPECT_THROW(autodt::correspondence_from_distances(Cs, Ct, Eigen::MatrixXd::Zero(12, 12), o), autodt::Cancelled);

  // The within-set distances (seconds at 2000 shapes, before any solve).
  std::vector<autodt::AcapFeatures> features(6, autodt::identity_features(4));
  for (size_t k = 0; k < features.size(); ++k) features[k](0, 0) = static_cast<double>(k);
  events.clear();
  const Eigen::MatrixXd pose = autodt::pose_distance_matrix(features, autodt::PoseDistance::kAcapFeatures, nullptr,
                                                            [&](const autodt::ProgressEvent& e) { events.push_back(e); });
  EXPECT_DOUBLE_EQ(pose(1, 4), 3.0 / 2.0);  // sqrt(3^2 / 4 vertices)
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.back().stage, "pose_distances");
  EXPECT_EQ(events.back().iteration, 15);
  EXPECT_EQ(events.back().total, 15);
  EXPECT_THROW(autodt::pose_distance_matrix(features, autodt::PoseDistance::kAcapFeatures, &cancelled), autodt::Cancelled);
}

// Sets above options.sample shapes are solved on a sample of each and every shape placed afterwards
// (issue 25: 2000 x 2000 shapes took 95 minutes of whole solves): the target is the source shuffled
// and jittered, so each source point's partner is known, and the sampled solve finds nearly all of
// them as the whole one does, with the whole sets' matrices, the sample said once, and a cancel obeyed.
TEST(Correspondence, LargeSetsAreSolvedOnASampleAndEveryShapeIsPlaced) {
  const int n = 90;
  const Eigen::MatrixXd X = points(n, 3, 5);
  std::vector<int> truth(n);
  std::iota(truth.begin(), truth.end(), 0);
  std::mt19937 rng(6);
  std::shuffle(truth.begin(), truth.end(), rng);  // source i is target truth[i]
  std::normal_distribution<double> jitter(0, 0.01);
  Eigen::MatrixXd Y(n, 3);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) Y(truth[i], k) = X(i, k) + jitter(rng);
  Eigen::MatrixXd cross(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) cross(i, j) = (X.row(i) - Y.row(j)).norm();
  const Eigen::MatrixXd Cs = pairwise(X), Ct = pairwise(Y);
  const auto found = [&](const autodt::Correspondence& c) {
    int right = 0;
    for (int i = 0; i < n; ++i) right += c.partner[i] == truth[i];
    return right;
  };
  autodt::CorrespondenceOptions o;
  const autodt::Correspondence whole = autodt::correspondence_from_distances(Cs, Ct, cross, o);
  o.sample = 30;
  std::vector<autodt::ProgressEvent> events;
  o.progress = [&](const autodt::ProgressEvent& e) { events.push_back(e); };
  const autodt::Correspondence sampled = autodt::correspondence_from_distances(Cs, Ct, cross, o);
  EXPECT_GE(found(whole), n - 2);
  EXPECT_GE(found(sampled), n - 5) << "whole " << found(whole);
  ASSERT_EQ(sampled.partner.size(), static_cast<size_t>(n));
  ASSERT_EQ(sampled.distance.rows(), n);
  ASSERT_EQ(sampled.distance.cols(), n);
  EXPECT_DOUBLE_EQ(sampled.distance.minCoeff(), 0.0);
  for (const auto& k : sampled.candidates) {
    EXPECT_EQ(k.distance.rows(), n);
    EXPECT_EQ(k.partner.size(), static_cast<size_t>(n));
  }
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.front().message, "solved on a sample of 30 x 30 of the 90 x 90 shapes, the others placed by the sample's coupling");
  for (size_t k = 1; k < events.size(); ++k) {
    EXPECT_TRUE(events[k].message.empty());
    EXPECT_EQ(events[k].total, static_cast<long>(o.alphas.size()) * (o.starts + 1));
  }
  // Seeded: the same call gives the same matrix; a sample as large as the sets is the whole solve.
  o.progress = {};
  EXPECT_EQ(autodt::correspondence_from_distances(Cs, Ct, cross, o).distance, sampled.distance);
  o.sample = n;
  EXPECT_EQ(autodt::correspondence_from_distances(Cs, Ct, cross, o).distance, whole.distance);
  o.sample = 1;
  EXPECT_THROW(autodt::correspondence_from_distances(Cs, Ct, cross, o), autodt::UsageError);
  o.sample = 30;
  autodt::CancelToken cancelled;
  cancelled.cancel();
  o.cancel = &cancelled;
  EXPECT_THROW(autodt::correspondence_from_distances(Cs, Ct, cross, o), autodt::Cancelled);
}

TEST(Correspondence, SummedCrossTermsPutEachSignalOnOneFooting) {
  // Two signals in units a thousand times apart: each is scaled to [0, 1] before the sum, so neither
  // drowns the other; the first is double-centred (lambda 1), the second taken as it is.
  const Eigen::Matrix2d a = (Eigen::Matrix2d() << 0, 2, 2, 0).finished();
  const Eigen::Matrix2d b = (Eigen::Matrix2d() << 0, 3000, 1000, 2000).finished();
  const Eigen::MatrixXd sum = autodt::summed_cross_terms(a, 1.0, b, 0.0);
  const Eigen::Matrix2d centred_a = (Eigen::Matrix2d() << 0, 1, 1, 0).finished();  // hubness changes nothing here
  const Eigen::Matrix2d scaled_b = (Eigen::Matrix2d() << 0, 1, 1.0 / 3, 2.0 / 3).finished();
  EXPECT_LT((sum - (centred_a + scaled_b)).norm(), 1e-12) << sum;
  EXPECT_THROW(autodt::summed_cross_terms(a, 1.0, Eigen::MatrixXd::Zero(2, 3), 0.0), autodt::UsageError);
  EXPECT_THROW(autodt::summed_cross_terms(a, 1.5, b, 0.0), autodt::UsageError);
  Eigen::MatrixXd nan = b;
  nan(0, 1) = NAN;
  EXPECT_THROW(autodt::summed_cross_terms(a, 1.0, nan, 0.0), autodt::UsageError);
}

TEST(MatchCli, WritesTheMatrixAndPartnersAndRefusesBadInput) {
  TempDir tmp;
  autodt::synth::PairOptions po;
  po.seed = 3;
  po.train = 6;
  po.test = 1;
  autodt::synth::write_pair(autodt::synth::make_bars_pair(po), tmp / "bars");
  const fs::path s = tmp / "bars" / "source_train", t = tmp / "bars" / "target_train";
  const auto r = run_cli("match " + q(s) + " " + q(t) + " --output " + q(tmp / "m.csv") + " --json --threads 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(tmp / "m.csv");
  std::string header, line;
  std::getline(in, header);
  EXPECT_EQ(header.substr(0, 9), ",000.obj,");
  int rows = 0;
  while (std::getline(in, line)) {
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), 6) << line;
    ++rows;
  }
  EXPECT_EQ(rows, 6);
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["partners"].size(), 6u);
  EXPECT_EQ(j["partners"][0]["source"], "000.obj");
  EXPECT_TRUE(j.contains("alpha"));
  EXPECT_TRUE(j.contains("candidates"));
  // The direct term joins where the fit holds or the sum distorts the pose distances no more; any fit
  // is below a threshold of 1, none below 0 (which solves no sum).
  const double share = j["direct_fit"]["median_rank"].get<double>() / 6;
  const bool distorts_no_more = j["summed_distortion"].get<double>() <= j["views_distortion"].get<double>();
  EXPECT_EQ(j["direct_term"].get<bool>(), share < 0.1 || distorts_no_more) << j.dump();
  for (const char* threshold : {"1", "0"}) {
    const auto r2 = run_cli("match " + q(s) + " " + q(t) + " --output " + q(tmp / "m.csv") +
                            " --json --threads 2 --direct-max-rank " + threshold);
    ASSERT_EQ(r2.exit_code, 0) << r2.err;
    const bool joined = std::string(threshold) == "1";
    const auto j2 = nlohmann::json::parse(r2.out);
    EXPECT_EQ(j2["direct_term"].get<bool>(), joined) << threshold;
    EXPECT_EQ(j2["summed_distortion"].get<double>() < 0, !joined) << threshold;
    EXPECT_NE(r2.err.find(joined ? "join the cross term" : "relative views stay alone"), std::string::npos) << r2.err;
  }
  const auto bad_rank = run_cli("match " + q(s) + " " + q(t) + " --output " + q(tmp / "x.csv") + " --direct-max-rank 2");
  EXPECT_EQ(bad_rank.exit_code, 2) << bad_rank.err;
  EXPECT_NE(bad_rank.err.find("--direct-max-rank"), std::string::npos) << bad_rank.err;
  EXPECT_FALSE(fs::exists(tmp / "x.csv"));

  const auto missing = run_cli("match " + q(tmp / "nowhere") + " " + q(t) + " --output " + q(tmp / "x.csv"));
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("nowhere"), std::string::npos) << missing.err;
  EXPECT_FALSE(fs::exists(tmp / "x.csv"));
  const auto no_output = run_cli("match " + q(s) + " " + q(t));
  EXPECT_EQ(no_output.exit_code, 2);
  const auto bad_rest = run_cli("match " + q(s) + " " + q(t) + " --output " + q(tmp / "x.csv") + " --rest-source 99");
  EXPECT_EQ(bad_rest.exit_code, 2) << bad_rest.err;
  EXPECT_FALSE(fs::exists(tmp / "x.csv"));
}
