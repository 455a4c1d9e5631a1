// autodt proxy SET --vertices N: the proxy training would use, and what carrying shapes through it costs.
#include <chrono>
#include <cstdio>
#include <iostream>

#include <nlohmann/json.hpp>

#include "acap_args.h"
#include "autodt/core/error.h"
#include "autodt/io/staged_output.h"
#include "autodt/mesh/shape_set.h"
#include "autodt/proxy/proxy.h"
#include "autodt/io/json_text.h"
#include "command.h"

namespace autodt::cli {
namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

int run_proxy(const Args& args) {
  const int threads = thread_count(args);
  const ShapeSet set = load_shape_set(args.positional[0]);
  std::string rest_label;
  const MatrixX3d rest = rest_shape(args, set, &rest_label);
  ProxyOptions options;
  options.vertices = static_cast<int>(args.get_int("vertices", options.vertices, 0, 100000000));

  auto start = std::chrono::steady_clock::now();
  const Proxy proxy = make_proxy(rest, set.F, options);
  const double simplify_s = seconds_since(start);
  // Every shape: its proxy shape's ACAP features carried to the full mesh and rebuilt there.
  start = std::chrono::steady_clock::now();
  const AcapExtractor extractor(proxy_shape(proxy, rest), proxy.F);
  const AcapReconstructor full(rest, set.F);
  const double setup_s = seconds_since(start);
  start = std::chrono::steady_clock::now();
  const std::vector<AcapFeatures> features = extractor.features(proxy_shape_set(proxy, set).shapes, threads);
  const double diagonal = (rest.colwise().maxCoeff() - rest.colwise().minCoeff()).norm();
  std::vector<double> mean(set.size()), max(set.size());
  double mean_all = 0, max_all = 0;
  for (int s = 0; s < set.size(); ++s) {
    const Eigen::RowVector3d c = set.shapes[s].colwise().mean();
    const Eigen::VectorXd d = (reconstruct_full(proxy, full, features[s], &c) - set.shapes[s]).rowwise().norm() / diagonal;
    mean[s] = d.mean();
    max[s] = d.maxCoeff();
    mean_all += mean[s] / set.size();
    max_all = std::max(max_all, max[s]);
  }
  const double ms_per_shape = 1000 * seconds_since(start) / set.size();
  if (args.has("output")) {
    StagedDirectory out(args.required("output"));
    write_proxy_files(out.staging(), "set", proxy, rest);
    out.commit();
  }

  if (args.has("json")) {
    nlohmann::json shapes = nlohmann::json::array();
    for (int s = 0; s < set.size(); ++s) shapes.push_back({{"name", set.names[s]}, {"mean_error", mean[s]}, {"max_error", max[s]}});
    std::cout << json_text({{"shapes", set.size()},
                                {"vertices", set.vertex_count()},
                                {"proxy_vertices", proxy.vertex_count()},
                                {"proxy_faces", proxy.F.rows()},
                                {"rest", rest_label},
                                {"simplify_s", simplify_s},
                                {"setup_s", setup_s},
                                {"ms_per_shape", ms_per_shape},
                                {"mean_error", mean_all},
                                {"max_error", max_all},
                                {"threads", threads},
                                {"per_shape", shapes}})
              << "\n";
    return 0;
  }
  std::printf("%-24s %12s %12s\n", "shape", "mean error", "max error");
  for (int s = 0; s < set.size(); ++s) std::printf("%-24s %12.3e %12.3e\n", set.names[s].c_str(), mean[s], max[s]);
  std::printf("%-24s %12.3e %12.3e\n", "all", mean_all, max_all);
  std::printf("\n%d shapes x %d vertices, rest %s: proxy of %d vertices (simplified and mapped in %.2f s); "
              "full reconstructor %.2f s, %.1f ms per shape carried\n(errors: vertex distance / rest bounding-box diagonal)\n",
              set.size(), set.vertex_count(), rest_label.c_str(), proxy.vertex_count(), simplify_s, setup_s, ms_per_shape);
  return 0;
}

}  // namespace

AUTODT_REGISTER_COMMAND((CommandSpec{
    "proxy",
    "the proxy training uses for a large mesh, and the error of carrying a set through it",
    "usage: autodt proxy SET [--vertices N] [--rest FILE|INDEX] [--output DIR] [--json] [--threads N]\n\n"
    "Simplifies the rest shape of SET to a proxy of N vertices (OpenMesh's Decimater; a mesh of at most\n"
    "N vertices is its own proxy), maps every vertex onto the proxy surface, then carries each shape of\n"
    "SET to the proxy and back as training and transfer do: the proxy's vertices follow the shape, the\n"
    "proxy's ACAP features are interpolated onto the full mesh, and the full mesh's own ACAP\n"
    "reconstruction rebuilds it (at the shape's centroid). Errors are vertex distances divided by the\n"
    "rest shape's bounding-box diagonal, per shape and over the set (compare autodt roundtrip, the same\n"
    "without the proxy).\n\n"
    "  --vertices N       proxy size (default 6000, as training's proxy.vertices; 0: no proxy)\n"
    "  --rest FILE|INDEX  the rest shape (as for autodt features; default the first shape)\n"
    "  --output DIR       also write DIR/set_proxy.obj (the proxy's rest mesh), set_proxy_vertices.npy\n"
    "                     (its vertices' indices in the full mesh) and set_proxy_map.npy ([#V, 6]: per\n"
    "                     vertex three proxy vertices and their barycentric weights)\n"
    "  --json             one JSON object: shapes, vertices, proxy_vertices, proxy_faces, rest,\n"
    "                     simplify_s, setup_s, ms_per_shape, mean_error, max_error, threads,\n"
    "                     per_shape [{name, mean_error, max_error}]\n"
    "  --threads N        worker threads (default: all cores)\n",
    {{"vertices"}, {"rest"}, {"output"}, {"json", false}, {"threads"}},
    1,
    1,
    run_proxy}));

}  // namespace autodt::cli
