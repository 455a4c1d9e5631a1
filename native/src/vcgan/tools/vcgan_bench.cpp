// autodt-vcgan-bench: measurements behind scripts/bench-vcgan-quality.sh and bench-train.sh that
// need the private networks.
//
//   autodt-vcgan-bench vae SET [--split random|pose] [--period P] [--repeats R] [--threads N]
//                      [--preset P] [--set KEY=VALUE]...
// trains the set's VAE on half of its shapes and reconstructs the other half (Table 3 of Gao et al.
// 2018): features -> encoder mean -> decoder -> ACAP reconstruction. --split pose holds out whole
// poses of a set recorded P times over (shape k and k + P are the same pose). Prints per repeat and
// the mean: the mean vertex distance with both shapes scaled into a unit cube (by the original's
// bounding box), its RMS, the same for the ACAP round trip alone (the floor), and the seconds.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "autodt/acap/acap.h"
#include "autodt/core/error.h"
#include "autodt/mesh/shape_set.h"
#include "autodt/vcgan/train.h"
#include "vcgan/allocator.h"
#include "vcgan/features.h"
#include "vcgan/stages.h"

using namespace autodt;
using namespace autodt::vcgan;

namespace {

struct Errors {
  double mean = 0, rms = 0;
};

Errors shape_errors(const MatrixX3d& a, const MatrixX3d& truth) {
  const double s = 1.0 / (truth.colwise().maxCoeff() - truth.colwise().minCoeff()).maxCoeff();
  const Eigen::VectorXd d = (a - truth).rowwise().norm() * s;
  return {d.mean(), std::sqrt(d.squaredNorm() / static_cast<double>(d.size()))};
}

int run_vae(int argc, char** argv) {
  std::string set_path, split = "random", preset = "fast";
  int repeats = 1, threads = 2, period = 24;
  std::vector<std::string> sets;
  for (int k = 2; k < argc; ++k) {
    const std::string a = argv[k];
    auto next = [&] {
      if (k + 1 >= argc) throw UsageError(a + " needs a value");
      return std::string(argv[++k]);
    };
    if (a == "--split") split = next();
    else if (a == "--repeats") repeats = std::stoi(next());
    else if (a == "--threads") threads = std::stoi(next());
    else if (a == "--period") period = std::stoi(next());
    else if (a == "--preset") preset = next();
    else if (a == "--set") sets.push_back(next());
    else if (set_path.empty()) set_path = a;
    else throw UsageError("unexpected argument " + a);
  }
  if (split != "random" && split != "pose") throw UsageError("--split is random or pose");
  TrainConfig config = preset_config(parse_preset(preset));
  for (const auto& s : sets) apply_override(config, s);
  install_caching_allocator();
  torch::set_num_threads(threads);
  const ShapeSet set = load_shape_set(set_path);
  const MatrixX3d rest = rounded_rest(set.shapes[0]);
  const AcapExtractor ex(rest, set.F);
  const AcapReconstructor rec(rest, set.F);
  const auto feats = ex.features(set.shapes, threads);
  auto mean_op = std::make_shared<NeighbourMean>(NeighbourMean::from_faces(set.F, set.vertex_count()));
  const int n = set.size();
  std::printf("%s: %d shapes, %d vertices, split %s, preset %s\n", set_path.c_str(), n, set.vertex_count(), split.c_str(),
              preset.c_str());
  std::printf("%6s %6s %6s %10s %12s %12s %12s %12s %8s\n", "repeat", "train", "test", "iters", "mean_err", "rms_err",
              "acap_mean", "acap_rms", "seconds");
  double sum_mean = 0, sum_rms = 0, sum_floor = 0;
  for (int r = 0; r < repeats; ++r) {
    torch::manual_seed(1000 + r);
    std::vector<int> train, test;
    if (split == "random") {
      const torch::Tensor perm = torch::randperm(n);
      for (int k = 0; k < n; ++k) (k < n / 2 ? train : test).push_back(static_cast<int>(perm[k].item<int64_t>()));
    } else {
      const int poses = std::min(period, n);
      const torch::Tensor perm = torch::randperm(poses);
      std::vector<bool> held(poses, false);
      for (int k = 0; k < poses / 2; ++k) held[perm[k].item<int64_t>()] = true;
      for (int k = 0; k < n; ++k) (held[k % poses] ? test : train).push_back(k);
    }
    std::vector<AcapFeatures> ftrain, ftest;
    for (int k : train) ftrain.push_back(feats[k]);
    for (int k : test) ftest.push_back(feats[k]);
    SetRecord record;
    fit_scaling(ftrain, record);
    Vae vae(mean_op, config.vae.latent);
    ProgressCallback none;
    StageReporter rep("vae", none, nullptr);
    const auto t0 = std::chrono::steady_clock::now();
    const VaeStageResult res = train_vae(vae, scale_features(ftrain, record), torch::zeros({0, set.vertex_count(), 9}), config.vae, rep);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    vae->eval();
    const auto out = unscale_features(decode_all(vae, encode_all(vae, scale_features(ftest, record)).mean), record);
    Errors e, f;
    for (size_t k = 0; k < test.size(); ++k) {
      const MatrixX3d& truth = set.shapes[test[k]];
      const Eigen::RowVector3d c = centroid(truth);
      const Errors ek = shape_errors(rec.reconstruct(out[k], &c), truth);
      const Errors fk = shape_errors(rec.reconstruct(ftest[k], &c), truth);
      e.mean += ek.mean / test.size();
      e.rms += ek.rms / test.size();
      f.mean += fk.mean / test.size();
      f.rms += fk.rms / test.size();
    }
    std::printf("%6d %6zu %6zu %10ld %12.5f %12.5f %12.5f %12.5f %8.1f\n", r, train.size(), test.size(), res.iterations,
                e.mean, e.rms, f.mean, f.rms, secs);
    std::fflush(stdout);
    sum_mean += e.mean;
    sum_rms += e.rms;
    sum_floor += f.mean;
  }
  std::printf("mean over %d repeats: mean_err %.5f rms_err %.5f (ACAP round trip alone %.5f)\n", repeats,
              sum_mean / repeats, sum_rms / repeats, sum_floor / repeats);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc >= 3 && std::strcmp(argv[1], "vae") == 0) return run_vae(argc, argv);
    std::fprintf(stderr, "usage: autodt-vcgan-bench vae SET [--split random|pose] [--period P] [--repeats R] "
                         "[--threads N] [--preset P] [--set KEY=VALUE]...\n");
    return 2;
  } catch (const UsageError& e) {
    std::fprintf(stderr, "autodt-vcgan-bench: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "autodt-vcgan-bench: %s\n", e.what());
    return 1;
  }
}
