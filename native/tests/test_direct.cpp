// Direct transfer (autodt/direct): the surface map between rest meshes, carrying deformations
// through it, and the check that tells whether it fits a pair.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <numeric>
#include <random>

#include "acap_fixtures.h"
#include "autodt/core/error.h"
#include "autodt/direct/direct_match.h"
#include "autodt/direct/direct_transfer.h"
#include "autodt/direct/surface_map.h"

using namespace autodt;

namespace {

// Bends a bar along x about the z axis by `angle` over its length (x in [0, length]).
MatrixX3d bend(const MatrixX3d& V, double angle, double length) {
  MatrixX3d out = V;
  const double radius = length / angle;
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    const double phi = V(i, 0) / radius, r = radius - V(i, 1);
    out(i, 0) = r * std::sin(phi);
    out(i, 1) = radius - r * std::cos(phi);
  }
  return out;
}

// The same mesh with its vertices in another order (vertex v of the result is vertex order[v] of m),
// scaled and moved: another "character" whose answer is known.
Mesh shuffled_copy(const Mesh& m, const std::vector<int>& order, double scale, const Eigen::RowVector3d& shift) {
  std::vector<int> where(order.size());
  for (size_t v = 0; v < order.size(); ++v) where[order[v]] = static_cast<int>(v);
  Mesh out;
  out.V.resize(m.V.rows(), 3);
  for (Eigen::Index v = 0; v < m.V.rows(); ++v) out.V.row(v) = scale * m.V.row(order[v]) + shift;
  out.F = m.F;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) out.F(f, k) = where[m.F(f, k)];
  return out;
}

std::vector<int> random_order(int n, unsigned seed) {
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), std::mt19937(seed));
  return order;
}

}  // namespace

TEST(SurfaceMap, AMeshMapsOntoItselfAndOntoAShuffledScaledCopy) {
  const Mesh bar = test::capped_bar(12, 20, 2.0, 0.25);
  const Eigen::VectorXi self = map_rest_surfaces(bar.V, bar.F, bar.V, bar.F);
  for (Eigen::Index v = 0; v < self.size(); ++v) ASSERT_EQ(self(v), v);

  const std::vector<int> order = random_order(static_cast<int>(bar.V.rows()), 5);
  const Mesh copy = shuffled_copy(bar, order, 3.0, Eigen::RowVector3d(1, -2, 0.5));
  // Each vertex of the copy lies where vertex order[v] of the bar lies, once both are normalised.
  const Eigen::VectorXi map = map_rest_surfaces(copy.V, copy.F, bar.V, bar.F);
  for (Eigen::Index v = 0; v < map.size(); ++v) ASSERT_EQ(map(v), order[v]) << "vertex " << v;
}

// Characters of another build, their vertices shuffled: the bar made five times as wide (its width
// becomes the largest side, so normalised alone the rings slide along it), and the bar bent by half a
// radian with a thicker far end (its parts lie elsewhere). Normalised alone, many vertices land on
// the wrong ring; aligned first, they land on or beside it.
TEST(SurfaceMap, AlignmentPairsTheVerticesOfCharactersOfAnotherBuild) {
  const Mesh bar = test::capped_bar(12, 20, 2.0, 0.25);
  const std::vector<int> order = random_order(static_cast<int>(bar.V.rows()), 7);
  Mesh wide = shuffled_copy(bar, order, 1.0, Eigen::RowVector3d::Zero());
  wide.V.col(1) *= 5.0;
  Mesh bent = shuffled_copy(bar, order, 1.0, Eigen::RowVector3d::Zero());
  for (Eigen::Index v = 0; v < bent.V.rows(); ++v) bent.V.block<1, 2>(v, 1) *= 1.0 + 0.3 * bent.V(v, 0) / 2.0;
  bent.V = bend(bent.V, 0.5, 2.0);
  // How far, on the bar, each vertex's partner lies from the vertex it came from: mean over the
  // vertices as a share of the bar's length.
  const auto mean_miss = [&](const Mesh& m, int rounds) {
    SurfaceMapOptions options;
    options.alignment_rounds = rounds;
    const Eigen::VectorXi map = map_rest_surfaces(m.V, m.F, bar.V, bar.F, options);
    double miss = 0;
    for (Eigen::Index v = 0; v < map.size(); ++v) miss += (bar.V.row(map(v)) - bar.V.row(order[v])).norm();
    return miss / static_cast<double>(map.size()) / 2.0;
  };
  const int rounds = SurfaceMapOptions{}.alignment_rounds;
  // Measured: wide 0.057 -> 0 (the box step undoes it exactly), bent 0.047 -> 0.025 (a ring apart is
  // 0.053).
  EXPECT_GT(mean_miss(wide, 0), 0.03);
  EXPECT_LT(mean_miss(wide, rounds), 1e-9);
  const double bent_before = mean_miss(bent, 0), bent_after = mean_miss(bent, rounds);
  EXPECT_LT(bent_after, 0.03);
  EXPECT_LT(bent_after, 0.6 * bent_before);
}

TEST(SurfaceMap, PartsGoWithParts) {
  // A bar with a drum around its middle (two parts, the drum's caps crossing the bar), mapped onto
  // the same at another resolution, the other's drum coarser: many of the drum's vertices find the
  // other's bar nearest, yet every part goes whole onto its counterpart.
  auto with_ring = [](int around, int rings, int ring_around) {
    const Mesh bar = test::capped_bar(around, rings, 4.0, 0.5);
    const Mesh ring = test::capped_bar(ring_around, 4, 0.3, 0.5);
    Mesh m;
    m.V.resize(bar.V.rows() + ring.V.rows(), 3);
    m.V << bar.V, (ring.V * 1.1).rowwise() + Eigen::RowVector3d(1.8, 0, 0);
    m.F.resize(bar.F.rows() + ring.F.rows(), 3);
    m.F << bar.F, ring.F.array() + static_cast<int>(bar.V.rows());
    return std::pair{m, static_cast<int>(bar.V.rows())};
  };
  const auto [from, from_bar] = with_ring(16, 30, 16);
  const auto [onto, onto_bar] = with_ring(12, 24, 10);
  const Eigen::VectorXi map = map_rest_surfaces(from.V, from.F, onto.V, onto.F);
  for (Eigen::Index v = 0; v < map.size(); ++v) EXPECT_EQ(v < from_bar, map(v) < onto_bar) << v;
}

// Two meshes alike, three bars in a row, whose middle piece moves with the first bar in one set's
// examples and with the last in the other's (one joint's pieces rigged otherwise): given the rigid
// groups, the middle piece of the first goes onto the second's first bar, whose motion it shares;
// without them, part onto part.
TEST(SurfaceMap, RigidGroupsGoWithRigidGroups) {
  const Mesh bar = test::capped_bar(12, 10, 1.0, 0.2), joint = test::capped_bar(12, 3, 0.2, 0.2);
  Mesh m;
  const auto nb = static_cast<int>(bar.V.rows()), nj = static_cast<int>(joint.V.rows());
  m.V.resize(2 * nb + nj, 3);
  m.V << bar.V, joint.V.rowwise() + Eigen::RowVector3d(1.02, 0, 0), bar.V.rowwise() + Eigen::RowVector3d(1.24, 0, 0);
  m.F.resize(2 * bar.F.rows() + joint.F.rows(), 3);
  m.F << bar.F, joint.F.array() + nb, bar.F.array() + nb + nj;
  const auto piece = [&](int v) { return v < nb ? 0 : v < nb + nj ? 1 : 2; };
  Eigen::VectorXi joint_with_first(m.V.rows()), joint_with_last(m.V.rows());
  for (int v = 0; v < m.V.rows(); ++v) {
    joint_with_first(v) = piece(v) == 2 ? 1 : 0;
    joint_with_last(v) = piece(v) == 0 ? 0 : 1;
  }
  const Eigen::VectorXi by_parts = map_rest_surfaces(m.V, m.F, m.V, m.F);
  const Eigen::VectorXi by_groups = map_rest_surfaces(m.V, m.F, m.V, m.F, {}, {{}, joint_with_first, joint_with_last});
  for (int v = 0; v < m.V.rows(); ++v) {
    EXPECT_EQ(piece(by_parts(v)), piece(v)) << v;
    EXPECT_EQ(piece(by_groups(v)), piece(v) == 1 ? 0 : piece(v)) << v;
  }
  Eigen::VectorXi split = joint_with_first;
  split(0) = 1;  // the first bar in two groups
  EXPECT_THROW(map_rest_surfaces(m.V, m.F, m.V, m.F, {}, {{}, split, {}}), Error);
  EXPECT_THROW(map_rest_surfaces(m.V, m.F, m.V, m.F, {}, {{}, Eigen::VectorXi::Zero(3), {}}), Error);
}

TEST(SurfaceMap, RefusesBadInput) {
  const Mesh bar = test::capped_bar(6, 6, 1.0, 0.2);
  MatrixX3d nan = bar.V;
  nan(3, 1) = std::nan("");
  EXPECT_THROW(map_rest_surfaces(nan, bar.F, bar.V, bar.F), Error);
  EXPECT_THROW(map_rest_surfaces(MatrixX3d(0, 3), MatrixX3i(0, 3), bar.V, bar.F), Error);
  const MatrixX3d point = MatrixX3d::Ones(bar.V.rows(), 3);
  EXPECT_THROW(map_rest_surfaces(bar.V, bar.F, point, bar.F), Error);  // no extent
  MatrixX3i bad = bar.F;
  bad(0, 0) = static_cast<int>(bar.V.rows());
  EXPECT_THROW(map_rest_surfaces(bar.V, bad, bar.V, bar.F), Error);
  EXPECT_THROW(map_rest_surfaces(bar.V, bar.F, bar.V, bar.F, SurfaceMapOptions{-1}), UsageError);
  EXPECT_THROW(map_rest_surfaces(bar.V, bar.F, bar.V, bar.F, SurfaceMapOptions{0.15, -1}), UsageError);
  Eigen::VectorXi map(2);
  map << 0, 7;
  EXPECT_THROW(pull_features(map, AcapFeatures::Zero(5, 9)), Error);
}

TEST(DirectTransfer, CarriesABendOntoAShuffledScaledCopyExactly) {
  const Mesh bar = test::capped_bar(12, 24, 2.0, 0.25);
  const std::vector<int> order = random_order(static_cast<int>(bar.V.rows()), 11);
  const double scale = 1.7;
  const Mesh copy = shuffled_copy(bar, order, scale, Eigen::RowVector3d(0, 3, 0));
  const DirectTransfer direct(bar.V, bar.F, copy.V, copy.F);
  const std::vector<MatrixX3d> frames = {bend(bar.V, 0.6, 2.0), bend(bar.V, 1.4, 2.0), bend(bar.V, 2.6, 2.0)};
  const std::vector<MatrixX3d> out = direct.transfer(frames, 1);
  ASSERT_EQ(out.size(), frames.size());
  // The answer: the bar's own round trip through its ACAP features (which is not exact without
  // --refine), scaled, in the copy's vertex order, up to a translation.
  const std::vector<MatrixX3d> own =
      AcapReconstructor(bar.V, bar.F).reconstruct(AcapExtractor(bar.V, bar.F).features(frames, 1), 1);
  for (size_t k = 0; k < frames.size(); ++k) {
    ASSERT_EQ(out[k].rows(), copy.V.rows());
    MatrixX3d expected(copy.V.rows(), 3);
    for (Eigen::Index v = 0; v < copy.V.rows(); ++v) expected.row(v) = scale * own[k].row(order[v]);
    const Eigen::RowVector3d shift = out[k].colwise().mean() - expected.colwise().mean();
    const double error = ((expected.rowwise() + shift) - out[k]).rowwise().norm().maxCoeff();
    EXPECT_LT(error, 1e-6 * scale * 2.0) << "frame " << k;
  }
  // The rest shape transfers to the target's rest.
  const MatrixX3d rest = direct.transfer({bar.V}, 1).front();
  const Eigen::RowVector3d c = copy.V.colwise().mean();
  EXPECT_LT(((rest.rowwise() - rest.colwise().mean()) - (copy.V.rowwise() - c)).norm(), 1e-6);
  EXPECT_THROW(direct.transfer({test::capped_bar(6, 6, 1.0, 0.2).V}), Error);  // not the source's vertex count
}

// A bar and a shuffled, scaled copy of it: six bends of the bar as the source set, the same bends
// carried onto the copy in reverse order as the target set, so the partner of source a is target 5 - a.
struct ReversedBends {
  Mesh bar, copy;
  DirectTransfer direct;
  std::vector<MatrixX3d> source, target;

  ReversedBends(unsigned seed, double scale)
      : bar(test::capped_bar(10, 20, 2.0, 0.25)),
        copy(shuffled_copy(bar, random_order(static_cast<int>(bar.V.rows()), seed), scale, Eigen::RowVector3d::Zero())),
        direct(bar.V, bar.F, copy.V, copy.F) {
    for (double angle : {0.3, 0.9, 1.5, 2.1, 2.7, 3.3}) source.push_back(bend(bar.V, angle, 2.0));
    for (auto it = source.rbegin(); it != source.rend(); ++it) target.push_back(direct.transfer({*it}, 1).front());
  }
};

TEST(DirectFit, PartnersRankFirstWhenTheMapIsRightAndByChanceWhenNot) {
  const ReversedBends pair(3, 1.3);
  const DirectTransfer& direct = pair.direct;
  const std::vector<MatrixX3d>&source = pair.source, &target = pair.target;
  std::vector<int> right = {5, 4, 3, 2, 1, 0}, wrong = {0, 1, 2, 3, 4, 5};
  const DirectFit fit = direct_fit(direct, source, target, right, 1);
  EXPECT_EQ(fit.median_rank, 0);
  EXPECT_EQ(fit.top1, 1.0);
  EXPECT_EQ(fit.target_shapes, 6);
  EXPECT_EQ(fit.rank_share(), 0);
  const DirectFit bad = direct_fit(direct, source, target, wrong, 1);
  EXPECT_GE(bad.median_rank, 1);
  EXPECT_LT(bad.top1, 0.5);
  EXPECT_THROW(direct_fit(direct, source, target, {0, 1}, 1), Error);                   // one partner per source shape
  EXPECT_THROW(direct_fit(direct, source, target, {0, 1, 2, 3, 4, 6}, 1), Error);       // out of range
  EXPECT_THROW(direct_fit(direct, source, {target[0]}, std::vector<int>(6, 0), 1), Error);  // one target shape
}

TEST(DirectCorrespondence, TheDirectTermJoinsWhereItKeepsThePoseDistancesBetterThanTheViewsAlone) {
  const ReversedBends pair(5, 0.8);
  const PoseSignals p = pose_signals(pair.source, pair.bar.V, pair.bar.F, pair.target, pair.copy.V, pair.copy.F, 1);
  const Eigen::MatrixXd errors = direct_transfer_errors(pair.direct, pair.source, pair.target, 1);
  const std::vector<int> truth = {5, 4, 3, 2, 1, 0};
  // A relative views' correspondence that paired poorly (here made so by a cross term that is the
  // indicator of a shuffled pairing, weighted up to decide alone): the fit, measured against its
  // partners, fails although direct transfer is right, and the sum of the views and the rigid errors
  // keeps the sets' pose distances better.
  const std::vector<int> shuffled = {2, 0, 4, 1, 5, 3};
  Eigen::MatrixXd indicator = Eigen::MatrixXd::Ones(6, 6);
  for (int a = 0; a < 6; ++a) indicator(a, shuffled[static_cast<size_t>(a)]) = 0;
  CorrespondenceOptions decisive;
  decisive.alphas = {0.95};
  const Correspondence poor = correspond(p.source, p.target, indicator, decisive);
  ASSERT_EQ(poor.partner, shuffled);
  const DirectFit failed = direct_fit(errors, poor.partner);
  ASSERT_GE(failed.rank_share(), 0.1);
  const DirectCorrespondence rescued = add_direct_term(p.source, p.target, p.relative_views, errors, poor, failed, false);
  EXPECT_LT(rescued.summed_distortion, rescued.views_distortion);
  EXPECT_TRUE(rescued.direct_term);
  EXPECT_EQ(rescued.correspondence.partner, truth);
  EXPECT_EQ(rescued.fit.median_rank, failed.median_rank);
  // Rigid errors that point at wrong partners (the shuffled pairing's indicator), weighted up as
  // before: the sum distorts the pose distances more than the views alone, and stays out unless the
  // fit holds.
  const Correspondence views = correspond(p.source, p.target, p.relative_views, decisive);
  ASSERT_EQ(views.partner, truth);
  const DirectFit fit = direct_fit(indicator, views.partner);
  const DirectCorrespondence kept =
      add_direct_term(p.source, p.target, p.relative_views, indicator, views, fit, false, decisive);
  EXPECT_GT(kept.summed_distortion, kept.views_distortion);
  EXPECT_FALSE(kept.direct_term);
  EXPECT_EQ(kept.correspondence.partner, views.partner);
  EXPECT_TRUE(add_direct_term(p.source, p.target, p.relative_views, indicator, views, fit, true, decisive).direct_term);
}

TEST(DirectCorrespondence, TheDirectTermJoinsWhereTheMapFitsAndFindsThePartners) {
  const ReversedBends pair(5, 0.8);
  const DirectTransfer& direct = pair.direct;
  const std::vector<MatrixX3d>&source = pair.source, &target = pair.target;
  const Eigen::MatrixXd errors = direct_transfer_errors(direct, source, target, 1);
  ASSERT_EQ(errors.rows(), 6);
  ASSERT_EQ(errors.cols(), 6);
  for (int a = 0; a < 6; ++a) {
    Eigen::Index nearest;
    errors.row(a).minCoeff(&nearest);
    EXPECT_EQ(nearest, 5 - a);
  }
  const DirectCorrespondence joined = correspond_with_direct(direct, source, target, 0.1, 1);
  EXPECT_TRUE(joined.direct_term);
  EXPECT_EQ(joined.fit.target_shapes, 6);
  EXPECT_LT(joined.fit.rank_share(), 0.1);
  EXPECT_EQ(joined.correspondence.partner, (std::vector<int>{5, 4, 3, 2, 1, 0}));
  const DirectCorrespondence alone = correspond_with_direct(direct, source, target, 0.0, 1);
  EXPECT_FALSE(alone.direct_term);
  EXPECT_EQ(alone.fit.median_rank, joined.fit.median_rank);  // the fit is measured the same either way
  EXPECT_THROW(correspond_with_direct(direct, source, target, 1.5, 1), UsageError);
  EXPECT_THROW(direct_transfer_errors(direct, source, {test::capped_bar(6, 6, 1.0, 0.2).V}, 1),
               Error);                                  // not the target's vertex count
  EXPECT_THROW(direct_fit(errors, {0, 1}), Error);  // one partner per source shape
}
