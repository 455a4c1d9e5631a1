// autodt-vcgan-bench: measurements behind scripts/bench-vcgan-quality.sh and bench-train.sh that
// need the private networks.
//
//   autodt-vcgan-bench vae SET [--split random|pose] [--period P] [--repeats R] [--threads N]
//                      [--preset P] [--set KEY=VALUE]... [--kernels portable|avx2|avx512]
// trains the set's VAE on half of its shapes and reconstructs the other half (Table 3 of Gao et al.
// 2018): features -> encoder mean -> decoder -> ACAP reconstruction. --split pose holds out whole
// poses of a set recorded P times over (shape k and k + P are the same pose). Prints per repeat and
// the mean: the mean vertex distance with both shapes scaled into a unit cube (by the original's
// bounding box), its RMS, the same for the ACAP round trip alone (the floor), and the seconds.
// --kernels runs the mesh convolutions with that kernel family (default: the best the CPU has).
//
//   autodt-vcgan-bench kernels MESH [--batch B] [--calls N]
// times one fused 9 -> 9 mesh convolution on MESH's connectivity (scripts/bench-mesh-conv.sh): the
// forward pass and the backward pass (input and weight gradients), in ms per call over N calls of
// a [B, #V, 9] batch, with each kernel family the CPU runs, on 1 and 2 threads. Prints the fastest
// call (the least disturbed on a shared machine) and the median.
#include <algorithm>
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
#include "vcgan/mesh_conv.h"
#include "vcgan/mesh_conv_kernels.h"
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

kernels::KernelLevel parse_kernel_level(const std::string& name) {
  for (auto level : {kernels::KernelLevel::portable, kernels::KernelLevel::avx2, kernels::KernelLevel::avx512}) {
    if (name == kernels::kernel_level_name(level)) {
      if (level > kernels::best_kernels()) throw UsageError("this CPU does not run the " + name + " kernels");
      return level;
    }
  }
  throw UsageError("--kernels is portable, avx2 or avx512");
}

int run_vae(int argc, char** argv) {
  std::string set_path, split = "random", preset = "fast";
  int repeats = 1, threads = 2, period = 24;
  std::vector<std::string> sets;
  kernels::KernelLevel level = kernels::best_kernels();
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
    else if (a == "--kernels") level = parse_kernel_level(next());
    else if (set_path.empty()) set_path = a;
    else throw UsageError("unexpected argument " + a);
  }
  if (split != "random" && split != "pose") throw UsageError("--split is random or pose");
  kernels::use_kernels(level);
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
  std::printf("%s: %d shapes, %d vertices, split %s, preset %s, %s kernels\n", set_path.c_str(), n, set.vertex_count(),
              split.c_str(), preset.c_str(), kernels::kernel_level_name(level));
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

struct Timing {
  double fastest_ms, median_ms;
};

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// Runs `call` (which returns the milliseconds of the part it times) `calls` times.
template <typename F>
Timing time_calls(int calls, F&& call) {
  std::vector<double> ms;
  for (int k = 0; k < calls; ++k) ms.push_back(call());
  std::sort(ms.begin(), ms.end());
  return {ms.front(), ms[ms.size() / 2]};
}

int run_kernels(int argc, char** argv) {
  std::string mesh_path;
  int batch = 32, calls = 20;
  for (int k = 2; k < argc; ++k) {
    const std::string a = argv[k];
    auto next = [&] {
      if (k + 1 >= argc) throw UsageError(a + " needs a value");
      return std::stoi(argv[++k]);
    };
    if (a == "--batch") batch = next();
    else if (a == "--calls") calls = next();
    else if (mesh_path.empty()) mesh_path = a;
    else throw UsageError("unexpected argument " + a);
  }
  if (mesh_path.empty()) throw UsageError("kernels needs a mesh");
  if (batch < 1 || calls < 1) throw UsageError("--batch and --calls must be positive");
  install_caching_allocator();
  ShapeSetOptions one;
  one.min_shapes = 1;
  const ShapeSet set = load_shape_set(mesh_path, one);
  auto mean_op = std::make_shared<NeighbourMean>(NeighbourMean::from_faces(set.F, set.vertex_count()));
  torch::manual_seed(0);
  MeshConv conv(mean_op, kernels::kC, kernels::kC);
  const torch::Tensor x = torch::randn({batch, set.vertex_count(), kernels::kC}).requires_grad_(true);
  const torch::Tensor g = torch::randn_like(x);
  const std::vector<torch::Tensor> wrt{x, conv->w_point, conv->w_neighbour, conv->bias};
  std::printf("%s: %d vertices, batch %d, %d calls each\n", mesh_path.c_str(), set.vertex_count(), batch, calls);
  std::printf("%-9s %7s %12s %12s %12s %12s\n", "kernels", "threads", "fwd_fastest", "fwd_median", "bwd_fastest",
              "bwd_median");
  for (int l = 0; l <= static_cast<int>(kernels::best_kernels()); ++l) {
    const auto level = static_cast<kernels::KernelLevel>(l);
    kernels::use_kernels(level);
    for (int threads : {1, 2}) {
      torch::set_num_threads(threads);
      conv->forward(x);  // first touch of the output and the allocator's blocks
      const Timing fwd = time_calls(calls, [&] {
        const auto t0 = std::chrono::steady_clock::now();
        conv->forward(x);
        return ms_since(t0);
      });
      const Timing bwd = time_calls(calls, [&] {
        // Each backward pass frees the graph: the forward pass runs again, off the clock.
        const torch::Tensor y = conv->forward(x);
        const auto t0 = std::chrono::steady_clock::now();
        torch::autograd::grad({y}, wrt, {g});
        return ms_since(t0);
      });
      std::printf("%-9s %7d %12.2f %12.2f %12.2f %12.2f\n", kernels::kernel_level_name(level), threads, fwd.fastest_ms,
                  fwd.median_ms, bwd.fastest_ms, bwd.median_ms);
      std::fflush(stdout);
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc >= 3 && std::strcmp(argv[1], "vae") == 0) return run_vae(argc, argv);
    if (argc >= 3 && std::strcmp(argv[1], "kernels") == 0) return run_kernels(argc, argv);
    std::fprintf(stderr, "usage: autodt-vcgan-bench vae SET [--split random|pose] [--period P] [--repeats R] "
                         "[--threads N] [--preset P] [--set KEY=VALUE]... [--kernels LEVEL]\n"
                         "       autodt-vcgan-bench kernels MESH [--batch B] [--calls N]\n");
    return 2;
  } catch (const UsageError& e) {
    std::fprintf(stderr, "autodt-vcgan-bench: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "autodt-vcgan-bench: %s\n", e.what());
    return 1;
  }
}
