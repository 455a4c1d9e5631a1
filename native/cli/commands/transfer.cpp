// autodt transfer: applies a trained model to source-topology shapes, writing target-topology OBJs.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>

#include <Eigen/SVD>
#include <nlohmann/json.hpp>

#include "autodt/core/error.h"
#include "autodt/io/json_text.h"
#include "autodt/io/staged_output.h"
#include "autodt/mesh/part_ties.h"
#include "autodt/mesh/shape_set.h"
#include "autodt/vcgan/model.h"
#include "command.h"

namespace fs = std::filesystem;

namespace autodt::cli {
namespace {

// A frame whose vertices all lie on a point or a line (a broken export) has no surface to carry
// over; it transfers, but the result is no pose of the target: one warning line names it.
void warn_of_collapsed_shapes(const ShapeSet& set, const MatrixX3d& rest) {
  const double scale = (rest.colwise().maxCoeff() - rest.colwise().minCoeff()).norm();
  for (int i = 0; i < set.size(); ++i) {
    const MatrixX3d centred = set.shapes[i].rowwise() - set.shapes[i].colwise().mean();
    const Eigen::Vector3d spread = Eigen::JacobiSVD<MatrixX3d>(centred).singularValues() /
                                   std::sqrt(static_cast<double>(std::max<Eigen::Index>(1, centred.rows())));
    const char* collapsed = spread(0) <= 1e-6 * scale ? "a point" : spread(1) <= 1e-6 * scale ? "a line" : nullptr;
    if (collapsed == nullptr) continue;
    const std::string name = i < static_cast<int>(set.paths.size()) ? set.paths[i].string() : set.names[i];
    std::fprintf(stderr, "autodt transfer: warning: %s is collapsed to %s (its vertices span no surface); its result is no pose\n",
                 name.c_str(), collapsed);
  }
}

int run_transfer(const Args& args) {
  const auto t0 = std::chrono::steady_clock::now();
  TransferOptions options;
  const std::string method_name = args.get_or("method", "chosen");
  try {
    options.method = parse_transfer_method(method_name);
  } catch (const UsageError&) {
    throw UsageError("--method must be chosen, vcgan, direct, retrieval, examples or blend, got '" + method_name + "'");
  }
  const TransferModel model = TransferModel::load(args.required("model"));
  const std::vector<std::string>& inputs = args.all("input");
  if (inputs.empty()) throw UsageError("missing --input (a folder of source-topology meshes, or mesh files)");
  ShapeSet set;
  if (inputs.size() == 1) {
    set = load_shape_set(inputs[0], ShapeSetOptions{1});
  } else {
    std::vector<fs::path> files(inputs.begin(), inputs.end());
    set = load_shape_set(files, ShapeSetOptions{1});
  }
  const std::vector<std::string> names = obj_output_names(set.paths, set.names);
  const std::string where = inputs.size() == 1 ? inputs[0] : set.paths.front().string();
  const int parts = mesh_parts(set.F, set.vertex_count()).maxCoeff() + 1;
  const int source_parts = mesh_parts(model.source_faces(), model.info().source_vertices).maxCoeff() + 1;
  if (parts != source_parts) {
    throw Error("input " + where + " is made of " + std::to_string(parts) + (parts == 1 ? " part" : " parts") +
                " (pieces joined by faces), but the model's source mesh of " + std::to_string(source_parts) +
                " (wrong connectivity for this model)");
  }
  if (set.vertex_count() != model.info().source_vertices) {
    throw Error("input " + where + " has " + std::to_string(set.vertex_count()) + " vertices, but the model's source mesh has " +
                std::to_string(model.info().source_vertices) + " (wrong connectivity for this model)");
  }
  if (!same_triangles(set.F, model.source_faces())) {
    throw Error("input " + where + " has the source's vertex count but another face list (wrong connectivity for this model)");
  }
  warn_of_collapsed_shapes(set, model.source_rest());
  const TransferMethod method = options.method == TransferMethod::chosen ? model.info().transfer_method : options.method;
  options.root_motion = !args.has("no-root-motion");
  options.rigid_parts = !args.has("no-rigid-parts");
  options.threads = thread_count(args);
  const auto t1 = std::chrono::steady_clock::now();
  const std::vector<MatrixX3d> out = model.transfer(set.shapes, options);
  const double transfer_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();

  StagedDirectory staged(args.required("output"));
  std::vector<std::string> written;
  for (size_t k = 0; k < out.size(); ++k) {
    write_obj(staged.file(names[k]), out[k], model.target_faces());
    written.push_back(names[k]);
  }
  const double ms_per_frame = 1000.0 * transfer_s / static_cast<double>(out.size());
  const double total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // The report is made before anything moves into place, so that nothing can fail after.
  std::string report;
  if (args.has("json")) {
    const nlohmann::json j = {{"frames", out.size()},       {"output", args.required("output")}, {"files", written},
                              {"ms_per_frame", ms_per_frame}, {"seconds", total_s}, {"method", transfer_method_name(method)}};
    report = json_text(j) + "\n";
  } else {
    const char* how = method == TransferMethod::direct ? "directly"
                      : method == TransferMethod::retrieval ? "by retrieval"
                      : method == TransferMethod::examples  ? "directly, corrected by the examples"
                      : method == TransferMethod::blend     ? "directly, and through the networks where direct transfer misses the examples' motion"
                                                            : "through the networks";
    char line[200];
    std::snprintf(line, sizeof line, " %s (%.1f ms per shape, %.2f s in all)\n", how, ms_per_frame, total_s);
    report = "transferred " + std::to_string(out.size()) + " shape(s) to " + args.required("output") + line;
  }
  staged.commit();
  std::cout << report;
  return 0;
}

}  // namespace

AUTODT_REGISTER_COMMAND((CommandSpec{
    "transfer",
    "transfer source-shape deformations onto the target with a trained model",
    "usage: autodt transfer --model DIR --input SET_OR_FILES --output DIR [options]\n\n"
    "Each input shape (the model's source connectivity) becomes a target-topology OBJ of the same\n"
    "file name in --output. The inputs are taken as the frames of one animation in order (a folder in\n"
    "natural order, or the files as given), so rotations are represented consistently over time.\n"
    "Nothing is written unless every shape succeeds.\n\n"
    "  --model DIR        a folder written by autodt train\n"
    "  --input PATH       a folder of meshes or one mesh file; repeat for several files\n"
    "  --output DIR       where the OBJs go (created; files of the same name are replaced)\n"
    "  --no-root-motion   place every output at the target rest centroid (default: the output's\n"
    "                     centroid follows the input's path relative to the source rest, scaled by\n"
    "                     the ratio of the rest shapes' bounding-box diagonals)\n"
    "  --no-rigid-parts   leave the target's rigid pieces (parts.rigid: small parts, parts that never\n"
    "                     bend in the examples) as the reconstruction puts them (default: each follows\n"
    "                     as a rigid body, moved with the surface it sits on)\n"
    "  --method M         chosen (default: the method of least error on training's held-out pairs,\n"
    "                     the manifest's transfer_method; training printed each one's error),\n"
    "                     vcgan (through the networks), direct (each target vertex takes the\n"
    "                     deformation of the source vertex its rest lies on; autodt baseline --help)\n"
    "                     retrieval (the target shape paired with the nearest training source shape)\n"
    "                     examples (direct, corrected by what the training pairs hold beyond it)\n"
    "                     or blend (direct where it carries the motion the target's examples show,\n"
    "                     the networks where it does not: a part the source lacks)\n"
    "  --threads N        worker threads (default: all cores)\n"
    "  --json             one JSON object: frames, output, files, ms_per_frame, seconds, method\n",
    {{"model"}, {"input", true, true}, {"output"}, {"no-root-motion", false}, {"no-rigid-parts", false}, {"method"}, {"threads"}, {"json", false}},
    0,
    0,
    run_transfer}));

}  // namespace autodt::cli
