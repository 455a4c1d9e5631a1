// autodt reconstruct --rest MESH --features F.npy --output DIR: meshes back from ACAP features.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <set>

#include "autodt/acap/acap.h"
#include "autodt/core/error.h"
#include "autodt/io/npy.h"
#include "autodt/io/staged_output.h"
#include "command.h"

namespace autodt::cli {
namespace {

std::vector<std::string> read_names(const std::string& path, std::size_t expected) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot read the names file");
  std::vector<std::string> names;
  std::set<std::string> seen;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    std::string stem = std::filesystem::path(line).stem().string();
    if (stem.empty() || line.find('/') != std::string::npos)
      throw Error(path + ": '" + line + "' is not a plain file name");
    if (!seen.insert(stem).second) throw Error(path + ": name '" + stem + "' appears twice");
    names.push_back(stem + ".obj");
  }
  if (names.size() != expected)
    throw Error(path + ": has " + std::to_string(names.size()) + " names, the features " + std::to_string(expected) +
                " shapes");
  return names;
}

int run_reconstruct(const Args& args) {
  const std::string rest_path = args.required("rest");
  const std::string features_path = args.required("features");
  const std::string output = args.required("output");
  const int threads = thread_count(args);
  const Mesh rest = read_mesh(rest_path);
  const NpyArray array = read_npy(features_path);
  if (array.shape.size() != 3 || array.shape[2] != 9)
    throw Error(features_path + ": expected an array of shape [N, V, 9]");
  if (array.shape[1] != static_cast<std::size_t>(rest.V.rows()))
    throw Error(features_path + ": features have " + std::to_string(array.shape[1]) + " vertices, the rest mesh " +
                rest_path + " has " + std::to_string(rest.V.rows()));
  const std::size_t n = array.shape[0];
  std::vector<std::string> names;
  if (auto names_path = args.get("names")) {
    names = read_names(*names_path, n);
  } else {
    for (std::size_t s = 0; s < n; ++s) names.push_back(std::to_string(s) + ".obj");
  }
  std::vector<AcapFeatures> features = unpack_features(array.data, n, array.shape[1]);
  for (std::size_t s = 0; s < n; ++s)
    if (!features[s].allFinite())
      throw Error(features_path + ": shape " + std::to_string(s) + " has NaN or infinite features");

  const auto start = std::chrono::steady_clock::now();
  const AcapReconstructor reconstructor(rest.V, rest.F);
  const std::vector<MatrixX3d> meshes = reconstructor.reconstruct(features, threads);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  StagedDirectory staged(output);
  for (std::size_t s = 0; s < n; ++s) write_obj(staged.file(names[s]), meshes[s], rest.F);
  staged.commit();
  if (!args.has("quiet"))
    std::fprintf(stderr, "reconstruct: %zu shapes x %lld vertices in %.2f s -> %s\n", n,
                 static_cast<long long>(rest.V.rows()), seconds, output.c_str());
  return 0;
}

}  // namespace

AUTODT_REGISTER_COMMAND((CommandSpec{
    "reconstruct",
    "meshes from ACAP features (one OBJ per shape)",
    "usage: autodt reconstruct --rest MESH --features F.npy --output DIR [--names NAMES.txt] [--threads N]\n\n"
    "Rebuilds one mesh per shape of F.npy (float32 or float64, shape [N, V, 9], as written by autodt\n"
    "features) by the sparse least-squares solve of the ACAP reconstruction, with the rest mesh's\n"
    "Laplacian factored once. Each mesh has the rest mesh's connectivity and is placed at the rest\n"
    "centroid (features carry no translation).\n"
    "Output files are DIR/0.obj .. DIR/<N-1>.obj, or the names in NAMES.txt (one per line, e.g. written by\n"
    "autodt features --names; the extension becomes .obj). DIR is created if needed; other files in it are\n"
    "kept, files of the same name replaced; on failure nothing is written.\n\n"
    "  --rest MESH        the rest mesh the features are relative to\n"
    "  --features F.npy   the features\n"
    "  --output DIR       folder for the meshes\n"
    "  --names FILE       output file names, one per shape\n"
    "  --threads N        worker threads (default: all cores)\n"
    "  --quiet            no summary line on stderr\n",
    {{"rest"}, {"features"}, {"output"}, {"names"}, {"threads"}, {"quiet", false}},
    0,
    0,
    run_reconstruct}));

}  // namespace autodt::cli
