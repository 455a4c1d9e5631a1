// ACAP features and reconstruction on meshes built in the test (shared/specs/acap.md).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <Eigen/Geometry>

#include "acap_fixtures.h"
#include "autodt/acap/acap.h"
#include "autodt/acap/roundtrip.h"
#include "autodt/core/error.h"
#include "test_data.h"

namespace {

using autodt::AcapExtractor;
using autodt::AcapFeatures;
using autodt::AcapReconstructor;
using autodt::MatrixX3d;

Eigen::Vector3d rotation_vector(const AcapFeatures& f, int i) { return {-f(i, 2), f(i, 1), -f(i, 0)}; }

MatrixX3d transform(const MatrixX3d& V, const Eigen::Matrix3d& A, const Eigen::RowVector3d& t) {
  return (V * A.transpose()).rowwise() + t;
}

double bbox_diagonal(const MatrixX3d& V) { return (V.colwise().maxCoeff() - V.colwise().minCoeff()).norm(); }

// Max vertex distance after matching centroids, relative to the rest bounding-box diagonal.
double max_error(const MatrixX3d& a, const MatrixX3d& b, const MatrixX3d& rest) {
  const Eigen::RowVector3d shift = b.colwise().mean() - a.colwise().mean();
  return (a.rowwise() + shift - b).rowwise().norm().maxCoeff() / bbox_diagonal(rest);
}

TEST(Acap, UndeformedShapeGivesIdentityFeatures) {
  const auto mesh = autodt::test::icosphere(2);
  const AcapExtractor extractor(mesh.V, mesh.F);
  const AcapFeatures f = extractor.features(mesh.V);
  ASSERT_EQ(f.rows(), mesh.V.rows());
  EXPECT_LT((f - autodt::identity_features(static_cast<int>(mesh.V.rows()))).cwiseAbs().maxCoeff(), 1e-10);
  // Translation changes nothing either.
  const AcapFeatures moved = extractor.features(mesh.V.rowwise() + Eigen::RowVector3d(3, -2, 7));
  EXPECT_LT((moved - autodt::identity_features(static_cast<int>(mesh.V.rows()))).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Acap, RigidRotationGivesItsLogEverywhereAndNoStretch) {
  const auto mesh = autodt::test::icosphere(2);
  const AcapExtractor extractor(mesh.V, mesh.F);
  for (double angle : {0.3, 2.0, 3.1}) {
    const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, -3).normalized();
    const Eigen::Matrix3d R = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
    const AcapFeatures f = extractor.features(transform(mesh.V, R, {1, 2, 3}));
    for (Eigen::Index i = 0; i < f.rows(); ++i) {
      ASSERT_LT((rotation_vector(f, static_cast<int>(i)) - angle * axis).norm(), 1e-8) << "vertex " << i;
      ASSERT_LT((f.row(i).tail<6>() - autodt::identity_features(1).row(0).tail<6>()).cwiseAbs().maxCoeff(), 1e-9);
    }
  }
}

TEST(Acap, UniformScaleGivesScaledIdentityStretch) {
  const auto mesh = autodt::test::icosphere(2);
  const AcapExtractor extractor(mesh.V, mesh.F);
  const double s = 1.7;
  const AcapFeatures f = extractor.features(mesh.V * s);
  Eigen::Matrix<double, 1, 9> expected;
  expected << 0, 0, 0, s, 0, 0, s, 0, s;
  for (Eigen::Index i = 0; i < f.rows(); ++i) ASSERT_LT((f.row(i) - expected).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Acap, FeaturesToGradientInvertsTheLayout) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(1.2, Eigen::Vector3d(0, 1, 1).normalized()).toRotationMatrix();
  Eigen::Matrix3d S;
  S << 1.1, 0.1, -0.2, 0.1, 0.9, 0.05, -0.2, 0.05, 1.3;
  const Eigen::Vector3d r = 1.2 * Eigen::Vector3d(0, 1, 1).normalized();
  const double f[9] = {-r.z(), r.y(), -r.x(), S(0, 0), S(0, 1), S(0, 2), S(1, 1), S(1, 2), S(2, 2)};
  EXPECT_LT((autodt::features_to_gradient(f) - R * S).cwiseAbs().maxCoeff(), 1e-12);
}

// Twists a closed bar by 2.6 pi along its length; returns the largest angle jump between neighbours,
// the largest angle and the round-trip error (relative to the bounding-box diagonal).
struct TwistResult {
  double max_jump = 0.0, max_angle = 0.0, error = 0.0;
};
TwistResult twist_bar(const autodt::AcapOptions& options) {
  const double length = 10.0, total = 2.6 * M_PI;
  const auto bar = autodt::test::capped_bar(24, 121, length, 0.5);
  const MatrixX3d twisted = autodt::test::twist(bar.V, total, length);
  const AcapExtractor extractor(bar.V, bar.F, options);
  const AcapFeatures f = extractor.features(twisted);
  const auto edges = autodt::acap_edge_weights(bar.V, bar.F).edges;
  // The angle of vertex i is |r_i| (r_i = phi_i a_i). (The rotation vectors themselves cannot all be
  // continuous: where the twist passes a full turn the small shear rotation left sets the axis.)
  TwistResult r;
  for (Eigen::Index e = 0; e < edges.rows(); ++e)
    r.max_jump = std::max(r.max_jump, std::abs(rotation_vector(f, edges(e, 0)).norm() - rotation_vector(f, edges(e, 1)).norm()));
  for (Eigen::Index i = 0; i < f.rows(); ++i) r.max_angle = std::max(r.max_angle, rotation_vector(f, static_cast<int>(i)).norm());
  const AcapReconstructor reconstructor(bar.V, bar.F);
  r.error = max_error(reconstructor.reconstruct(f), twisted, bar.V);
  return r;
}

TEST(Acap, TwistBeyondTwoPiStaysContinuousAndRoundTrips) {
  for (auto consistency : {autodt::AcapConsistency::kRotationVectors, autodt::AcapConsistency::kAxesThenCycles}) {
    autodt::AcapOptions options;
    options.consistency = consistency;
    const TwistResult r = twist_bar(options);
    SCOPED_TRACE(consistency == autodt::AcapConsistency::kRotationVectors ? "rotation vectors" : "axes then cycles");
    EXPECT_LT(r.max_jump, M_PI);
    EXPECT_LT(r.max_jump, 0.5);  // neighbours are 1/120 of the twist apart; a wrapped angle would jump by ~2 pi
    // Principal logarithms never exceed pi; the consistent representatives follow the twist beyond it.
    // (Past a full turn the axis swings through the shear rotation's, so the angle need not exceed 2 pi.)
    EXPECT_GT(r.max_angle, 1.5 * M_PI);
    EXPECT_LT(r.error, 1e-3);
  }
}

TEST(Acap, RefinementMakesTheRoundTripExact) {
  autodt::AcapOptions options;
  options.refine_integrable = true;
  const TwistResult twist = twist_bar(options);
  EXPECT_LT(twist.error, 1e-9);
  EXPECT_LT(twist.max_jump, 0.5);
  // What is already exact stays as it is: the rest shape and a rigid rotation.
  const auto mesh = autodt::test::icosphere(2);
  const AcapExtractor extractor(mesh.V, mesh.F, options);
  const int nv = static_cast<int>(mesh.V.rows());
  EXPECT_LT((extractor.features(mesh.V) - autodt::identity_features(nv)).cwiseAbs().maxCoeff(), 1e-9);
  const Eigen::Vector3d axis = Eigen::Vector3d(1, -1, 2).normalized();
  const AcapFeatures f = extractor.features(transform(mesh.V, Eigen::AngleAxisd(1.1, axis).toRotationMatrix(), {0, 0, 0}));
  for (int i = 0; i < nv; ++i) ASSERT_LT((rotation_vector(f, i) - 1.1 * axis).norm(), 1e-8);
}

TEST(Acap, SequenceKeepsRotationsContinuousOverTime) {
  const auto mesh = autodt::test::icosphere(1);
  const AcapExtractor extractor(mesh.V, mesh.F);
  const Eigen::Vector3d axis = Eigen::Vector3d(0.2, 1, 0.1).normalized();
  std::vector<MatrixX3d> frames;
  for (int k = 0; k < 20; ++k)
    frames.push_back(transform(mesh.V, Eigen::AngleAxisd(0.5 * k, axis).toRotationMatrix(), Eigen::RowVector3d::Zero()));
  const auto f = extractor.features(frames, 2);
  for (int k = 0; k < 20; ++k)
    for (int i = 0; i < static_cast<int>(mesh.V.rows()); ++i)
      ASSERT_LT((rotation_vector(f[k], i) - 0.5 * k * axis).norm(), 1e-7) << "frame " << k << " vertex " << i;
  // A single frame on its own takes the representative nearest to no rotation.
  const AcapFeatures alone = extractor.features(frames[9]);
  const double wrapped = 4.5 - 2.0 * M_PI;
  EXPECT_LT((rotation_vector(alone, 0) - wrapped * axis).norm(), 1e-7);
}

TEST(Acap, ObtuseTrianglesStayFinite) {
  const auto sheet = autodt::test::obtuse_sheet(30, 40, 0.05);
  const auto weights = autodt::acap_edge_weights(sheet.V, sheet.F);
  EXPECT_TRUE(weights.weights.allFinite());
  EXPECT_GT(weights.weights.minCoeff(), 0.0);
  // Bend the sheet into a cylinder patch around the y axis.
  MatrixX3d bent = sheet.V;
  for (Eigen::Index i = 0; i < bent.rows(); ++i) {
    const double a = sheet.V(i, 0) / 20.0;
    bent(i, 0) = 20.0 * std::sin(a);
    bent(i, 2) = 20.0 * (1.0 - std::cos(a));
  }
  const AcapExtractor extractor(sheet.V, sheet.F);
  const AcapFeatures f = extractor.features(bent);
  ASSERT_TRUE(f.allFinite());
  const AcapReconstructor reconstructor(sheet.V, sheet.F);
  const MatrixX3d rebuilt = reconstructor.reconstruct(f);
  ASSERT_TRUE(rebuilt.allFinite());
  EXPECT_LT(max_error(rebuilt, bent, sheet.V), 1e-2);
}

TEST(Acap, MirroredShapeGoesThroughTheReflectionBranch) {
  // A mirror image has det T < 0 everywhere: R must still be a proper rotation (S takes the sign).
  const auto mesh = autodt::test::icosphere(2);
  const AcapExtractor extractor(mesh.V, mesh.F);
  MatrixX3d mirrored = mesh.V;
  mirrored.col(0) *= -1.0;
  const AcapFeatures f = extractor.features(mirrored);
  ASSERT_TRUE(f.allFinite());
  for (Eigen::Index i = 0; i < f.rows(); ++i) {
    const Eigen::Matrix3d T = autodt::features_to_gradient(f.row(i).data());
    ASSERT_LT(T.determinant(), 0.0) << "vertex " << i;
  }
  const AcapReconstructor reconstructor(mesh.V, mesh.F);
  // (Not exact: the mirrored normal edge points inwards, which no linear T maps the rest normal to.)
  EXPECT_LT(max_error(reconstructor.reconstruct(f), mirrored, mesh.V), 2e-2);
}

TEST(Acap, ReconstructionPlacesTheResult) {
  auto mesh = autodt::test::icosphere(2);
  const AcapReconstructor reconstructor(mesh.V, mesh.F);
  const int nv = static_cast<int>(mesh.V.rows());
  EXPECT_GE(reconstructor.factorization_seconds(), 0.0);
  const MatrixX3d same = reconstructor.reconstruct(autodt::identity_features(nv));
  EXPECT_LT((same - mesh.V).cwiseAbs().maxCoeff(), 1e-9);
  const Eigen::RowVector3d c(5, 6, 7);
  const MatrixX3d placed = reconstructor.reconstruct(autodt::identity_features(nv), &c);
  EXPECT_LT((placed.colwise().mean() - c).norm(), 1e-9);
}

TEST(Acap, SeveralComponentsKeepTheirPlaces) {
  const auto a = autodt::test::icosphere(1);
  autodt::Mesh two;
  const Eigen::Index n = a.V.rows();
  two.V.resize(2 * n, 3);
  two.V << a.V, a.V.rowwise() + Eigen::RowVector3d(4, 0, 0);
  two.F.resize(2 * a.F.rows(), 3);
  two.F << a.F, a.F.array() + static_cast<int>(n);
  // Without ties (an empty list) each sphere is scaled about its own centre and keeps its rest offset.
  autodt::AcapOptions untied;
  untied.ties = autodt::TieEdges();
  autodt::AcapReconstructorOptions untied_reconstruction;
  untied_reconstruction.ties = autodt::TieEdges();
  const AcapExtractor extractor(two.V, two.F, untied);
  const AcapReconstructor reconstructor(two.V, two.F, untied_reconstruction);
  const MatrixX3d scaled = two.V * 1.5;
  const MatrixX3d rebuilt = reconstructor.reconstruct(extractor.features(scaled));
  EXPECT_NEAR((rebuilt.topRows(n).colwise().mean() - two.V.topRows(n).colwise().mean()).norm(), 0.0, 1e-9);
  EXPECT_NEAR(bbox_diagonal(rebuilt.topRows(n)), 1.5 * bbox_diagonal(a.V), 1e-9);
  // With the default ties (the spheres are apart: tied to the nearest surface) the whole is scaled.
  const AcapExtractor tied(two.V, two.F);
  EXPECT_GT(tied.ties().rows(), 0);
  const MatrixX3d whole = AcapReconstructor(two.V, two.F).reconstruct(tied.features(scaled));
  EXPECT_LT(max_error(whole, scaled, scaled), 1e-9);
}

// Two spheres that overlap a little and a small one floating in front of the first, as one mesh.
autodt::Mesh three_parts() {
  const auto big = autodt::test::icosphere(3), small = autodt::test::icosphere(2);
  autodt::Mesh m;
  const Eigen::Index n = big.V.rows(), s = small.V.rows();
  m.V.resize(2 * n + s, 3);
  m.V << big.V, big.V.rowwise() + Eigen::RowVector3d(1.9, 0, 0), (0.2 * small.V).rowwise() + Eigen::RowVector3d(0, 0, 1.5);
  m.F.resize(2 * big.F.rows() + small.F.rows(), 3);
  m.F << big.F, big.F.array() + static_cast<int>(n), small.F.array() + static_cast<int>(2 * n);
  return m;
}

TEST(Acap, TiedPartsMoveAsOneBody) {
  const autodt::Mesh m = three_parts();
  const Eigen::Matrix3d R = Eigen::AngleAxisd(1.1, Eigen::Vector3d(0.3, -1, 0.5).normalized()).toRotationMatrix();
  const MatrixX3d moved = transform(m.V, R, Eigen::RowVector3d(2, -1, 3));
  // Tied (the default), a rigid motion of the whole is rebuilt exactly.
  const AcapExtractor tied(m.V, m.F);
  const MatrixX3d rebuilt = AcapReconstructor(m.V, m.F).reconstruct(tied.features(moved));
  EXPECT_LT(max_error(rebuilt, moved, m.V), 1e-9);
  // Each part alone turns about its own centre, its centre left where the rest shape had it.
  autodt::AcapOptions untied;
  untied.ties = autodt::TieEdges();
  autodt::AcapReconstructorOptions untied_reconstruction;
  untied_reconstruction.ties = autodt::TieEdges();
  const MatrixX3d drifted =
      AcapReconstructor(m.V, m.F, untied_reconstruction).reconstruct(AcapExtractor(m.V, m.F, untied).features(moved));
  EXPECT_GT(max_error(drifted, moved, m.V), 0.1);
}

TEST(Acap, TiedPartsBendTogether) {
  // A bend of the whole (a smooth, non-rigid deformation) rebuilt with ties keeps the parts where
  // the bend put them; without ties the pieces stay at their rest offsets.
  const autodt::Mesh m = three_parts();
  MatrixX3d bent = m.V;
  for (Eigen::Index i = 0; i < bent.rows(); ++i) {
    const double a = 0.35 * m.V(i, 0);
    bent(i, 0) = std::cos(a) * m.V(i, 0) - std::sin(a) * m.V(i, 2);
    bent(i, 2) = std::sin(a) * m.V(i, 0) + std::cos(a) * m.V(i, 2);
  }
  const MatrixX3d tied = AcapReconstructor(m.V, m.F).reconstruct(AcapExtractor(m.V, m.F).features(bent));
  autodt::AcapOptions untied;
  untied.ties = autodt::TieEdges();
  autodt::AcapReconstructorOptions untied_reconstruction;
  untied_reconstruction.ties = autodt::TieEdges();
  const MatrixX3d alone =
      AcapReconstructor(m.V, m.F, untied_reconstruction).reconstruct(AcapExtractor(m.V, m.F, untied).features(bent));
  EXPECT_LT(max_error(tied, bent, m.V), 0.5 * max_error(alone, bent, m.V));
  EXPECT_LT(max_error(tied, bent, m.V), 0.02);
}

TEST(Acap, OnePartMeshIsUnchangedByTies) {
  // No ties to find: the same numbers as with ties turned off.
  const auto mesh = autodt::test::icosphere(3);
  const MatrixX3d bent = autodt::test::twist(mesh.V, 1.3, 1.0);
  autodt::AcapOptions untied;
  untied.ties = autodt::TieEdges();
  autodt::AcapReconstructorOptions untied_reconstruction;
  untied_reconstruction.ties = autodt::TieEdges();
  const AcapFeatures a = AcapExtractor(mesh.V, mesh.F).features(bent);
  const AcapFeatures b = AcapExtractor(mesh.V, mesh.F, untied).features(bent);
  EXPECT_EQ(a, b);
  EXPECT_EQ(AcapReconstructor(mesh.V, mesh.F).reconstruct(a), AcapReconstructor(mesh.V, mesh.F, untied_reconstruction).reconstruct(a));
}

TEST(Acap, RefusesTiesOutsideTheMesh) {
  const auto mesh = autodt::test::icosphere(1);
  autodt::AcapOptions options;
  options.ties = autodt::TieEdges(1, 2);
  *options.ties << 0, static_cast<int>(mesh.V.rows());
  EXPECT_THROW(AcapExtractor(mesh.V, mesh.F, options), autodt::Error);
}

TEST(Acap, RoundTripOfASmoothDeformationIsClose) {
  const auto mesh = autodt::test::icosphere(3);
  std::vector<MatrixX3d> shapes;
  for (int k = 0; k < 4; ++k) {
    MatrixX3d V = mesh.V;
    for (Eigen::Index i = 0; i < V.rows(); ++i) {
      const double bend = 0.4 * k * V(i, 1);
      const double x = V(i, 0), z = V(i, 2);
      V(i, 0) = std::cos(bend) * x - std::sin(bend) * z;
      V(i, 2) = std::sin(bend) * x + std::cos(bend) * z;
    }
    shapes.push_back(V);
  }
  const auto r = autodt::acap_round_trip(shapes, mesh.F, mesh.V, 2);
  EXPECT_EQ(r.shapes, 4);
  EXPECT_LT(r.shape_max_error[0], 1e-9);
  EXPECT_LT(r.mean_error, 2e-3);
  EXPECT_LT(r.max_error, 1e-2);
}

TEST(Acap, DegenerateAndNonManifoldMeshesStayFinite) {
  // A sheet with one zero-area triangle (a vertex moved onto its neighbour's edge) and a fin: a
  // third triangle on one interior edge, which makes that edge non-manifold.
  auto sheet = autodt::test::obtuse_sheet(8, 8, 0.8);
  const int a = sheet.F(10, 0), b = sheet.F(10, 1), c = sheet.F(10, 2);
  sheet.V.row(c) = 0.5 * (sheet.V.row(a) + sheet.V.row(b));
  const Eigen::Index n = sheet.V.rows();
  sheet.V.conservativeResize(n + 1, 3);
  sheet.V.row(n) = 0.5 * (sheet.V.row(sheet.F(30, 0)) + sheet.V.row(sheet.F(30, 1))) + Eigen::RowVector3d(0, 0, 1);
  sheet.F.conservativeResize(sheet.F.rows() + 1, 3);
  sheet.F.row(sheet.F.rows() - 1) << sheet.F(30, 0), sheet.F(30, 1), static_cast<int>(n);
  const AcapExtractor extractor(sheet.V, sheet.F);
  const AcapReconstructor reconstructor(sheet.V, sheet.F);
  const int nv = static_cast<int>(sheet.V.rows());
  EXPECT_LT((extractor.features(sheet.V) - autodt::identity_features(nv)).cwiseAbs().maxCoeff(), 1e-8);
  MatrixX3d bent = sheet.V;
  for (Eigen::Index i = 0; i < bent.rows(); ++i) bent(i, 2) += 0.05 * sheet.V(i, 0) * sheet.V(i, 0);
  const AcapFeatures f = extractor.features(bent);
  ASSERT_TRUE(f.allFinite());
  const MatrixX3d rebuilt = reconstructor.reconstruct(f);
  ASSERT_TRUE(rebuilt.allFinite());
  EXPECT_LT(max_error(rebuilt, bent, sheet.V), 5e-2);
}

TEST(Acap, SequencesReportProgressAndCancel) {
  const auto mesh = autodt::test::icosphere(2);
  const AcapExtractor extractor(mesh.V, mesh.F);
  const AcapReconstructor reconstructor(mesh.V, mesh.F);
  const std::vector<MatrixX3d> shapes(6, mesh.V * 1.2);
  std::vector<long> seen;
  const auto features = extractor.features(shapes, 2, [&](const autodt::ProgressEvent& e) {
    EXPECT_EQ(e.stage, "acap_features");
    EXPECT_EQ(e.total, 6);
    seen.push_back(e.iteration);
  });
  EXPECT_EQ(seen, (std::vector<long>{1, 2, 3, 4, 5, 6}));
  autodt::CancelToken cancel;
  cancel.cancel();
  EXPECT_THROW(extractor.features(shapes, 2, {}, &cancel), autodt::Cancelled);
  EXPECT_THROW(reconstructor.reconstruct(features, 2, {}, &cancel), autodt::Cancelled);
  long last = 0;
  const auto meshes = reconstructor.reconstruct(features, 1, [&](const autodt::ProgressEvent& e) { last = e.iteration; });
  EXPECT_EQ(last, 6);
  EXPECT_LT(max_error(meshes[3], shapes[3], mesh.V), 1e-9);
}

TEST(Acap, BadInputIsRejected) {
  const auto mesh = autodt::test::icosphere(1);
  const AcapExtractor extractor(mesh.V, mesh.F);
  EXPECT_THROW(extractor.features(MatrixX3d(mesh.V.topRows(10))), autodt::Error);
  MatrixX3d nan = mesh.V;
  nan(3, 1) = std::nan("");
  EXPECT_THROW(extractor.features(nan), autodt::Error);
  autodt::MatrixX3i bad = mesh.F;
  bad(0, 0) = 1000;
  EXPECT_THROW(AcapExtractor(mesh.V, bad), autodt::Error);
  EXPECT_THROW(AcapReconstructor(mesh.V, bad), autodt::Error);
  const AcapReconstructor reconstructor(mesh.V, mesh.F);
  EXPECT_THROW(reconstructor.reconstruct(autodt::identity_features(5)), autodt::Error);
  AcapFeatures f = autodt::identity_features(static_cast<int>(mesh.V.rows()));
  f(2, 4) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(reconstructor.reconstruct(f), autodt::Error);
  EXPECT_THROW(autodt::unpack_features(std::vector<float>(10), 1, 2), autodt::Error);
}

TEST(Acap, PackAndUnpackRoundTrip) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<AcapFeatures> f(3, AcapFeatures(5, 9));
  for (auto& x : f)
    for (Eigen::Index k = 0; k < x.size(); ++k) x.data()[k] = u(rng);
  const auto packed = autodt::pack_features(f);
  ASSERT_EQ(packed.size(), 3u * 5 * 9);
  EXPECT_FLOAT_EQ(packed[9 + 2], static_cast<float>(f[0](1, 2)));  // [N, V, 9] C order
  const auto back = autodt::unpack_features(packed, 3, 5);
  for (int s = 0; s < 3; ++s) EXPECT_LT((back[s] - f[s]).cwiseAbs().maxCoeff(), 1e-6);
}

}  // namespace
