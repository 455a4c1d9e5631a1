// autodt features SET --output F.npy: ACAP features of every shape of a set.
#include <chrono>
#include <cstdio>
#include <fstream>

#include "autodt/core/error.h"
#include "autodt/acap/acap.h"
#include "autodt/io/npy.h"
#include "autodt/io/staged_output.h"
#include "autodt/mesh/shape_set.h"
#include "command.h"
#include "acap_args.h"

namespace autodt::cli {
namespace {

int run_features(const Args& args) {
  const std::string output = args.required("output");
  const int threads = thread_count(args);
  const AcapOptions options = acap_options(args);
  const ShapeSet set = load_shape_set(args.positional[0]);
  std::string rest_label;
  const MatrixX3d rest = rest_shape(args, set, &rest_label);
  const auto start = std::chrono::steady_clock::now();
  const AcapExtractor extractor(rest, set.F, options);
  const std::vector<AcapFeatures> features = extractor.features(set.shapes, threads);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // The array and its names file appear together or not at all.
  StagedFiles staged;
  const std::filesystem::path array_file = staged.add(output);
  if (auto names = args.get("names")) {
    std::string text;
    for (const auto& n : set.names) text += n + "\n";
    write_file_atomically(staged.add(*names), text);
  }
  write_npy(array_file, pack_features(features),
            {features.size(), static_cast<std::size_t>(set.vertex_count()), std::size_t{9}});
  staged.commit();
  if (!args.has("quiet"))
    std::fprintf(stderr, "features: %d shapes x %d vertices relative to %s in %.2f s -> %s\n", set.size(),
                 set.vertex_count(), rest_label.c_str(), seconds, output.c_str());
  return 0;
}

}  // namespace

AUTODT_REGISTER_COMMAND((CommandSpec{
    "features",
    "ACAP deformation features of a shape set, as an .npy array",
    "usage: autodt features SET --output F.npy [--rest FILE|INDEX] [--names NAMES.txt] [--refine] [--threads N]\n\n"
    "Computes the ACAP features (Gao et al. 2018, sec. 3.2) of every shape of SET (a folder of meshes with\n"
    "one connectivity, natural sort order) relative to the rest shape, and writes them as a float32 .npy\n"
    "array of shape [N, V, 9]: per vertex [K01, K02, K12, S00, S01, S02, S11, S12, S22], K = log R and S\n"
    "the stretch of the deformation gradient T = R S. The rest shape gives [0,0,0, 1,0,0, 1,0, 1].\n"
    "Rotation axes and angle cycles are made consistent over each mesh and along the set (each shape\n"
    "nearest to the one before), so a rotation beyond pi stays continuous.\n\n"
    "  --output F.npy     where to write the features (replaced atomically)\n"
    "  --rest FILE|INDEX  the rest shape: an index or file name of a member of SET, or another mesh file\n"
    "                     with the same connectivity (default: 0, the first shape)\n"
    "  --names FILE       also write the shapes' file names, one per line (for autodt reconstruct --names)\n"
    "  --refine           refinement step: correct the fitted gradients minimally so that the\n"
    "                     reconstruction reproduces each shape exactly (round trip = identity)\n"
    "  --normal-edge-scale X  length of the normal edge that regularises flat one-rings, relative to\n"
    "                     the mean one-ring edge (default 0.3, the authors'; smaller fits edges closer)\n"
    "  --consistency vectors|paper  how rotation representatives are made consistent: 'vectors'\n"
    "                     (default) minimises the neighbour differences of the stored rotation vectors,\n"
    "                     'paper' the authors' axis signs then angle cycles\n"
    "  --sweeps N         at most N local refinement sweeps for axis signs and angle cycles (default 100)\n"
    "  --threads N        worker threads (default: all cores)\n"
    "  --quiet            no summary line on stderr\n",
    {{"output"}, {"rest"}, {"names"}, {"sweeps"}, {"normal-edge-scale"}, {"refine", false}, {"consistency"}, {"threads"}, {"quiet", false}},
    1,
    1,
    run_features}));

}  // namespace autodt::cli
