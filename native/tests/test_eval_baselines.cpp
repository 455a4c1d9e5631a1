// The baselines: nearest-LFD retrieval, the PCA map, the rest pose; and their command's bad input.
#include <gtest/gtest.h>

#include <algorithm>

#include <nlohmann/json.hpp>

#include "autodt/acap/acap.h"
#include "autodt/core/error.h"
#include "autodt/eval/baselines.h"
#include "autodt/eval/evaluate.h"
#include "autodt/mesh/shape_set.h"
#include "autodt/synth/synthetic.h"
#include "test_data.h"

namespace fs = std::filesystem;
using autodt::test::run_cli;
using autodt::test::TempDir;

namespace {

// A small bars pair on disk: 8 training shapes per side, 3 test shapes.
fs::path bars(const TempDir& tmp) {
  autodt::synth::PairOptions o;
  o.seed = 11;
  o.train = 8;
  o.test = 3;
  autodt::synth::write_pair(autodt::synth::make_bars_pair(o), tmp / "bars");
  return tmp / "bars";
}

// The same mesh up to float32 rounding (OBJ files are read as float32).
bool same_mesh(const fs::path& a, const fs::path& b) {
  const auto ma = autodt::read_mesh(a), mb = autodt::read_mesh(b);
  return ma.F == mb.F && ma.V.rows() == mb.V.rows() && (ma.V - mb.V).cwiseAbs().maxCoeff() < 1e-6;
}

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

}  // namespace

TEST(EvalBaselines, NearestLfdReturnsATargetSetMember) {
  TempDir tmp;
  const fs::path data = bars(tmp);
  auto r = run_cli("baseline nearest-lfd --target " + q(data / "target_train") + " --input " + q(data / "source_test") +
                   " --output " + q(tmp / "out") + " --threads 2 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["shapes"].size(), 3u);
  for (const auto& s : j["shapes"]) {
    const std::string chosen = s["chosen"];
    EXPECT_TRUE(same_mesh(tmp / "out" / s["output"].get<std::string>(), data / "target_train" / chosen)) << chosen;
  }
  // Retrieving the target set's own shapes finds each one itself, at distance 0.
  auto self = run_cli("baseline nearest-lfd --target " + q(data / "target_train") + " --input " +
                      q(data / "target_train") + " --output " + q(tmp / "self") + " --json");
  ASSERT_EQ(self.exit_code, 0) << self.err;
  for (const auto& s : nlohmann::json::parse(self.out)["shapes"]) {
    EXPECT_EQ(s["chosen"], s["input"]);
    EXPECT_EQ(s["lfd"], 0);
  }
}

TEST(EvalBaselines, PcaWithAllComponentsReproducesASetShapeFromItsOwnWeights) {
  TempDir tmp;
  const fs::path data = bars(tmp);
  const auto set = autodt::load_shape_set(data / "target_train");
  const autodt::eval::PcaTransfer pca(set, set, 0, 2);
  EXPECT_EQ(pca.components(), set.size() - 1);
  // With the same set on both sides the weights are the target's own: the result is the target shape
  // as well as ACAP reconstruction can give it.
  const autodt::AcapExtractor extractor(set.shapes[0], set.F);
  const autodt::AcapReconstructor reconstructor(set.shapes[0], set.F);
  for (int i : {2, 5}) {
    const auto out = pca.transfer(set.shapes[i]);
    const auto direct = reconstructor.reconstruct(extractor.features(set.shapes[i]));
    EXPECT_LT((out - direct).cwiseAbs().maxCoeff(), 1e-6) << i;
    EXPECT_LT(autodt::eval::shape_error(out, set.shapes[i]).error_rigid, 0.01) << i;
  }
  // Fewer components lose detail.
  const autodt::eval::PcaTransfer two(set, set, 2, 2);
  EXPECT_EQ(two.components(), 2);
  EXPECT_GT(autodt::eval::shape_error(two.transfer(set.shapes[5]), set.shapes[5]).error_rigid,
            autodt::eval::shape_error(pca.transfer(set.shapes[5]), set.shapes[5]).error_rigid);
  // The standardised weights of the set have unit deviation along every direction.
  const auto& p = pca.target_pca();
  for (int c = 0; c < p.size(); ++c) EXPECT_NEAR(p.components.col(c).norm(), 1.0, 1e-9);
  EXPECT_THROW(pca.transfer(set.shapes[0].topRows(10)), autodt::Error);
}

TEST(EvalBaselines, CommandsWriteTargetConnectivityAndScore) {
  TempDir tmp;
  const fs::path data = bars(tmp);
  const std::string common = " --target " + q(data / "target_train") + " --input " + q(data / "source_test");
  ASSERT_EQ(run_cli("baseline pca --source " + q(data / "source_train") + common + " --output " + q(tmp / "pca") +
                    " --components 4").exit_code, 0);
  ASSERT_EQ(run_cli("baseline rest-pose" + common + " --output " + q(tmp / "rest")).exit_code, 0);
  const auto target = autodt::load_shape_set(data / "target_train");
  for (const char* method : {"pca", "rest"}) {
    const auto out = autodt::load_shape_set(tmp / method, autodt::ShapeSetOptions{1});
    EXPECT_EQ(out.F, target.F) << method;
    EXPECT_EQ(out.size(), 3) << method;
    const auto e = autodt::eval::evaluate_folders(tmp / method, data / "target_truth");
    EXPECT_GT(e.mean_error_rigid, 0.0) << method;
  }
  EXPECT_TRUE(same_mesh(tmp / "rest" / "001.obj", data / "target_train" / "000.obj"));
}

TEST(EvalBaselines, BadInput) {
  TempDir tmp;
  const fs::path data = bars(tmp);
  const std::string out = " --output " + q(tmp / "out");
  auto unknown = run_cli("baseline magic --target " + q(data / "target_train") + " --input " + q(data / "source_test") + out);
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.err.find("unknown baseline 'magic'"), std::string::npos) << unknown.err;
  EXPECT_EQ(run_cli("baseline pca --target " + q(data / "target_train") + " --input " + q(data / "source_test") + out)
                .exit_code, 2);  // no --source
  EXPECT_EQ(run_cli("baseline nearest-lfd --input " + q(data / "source_test") + out).exit_code, 2);
  EXPECT_EQ(run_cli("baseline nearest-lfd --components 3 --target " + q(data / "target_train") + " --input " +
                    q(data / "source_test") + out).exit_code, 2);
  // The pca input must have the source's connectivity: target shapes are not.
  auto wrong = run_cli("baseline pca --source " + q(data / "source_train") + " --target " + q(data / "target_train") +
                       " --input " + q(data / "target_truth") + out);
  EXPECT_EQ(wrong.exit_code, 1);
  EXPECT_NE(wrong.err.find("the input must have the source's connectivity"), std::string::npos) << wrong.err;
  auto missing = run_cli("baseline rest-pose --target /nonexistent/t --input " + q(data / "source_test") + out);
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("/nonexistent/t"), std::string::npos);
  EXPECT_FALSE(fs::exists(tmp / "out"));  // nothing half-written
  EXPECT_EQ(run_cli("baseline --help").exit_code, 0);
}

// Direct transfer as a baseline: one output per input with the target's connectivity, the fit in
// --json, and bad input refused with one line before anything is written.
TEST(EvalBaselines, DirectWritesTheTargetMeshAndRefusesBadInput) {
  TempDir tmp;
  const fs::path data = bars(tmp);
  const std::string sets = " --source " + q(data / "source_train") + " --target " + q(data / "target_train");
  const auto r = run_cli("baseline direct" + sets + " --input " + q(data / "source_test") + " --output " +
                         q(tmp / "out") + " --threads 1 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("\"fit\""), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"median_rank\""), std::string::npos) << r.out;
  const auto target = autodt::read_mesh(data / "target_train" / "000.obj");
  for (const char* name : {"000.obj", "001.obj", "002.obj"}) EXPECT_EQ(autodt::read_mesh(tmp / "out" / name).F, target.F);

  const auto no_source = run_cli("baseline direct --target " + q(data / "target_train") + " --input " +
                                 q(data / "source_test") + " --output " + q(tmp / "o1"));
  EXPECT_EQ(no_source.exit_code, 2) << no_source.err;
  EXPECT_FALSE(fs::exists(tmp / "o1"));
  // The input must have the source's connectivity: the target's shapes are refused, naming the input.
  const auto wrong = run_cli("baseline direct" + sets + " --input " + q(data / "target_train") + " --output " + q(tmp / "o2"));
  EXPECT_EQ(wrong.exit_code, 1);
  EXPECT_NE(wrong.err.find("the input must have the source's connectivity"), std::string::npos) << wrong.err;
  EXPECT_EQ(std::count(wrong.err.begin(), wrong.err.end(), '\n'), 1) << wrong.err;
  EXPECT_FALSE(fs::exists(tmp / "o2"));
  const auto components = run_cli("baseline direct" + sets + " --input " + q(data / "source_test") +
                                  " --output " + q(tmp / "o3") + " --components 2");
  EXPECT_EQ(components.exit_code, 2);
  // --align-rounds: a whole number 0..100, and only for direct.
  for (const char* rounds : {"-1", "101", "two"}) {
    const auto bad = run_cli("baseline direct" + sets + " --input " + q(data / "source_test") + " --output " +
                             q(tmp / "o4") + " --align-rounds " + rounds);
    EXPECT_EQ(bad.exit_code, 2) << rounds << ": " << bad.err;
    EXPECT_NE(bad.err.find("--align-rounds"), std::string::npos) << bad.err;
    EXPECT_FALSE(fs::exists(tmp / "o4"));
  }
  const auto pca_rounds = run_cli("baseline pca" + sets + " --input " + q(data / "source_test") + " --output " +
                                  q(tmp / "o5") + " --align-rounds 3");
  EXPECT_EQ(pca_rounds.exit_code, 2) << pca_rounds.err;
  EXPECT_NE(pca_rounds.err.find("only for the direct baseline"), std::string::npos) << pca_rounds.err;
  // Unaligned is another map: the same command with 0 rounds runs and writes every shape.
  const auto unaligned = run_cli("baseline direct" + sets + " --input " + q(data / "source_test") + " --output " +
                                 q(tmp / "o6") + " --align-rounds 0");
  EXPECT_EQ(unaligned.exit_code, 0) << unaligned.err;
  EXPECT_TRUE(fs::exists(tmp / "o6" / "000.obj"));
}
