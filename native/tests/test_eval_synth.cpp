// The synthetic pair generator: determinism, distinct characters, ground truth on the target's mesh.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "autodt/core/error.h"
#include "autodt/mesh/mesh_report.h"
#include "autodt/mesh/part_ties.h"
#include "autodt/mesh/shape_set.h"
#include "autodt/synth/synthetic.h"
#include "test_data.h"

namespace fs = std::filesystem;
using autodt::test::run_cli;
using autodt::test::TempDir;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

autodt::synth::PairOptions small(std::uint64_t seed) {
  autodt::synth::PairOptions o;
  o.seed = seed;
  o.train = 6;
  o.test = 4;
  return o;
}

void expect_closed_manifold(const autodt::Mesh& m) {
  const auto r = autodt::mesh_report(m.V, m.F);
  EXPECT_EQ(r.components, 1);
  EXPECT_EQ(r.boundary_edges, 0);
  EXPECT_EQ(r.nonmanifold_edges, 0);
  EXPECT_EQ(r.degenerate_faces, 0);
  double volume = 0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    volume += m.V.row(m.F(f, 0)).dot(m.V.row(m.F(f, 1)).cross(m.V.row(m.F(f, 2))));
  EXPECT_GT(volume, 0) << "faces must face outwards";
}

}  // namespace

TEST(EvalSynth, BarsCharactersDifferAndAreClosed) {
  const auto pair = autodt::synth::make_bars_pair(small(3));
  EXPECT_NE(pair.source.rest.V.rows(), pair.target.rest.V.rows());
  EXPECT_NE(pair.source.rest.F.rows(), pair.target.rest.F.rows());
  EXPECT_GE(pair.source.rest.V.rows(), 300);
  EXPECT_LE(pair.source.rest.V.rows(), 2000);
  EXPECT_GE(pair.target.rest.V.rows(), 300);
  EXPECT_LE(pair.target.rest.V.rows(), 2000);
  expect_closed_manifold(pair.source.rest);
  expect_closed_manifold(pair.target.rest);
  EXPECT_EQ(pair.source.skeleton.size(), pair.target.skeleton.size());
  for (const auto* c : {&pair.source, &pair.target})
    for (Eigen::Index v = 0; v < c->weights.rows(); ++v) {
      ASSERT_NEAR(c->weights.row(v).sum(), 1.0, 1e-12);
      ASSERT_GE(c->weights.row(v).minCoeff(), 0.0);
    }
}

TEST(EvalSynth, RestPoseIsTheRestMeshAndPosesBend) {
  const auto pair = autodt::synth::make_bars_pair(small(3));
  EXPECT_EQ(pair.source_train[0].label, "rest");
  EXPECT_LT((autodt::synth::pose_character(pair.source, pair.source_train[0]) - pair.source.rest.V)
                .cwiseAbs().maxCoeff(), 1e-12);
  const auto bent = autodt::synth::pose_character(pair.source, pair.test[0]);
  EXPECT_GT((bent - pair.source.rest.V).rowwise().norm().maxCoeff(), 0.1);
  expect_closed_manifold(autodt::Mesh{bent, pair.source.rest.F});
  autodt::synth::Pose wrong;
  wrong.rotations.resize(2);
  EXPECT_THROW(autodt::synth::pose_character(pair.source, wrong), autodt::Error);
}

TEST(EvalSynth, TrainingPosesAreIndependentPerSide) {
  const auto pair = autodt::synth::make_bars_pair(small(5));
  ASSERT_EQ(pair.source_train.size(), 6u);
  ASSERT_EQ(pair.target_train.size(), 6u);
  ASSERT_EQ(pair.test.size(), 4u);
  // Shape 0 is the rest pose of both sides; no other target training pose equals any source pose.
  for (std::size_t i = 1; i < pair.target_train.size(); ++i)
    for (const auto& s : pair.source_train) EXPECT_NE(pair.target_train[i].rotations, s.rotations);
  for (const auto& t : pair.test)
    for (std::size_t i = 1; i < pair.source_train.size(); ++i) EXPECT_NE(t.rotations, pair.source_train[i].rotations);
}

TEST(EvalSynth, WrittenPairIsDeterministicAndTruthHasTargetConnectivity) {
  TempDir tmp;
  autodt::synth::write_pair(autodt::synth::make_bars_pair(small(7)), tmp / "a");
  autodt::synth::write_pair(autodt::synth::make_bars_pair(small(7)), tmp / "b");
  autodt::synth::write_pair(autodt::synth::make_bars_pair(small(8)), tmp / "c");
  for (const char* folder : {"source_train", "target_train", "source_test", "target_truth"})
    for (const auto& entry : fs::directory_iterator(tmp / "a" / folder)) {
      const auto name = entry.path().filename();
      EXPECT_EQ(slurp(entry.path()), slurp(tmp / "b" / folder / name)) << folder << "/" << name;
    }
  EXPECT_EQ(slurp(tmp / "a" / "synthetic.json"), slurp(tmp / "b" / "synthetic.json"));
  EXPECT_NE(slurp(tmp / "a" / "target_truth" / "001.obj"), slurp(tmp / "c" / "target_truth" / "001.obj"));

  const auto target = autodt::load_shape_set(tmp / "a" / "target_train");
  const auto truth = autodt::load_shape_set(tmp / "a" / "target_truth");
  const auto source_test = autodt::load_shape_set(tmp / "a" / "source_test");
  const auto source = autodt::load_shape_set(tmp / "a" / "source_train");
  EXPECT_EQ(truth.F, target.F);
  EXPECT_EQ(source_test.F, source.F);
  EXPECT_NE(source.vertex_count(), target.vertex_count());
  EXPECT_EQ(truth.names, source_test.names);

  const auto j = nlohmann::json::parse(slurp(tmp / "a" / "synthetic.json"));
  EXPECT_EQ(j["version"], autodt::synth::kGeneratorVersion);
  EXPECT_EQ(j["seed"], 7);
  EXPECT_EQ(j["pair"], "bars");
  EXPECT_EQ(j["poses"]["test"].size(), 4u);
  EXPECT_EQ(j["poses"]["source_train"][0]["label"], "rest");
  EXPECT_FALSE(fs::exists(tmp / "a" / "source_walk")) << "the bars have no walk cycle";
}

TEST(EvalSynth, GenerateCommandAndBadInput) {
  TempDir tmp;
  const std::string out = (tmp / "bars").string();
  auto ok = run_cli("generate bars --output '" + out + "' --train 3 --test 2 --seed 4 --json");
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_EQ(nlohmann::json::parse(ok.out)["test"], 2);
  EXPECT_EQ(autodt::load_shape_set(tmp / "bars" / "source_train").size(), 3);
  // Regenerating over an earlier output replaces it whole.
  ASSERT_EQ(run_cli("generate bars --output '" + out + "' --train 2 --test 1").exit_code, 0);
  EXPECT_EQ(autodt::load_shape_set(tmp / "bars" / "source_train").size(), 2);

  auto unknown = run_cli("generate horses --output '" + out + "'");
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.err.find("unknown pair 'horses'"), std::string::npos) << unknown.err;
  EXPECT_EQ(run_cli("generate bars").exit_code, 2);
  EXPECT_EQ(run_cli("generate bars --output '" + out + "' --train 1").exit_code, 2);
  EXPECT_EQ(run_cli("generate bars --output '" + out + "' --seed x").exit_code, 2);

  // An unrelated non-empty folder is never replaced.
  fs::create_directories(tmp / "mine");
  std::ofstream(tmp / "mine" / "keep.txt") << "precious";
  auto refused = run_cli("generate bars --output '" + (tmp / "mine").string() + "'");
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_NE(refused.err.find("refusing to replace"), std::string::npos) << refused.err;
  EXPECT_EQ(slurp(tmp / "mine" / "keep.txt"), "precious");
  EXPECT_EQ(run_cli("generate --help").exit_code, 0);
}

TEST(EvalSynth, QuadrupedsAreSingleClosedSurfacesOfDifferentSizes) {
  const auto pair = autodt::synth::make_quadrupeds_pair(small(2));
  for (const auto* c : {&pair.source, &pair.target}) {
    SCOPED_TRACE(c->name);
    EXPECT_GE(c->rest.V.rows(), 3000);
    EXPECT_LE(c->rest.V.rows(), 10000);
    expect_closed_manifold(c->rest);
    EXPECT_EQ(c->skeleton.size(), 13);
    for (Eigen::Index v = 0; v < c->weights.rows(); ++v) ASSERT_NEAR(c->weights.row(v).sum(), 1.0, 1e-12);
    // Every bone moves some vertices, and feet (lowest vertices) follow their lower leg bone most.
    for (int b = 0; b < 13; ++b) EXPECT_GT(c->weights.col(b).maxCoeff(), 0.5) << c->skeleton.names[b];
    Eigen::Index lowest;
    c->rest.V.col(1).minCoeff(&lowest);
    Eigen::Index bone;
    c->weights.row(lowest).maxCoeff(&bone);
    EXPECT_NE(c->skeleton.names[bone].find("lower"), std::string::npos);
  }
  EXPECT_NE(pair.source.rest.V.rows(), pair.target.rest.V.rows());
  // The slender one stands taller on longer legs.
  EXPECT_GT(pair.source.rest.V.col(1).maxCoeff(), pair.target.rest.V.col(1).maxCoeff());
  for (std::size_t i = 1; i < pair.target_train.size(); ++i)
    for (const auto& s : pair.source_train) EXPECT_NE(pair.target_train[i].rotations, s.rotations);
  // A posed shape is still one closed surface, and the same seed gives the same shapes.
  const auto posed = autodt::synth::pose_character(pair.target, pair.test[1]);
  expect_closed_manifold(autodt::Mesh{posed, pair.target.rest.F});
  const auto again = autodt::synth::make_quadrupeds_pair(small(2));
  EXPECT_EQ(again.target.rest.F, pair.target.rest.F);
  EXPECT_EQ(autodt::synth::pose_character(again.target, again.test[1]), posed);
  EXPECT_TRUE(pair.test[0].label == "walk" || pair.test[0].label == "gallop");
  EXPECT_EQ(pair.test[0].params.count("phase"), 1u);
}

TEST(EvalSynth, PartsPairIsTheQuadrupedsInEightTiedPieces) {
  const auto pair = autodt::synth::make_parts_pair(small(2));
  const auto plain = autodt::synth::make_quadrupeds_pair(small(2));
  for (const auto* c : {&pair.source, &pair.target}) {
    SCOPED_TRACE(c->name);
    const auto r = autodt::mesh_report(c->rest.V, c->rest.F);
    EXPECT_EQ(r.components, 8);
    EXPECT_EQ(r.boundary_edges, 0);
    EXPECT_EQ(r.nonmanifold_edges, 0);
    EXPECT_EQ(r.degenerate_faces, 0);
    for (Eigen::Index v = 0; v < c->weights.rows(); ++v) ASSERT_NEAR(c->weights.row(v).sum(), 1.0, 1e-12);
    // Every piece touches the body or another piece within the default reach.
    const auto ties = autodt::part_ties(c->rest.V, c->rest.F);
    EXPECT_EQ(ties.parts, 8);
    EXPECT_TRUE(ties.all_within_reach()) << autodt::describe_parts(ties);
  }
  // The body is the quadrupeds' own mesh, first, and moves as theirs does.
  const Eigen::Index body = plain.source.rest.V.rows();
  EXPECT_EQ(pair.source.rest.V.topRows(body), plain.source.rest.V);
  EXPECT_EQ(autodt::synth::pose_character(pair.source, pair.test[1]).topRows(body),
            autodt::synth::pose_character(plain.source, pair.test[1]));
}

TEST(EvalSynth, BuildsAreClosedCharactersOfVeryDifferentBuildOnOnePoseSpace) {
  auto options = small(2);
  options.walk = 6;
  const auto pair = autodt::synth::make_builds_pair(options);
  EXPECT_EQ(pair.name, "builds");
  // The bone each vertex follows most.
  auto dominant = [](const autodt::synth::Character& c, Eigen::Index v) {
    Eigen::Index bone;
    c.weights.row(v).maxCoeff(&bone);
    return c.skeleton.names[bone];
  };
  for (const auto* c : {&pair.source, &pair.target}) {
    SCOPED_TRACE(c->name);
    EXPECT_GE(c->rest.V.rows(), 3000);
    EXPECT_LE(c->rest.V.rows(), 10000);
    expect_closed_manifold(c->rest);
    ASSERT_EQ(c->skeleton.size(), 13);
    for (Eigen::Index v = 0; v < c->weights.rows(); ++v) ASSERT_NEAR(c->weights.row(v).sum(), 1.0, 1e-12);
    for (int b = 0; b < 13; ++b) EXPECT_GT(c->weights.col(b).maxCoeff(), 0.5) << c->skeleton.names[b];
  }
  EXPECT_EQ(pair.source.skeleton.names, pair.target.skeleton.names);
  // The lanky one stands on legs about twice as long and carries its head higher; the heavy one is
  // about twice as wide in the body.
  const int leg = 5;  // front_left_upper: its head is the top of the leg
  EXPECT_EQ(pair.source.skeleton.names[leg], "front_left_upper");
  EXPECT_GT(pair.source.skeleton.head[leg].y(), 1.8 * pair.target.skeleton.head[leg].y());
  EXPECT_GT(pair.source.rest.V.col(1).maxCoeff(), 1.5 * pair.target.rest.V.col(1).maxCoeff());
  auto body_width = [&](const autodt::synth::Character& c) {
    double w = 0;
    for (Eigen::Index v = 0; v < c.rest.V.rows(); ++v)
      if (dominant(c, v).rfind("spine", 0) == 0) w = std::max(w, std::abs(c.rest.V(v, 2)));
    return w;
  };
  EXPECT_GT(body_width(pair.target), 1.8 * body_width(pair.source));
  // The heavy one's head carries a trunk that hangs below its shoulder; the lanky one's head is
  // carried high on its neck.
  const double heavy_spine = pair.target.skeleton.head[0].y(), lanky_spine = pair.source.skeleton.head[0].y();
  double heavy_head_low = 1e9, lanky_head_low = 1e9;
  for (Eigen::Index v = 0; v < pair.target.rest.V.rows(); ++v)
    if (dominant(pair.target, v) == "head") heavy_head_low = std::min(heavy_head_low, pair.target.rest.V(v, 1));
  for (Eigen::Index v = 0; v < pair.source.rest.V.rows(); ++v)
    if (dominant(pair.source, v) == "head") lanky_head_low = std::min(lanky_head_low, pair.source.rest.V(v, 1));
  EXPECT_LT(heavy_head_low, 0.5 * heavy_spine);
  EXPECT_GT(lanky_head_low, 1.3 * lanky_spine);
  // Poses drawn independently per side from the gait space.
  for (std::size_t i = 1; i < pair.target_train.size(); ++i) {
    EXPECT_TRUE(pair.target_train[i].label == "walk" || pair.target_train[i].label == "gallop");
    for (const auto& s : pair.source_train) EXPECT_NE(pair.target_train[i].rotations, s.rotations);
  }
  // Deterministic for a seed.
  const auto again = autodt::synth::make_builds_pair(options);
  EXPECT_EQ(again.target.rest.F, pair.target.rest.F);
  EXPECT_EQ(autodt::synth::pose_character(again.target, again.test[1]),
            autodt::synth::pose_character(pair.target, pair.test[1]));
  EXPECT_NE(autodt::synth::make_builds_pair(small(3)).test[1].rotations, pair.test[1].rotations);

  // Written: the truth is the target posed with the source test pose's joint angles, and the walk
  // cycle is on both characters.
  TempDir tmp;
  autodt::synth::write_pair(pair, tmp / "builds");
  const auto truth = autodt::load_shape_set(tmp / "builds" / "target_truth");
  const auto source_test = autodt::load_shape_set(tmp / "builds" / "source_test");
  ASSERT_EQ(truth.size(), 4);
  for (int k = 0; k < truth.size(); ++k) {
    EXPECT_LT((truth.shapes[k] - autodt::synth::pose_character(pair.target, pair.test[k])).cwiseAbs().maxCoeff(), 1e-5);
    EXPECT_LT((source_test.shapes[k] - autodt::synth::pose_character(pair.source, pair.test[k])).cwiseAbs().maxCoeff(),
              1e-5);
  }
  expect_closed_manifold(autodt::Mesh{truth.shapes[1], truth.F});
  const auto j = nlohmann::json::parse(slurp(tmp / "builds" / "synthetic.json"));
  EXPECT_EQ(j["version"], autodt::synth::kGeneratorVersion);
  EXPECT_EQ(j["pair"], "builds");
  ASSERT_EQ(j["poses"]["test"].size(), 4u);
  for (int b = 0; b < 13; ++b)
    for (int axis = 0; axis < 3; ++axis)
      EXPECT_EQ(j["poses"]["test"][2]["rotations"][b][axis].get<double>(), pair.test[2].rotations[b][axis]);
  EXPECT_EQ(autodt::load_shape_set(tmp / "builds" / "source_walk").size(), 6);
  EXPECT_EQ(autodt::load_shape_set(tmp / "builds" / "target_walk_truth").size(), 6);
  EXPECT_EQ(j["poses"]["walk"].size(), 6u);
}

TEST(EvalSynth, WalkCycleIsSmoothAndEvenlyPhased) {
  auto options = small(4);
  options.walk = 24;
  const auto pair = autodt::synth::make_quadrupeds_pair(options);
  ASSERT_EQ(pair.walk.size(), 24u);
  double largest_step = 0, largest_random_step = 0;
  for (std::size_t k = 0; k < pair.walk.size(); ++k) {
    const auto& pose = pair.walk[k];
    EXPECT_EQ(pose.label, "walk");
    EXPECT_DOUBLE_EQ(pose.params.at("phase"), static_cast<double>(k) / 24);
    EXPECT_EQ(pose.params.at("amplitude"), pair.walk[0].params.at("amplitude"));
    // Consecutive frames, the last wrapping round to the first: one cycle.
    const auto& next = pair.walk[(k + 1) % pair.walk.size()];
    for (int b = 0; b < 13; ++b) largest_step = std::max(largest_step, (next.rotations[b] - pose.rotations[b]).norm());
  }
  for (std::size_t k = 0; k + 1 < pair.test.size(); ++k)
    for (int b = 0; b < 13; ++b)
      largest_random_step = std::max(largest_random_step, (pair.test[k + 1].rotations[b] - pair.test[k].rotations[b]).norm());
  EXPECT_LT(largest_step, 0.15);
  EXPECT_GT(largest_random_step, 2 * largest_step);
  options.walk = 0;
  EXPECT_TRUE(autodt::synth::make_quadrupeds_pair(options).walk.empty());
  options.walk = -1;
  EXPECT_THROW(autodt::synth::make_pair("quadrupeds", options), autodt::UsageError);
}

TEST(EvalSynth, DensityScalesTheMeshesAndKeepsThePoses) {
  auto dense = small(3);
  dense.density = 3;
  const auto base = autodt::synth::make_quadrupeds_pair(small(3));
  const auto fine = autodt::synth::make_quadrupeds_pair(dense);
  for (const auto& [a, b] : {std::pair{&base.source, &fine.source}, std::pair{&base.target, &fine.target}}) {
    SCOPED_TRACE(a->name);
    const double ratio = static_cast<double>(b->rest.V.rows()) / a->rest.V.rows();
    EXPECT_GT(ratio, 2.5);
    EXPECT_LT(ratio, 3.5);
    expect_closed_manifold(b->rest);
    // The same body, sampled more finely.
    EXPECT_NEAR(b->rest.V.col(1).maxCoeff(), a->rest.V.col(1).maxCoeff(), 0.01);
  }
  ASSERT_EQ(fine.test.size(), base.test.size());
  for (std::size_t i = 0; i < base.test.size(); ++i) EXPECT_EQ(fine.test[i].rotations, base.test[i].rotations);
  const auto bars = autodt::synth::make_bars_pair(small(3));
  auto bars_options = small(3);
  bars_options.density = 4;
  const auto dense_bars = autodt::synth::make_bars_pair(bars_options);
  EXPECT_NEAR(static_cast<double>(dense_bars.source.rest.V.rows()) / bars.source.rest.V.rows(), 4.0, 0.3);
  expect_closed_manifold(dense_bars.target.rest);
  EXPECT_EQ(dense_bars.source_train[2].rotations, bars.source_train[2].rotations);
  bars_options.density = 0.01;
  EXPECT_THROW(autodt::synth::make_pair("bars", bars_options), autodt::UsageError);
  TempDir tmp;
  auto bad = run_cli("generate bars --output '" + (tmp / "b").string() + "' --density 500");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("density"), std::string::npos) << bad.err;
  EXPECT_EQ(run_cli("generate bars --output '" + (tmp / "b").string() + "' --density many").exit_code, 2);
}
