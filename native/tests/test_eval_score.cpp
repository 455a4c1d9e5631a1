// autodt evaluate: the Table 4 error, its rigid variant, and bad input.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "autodt/core/error.h"
#include "autodt/eval/evaluate.h"
#include "autodt/mesh/part_ties.h"
#include "test_data.h"

namespace fs = std::filesystem;
using autodt::MatrixX3d;
using autodt::test::run_cli;
using autodt::test::TempDir;

namespace {

MatrixX3d rigidly_moved(const MatrixX3d& V) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.9, Eigen::Vector3d(1, 2, -0.5).normalized()).toRotationMatrix();
  return (V * R.transpose()).rowwise() + Eigen::RowVector3d(3.0, -1.5, 0.25);
}

}  // namespace

TEST(EvalScore, HandComputedCase) {
  // Truth: a 2 x 1 x 1 box's corners (largest side 2, so everything is halved). The prediction is the
  // truth with vertex 0 moved by 0.8 along x: after halving, centroids differ by 0.4 / 8 = 0.05 along
  // x, so vertex 0 is 0.4 - 0.05 = 0.35 off and the other seven 0.05: mean (0.35 + 7 * 0.05) / 8.
  MatrixX3d truth(8, 3);
  for (int i = 0; i < 8; ++i) truth.row(i) << 2.0 * (i & 1), (i >> 1) & 1, (i >> 2) & 1;
  MatrixX3d pred = truth;
  pred(0, 0) += 0.8;
  const auto e = autodt::eval::shape_error(pred, truth);
  EXPECT_NEAR(e.error, (0.35 + 7 * 0.05) / 8, 1e-12);
  EXPECT_DOUBLE_EQ(autodt::eval::unit_cube_scale(truth), 0.5);
  // A pure translation costs nothing in either measure.
  const auto shifted = autodt::eval::shape_error(truth.rowwise() + Eigen::RowVector3d(5, 6, 7), truth);
  EXPECT_NEAR(shifted.error, 0, 1e-12);
  EXPECT_NEAR(shifted.error_rigid, 0, 1e-12);
}

TEST(EvalScore, RigidErrorIsInvariantToARigidMotionOfThePrediction) {
  const auto sphere = autodt::test::icosphere(2);
  MatrixX3d truth = sphere.V;
  truth.col(0) *= 1.7;  // an ellipsoid, so a rotation is visible
  MatrixX3d pred = truth;
  for (Eigen::Index i = 0; i < pred.rows(); ++i) pred(i, 1) += 0.05 * std::sin(3.0 * i);
  const auto before = autodt::eval::shape_error(pred, truth);
  const auto after = autodt::eval::shape_error(rigidly_moved(pred), truth);
  EXPECT_GT(before.error_rigid, 0.001);
  EXPECT_NEAR(after.error_rigid, before.error_rigid, 1e-9);
  EXPECT_GT(after.error, before.error + 0.1);  // the centroid-only measure sees the rotation
  // Aligning a rotated copy recovers it exactly, and never reflects.
  EXPECT_NEAR((autodt::eval::rigid_align(rigidly_moved(truth), truth) - truth).cwiseAbs().maxCoeff(), 0, 1e-9);
  MatrixX3d mirrored = truth;
  mirrored.col(2) *= -1;
  EXPECT_GT((autodt::eval::rigid_align(mirrored, truth) - truth).rowwise().norm().mean(), 0.01);
}

TEST(EvalScore, IdenticalFoldersScoreZero) {
  TempDir tmp;
  fs::create_directories(tmp / "truth");
  fs::create_directories(tmp / "pred");
  for (int i = 0; i < 3; ++i) {
    auto m = autodt::test::icosphere(1);
    m.V.col(i) *= 2.0;
    autodt::test::write_fixture(tmp / "truth" / (std::to_string(i) + ".obj"), m);
    autodt::test::write_fixture(tmp / "pred" / (std::to_string(i) + ".obj"), m);
  }
  autodt::test::write_fixture(tmp / "pred" / "extra.obj", autodt::test::icosphere(1));
  auto r = run_cli("evaluate --pred '" + (tmp / "pred").string() + "' --truth '" + (tmp / "truth").string() + "' --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["shapes"], 3);
  EXPECT_EQ(j["mean_error"], 0.0);
  EXPECT_LT(j["mean_error_rigid"].get<double>(), 1e-12);
  ASSERT_EQ(j["per_shape"].size(), 3u);
  EXPECT_EQ(j["per_shape"][0]["name"], "0.obj");
  EXPECT_EQ(j["unmatched_predictions"][0], "extra.obj");
  auto text = run_cli("evaluate --pred '" + (tmp / "pred").string() + "' --truth '" + (tmp / "truth").string() + "'");
  EXPECT_EQ(text.exit_code, 0);
  EXPECT_NE(text.out.find("mean of 3"), std::string::npos) << text.out;
}

// A body and a small piece on it: moved with the body, the piece has about its neighbours' error;
// moved off alone, it drifts and its error is a multiple of theirs.
TEST(EvalScore, APartDriftingFromItsNeighboursShowsAgainstTheirError) {
  const autodt::Mesh body = autodt::test::icosphere(3), piece = autodt::test::icosphere(1);
  const Eigen::Index nb = body.V.rows(), np = piece.V.rows();
  autodt::Mesh both;
  both.V.resize(nb + np, 3);
  both.F.resize(body.F.rows() + piece.F.rows(), 3);
  both.V.topRows(nb) = body.V;
  both.V.bottomRows(np) = (piece.V * 0.25).rowwise() + Eigen::RowVector3d(1.24, 0, 0);
  both.F.topRows(body.F.rows()) = body.F;
  both.F.bottomRows(piece.F.rows()) = piece.F.array() + static_cast<int>(nb);
  const Eigen::VectorXi parts = autodt::mesh_parts(both.F, static_cast<int>(both.V.rows()));
  const auto neighbours = autodt::eval::part_neighbours(both.V, parts, autodt::eval::kPartNeighbours);
  ASSERT_EQ(neighbours.size(), 2u);
  ASSERT_EQ(neighbours[1].size(), static_cast<std::size_t>(autodt::eval::kPartNeighbours));
  for (const int v : neighbours[1]) EXPECT_GT(both.V(v, 0), 0.5) << v;  // the body's side under the piece

  auto drift_of_piece = [&](const autodt::Mesh& prediction) {
    TempDir tmp;
    fs::create_directories(tmp / "truth");
    fs::create_directories(tmp / "pred");
    autodt::test::write_fixture(tmp / "truth" / "0.obj", both);
    autodt::test::write_fixture(tmp / "pred" / "0.obj", prediction);
    const auto e = autodt::eval::evaluate_folders(tmp / "pred", tmp / "truth");
    EXPECT_EQ(e.part_neighbour_error_rigid.size(), 2u);
    return e.part_mean_error_rigid.at(1) / e.part_neighbour_error_rigid.at(1);
  };
  autodt::Mesh bent = both, off = both;  // bent: a smooth bump over the body where the piece sits
  for (Eigen::Index v = 0; v < bent.V.rows(); ++v)
    bent.V(v, 1) += 0.1 * std::exp(-(both.V.row(v) - Eigen::RowVector3d(1.24, 0, 0)).squaredNorm() / 4);
  off.V.bottomRows(np).rowwise() += Eigen::RowVector3d(0, 0.1, 0);
  EXPECT_LT(drift_of_piece(bent), 1.5);
  EXPECT_GT(drift_of_piece(off), 2.0);
  EXPECT_TRUE(autodt::eval::part_neighbours(body.V, Eigen::VectorXi::Zero(nb), 10).empty());
}

TEST(EvalScore, BadInput) {
  TempDir tmp;
  fs::create_directories(tmp / "truth");
  fs::create_directories(tmp / "pred");
  autodt::test::write_fixture(tmp / "truth" / "a.obj", autodt::test::icosphere(1));
  autodt::test::write_fixture(tmp / "truth" / "b.obj", autodt::test::icosphere(1));
  autodt::test::write_fixture(tmp / "pred" / "a.obj", autodt::test::icosphere(2));
  const std::string pred = " --pred '" + (tmp / "pred").string() + "'";
  const std::string truth = " --truth '" + (tmp / "truth").string() + "'";

  auto missing = run_cli("evaluate" + pred + truth);
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("prediction for b.obj missing"), std::string::npos) << missing.err;

  autodt::test::write_fixture(tmp / "pred" / "b.obj", autodt::test::icosphere(1));
  auto count = run_cli("evaluate" + pred + truth);
  EXPECT_EQ(count.exit_code, 1);
  EXPECT_NE(count.err.find("a.obj has 162 vertices"), std::string::npos) << count.err;

  EXPECT_EQ(run_cli("evaluate" + pred).exit_code, 2);
  auto nofolder = run_cli("evaluate --pred /nonexistent/p" + truth);
  EXPECT_EQ(nofolder.exit_code, 1);
  EXPECT_NE(nofolder.err.find("/nonexistent/p: no such folder"), std::string::npos) << nofolder.err;
  fs::create_directories(tmp / "empty");
  auto empty = run_cli("evaluate" + pred + " --truth '" + (tmp / "empty").string() + "'");
  EXPECT_EQ(empty.exit_code, 1);
  EXPECT_NE(empty.err.find("holds no mesh files"), std::string::npos) << empty.err;
  EXPECT_THROW(autodt::eval::shape_error(MatrixX3d::Zero(3, 3), MatrixX3d::Zero(4, 3)), autodt::Error);
  EXPECT_THROW(autodt::eval::unit_cube_scale(MatrixX3d::Ones(4, 3)), autodt::Error);
}

TEST(EvalScore, JitterOfKnownMotions) {
  const MatrixX3d rest = autodt::test::icosphere(1).V;
  const double diagonal = autodt::eval::bounding_box_diagonal(rest);
  EXPECT_NEAR(diagonal, (rest.colwise().maxCoeff() - rest.colwise().minCoeff()).norm(), 1e-15);
  std::vector<MatrixX3d> uniform, accelerating;
  for (int t = 0; t < 6; ++t) {
    uniform.push_back(rest.rowwise() + Eigen::RowVector3d(0.1 * t, -0.05 * t, 0));
    accelerating.push_back(rest.rowwise() + Eigen::RowVector3d(0, 0.01 * t * t, 0));
  }
  // A uniform motion has no second difference; x = 0.01 t^2 has 0.02 at every vertex and frame.
  EXPECT_LT(autodt::eval::sequence_jitter(uniform, diagonal), 1e-12);
  EXPECT_NEAR(autodt::eval::sequence_jitter(accelerating, diagonal), 0.02 / diagonal, 1e-12);
  EXPECT_NEAR(autodt::eval::sequence_jitter(accelerating, 2 * diagonal), 0.01 / diagonal, 1e-12);
  EXPECT_THROW(autodt::eval::sequence_jitter({rest, rest}, 1.0), autodt::Error);
  EXPECT_THROW(autodt::eval::sequence_jitter(uniform, 0.0), autodt::Error);
  EXPECT_THROW(autodt::eval::sequence_jitter({rest, rest, rest.topRows(5)}, 1.0), autodt::Error);
}

TEST(EvalScore, SequenceJitterThroughTheCli) {
  // A source animation of 12 frames (names 0..11: natural order puts 10 and 11 last) and a
  // "transfer" onto a mesh twice the size that shakes: every other frame pushed sideways.
  TempDir tmp;
  const auto small = autodt::test::icosphere(1), big_rest = autodt::test::icosphere(2);
  autodt::Mesh big = big_rest;
  big.V *= 2.0;
  for (const char* d : {"source", "pred", "truth"}) fs::create_directories(tmp / d);
  for (int t = 0; t < 12; ++t) {
    const std::string name = std::to_string(t) + ".obj";
    autodt::Mesh s = small, p = big, truth = big;
    s.V.rowwise() += Eigen::RowVector3d(0, 0.01 * t * t, 0);
    truth.V.rowwise() += Eigen::RowVector3d(0, 0.02 * t * t, 0);  // the source's motion at twice the size
    p.V = truth.V.rowwise() + Eigen::RowVector3d(t % 2 ? 0.05 : 0.0, 0, 0);
    autodt::test::write_fixture(tmp / "source" / name, s);
    autodt::test::write_fixture(tmp / "pred" / name, p);
    autodt::test::write_fixture(tmp / "truth" / name, truth);
  }
  autodt::test::write_fixture(tmp / "source_rest.obj", small);
  autodt::test::write_fixture(tmp / "target_rest.obj", big);
  const std::string sequence = " --sequence '" + (tmp / "source").string() + "' --source-rest '" +
                               (tmp / "source_rest.obj").string() + "' --target-rest '" + (tmp / "target_rest.obj").string() + "'";
  auto r = run_cli("evaluate --json --pred '" + (tmp / "pred").string() + "' --truth '" + (tmp / "truth").string() + "'" + sequence);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out)["jitter"];
  const double d_small = autodt::eval::bounding_box_diagonal(small.V), d_big = autodt::eval::bounding_box_diagonal(big.V);
  EXPECT_EQ(j["frames"], 12);
  EXPECT_NEAR(j["source"].get<double>(), 0.02 / d_small, 1e-6);
  EXPECT_NEAR(j["truth"].get<double>(), 0.04 / d_big, 1e-6);  // as smooth as the source: ratio about 1
  // The shake adds |0.05 - 2 * 0 + 0.05| or |0 - 0.1 + 0| = 0.1 sideways to the 0.04 upward.
  EXPECT_NEAR(j["prediction"].get<double>(), std::hypot(0.1, 0.04) / d_big, 1e-6);
  EXPECT_NEAR(j["ratio"].get<double>(), j["prediction"].get<double>() / j["source"].get<double>(), 1e-12);
  // Jitter alone (no truth); the text form.
  auto text = run_cli("evaluate --pred '" + (tmp / "pred").string() + "'" + sequence);
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_NE(text.out.find("jitter of 12 frames"), std::string::npos) << text.out;
  EXPECT_EQ(text.out.find("mean of"), std::string::npos) << text.out;

  // Bad input: a missing frame, too short a sequence, rests without a sequence, a wrong rest.
  fs::remove(tmp / "pred" / "7.obj");
  auto missing = run_cli("evaluate --pred '" + (tmp / "pred").string() + "'" + sequence);
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("prediction for frame 7.obj missing"), std::string::npos) << missing.err;
  fs::create_directories(tmp / "short");
  autodt::test::write_fixture(tmp / "short" / "0.obj", small);
  autodt::test::write_fixture(tmp / "short" / "1.obj", small);
  auto short_run = run_cli("evaluate --pred '" + (tmp / "truth").string() + "' --sequence '" + (tmp / "short").string() + "'");
  EXPECT_EQ(short_run.exit_code, 1);
  EXPECT_NE(short_run.err.find("at least 3 frames"), std::string::npos) << short_run.err;
  EXPECT_EQ(run_cli("evaluate --pred '" + (tmp / "truth").string() + "' --truth '" + (tmp / "truth").string() +
                    "' --source-rest '" + (tmp / "source_rest.obj").string() + "'").exit_code,
            2);
  auto wrong_rest = run_cli("evaluate --pred '" + (tmp / "truth").string() + "' --sequence '" + (tmp / "source").string() +
                            "' --source-rest '" + (tmp / "target_rest.obj").string() + "'");
  EXPECT_EQ(wrong_rest.exit_code, 1);
  EXPECT_NE(wrong_rest.err.find("the source rest has"), std::string::npos) << wrong_rest.err;
}
