// autodt baseline METHOD: the reference methods a learned transfer must beat.
#include <unistd.h>

#include <cstdio>
#include <iostream>

#include <nlohmann/json.hpp>

#include "autodt/core/error.h"
#include "autodt/direct/direct_transfer.h"
#include "autodt/eval/baselines.h"
#include "autodt/io/staged_output.h"
#include "autodt/lfd/lfd.h"
#include "autodt/mesh/shape_set.h"
#include "autodt/vcgan/config.h"
#include "autodt/io/json_text.h"
#include "command.h"
#include "progress_display.h"

namespace fs = std::filesystem;

namespace autodt::cli {
namespace {

int run_baseline(const Args& args) {
  const std::string method = args.positional[0];
  if (method != "nearest-lfd" && method != "pca" && method != "rest-pose" && method != "direct")
    throw UsageError("unknown baseline '" + method + "' (known: direct, nearest-lfd, pca, rest-pose)");
  const bool needs_source = method == "pca" || method == "direct";
  if (!needs_source && args.has("source")) throw UsageError("--source is only for the pca and direct baselines");
  if (method != "pca" && args.has("components")) throw UsageError("--components is only for the pca baseline");
  if (method != "direct" && args.has("align-rounds")) throw UsageError("--align-rounds is only for the direct baseline");
  SurfaceMapOptions map_options;  // training's (the fast preset's) unless given
  map_options.alignment_rounds = static_cast<int>(
      args.get_int("align-rounds", preset_config(Preset::fast).direct.align_rounds, 0, 100));
  const int threads = thread_count(args);
  const std::string target_path = args.required("target"), input_path = args.required("input");
  const std::string output = args.required("output");
  const ShapeSet target = load_shape_set(target_path, ShapeSetOptions{needs_source ? 2 : 1});
  const ShapeSet input = load_shape_set(input_path, ShapeSetOptions{1});
  const std::vector<std::string> output_names = obj_output_names(input.paths, input.names);

  // Ctrl-C cancels at the next shape; the staged output is then discarded, leaving DIR as it was.
  const ScopedInterrupt interrupt;
  const CancelToken& cancel = interrupt.token();
  StagedDirectory staged(output);
  nlohmann::json results = nlohmann::json::array();
  nlohmann::json fit_json;  // direct: how well it fits the pair (autodt/direct/direct_transfer.h)
  if (method == "rest-pose") {
    for (std::size_t i = 0; i < input.names.size(); ++i) {
      write_obj(staged.file(output_names[i]), target.shapes.front(), target.F);
      results.push_back({{"input", input.names[i]}, {"output", output_names[i]}});
    }
  } else if (method == "nearest-lfd") {
    ProgressDisplay display(false, isatty(STDERR_FILENO) != 0, false);
    const auto input_lfd = lfd_descriptors(input.shapes, input.F, threads, display.callback(), &cancel);
    const auto target_lfd = lfd_descriptors(target.shapes, target.F, threads, display.callback(), &cancel);
    display.finish();
    std::vector<int> distances;
    const auto chosen = eval::nearest_lfd(input_lfd, target_lfd, &distances, threads, &cancel);
    for (std::size_t i = 0; i < chosen.size(); ++i) {
      write_obj(staged.file(output_names[i]), target.shapes[chosen[i]], target.F);
      results.push_back({{"input", input.names[i]},
                         {"output", output_names[i]},
                         {"chosen", target.names[chosen[i]]},
                         {"lfd", distances[i]}});
    }
  } else {
    const ShapeSet source = load_shape_set(args.required("source"));
    if (input.vertex_count() != source.vertex_count() || input.F != source.F)
      throw Error("input " + input_path + " has " + std::to_string(input.vertex_count()) + " vertices per shape" +
                  (input.vertex_count() == source.vertex_count() ? " but another face list" : "") + ", the source set " +
                  args.required("source") + " has " + std::to_string(source.vertex_count()) +
                  " (the input must have the source's connectivity)");
    if (method == "direct") {
      const DirectTransfer direct(source.shapes.front(), source.F, target.shapes.front(), target.F, map_options);
      const DirectFit fit = direct_fit(direct, source.shapes, target.shapes, threads, &cancel);
      const std::vector<MatrixX3d> out = direct.transfer(input.shapes, threads, &cancel);
      for (int i = 0; i < input.size(); ++i) {
        write_obj(staged.file(output_names[i]), out[i], target.F);
        results.push_back({{"input", input.names[i]}, {"output", output_names[i]}});
      }
      fit_json = {{"median_rank", fit.median_rank}, {"top1", fit.top1}, {"target_shapes", fit.target_shapes}};
      if (!args.has("json"))
        std::printf("direct: fit: %.0f%% of the source set's shapes come out nearest to their partner by the pose "
                    "correspondence, median rank %.1f of %d target shapes (training goes direct below "
                    "direct.max_rank of them)\n",
                    100 * fit.top1, fit.median_rank, fit.target_shapes);
    } else {
      const int components = static_cast<int>(args.get_int("components", 0, 0, 100000));
      const eval::PcaTransfer pca(source, target, components, threads);
      for (int i = 0; i < input.size(); ++i) {
        cancel.throw_if_cancelled();
        write_obj(staged.file(output_names[i]), pca.transfer(input.shapes[i]), target.F);
        results.push_back({{"input", input.names[i]}, {"output", output_names[i]}});
      }
      if (!args.has("json"))
        std::printf("pca: %d weights copied (source set %d directions, target set %d)\n", pca.components(),
                    pca.source_pca().size(), pca.target_pca().size());
    }
  }
  std::string report;  // made before anything moves into place, so that nothing can fail after
  if (args.has("json")) {
    nlohmann::json summary{{"method", method}, {"output", output}, {"shapes", results}};
    if (!fit_json.is_null()) summary["fit"] = fit_json;
    report = json_text(summary) + "\n";
  }
  staged.commit();
  if (args.has("json")) {
    std::cout << report;
  } else {
    for (const auto& r : results)
      if (r.contains("chosen"))
        std::printf("%s -> %s (LFD %d)\n", r["input"].get<std::string>().c_str(), r["chosen"].get<std::string>().c_str(),
                    r["lfd"].get<int>());
    std::printf("%s: wrote %zu shapes to %s\n", method.c_str(), results.size(), output.c_str());
  }
  return 0;
}

}  // namespace

AUTODT_REGISTER_COMMAND((CommandSpec{
    "baseline",
    "reference transfers to compare with: direct, nearest-lfd, pca, rest-pose",
    "usage: autodt baseline nearest-lfd --target SET --input SET --output DIR [--threads N] [--json]\n"
    "       autodt baseline pca --source SET --target SET --input SET --output DIR [--components K]\n"
    "                           [--threads N] [--json]\n"
    "       autodt baseline rest-pose --target SET --input SET --output DIR [--json]\n"
    "       autodt baseline direct --source SET --target SET --input SET --output DIR [--align-rounds N]\n"
    "                              [--threads N] [--json]\n\n"
    "Each writes one target-connectivity OBJ per input mesh into DIR, named like the input (with .obj),\n"
    "so that `autodt evaluate --pred DIR --truth ...` scores it. The comparisons of Fig. 20 of the paper:\n"
    "  nearest-lfd  for each input, the target set's shape with the smallest light field distance to it\n"
    "               (retrieval: it cannot make a new shape). Input and target may differ in connectivity.\n"
    "  pca          PCA of each set's ACAP features (relative to its first shape); the input's\n"
    "               standardised weights on the source directions are copied onto the target's and the\n"
    "               result reconstructed on the target rest mesh. The input needs the source's\n"
    "               connectivity.\n"
    "  rest-pose    the target's first (rest) shape for every input: the error of doing nothing.\n"
    "  direct       deformation transfer without learning: each target vertex takes the ACAP deformation\n"
    "               (rotation and stretch relative to the rest) of the source vertex nearest to it in\n"
    "               position and normal once both rest shapes (the sets' first shapes, in corresponding\n"
    "               poses, sharing an up axis and a facing) are normalised and the target's aligned\n"
    "               onto the source's (scaled per axis, then moved by a smooth displacement field).\n"
    "               Prints its fit: each shape\n"
    "               of the source set transferred so, the rank of its partner by the pose\n"
    "               correspondence (autodt match) among the target shapes ordered by distance to it\n"
    "               (training goes direct when the median is below direct.max_rank of the target\n"
    "               shapes). The input needs the source's connectivity.\n\n"
    "  --source SET      the source training set (pca, direct)\n"
    "  --target SET      the target training set\n"
    "  --input SET       the shapes to transfer (a folder or one mesh)\n"
    "  --output DIR      where to write (files of the same name are replaced, others kept)\n"
    "  --components K    principal directions per set (default 0: all)\n"
    "  --align-rounds N  rounds of alignment of the two rest meshes before the vertices are paired\n"
    "                    (direct.align_rounds; default 12 as training's, 0: only normalised)\n"
    "  --threads N       worker threads (default: all cores)\n"
    "  --json            a JSON summary: method, output, shapes [{input, output, chosen, lfd}], and for\n"
    "                    direct the fit {median_rank, top1, target_shapes}\n",
    {{"source"}, {"target"}, {"input"}, {"output"}, {"components"}, {"align-rounds"}, {"threads"}, {"json", false}},
    1,
    1,
    run_baseline}));

}  // namespace autodt::cli
