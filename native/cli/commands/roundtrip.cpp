// autodt roundtrip SET: mesh -> ACAP features -> mesh, with errors and timings.
#include <cstdio>
#include <iostream>

#include <nlohmann/json.hpp>

#include "autodt/core/error.h"
#include "autodt/acap/roundtrip.h"
#include "autodt/mesh/shape_set.h"
#include "autodt/io/json_text.h"
#include "command.h"
#include "acap_args.h"

namespace autodt::cli {
namespace {

int run_roundtrip(const Args& args) {
  const int threads = thread_count(args);
  const AcapOptions options = acap_options(args);
  const ShapeSet set = load_shape_set(args.positional[0]);
  std::string rest_label;
  const MatrixX3d rest = rest_shape(args, set, &rest_label);
  const AcapRoundTrip r = acap_round_trip(set.shapes, set.F, rest, threads, options);
  if (args.has("json")) {
    nlohmann::json shapes = nlohmann::json::array();
    for (int s = 0; s < r.shapes; ++s)
      shapes.push_back({{"name", set.names[s]}, {"mean_error", r.shape_mean_error[s]}, {"max_error", r.shape_max_error[s]}});
    nlohmann::json j = {{"shapes", r.shapes},
                        {"vertices", r.vertices},
                        {"rest", rest_label},
                        {"mean_error", r.mean_error},
                        {"max_error", r.max_error},
                        {"ms_features_per_shape", r.ms_features_per_shape},
                        {"ms_reconstruct_per_shape", r.ms_reconstruct_per_shape},
                        {"cpu_ms_features_per_shape", r.cpu_ms_features_per_shape},
                        {"cpu_ms_reconstruct_per_shape", r.cpu_ms_reconstruct_per_shape},
                        {"ms_factorization", r.ms_factorization},
                        {"ms_setup", r.ms_setup},
                        {"threads", threads},
                        {"per_shape", shapes}};
    std::cout << json_text(j) << "\n";
    return 0;
  }
  std::printf("%-24s %12s %12s\n", "shape", "mean error", "max error");
  for (int s = 0; s < r.shapes; ++s)
    std::printf("%-24s %12.3e %12.3e\n", set.names[s].c_str(), r.shape_mean_error[s], r.shape_max_error[s]);
  std::printf("%-24s %12.3e %12.3e\n", "all", r.mean_error, r.max_error);
  std::printf("\n%d shapes x %d vertices, rest %s, %d threads: features %.2f ms/shape, reconstruction %.2f ms/shape, "
              "factorisation %.1f ms\n(errors: vertex distance / rest bounding-box diagonal)\n",
              r.shapes, r.vertices, rest_label.c_str(), threads, r.ms_features_per_shape, r.ms_reconstruct_per_shape,
              r.ms_factorization);
  return 0;
}

}  // namespace

AUTODT_REGISTER_COMMAND((CommandSpec{
    "roundtrip",
    "mesh -> ACAP features -> mesh: errors and timings of a shape set",
    "usage: autodt roundtrip SET [--json] [--rest FILE|INDEX] [--refine] [--threads N]\n\n"
    "Computes the ACAP features of every shape of SET, reconstructs each shape from them and compares it\n"
    "with the original (placed at the original's centroid). Errors are vertex distances divided by the\n"
    "rest shape's bounding-box diagonal: per shape and over the whole set, mean and max. Timings are\n"
    "wall-clock milliseconds per shape with the given threads.\n\n"
    "  --json             one JSON object: shapes, vertices, rest, mean_error, max_error,\n"
    "                     ms_features_per_shape, ms_reconstruct_per_shape (wall clock),\n"
    "                     cpu_ms_features_per_shape, cpu_ms_reconstruct_per_shape (CPU time, all threads),\n"
    "                     ms_factorization, ms_setup,\n"
    "                     threads, per_shape [{name, mean_error, max_error}]\n"
    "  --rest FILE|INDEX  the rest shape (as for autodt features; default the first shape)\n"
    "  --refine           refinement step: correct the fitted gradients minimally so that the\n"
    "                     reconstruction reproduces each shape exactly (round trip = identity)\n"
    "  --normal-edge-scale X  length of the normal edge that regularises flat one-rings, relative to\n"
    "                     the mean one-ring edge (default 0.3, the authors'; smaller fits edges closer)\n"
    "  --consistency vectors|paper  how rotation representatives are made consistent: 'vectors'\n"
    "                     (default) minimises the neighbour differences of the stored rotation vectors,\n"
    "                     'paper' the authors' axis signs then angle cycles\n"
    "  --sweeps N         at most N local refinement sweeps (default 100)\n"
    "  --threads N        worker threads (default: all cores)\n",
    {{"json", false}, {"rest"}, {"sweeps"}, {"normal-edge-scale"}, {"refine", false}, {"consistency"}, {"threads"}},
    1,
    1,
    run_roundtrip}));

}  // namespace autodt::cli
