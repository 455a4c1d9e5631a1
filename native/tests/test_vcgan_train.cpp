// Training and transfer end to end on the synthetic "bars" pair (tiny preset): quality against the
// rest-pose baseline, determinism, save/load, cancellation and resume, and the errors a user meets.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <thread>

#include "autodt/core/error.h"
#include "autodt/eval/evaluate.h"
#include "autodt/io/npy.h"
#include "autodt/mesh/part_ties.h"
#include "autodt/mesh/rigid_parts.h"
#include "autodt/mesh/shape_set.h"
#include "autodt/synth/synthetic.h"
#include "autodt/vcgan/model.h"
#include "autodt/vcgan/train.h"
#include "test_data.h"
#include "vcgan/choice.h"
#include "vcgan/training_lock.h"

namespace fs = std::filesystem;

namespace autodt {
namespace {

struct Bars {
  test::TempDir dir;
  ShapeSet source, target, test_source, truth;
  Bars() {
    synth::PairOptions o;
    o.seed = 3;
    o.train = 30;
    o.test = 8;
    synth::write_pair(synth::make_bars_pair(o), dir / "bars");
    source = load_shape_set(dir / "bars" / "source_train");
    target = load_shape_set(dir / "bars" / "target_train");
    test_source = load_shape_set(dir / "bars" / "source_test");
    truth = load_shape_set(dir / "bars" / "target_truth");
  }
};

TrainOptions tiny() {
  TrainOptions o;
  o.config = preset_config(Preset::tiny);
  o.seed = 7;
  o.threads = 1;
  return o;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class VcganTrain : public ::testing::Test {
protected:
  static void SetUpTestSuite() {
    bars_ = new Bars;
    model_ = new test::TempDir;
    result_ = new TrainResult(train_model(bars_->source, bars_->target, *model_ / "m", tiny()));
  }
  static void TearDownTestSuite() {
    delete result_;
    delete model_;
    delete bars_;
  }
  static fs::path model() { return *model_ / "m"; }
  static Bars* bars_;
  static test::TempDir* model_;
  static TrainResult* result_;
};
Bars* VcganTrain::bars_ = nullptr;
test::TempDir* VcganTrain::model_ = nullptr;
TrainResult* VcganTrain::result_ = nullptr;

TEST_F(VcganTrain, ManifestRecordsEverythingAndLoadingTwiceGivesIdenticalTransfers) {
  ASSERT_EQ(result_->stages_run,
            (std::vector<std::string>{"vae_source", "vae_target", "simnet", "cyclegan", "choice"}));
  const std::string manifest = slurp(model() / "manifest.json");
  for (const char* key : {"format_version", "feature_lo", "feature_hi", "vae.kl_weight", "gan.cycle_weight",
                          "val_rel_error", "seconds", "fingerprint", "transfer_method", "direct_median_rank", "direct_top1",
                          "direct_fits", "validation_pairs", "candidate_errors", "candidate_agreement",
                          "choice_by_agreement", "retrieval.npy", "target_rigid.npy", "rigid_parts", "parts.rigid_bend"}) {
    EXPECT_NE(manifest.find(key), std::string::npos) << key;
  }
  // The bars fit direct transfer, so the anchors' correspondence (match.anchors) had its term.
  EXPECT_NE(manifest.find("\"match_direct\": true"), std::string::npos) << manifest;
  const TransferModel a = TransferModel::load(model());
  // A copy of the folder elsewhere is the same model.
  test::TempDir copy;
  fs::copy(model(), copy / "m", fs::copy_options::recursive);
  const TransferModel b = TransferModel::load(copy / "m");
  const auto ta = a.transfer(bars_->test_source.shapes), tb = b.transfer(bars_->test_source.shapes);
  const auto ta2 = a.transfer(bars_->test_source.shapes);
  for (size_t k = 0; k < ta.size(); ++k) {
    EXPECT_TRUE(ta[k] == tb[k]) << k;
    EXPECT_TRUE(ta[k] == ta2[k]) << k;
  }
}

// The answer a transfer must beat: doing nothing (the target's rest shape for every input), scored
// like the transfers, after the least-squares rigid alignment (the paper's Table 4 protocol); through
// the networks, directly, by retrieval, corrected by the examples and blended. The choice measured
// all but the examples on the 30 shapes' held-out pairs (a share of 0.15: 5 pairs) and transfer uses
// what it chose, bit for bit.
TEST_F(VcganTrain, TransferBeatsTheRestPoseBaselineAndUsesTheCandidateTheChoiceChose) {
  const TransferModel m = TransferModel::load(model());
  // On the bars the direct fit holds (the tube and the bar lie along one axis and bend alike).
  EXPECT_TRUE(m.info().direct_fits);
  EXPECT_GE(m.info().direct_median_rank, 0);
  EXPECT_LT(m.info().direct_median_rank, 0.1 * bars_->target.size());
  EXPECT_EQ(m.info().validation_pairs, 5);
  EXPECT_EQ(result_->validation_pairs, 5);
  // Retrieval draws on the 25 source shapes fitted on, never on the held-out ones.
  EXPECT_EQ(read_npy(model() / "retrieval.npy").shape.front(), 25u);
  const auto& candidates = m.info().candidate_errors;
  const auto& agreement = m.info().candidate_agreement;
  ASSERT_EQ(candidates.size(), 4u);  // direct, retrieval, vcgan and the blend
  ASSERT_EQ(agreement.size(), 4u);
  EXPECT_EQ(result_->choice_by_agreement, m.info().choice_by_agreement);
  EXPECT_EQ(result_->candidate_agreement, agreement);
  EXPECT_EQ(result_->choice_refines, m.info().choice_refines);
  std::string best_agreement;
  for (const auto& [name, error] : candidates) {
    EXPECT_GT(error, 0) << name;
    EXPECT_GT(agreement.at(name), 0) << name;
    // The blend is not judged by the agreement (it refines direct transfer).
    if (name != "blend" && (best_agreement.empty() || agreement.at(name) < agreement.at(best_agreement)))
      best_agreement = name;
  }
  // The best agreement wins alone, or the least error among the agreements chance cannot tell from
  // it, which include the best's own; the blend only in direct transfer's place, by less error.
  const std::string chosen_name = transfer_method_name(m.info().transfer_method);
  if (!m.info().choice_refines.empty()) {
    EXPECT_EQ(chosen_name, "blend");
    EXPECT_EQ(m.info().choice_refines, "direct");
    EXPECT_LT(candidates.at("blend"), candidates.at("direct"));
    EXPECT_FALSE(m.info().choice_by_agreement);
  } else if (m.info().choice_by_agreement) {
    EXPECT_TRUE(chosen_name == best_agreement || chosen_name == "direct") << chosen_name;
  } else {
    EXPECT_NE(chosen_name, "blend");
    EXPECT_LE(candidates.at(chosen_name), candidates.at(best_agreement));
  }
  EXPECT_EQ(result_->transfer_method, chosen_name);
  double rest = 0;
  for (size_t k = 0; k < bars_->truth.shapes.size(); ++k)
    rest += eval::shape_error(bars_->target.shapes[0], bars_->truth.shapes[k]).error_rigid / bars_->truth.shapes.size();
  std::map<std::string, double> errors;
  for (const auto method : {TransferMethod::vcgan, TransferMethod::direct, TransferMethod::retrieval,
                            TransferMethod::examples, TransferMethod::blend}) {
    TransferOptions o;
    o.method = method;
    const auto out = m.transfer(bars_->test_source.shapes, o);
    ASSERT_EQ(out.size(), bars_->truth.shapes.size());
    double& transfer = errors[transfer_method_name(method)];
    for (size_t k = 0; k < out.size(); ++k)
      transfer += eval::shape_error(out[k], bars_->truth.shapes[k]).error_rigid / out.size();
    EXPECT_LT(transfer, 0.5 * rest) << transfer_method_name(method) << ": rigid mean error " << transfer
                                    << ", rest-pose baseline " << rest;
  }
  // Retrieval only makes poses of the target set; the other two make new ones.
  EXPECT_LT(errors["direct"], errors["retrieval"]);
  // The chosen method, bit for bit.
  const auto chosen = m.transfer(bars_->test_source.shapes);
  TransferOptions same;
  same.method = m.info().transfer_method;
  EXPECT_TRUE(chosen.front() == m.transfer(bars_->test_source.shapes, same).front());
}

// Partners that are the poses (the truth of test shapes) are trusted: the least error among the
// candidates whose agreement chance cannot tell from the best's wins. Partners that are not (the
// target's rest shape for every pose, as the nearest pose of a set that holds no bend would be) agree
// with their sources far less than direct transfer's results do: the agreement alone judges, and a
// candidate that answers near the partner does not win by it.
TEST_F(VcganTrain, TheAgreementJudgesWhereThePartnersAreNotThePoses) {
  const TransferModel m = TransferModel::load(model());
  const std::vector<vcgan::ChoiceCandidate> candidates = {{"direct", TransferMethod::direct, "", false},
                                                          {"retrieval", TransferMethod::retrieval, "", true},
                                                          {"vcgan", TransferMethod::vcgan, "", true}};
  int steps = 0;
  const auto count = [&](int done, int total) {
    EXPECT_LE(done, total);
    steps = done;
  };
  const auto sources = bars_->test_source.shapes;
  const vcgan::TransferChoice poses = vcgan::choose_transfer(m, sources, bars_->truth.shapes, candidates, 1, count, nullptr);
  EXPECT_TRUE(poses.partners_judge);
  EXPECT_EQ(steps, 3 * 2 * 8 + 2 * 8 + 2);
  ASSERT_EQ(poses.candidates.size(), 3u);
  ASSERT_FALSE(poses.tied.empty());
  EXPECT_NE(std::find(poses.tied.begin(), poses.tied.end(), poses.chosen), poses.tied.end());
  // Where direct transfer (fitted to no partner) ties with a fitted candidate it is preferred;
  // otherwise the least error among the tied wins.
  const bool direct_tied = std::find(poses.tied.begin(), poses.tied.end(), "direct") != poses.tied.end();
  EXPECT_EQ(poses.unfitted_preferred, direct_tied && poses.tied.size() > 1);
  if (poses.unfitted_preferred) EXPECT_EQ(poses.chosen, "direct");
  else
    for (const auto& name : poses.tied) EXPECT_LE(poses.candidates.at(poses.chosen).error, poses.candidates.at(name).error) << name;
  std::string best_agreement = "direct";
  for (const auto& [name, score] : poses.candidates)
    if (score.agreement < poses.candidates.at(best_agreement).agreement) best_agreement = name;
  EXPECT_NE(std::find(poses.tied.begin(), poses.tied.end(), best_agreement), poses.tied.end());

  const std::vector<MatrixX3d> rest(sources.size(), bars_->target.shapes[0]);
  const vcgan::TransferChoice no_poses = vcgan::choose_transfer(m, sources, rest, candidates, 1, count, nullptr);
  EXPECT_FALSE(no_poses.partners_judge);
  EXPECT_TRUE(no_poses.tied.empty());
  EXPECT_EQ(no_poses.chosen, "direct");
  for (const auto& [name, score] : no_poses.candidates)
    EXPECT_LE(no_poses.candidates.at("direct").agreement, score.agreement) << name;
  EXPECT_LT(no_poses.candidates.at("direct").agreement, 1 / 1.5);
  EXPECT_THROW(vcgan::choose_transfer(m, {}, {}, candidates, 1, count, nullptr), UsageError);
  EXPECT_THROW(vcgan::choose_transfer(m, sources, bars_->truth.shapes, {}, 1, count, nullptr), UsageError);
  const std::vector<vcgan::ChoiceCandidate> refinement_first = {{"blend", TransferMethod::blend, "direct", true},
                                                                {"direct", TransferMethod::direct, "", false}};
  EXPECT_THROW(vcgan::choose_transfer(m, sources, rest, refinement_first, 1, count, nullptr), UsageError);
  CancelToken cancelled;
  cancelled.cancel();
  EXPECT_THROW(vcgan::choose_transfer(m, sources, bars_->truth.shapes, candidates, 1, count, &cancelled), Cancelled);
}

// A refinement (the blend refines direct transfer) is not judged by the agreement: it takes its
// base's place only where the base is chosen, the partners are trusted and its error is lower by more
// than chance. A refinement that is its base itself never is.
TEST_F(VcganTrain, ARefinementReplacesItsBaseOnlyByLessErrorThanChanceGives) {
  const TransferModel m = TransferModel::load(model());
  const auto sources = bars_->test_source.shapes;
  const auto ignore = [](int, int) {};
  const std::vector<vcgan::ChoiceCandidate> candidates = {{"direct", TransferMethod::direct, "", false},
                                                          {"vcgan", TransferMethod::vcgan, "", true},
                                                          {"blend", TransferMethod::blend, "direct", true},
                                                          {"direct again", TransferMethod::direct, "direct", false}};
  const vcgan::TransferChoice poses = vcgan::choose_transfer(m, sources, bars_->truth.shapes, candidates, 1, ignore, nullptr);
  ASSERT_EQ(poses.candidates.size(), 4u);
  EXPECT_EQ(poses.candidates.at("direct again").error, poses.candidates.at("direct").error);
  EXPECT_NE(poses.chosen, "direct again");
  for (const auto& name : poses.tied) EXPECT_TRUE(name == "direct" || name == "vcgan") << name;
  if (poses.refined.empty()) {
    EXPECT_NE(poses.chosen, "blend");
  } else {
    EXPECT_EQ(poses.refined, "direct");
    EXPECT_EQ(poses.chosen, "blend");
    EXPECT_LT(poses.candidates.at("blend").error, poses.candidates.at("direct").error);
  }
  // Partners that are not the poses: the agreement alone judges, and no refinement is weighed.
  const std::vector<MatrixX3d> rest(sources.size(), bars_->target.shapes[0]);
  const vcgan::TransferChoice no_poses = vcgan::choose_transfer(m, sources, rest, candidates, 1, ignore, nullptr);
  EXPECT_FALSE(no_poses.partners_judge);
  EXPECT_EQ(no_poses.chosen, "direct");
  EXPECT_TRUE(no_poses.refined.empty());
  const std::vector<vcgan::ChoiceCandidate> refines_nothing = {{"direct", TransferMethod::direct, "", false},
                                                               {"blend", TransferMethod::blend, "vcgan", true}};
  EXPECT_THROW(vcgan::choose_transfer(m, sources, rest, refines_nothing, 1, ignore, nullptr), UsageError);
}

TEST_F(VcganTrain, CancelledRunKeepsFinishedStagesAndResumeGivesTheSameModel) {
  test::TempDir dir;
  CancelToken token;
  const ProgressCallback cancel_at_simnet = [&](const ProgressEvent& e) {
    if (e.stage == "simnet") token.cancel();
  };
  EXPECT_THROW(train_model(bars_->source, bars_->target, dir / "m", tiny(), cancel_at_simnet, &token), Cancelled);
  const ModelInfo info = read_model_info(dir / "m");
  EXPECT_EQ(info.finished_stages, (std::vector<std::string>{"vae_source", "vae_target"}));
  EXPECT_TRUE(fs::exists(dir / "m" / "vae_target.pt"));
  try {
    TransferModel::load(dir / "m");
    ADD_FAILURE() << "loaded a model without its CycleGAN";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cyclegan"), std::string::npos) << e.what();
  }
  // Without --resume the folder is refused; with it training continues after the VAEs.
  EXPECT_THROW(train_model(bars_->source, bars_->target, dir / "m", tiny()), UsageError);
  const TrainResult r = train_model(bars_->source, bars_->target, dir / "m", tiny(), {}, nullptr, true);
  EXPECT_EQ(r.stages_run, (std::vector<std::string>{"simnet", "cyclegan", "choice"}));
  // Same seed and threads: the same model as the uninterrupted run, bit for bit.
  const auto a = TransferModel::load(model()).transfer(bars_->test_source.shapes);
  const auto b = TransferModel::load(dir / "m").transfer(bars_->test_source.shapes);
  for (size_t k = 0; k < a.size(); ++k) EXPECT_TRUE(a[k] == b[k]) << k;
  // Resuming with other options is refused.
  TrainOptions other = tiny();
  other.config.gan.iterations = 5;
  EXPECT_THROW(train_model(bars_->source, bars_->target, dir / "m", other, {}, nullptr, true), UsageError);
}

// direct.networks 0: where direct transfer fits, as on the bars, training stops after preparing the
// sets and the choice weighs direct transfer and retrieval alone; the model transfers directly as the
// fully trained one does, refuses what needs the networks naming the way to add them, and --resume
// with direct.networks 1 adds them and makes the choice again with them.
TEST_F(VcganTrain, APairThatFitsDirectTransferTrainsWithoutTheNetworksAndResumeAddsThem) {
  test::TempDir dir;
  TrainOptions without = tiny();
  without.config.direct.networks = false;
  const TrainResult r = train_model(bars_->source, bars_->target, dir / "m", without);
  EXPECT_TRUE(r.networks_left_out);
  EXPECT_EQ(r.stages_run, (std::vector<std::string>{"choice"}));
  EXPECT_EQ(read_model_info(dir / "m").finished_stages, (std::vector<std::string>{"choice"}));
  EXPECT_FALSE(fs::exists(dir / "m" / "vae_source.pt"));
  const TransferModel m = TransferModel::load(dir / "m");
  EXPECT_TRUE(m.info().direct_fits);
  EXPECT_FALSE(m.info().has_networks);
  EXPECT_EQ(m.info().candidate_errors.size(), 2u);
  EXPECT_EQ(m.info().candidate_errors.count("vcgan"), 0u);
  // The same held-out pairs as the full training, so the same figures for the same candidates.
  const ModelInfo full_info = read_model_info(model());
  EXPECT_EQ(m.info().candidate_errors.at("direct"), full_info.candidate_errors.at("direct"));
  EXPECT_EQ(m.info().candidate_errors.at("retrieval"), full_info.candidate_errors.at("retrieval"));
  TransferOptions direct;
  direct.method = TransferMethod::direct;
  const auto ours = m.transfer(bars_->test_source.shapes, direct);
  const auto full = TransferModel::load(model()).transfer(bars_->test_source.shapes, direct);
  ASSERT_EQ(ours.size(), full.size());
  for (size_t k = 0; k < ours.size(); ++k) EXPECT_TRUE(ours[k] == full[k]) << k;
  TransferOptions vcgan, blend;
  vcgan.method = TransferMethod::vcgan;
  blend.method = TransferMethod::blend;
  for (const auto& attempt : {std::function<void()>([&] { m.transfer(bars_->test_source.shapes, vcgan); }),
                              std::function<void()>([&] { m.transfer(bars_->test_source.shapes, blend); }),
                              std::function<void()>([&] { m.autoencode(bars_->truth.shapes, ModelSide::target); })}) {
    try {
      attempt();
      ADD_FAILURE() << "used the networks of a model trained without them";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("--resume --set direct.networks=1"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find((dir / "m").string()), std::string::npos) << e.what();
    }
  }
  for (const char* method : {"vcgan", "blend"}) {
    const auto cli = test::run_cli(std::string("transfer --method ") + method + " --model '" + (dir / "m").string() +
                                   "' --input '" + (bars_->dir / "bars" / "source_test").string() + "' --output '" +
                                   (dir / "o").string() + "'");
    EXPECT_EQ(cli.exit_code, 1) << method << ": " << cli.err;
    EXPECT_EQ(std::count(cli.err.begin(), cli.err.end(), '\n'), 1) << method << ": " << cli.err;
    EXPECT_NE(cli.err.find("has no networks"), std::string::npos) << method << ": " << cli.err;
    EXPECT_FALSE(fs::exists(dir / "o"));
  }
  // The resume that adds the networks trains beside the model (issue 25): the model transfers as before
  // while it runs and after it is cancelled, and a resume without the networks leaves it so.
  const auto chosen = m.transfer(bars_->test_source.shapes);
  const auto transfers_as_before = [&](const char* when) {
    for (const TransferOptions& options : {TransferOptions{}, direct}) {
      const auto now = TransferModel::load(dir / "m").transfer(bars_->test_source.shapes, options);
      const auto& before = options.method == TransferMethod::direct ? ours : chosen;
      for (size_t k = 0; k < now.size(); ++k) EXPECT_TRUE(now[k] == before[k]) << when << ", frame " << k;
    }
  };
  CancelToken cancel;
  int checked = 0;
  const auto check_then_cancel = [&](const ProgressEvent& e) {
    if (e.stage != "vae_target" || checked++ > 0) return;  // vae_source has finished
    transfers_as_before("during the resume");
    cancel.cancel();
  };
  EXPECT_THROW(train_model(bars_->source, bars_->target, dir / "m", tiny(), check_then_cancel, &cancel, true), Cancelled);
  EXPECT_EQ(checked, 1);
  EXPECT_EQ(read_model_info(dir / "m").finished_stages, (std::vector<std::string>{"choice"}));
  transfers_as_before("after the cancelled resume");
  const TrainResult unchanged = train_model(bars_->source, bars_->target, dir / "m", without, {}, nullptr, true);
  EXPECT_TRUE(unchanged.stages_run.empty());
  EXPECT_TRUE(unchanged.networks_left_out);
  transfers_as_before("after a resume without the networks");
  EXPECT_TRUE(fs::exists(dir / "m" / "resume.partial" / "vae_source.pt"));
  // Resumed with the networks: the unfinished resume continues, the choice is made again with them, and
  // the model is the one trained with them at once.
  const TrainResult added = train_model(bars_->source, bars_->target, dir / "m", tiny(), {}, nullptr, true);
  EXPECT_FALSE(added.networks_left_out);
  EXPECT_EQ(added.stages_run, (std::vector<std::string>{"vae_target", "simnet", "cyclegan", "choice"}));
  EXPECT_EQ(read_model_info(dir / "m").candidate_errors, full_info.candidate_errors);
  EXPECT_EQ(read_model_info(dir / "m").finished_stages,
            (std::vector<std::string>{"vae_source", "vae_target", "simnet", "cyclegan", "choice"}));
  EXPECT_FALSE(fs::exists(dir / "m" / "resume.partial"));
  const auto a = TransferModel::load(model()).transfer(bars_->test_source.shapes, vcgan);
  const auto b = TransferModel::load(dir / "m").transfer(bars_->test_source.shapes, vcgan);
  for (size_t k = 0; k < a.size(); ++k) EXPECT_TRUE(a[k] == b[k]) << k;
}

// One training at a time per model folder and per process (issue 25), each refusal one line: a
// folder another process trains (its lock file names the holder), a train called from another's
// progress callback, a second training from another thread (torch's global random generator would
// mix the two trainings' draws, giving models neither gives alone), and of two trainings started at
// once into one new folder, the loser (it said "cannot resume" though no --resume was given).
TEST_F(VcganTrain, ASecondTrainingOfTheFolderOrTheProcessIsRefusedInOneLine) {
  test::TempDir dir;
  const auto message_of = [](const std::function<void()>& f) -> std::string {
    try {
      f();
    } catch (const Cancelled&) {
      return "cancelled";
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  CancelToken cancel;
  std::string nested, threaded;
  const auto second_trainings = [&](const ProgressEvent&) {
    if (cancel.cancelled()) return;
    nested = message_of([&] { train_model(bars_->source, bars_->target, dir / "nested", tiny()); });
    std::thread other([&] { threaded = message_of([&] { train_model(bars_->source, bars_->target, dir / "other", tiny()); }); });
    other.join();
    cancel.cancel();
  };
  EXPECT_EQ(message_of([&] { train_model(bars_->source, bars_->target, dir / "first", tiny(), second_trainings, &cancel); }),
            "cancelled");
  EXPECT_NE(nested.find("cannot train into " + (dir / "nested").string() + " from within the training into " +
                        (dir / "first").string() + " (a train called from its progress callback)"),
            std::string::npos)
      << nested;
  EXPECT_NE(threaded.find("cannot train into " + (dir / "other").string() + ": this process trains into " +
                          (dir / "first").string() + " since "),
            std::string::npos)
      << threaded;
  for (const char* name : {"first", "nested", "other", ".first.lock", ".nested.lock", ".other.lock"})
    EXPECT_FALSE(fs::exists(dir / name)) << name;
  // The slot is free again once the training returned.
  EXPECT_EQ(message_of([&] {
              CancelToken cancelled;
              cancelled.cancel();
              train_model(bars_->source, bars_->target, dir / "after", tiny(), {}, &cancelled);
            }),
            "cancelled");

  // Held by another process, as a training holds it.
  const int fd = ::open((dir / ".held.lock").c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX), 0);
  const std::string holder = "pid 4242 on host elsewhere since 2026-01-01 00:00:00 UTC\n";
  ASSERT_EQ(::write(fd, holder.data(), holder.size()), static_cast<ssize_t>(holder.size()));
  const std::string sets = "--source '" + (bars_->dir / "bars" / "source_train").string() + "' --target '" +
                           (bars_->dir / "bars" / "target_train").string() + "' --preset tiny --threads 1 --seed 7";
  const auto held = test::run_cli("train " + sets + " --model '" + (dir / "held").string() + "'");
  ::close(fd);
  EXPECT_EQ(held.exit_code, 1) << held.err;
  EXPECT_EQ(held.err, "autodt train: model folder " + (dir / "held").string() +
                          " is being trained by another process (pid 4242 on host elsewhere since 2026-01-01 00:00:00 "
                          "UTC; lock " + (dir / ".held.lock").string() +
                          "): wait for it to finish, or train into another folder\n");
  EXPECT_FALSE(fs::exists(dir / "held"));

  // Two trainings started at once into one new folder: one trains it, the other is refused.
  test::TempDir logs;
  const std::string train = "'" + test::cli_path() + "' train " + sets + " --model '" + (dir / "race").string() + "'";
  const auto run = [&](const std::string& k) {
    return "(" + train + " >/dev/null 2>'" + (logs / ("err" + k)).string() + "'; echo $? >'" + (logs / ("code" + k)).string() + "')";
  };
  ASSERT_EQ(std::system((run("1") + " & " + run("2") + "; wait").c_str()), 0);
  const std::string codes = slurp(logs / "code1") + slurp(logs / "code2");
  EXPECT_TRUE(codes == "0\n1\n" || codes == "1\n0\n") << codes;
  // Under load the loser may report reading its sets ("[reading] 24/30") before it reaches the lock.
  std::string loser;
  std::istringstream loser_lines(slurp(logs / (codes == "0\n1\n" ? "err2" : "err1")));
  for (std::string line; std::getline(loser_lines, line);)
    if (line.rfind("[reading] ", 0) != 0) loser += line + "\n";
  EXPECT_EQ(loser.rfind("autodt train: model folder " + (dir / "race").string() + " is being trained by another process (pid ", 0),
            0u)
      << loser;
  EXPECT_EQ(std::count(loser.begin(), loser.end(), '\n'), 1) << loser;
  EXPECT_NO_THROW(TransferModel::load(dir / "race"));
  EXPECT_FALSE(fs::exists(dir / ".race.lock"));
}

// Starts `autodt train ARGS --json` (stdout to logs/out, stderr to logs/err), polls every 25 ms for
// at most 20 s until the shell condition `until` holds, sends the training `signal` and waits for it;
// returns its exit status.
int train_signalled(const std::string& args, const fs::path& logs, const std::string& until, const char* signal) {
  const fs::path script = logs / "run.sh";
  std::ofstream(script) << "'" << test::cli_path() << "' train " << args << " --json >'" << (logs / "out").string()
                        << "' 2>'" << (logs / "err").string() << "' &\npid=$!\ni=0\nwhile [ $i -lt 800 ] && ! " << until
                        << "; do sleep 0.025; i=$((i + 1)); done\nkill -" << signal << " $pid\nwait $pid\n";
  // The shell's own stderr (its "Killed" of the job) is not the training's.
  const int status = std::system(("sh '" + script.string() + "' 2>/dev/null").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// A training's lock file goes when it ends, SIGTERM included (the CLI's handler); kill -9 leaves it,
// unheld, and the next training or anything that opens the model removes it, never while a live
// training holds it (issue 25).
TEST_F(VcganTrain, ALockFileAKilledTrainingLeftIsRemovedOnceNoTrainingHoldsIt) {
  test::TempDir dir, logs;
  const std::string sets = "--source '" + (bars_->dir / "bars" / "source_train").string() + "' --target '" +
                           (bars_->dir / "bars" / "target_train").string() + "' --preset tiny --threads 1 --seed 7";
  const auto lock_of = [&](const std::string& name) { return dir / ("." + name + ".lock"); };
  const auto killed = [&](const std::string& name, const char* signal) {
    return train_signalled(sets + " --model '" + (dir / name).string() + "'", logs.path(),
                           "[ -e '" + lock_of(name).string() + "' ]", signal);
  };
  EXPECT_EQ(killed("term", "TERM"), 128 + SIGTERM);
  EXPECT_FALSE(fs::exists(lock_of("term")));
  EXPECT_EQ(killed("k9", "KILL"), 128 + SIGKILL);
  ASSERT_TRUE(fs::exists(lock_of("k9")));

  // Held (here by this process, as a live training holds it), it stays.
  const int fd = ::open(lock_of("k9").c_str(), O_RDONLY);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX), 0);
  EXPECT_FALSE(vcgan::remove_stale_training_lock(dir / "k9"));
  EXPECT_THROW(read_model_info(dir / "k9"), Error);
  EXPECT_TRUE(fs::exists(lock_of("k9")));
  ::close(fd);
  // Unheld, opening the folder removes it, whether or not a model is there yet.
  EXPECT_THROW(read_model_info(dir / "k9"), Error);
  EXPECT_FALSE(fs::exists(lock_of("k9")));
  EXPECT_FALSE(vcgan::remove_stale_training_lock(dir / "k9"));

  fs::copy(model(), dir / "m", fs::copy_options::recursive);
  std::ofstream(lock_of("m")) << "pid 4242 on host elsewhere since 2026-01-01 00:00:00 UTC\n";
  EXPECT_NO_THROW(TransferModel::load(dir / "m"));
  EXPECT_FALSE(fs::exists(lock_of("m")));

  // The next training takes a stale lock and removes it when it ends.
  std::ofstream(lock_of("again")) << "pid 4242 on host elsewhere since 2026-01-01 00:00:00 UTC\n";
  CancelToken cancelled;
  cancelled.cancel();
  EXPECT_THROW(train_model(bars_->source, bars_->target, dir / "again", tiny(), {}, &cancelled), Cancelled);
  EXPECT_FALSE(fs::exists(lock_of("again")));
}

// Ctrl-C says what was kept: nothing before the folder was made (it said "the stages finished before
// are saved in DIR" of a folder that did not exist), the finished stages after (issue 25).
TEST_F(VcganTrain, ACancelSaysWhichStagesItKeptOrThatNothingWasSaved) {
  test::TempDir dir, logs;
  const std::string sets = "--source '" + (bars_->dir / "bars" / "source_train").string() + "' --target '" +
                           (bars_->dir / "bars" / "target_train").string() + "' --preset tiny --threads 1 --seed 7";
  const fs::path out = logs / "out", err = logs / "err";
  // The first line is the preparation's first message: the folder is made once both sets are prepared.
  EXPECT_EQ(train_signalled(sets + " --model '" + (dir / "early").string() + "'", logs.path(), "[ -s '" + out.string() + "' ]", "INT"), 1);
  EXPECT_EQ(slurp(err), "autodt train: cancelled before any stage finished: nothing was saved (" + (dir / "early").string() +
                            " was not created)\n");
  EXPECT_FALSE(fs::exists(dir / "early"));
  EXPECT_EQ(train_signalled(sets + " --model '" + (dir / "later").string() + "'", logs.path(),
                            "grep -q '\"stage\":\"vae_target\"' '" + out.string() + "'", "INT"),
            1);
  EXPECT_EQ(slurp(err), "autodt train: cancelled; the stages finished are saved in " + (dir / "later").string() +
                            " (vae_source; continue with --resume)\n");
}

TEST_F(VcganTrain, UnknownFormatVersionIsAClearError) {
  test::TempDir dir;
  fs::copy(model(), dir / "m", fs::copy_options::recursive);
  std::string manifest = slurp(dir / "m" / "manifest.json");
  const std::string key = "\"format_version\": ";
  const auto at = manifest.find(key);
  ASSERT_NE(at, std::string::npos);
  manifest.replace(at, key.size() + 1, key + "99");
  std::ofstream(dir / "m" / "manifest.json") << manifest;
  try {
    TransferModel::load(dir / "m");
    ADD_FAILURE() << "loaded a model of format version 99";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("format version 99"), std::string::npos) << e.what();
  }
}

// A model of format 4 (before the aligned surface map: no direct_map.npy, no direct.align_rounds, no
// direct.networks)
// still loads and transfers directly, its map made unaligned as it was trained; one of format 5 with
// its map file removed is refused, naming the file.
TEST_F(VcganTrain, AModelOfFormat4TransfersDirectlyWithoutAMapFile) {
  test::TempDir dir;
  fs::copy(model(), dir / "m", fs::copy_options::recursive);
  fs::remove(dir / "m" / "direct_map.npy");
  TransferOptions direct;
  direct.method = TransferMethod::direct;
  try {
    TransferModel::load(dir / "m");
    ADD_FAILURE() << "loaded a format 13 model without direct_map.npy";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "m" / "direct_map.npy").string()), std::string::npos) << e.what();
  }
  std::string manifest = slurp(dir / "m" / "manifest.json");
  for (const std::string& remove : {std::string("\"direct.align_rounds\": 12,"), std::string("\"direct.networks\": 1,"),
                                    std::string("\"match.direct\": 1,"), std::string("\"direct_map.npy\": \"")}) {
    const auto at = manifest.find(remove);
    ASSERT_NE(at, std::string::npos) << remove;
    // The checksum entry is the key, its 8 hex digits, the closing quote and a comma (or newline).
    manifest.erase(at, remove.size() + (remove.back() == '"' ? 10 : 0));
  }
  const std::string version = "\"format_version\": 13";
  ASSERT_NE(manifest.find(version), std::string::npos);
  manifest.replace(manifest.find(version), version.size(), "\"format_version\": 4");
  // Format 4 knew only these two methods (and no choice stage).
  const std::string method = "\"transfer_method\": \"";
  const auto m_at = manifest.find(method);
  ASSERT_NE(m_at, std::string::npos);
  manifest.replace(m_at + method.size(), manifest.find('"', m_at + method.size()) - m_at - method.size(), "direct");
  const std::string choice = ",\n    \"choice\"";
  ASSERT_NE(manifest.find(choice), std::string::npos);
  manifest.erase(manifest.find(choice), choice.size());
  std::ofstream(dir / "m" / "manifest.json") << manifest;
  const TransferModel old = TransferModel::load(dir / "m");
  const auto out = old.transfer(bars_->test_source.shapes, direct);
  ASSERT_EQ(out.size(), bars_->test_source.shapes.size());
  for (const auto& shape : out) EXPECT_TRUE(shape.allFinite());
  // Retrieval came with format 8: asked of an older model, one line saying what is missing.
  TransferOptions retrieval;
  retrieval.method = TransferMethod::retrieval;
  try {
    old.transfer(bars_->test_source.shapes, retrieval);
    ADD_FAILURE() << "retrieved with a model of format 4";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("has no retrieval table"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find((dir / "m").string()), std::string::npos) << e.what();
  }
  const auto cli = test::run_cli("transfer --method retrieval --model '" + (dir / "m").string() + "' --input '" +
                                 (bars_->dir / "bars" / "source_test").string() + "' --output '" + (dir / "o").string() + "'");
  EXPECT_EQ(cli.exit_code, 1) << cli.err;
  EXPECT_EQ(std::count(cli.err.begin(), cli.err.end(), '\n'), 1) << cli.err;
  EXPECT_FALSE(fs::exists(dir / "o"));
}

// Bytes flipped inside a weight file were accepted before (the transfers moved by 0.02-0.29): the
// manifest's CRC-32 of every file finds them, and edits too.
TEST_F(VcganTrain, DamagedOrEditedModelFilesAreRefusedNamingTheFile) {
  for (const std::string file : {"G.pt", "vae_source.pt", "target_rest.obj", "direct_map.npy", "retrieval.npy"}) {
    test::TempDir dir;
    fs::copy(model(), dir / "m", fs::copy_options::recursive);
    std::string bytes = slurp(dir / "m" / file);
    for (std::size_t k = 0; k < 64; ++k) bytes[bytes.size() / 2 + k] ^= 0x5a;
    std::ofstream(dir / "m" / file, std::ios::binary) << bytes;
    try {
      TransferModel::load(dir / "m");
      ADD_FAILURE() << "loaded a model with a damaged " << file;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find((dir / "m" / file).string()), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("damaged"), std::string::npos) << e.what();
    }
  }
  // A manifest whose values are impossible is damaged, named, not a torch trace.
  test::TempDir dir;
  fs::copy(model(), dir / "m", fs::copy_options::recursive);
  std::string manifest = slurp(dir / "m" / "manifest.json");
  const std::string key = "\"vertices\": ";
  const auto at = manifest.find(key);
  ASSERT_NE(at, std::string::npos);
  manifest.insert(at + key.size(), "-");
  std::ofstream(dir / "m" / "manifest.json") << manifest;
  const auto r = test::run_cli("transfer --model '" + (dir / "m").string() + "' --input '" +
                               (bars_->dir / "bars" / "source_test").string() + "' --output '" + (dir / "o").string() + "'");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("manifest.json is damaged"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  // A whole-number field holding a number no integer can hold (found by fuzz_manifest: converting it
  // was undefined behaviour) is damage too.
  for (const std::string field : {"\"seed\": ", "\"threads\": ", "\"shapes\": "}) {
    fs::remove_all(dir / "m");
    fs::copy(model(), dir / "m", fs::copy_options::recursive);
    std::string text = slurp(dir / "m" / "manifest.json");
    const auto where = text.find(field);
    ASSERT_NE(where, std::string::npos) << field;
    text.insert(where + field.size(), "8e+32, \"was\": ");
    std::ofstream(dir / "m" / "manifest.json") << text;
    try {
      TransferModel::load(dir / "m");
      ADD_FAILURE() << "loaded a manifest with " << field << "8e+32";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("manifest.json is damaged"), std::string::npos) << e.what();
    }
  }
  // A hyperparameter out of its range, read back by transfer and by --resume (a torch trace before).
  fs::remove_all(dir / "m");
  fs::copy(model(), dir / "m", fs::copy_options::recursive);
  manifest = slurp(dir / "m" / "manifest.json");
  const std::string latent = "\"latent\": ";
  const auto l = manifest.find(latent);
  ASSERT_NE(l, std::string::npos);
  manifest.insert(l + latent.size(), "-");
  std::ofstream(dir / "m" / "manifest.json") << manifest;
  const auto t = test::run_cli("transfer --model '" + (dir / "m").string() + "' --input '" +
                               (bars_->dir / "bars" / "source_test").string() + "' --output '" + (dir / "o").string() + "'");
  EXPECT_EQ(t.exit_code, 1) << t.err;
  EXPECT_NE(t.err.find("latent"), std::string::npos) << t.err;
  EXPECT_EQ(std::count(t.err.begin(), t.err.end(), '\n'), 1) << t.err;
  try {
    train_model(bars_->source, bars_->target, dir / "m", tiny(), {}, nullptr, true);
    ADD_FAILURE() << "resumed a model whose manifest has latent < 0";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("latent"), std::string::npos) << e.what();
  }
}

// Faults in training (issue 13, item 3): a damaged stage is trained again on --resume, with the
// stages after it; what an interrupted run left is removed; the model ends bit-identical to the
// uninterrupted one. (kill -9 in each stage, a full disk in each stage and a damaged file of every
// stage: scripts/faults.sh.)
int temporaries_in(const fs::path& folder) {
  int n = 0;
  for (const auto& e : fs::recursive_directory_iterator(folder))
    if (e.path().filename().string().find(".tmp-") != std::string::npos) ++n;
  return n;
}

TEST_F(VcganTrain, ResumeTrainsADamagedStageAgainAndRemovesStaleTemporaries) {
  test::TempDir dir;
  fs::copy(model(), dir / "m", fs::copy_options::recursive);
  std::string bytes = slurp(dir / "m" / "simnet.pt");
  for (std::size_t k = 0; k < 64; ++k) bytes[bytes.size() / 2 + k] ^= 0x5a;
  std::ofstream(dir / "m" / "simnet.pt", std::ios::binary) << bytes;
  std::ofstream(dir / "m" / "G.pt.tmp-99999-0") << "left by a killed run";
  std::vector<std::string> messages;
  const ProgressCallback log = [&](const ProgressEvent& e) {
    if (!e.message.empty()) messages.push_back(e.message);
  };
  const TrainResult r = train_model(bars_->source, bars_->target, dir / "m", tiny(), log, nullptr, true);
  EXPECT_EQ(r.stages_run, (std::vector<std::string>{"simnet", "cyclegan", "choice"}));
  EXPECT_EQ(temporaries_in(dir / "m"), 0);
  bool named = false;
  for (const auto& m : messages) named = named || m.find("simnet.pt is missing or damaged") != std::string::npos;
  EXPECT_TRUE(named);
  const auto a = TransferModel::load(model()).transfer(bars_->test_source.shapes);
  const auto b = TransferModel::load(dir / "m").transfer(bars_->test_source.shapes);
  for (size_t k = 0; k < a.size(); ++k) EXPECT_TRUE(a[k] == b[k]) << k;
  // Resuming with another thread count would make a model neither run gives: refused.
  TrainOptions other = tiny();
  other.threads = 2;
  try {
    train_model(bars_->source, bars_->target, dir / "m", other, {}, nullptr, true);
    ADD_FAILURE() << "resumed with other threads";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("--threads 1"), std::string::npos) << e.what();
  }
}

TEST_F(VcganTrain, AFullDiskIsAnErrorNamingTheFileAndLeavesNothingHalfWritten) {
  // From the start: no model folder is left (an empty one was before).
  test::TempDir dir;
  {
    test::FileSizeLimit limit(1000);
    try {
      train_model(bars_->source, bars_->target, dir / "m", tiny());
      ADD_FAILURE() << "trained onto a full disk";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("rest.obj"), std::string::npos) << e.what();
    }
  }
  EXPECT_FALSE(fs::exists(dir / "m"));
  EXPECT_EQ(temporaries_in(dir.path()), 0);
  // While saving the first VAE (room for the rest meshes, the retrieval table and the manifest, not
  // for its weights):
  // libtorch's writer aborted the process before and left *.pt.tmp-* files.
  const auto size = [&](const char* name) { return fs::file_size(model() / name); };
  const unsigned long room =
      std::max({size("source_rest.obj"), size("target_rest.obj"), size("retrieval.npy"), size("manifest.json")}) + 1;
  if (room >= size("vae_source.pt")) GTEST_SKIP() << "the tiny VAE's weights are smaller than the rest files";
  {
    test::FileSizeLimit limit(room);
    try {
      train_model(bars_->source, bars_->target, dir / "m", tiny());
      ADD_FAILURE() << "trained onto a full disk";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("vae_source.pt"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(temporaries_in(dir.path()), 0);
  EXPECT_TRUE(read_model_info(dir / "m").finished_stages.empty());
  const TrainResult r = train_model(bars_->source, bars_->target, dir / "m", tiny(), {}, nullptr, true);
  EXPECT_EQ(r.stages_run.size(), 5u);
  const auto a = TransferModel::load(model()).transfer(bars_->test_source.shapes);
  const auto b = TransferModel::load(dir / "m").transfer(bars_->test_source.shapes);
  for (size_t k = 0; k < a.size(); ++k) EXPECT_TRUE(a[k] == b[k]) << k;
}

TEST_F(VcganTrain, WrongConnectivityInputIsAClearError) {
  const TransferModel m = TransferModel::load(model());
  EXPECT_THROW(m.transfer({bars_->target.shapes[0]}), Error);
  // The CLI names the file and exits 1, writing nothing.
  test::TempDir out;
  const auto r = test::run_cli("transfer --model '" + model().string() + "' --input '" +
                               (bars_->dir / "bars" / "target_train").string() + "' --output '" + (out / "o").string() + "'");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("connectivity"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out / "o"));
  // The source's vertices with the faces around vertex 0 left out: another part structure (2 parts).
  const ShapeSet& source = bars_->source;
  MatrixX3i F(source.F.rows(), 3);
  Eigen::Index kept = 0;
  for (Eigen::Index f = 0; f < source.F.rows(); ++f)
    if ((source.F.row(f).array() != 0).all()) F.row(kept++) = source.F.row(f);
  F.conservativeResize(kept, 3);
  fs::create_directories(out / "split");
  test::write_fixture(out / "split" / "0.obj", Mesh{source.shapes[0], F});
  const auto split = test::run_cli("transfer --model '" + model().string() + "' --input '" + (out / "split").string() +
                                   "' --output '" + (out / "o").string() + "'");
  EXPECT_EQ(split.exit_code, 1) << split.err;
  EXPECT_NE(split.err.find("is made of 2 parts (pieces joined by faces), but the model's source mesh of 1"), std::string::npos)
      << split.err;
  EXPECT_FALSE(fs::exists(out / "o"));
}

// The generated parts pair, small (6 training shapes a side, 3 test poses): written into `dir`.
void write_small_parts_pair(const fs::path& dir) {
  synth::PairOptions o;
  o.seed = 2;
  o.train = 6;
  o.test = 3;
  o.walk = 0;
  o.density = 0.3;
  synth::write_pair(synth::make_parts_pair(o), dir);
}

// A character of several parts (the generated parts pair, small): training records the target's rigid
// pieces (the hooves never bend) in the model, and every transfer puts each back as its rest moved
// rigidly, leaving the other parts as the reconstruction made them; TransferOptions::rigid_parts
// false leaves the pieces bent as reconstructed.
TEST(VcganParts, TransferPutsTheRigidPiecesBackAsRigidBodies) {
  test::TempDir dir;
  write_small_parts_pair(dir / "parts");
  TrainOptions options = tiny();
  set_parameter(options.config, "direct.networks", 0.0);
  train_model(load_shape_set(dir / "parts" / "source_train"), load_shape_set(dir / "parts" / "target_train"), dir / "m", options);
  const TransferModel m = TransferModel::load(dir / "m");
  EXPECT_NE(slurp(dir / "m" / "manifest.json").find("\"target_rigid.npy\""), std::string::npos);
  const PartTies ties = part_ties(m.target_rest(), m.target_faces());
  const std::vector<int> rigid = read_rigid_parts(dir / "m" / "target_rigid.npy", ties.parts);
  ASSERT_GE(rigid.size(), 4u);  // the hooves at least
  ASSERT_LT(rigid.size(), 8u);  // never the body
  const ModelInfo info = read_model_info(dir / "m");
  EXPECT_EQ(info.target_parts, 8);
  EXPECT_EQ(info.target_ties, ties.edges.rows());
  EXPECT_EQ(info.target_rigid_parts, static_cast<int>(rigid.size()));
  TransferOptions direct;
  direct.method = TransferMethod::direct;
  const ShapeSet input = load_shape_set(dir / "parts" / "source_test");
  const auto carried = m.transfer(input.shapes, direct);
  direct.rigid_parts = false;
  const auto as_reconstructed = m.transfer(input.shapes, direct);
  double bent = 0;
  for (int p = 0; p < ties.parts; ++p) {
    std::vector<int> rows;
    for (Eigen::Index i = 0; i < ties.part.size(); ++i)
      if (ties.part(i) == p) rows.push_back(static_cast<int>(i));
    const bool is_rigid = std::binary_search(rigid.begin(), rigid.end(), p);
    for (size_t k = 0; k < carried.size(); ++k) {
      if (is_rigid) {
        EXPECT_LT(part_bend(m.target_rest(), {carried[k]}, rows), 1e-9) << "part " << p;
        bent = std::max(bent, part_bend(m.target_rest(), {as_reconstructed[k]}, rows));
      } else {
        for (int i : rows) ASSERT_TRUE(carried[k].row(i) == as_reconstructed[k].row(i)) << "part " << p;
      }
    }
  }
  EXPECT_GT(bent, 1e-9);
}

// Direct transfer reads the source with each part's own one-rings by default (direct.source_ties 0)
// and with the ties at 1, which gives other results on a character of several parts; a model of
// format 12, which knew no such parameter, reads as 1 and transfers as the model trained so.
TEST(VcganParts, DirectTransferReadsTheSourceWithEachPartsOwnOneRingsOrWithTheTies) {
  test::TempDir dir;
  write_small_parts_pair(dir / "parts");
  const ShapeSet source = load_shape_set(dir / "parts" / "source_train");
  const ShapeSet target = load_shape_set(dir / "parts" / "target_train");
  TrainOptions options = tiny();
  set_parameter(options.config, "direct.networks", 0.0);
  train_model(source, target, dir / "own", options);
  set_parameter(options.config, "direct.source_ties", 1.0);
  train_model(source, target, dir / "tied", options);
  TransferOptions direct;
  direct.method = TransferMethod::direct;
  const ShapeSet input = load_shape_set(dir / "parts" / "source_test");
  const auto own = TransferModel::load(dir / "own").transfer(input.shapes, direct);
  const auto tied = TransferModel::load(dir / "tied").transfer(input.shapes, direct);
  ASSERT_EQ(own.size(), tied.size());
  double apart = 0;
  for (size_t k = 0; k < own.size(); ++k) apart = std::max(apart, (own[k] - tied[k]).cwiseAbs().maxCoeff());
  EXPECT_GT(apart, 1e-6);

  fs::copy(dir / "own", dir / "old", fs::copy_options::recursive);
  std::string manifest = slurp(dir / "old" / "manifest.json");
  for (const std::string& remove : {std::string("\"direct.source_ties\": 0,")}) {
    ASSERT_NE(manifest.find(remove), std::string::npos) << remove;
    manifest.erase(manifest.find(remove), remove.size());
  }
  const std::string version = "\"format_version\": 13";
  ASSERT_NE(manifest.find(version), std::string::npos);
  manifest.replace(manifest.find(version), version.size(), "\"format_version\": 12");
  std::ofstream(dir / "old" / "manifest.json") << manifest;
  const auto old = TransferModel::load(dir / "old").transfer(input.shapes, direct);
  for (size_t k = 0; k < old.size(); ++k) EXPECT_TRUE(old[k] == tied[k]) << k;
}

TEST_F(VcganTrain, CliTransferWritesOneObjPerInputWithTheSameNames) {
  test::TempDir out;
  const auto r = test::run_cli("transfer --json --model '" + model().string() + "' --input '" +
                               (bars_->dir / "bars" / "source_test").string() + "' --output '" + (out / "o").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const auto& name : bars_->test_source.names) {
    const Mesh mesh = read_mesh(out / "o" / fs::path(name).replace_extension(".obj"));
    EXPECT_EQ(mesh.V.rows(), bars_->target.vertex_count());
    EXPECT_TRUE(mesh.F == bars_->target.F);
  }
}

// Two inputs that would be written as one file (issue 25: one result was silently overwritten) are
// refused before any work, naming both, and nothing is written; so are 001.off beside 001.obj.
TEST_F(VcganTrain, CliTransferRefusesInputsThatWouldShareAnOutputFile) {
  test::TempDir dir;
  const fs::path a = dir / "a" / "001.obj", b = dir / "b" / "001.obj";
  fs::create_directories(a.parent_path());
  fs::create_directories(b.parent_path());
  fs::copy_file(bars_->dir / "bars" / "source_test" / "001.obj", a);
  fs::copy_file(bars_->dir / "bars" / "source_test" / "002.obj", b);
  const auto r = test::run_cli("transfer --json --model '" + model().string() + "' --input '" + a.string() +
                               "' --input '" + b.string() + "' --output '" + (dir / "o").string() + "'");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(a.string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(b.string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("would both be written as 001.obj"), std::string::npos) << r.err;
  EXPECT_EQ(r.out, "");
  EXPECT_FALSE(fs::exists(dir / "o"));
  // The same in a folder: 001.obj and 001.off, through the baselines too.
  const Mesh third = read_mesh(bars_->dir / "bars" / "source_test" / "003.obj");
  {
    std::ofstream off(dir / "a" / "001.off");
    off << "OFF\n" << third.V.rows() << " " << third.F.rows() << " 0\n";
    for (Eigen::Index v = 0; v < third.V.rows(); ++v) off << third.V(v, 0) << " " << third.V(v, 1) << " " << third.V(v, 2) << "\n";
    for (Eigen::Index f = 0; f < third.F.rows(); ++f) off << "3 " << third.F(f, 0) << " " << third.F(f, 1) << " " << third.F(f, 2) << "\n";
  }
  const auto folder = test::run_cli("baseline rest-pose --target '" + (bars_->dir / "bars" / "target_train").string() +
                                    "' --input '" + (dir / "a").string() + "' --output '" + (dir / "o").string() + "'");
  EXPECT_EQ(folder.exit_code, 2) << folder.err;
  EXPECT_NE(folder.err.find("would both be written as 001.obj"), std::string::npos) << folder.err;
  EXPECT_FALSE(fs::exists(dir / "o"));
}

// The floor: the truth through the target VAE is nearer the truth than doing nothing, and nearer
// than the transfer can be on average (a perfect latent mapping could only reach this).
TEST_F(VcganTrain, AutoencodeGivesTheFloorOfAnyLatentMapping) {
  const TransferModel m = TransferModel::load(model());
  const auto floor = m.autoencode(bars_->truth.shapes);
  // The floor of transfer through the latent space (direct transfer goes around it).
  TransferOptions through_networks;
  through_networks.method = TransferMethod::vcgan;
  const auto transferred = m.transfer(bars_->test_source.shapes, through_networks);
  ASSERT_EQ(floor.size(), bars_->truth.shapes.size());
  double floor_error = 0, transfer_error = 0, rest_error = 0;
  for (size_t k = 0; k < floor.size(); ++k) {
    ASSERT_EQ(floor[k].rows(), bars_->target.vertex_count());
    floor_error += eval::shape_error(floor[k], bars_->truth.shapes[k]).error_rigid / floor.size();
    transfer_error += eval::shape_error(transferred[k], bars_->truth.shapes[k]).error_rigid / floor.size();
    rest_error += eval::shape_error(bars_->target.shapes[0], bars_->truth.shapes[k]).error_rigid / floor.size();
    // Placed at the input's centroid.
    EXPECT_LT((floor[k].colwise().mean() - bars_->truth.shapes[k].colwise().mean()).norm(), 1e-6);
  }
  EXPECT_LT(floor_error, 0.5 * rest_error) << "floor " << floor_error << ", rest pose " << rest_error;
  EXPECT_LT(floor_error, transfer_error) << "floor " << floor_error << ", transfer " << transfer_error;
  // The source side: the source's VAE on source shapes; a shape of the other character is refused.
  const auto source = m.autoencode(bars_->test_source.shapes, ModelSide::source);
  EXPECT_EQ(source.front().rows(), bars_->source.vertex_count());
  EXPECT_THROW(m.autoencode({bars_->source.shapes[0]}), Error);
  EXPECT_THROW(m.autoencode({bars_->target.shapes[0]}, ModelSide::source), Error);
}

TEST_F(VcganTrain, CliAutoencodeWritesEachShapeAndRefusesTheWrongCharacter) {
  test::TempDir out;
  const std::string base = "autoencode --model '" + model().string() + "' --input '";
  const std::string truth = (bars_->dir / "bars" / "target_truth").string();
  const auto ok = test::run_cli(base + truth + "' --output '" + (out / "o").string() + "' --json");
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  const eval::Evaluation e = eval::evaluate_folders(out / "o", truth);
  EXPECT_EQ(e.per_shape.size(), bars_->truth.shapes.size());
  EXPECT_GT(e.mean_error_rigid, 0.0);
  // Source shapes on the (default) target side: one line naming the input, nothing written.
  const std::string source = (bars_->dir / "bars" / "source_test").string();
  const auto wrong = test::run_cli(base + source + "' --output '" + (out / "w").string() + "'");
  EXPECT_EQ(wrong.exit_code, 1);
  EXPECT_NE(wrong.err.find("not the model's target mesh"), std::string::npos) << wrong.err;
  EXPECT_NE(wrong.err.find(source), std::string::npos) << wrong.err;
  EXPECT_FALSE(fs::exists(out / "w"));
  EXPECT_EQ(test::run_cli(base + source + "' --output '" + (out / "s").string() + "' --side source").exit_code, 0);
  EXPECT_EQ(test::run_cli(base + source + "' --output '" + (out / "x").string() + "' --side left").exit_code, 2);
  EXPECT_EQ(test::run_cli("autoencode --input '" + source + "' --output '" + (out / "x").string() + "'").exit_code, 2);
  const auto no_model = test::run_cli("autoencode --model '" + (out / "none").string() + "' --input '" + source +
                                      "' --output '" + (out / "x").string() + "'");
  EXPECT_EQ(no_model.exit_code, 1);
  EXPECT_FALSE(fs::exists(out / "x"));
}

TEST(VcganCli, BadArgumentsAreUsageErrors) {
  EXPECT_EQ(test::run_cli("train --target x --model y").exit_code, 2);
  EXPECT_EQ(test::run_cli("train --source a --target b --model c --preset huge").exit_code, 2);
  EXPECT_EQ(test::run_cli("train --source a --target b --model c --set no.such=1").exit_code, 2);
  const auto r = test::run_cli("train --list-params");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("gan.cycle_weight"), std::string::npos);
  // An unknown --method is refused before the model is read.
  const auto method = test::run_cli("transfer --model /nonexistent/model --input x --output y --method best");
  EXPECT_EQ(method.exit_code, 2);
  EXPECT_NE(method.err.find("--method must be chosen, vcgan, direct, retrieval, examples or blend"), std::string::npos) << method.err;
  const auto missing = test::run_cli("transfer --model /nonexistent/model --input x --output y");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("/nonexistent/model"), std::string::npos) << missing.err;
}

}  // namespace
}  // namespace autodt
