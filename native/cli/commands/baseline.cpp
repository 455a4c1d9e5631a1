// autodt baseline METHOD: the reference methods a learned transfer must beat.
#include <unistd.h>

#include <cstdio>
#include <iostream>

#include <nlohmann/json.hpp>

#include "autodt/core/error.h"
#include "autodt/eval/baselines.h"
#include "autodt/io/staged_output.h"
#include "autodt/lfd/lfd.h"
#include "autodt/mesh/shape_set.h"
#include "command.h"
#include "progress_display.h"

namespace fs = std::filesystem;

namespace autodt::cli {
namespace {

std::string output_name(const std::string& input_name) { return fs::path(input_name).stem().string() + ".obj"; }

int run_baseline(const Args& args) {
  const std::string method = args.positional[0];
  if (method != "nearest-lfd" && method != "pca" && method != "rest-pose")
    throw UsageError("unknown baseline '" + method + "' (known: nearest-lfd, pca, rest-pose)");
  if (method != "pca" && args.has("source")) throw UsageError("--source is only for the pca baseline");
  if (method != "pca" && args.has("components")) throw UsageError("--components is only for the pca baseline");
  const int threads = thread_count(args);
  const std::string target_path = args.required("target"), input_path = args.required("input");
  const std::string output = args.required("output");
  const ShapeSet target = load_shape_set(target_path, ShapeSetOptions{method == "pca" ? 2 : 1});
  const ShapeSet input = load_shape_set(input_path, ShapeSetOptions{1});

  // Ctrl-C cancels at the next shape; the staged output is then discarded, leaving DIR as it was.
  const ScopedInterrupt interrupt;
  const CancelToken& cancel = interrupt.token();
  StagedDirectory staged(output);
  nlohmann::json results = nlohmann::json::array();
  if (method == "rest-pose") {
    for (const auto& name : input.names) {
      write_obj(staged.file(output_name(name)), target.shapes.front(), target.F);
      results.push_back({{"input", name}, {"output", output_name(name)}});
    }
  } else if (method == "nearest-lfd") {
    ProgressDisplay display(false, isatty(STDERR_FILENO) != 0, false);
    const auto input_lfd = lfd_descriptors(input.shapes, input.F, threads, display.callback(), &cancel);
    const auto target_lfd = lfd_descriptors(target.shapes, target.F, threads, display.callback(), &cancel);
    display.finish();
    std::vector<int> distances;
    const auto chosen = eval::nearest_lfd(input_lfd, target_lfd, &distances, threads, &cancel);
    for (std::size_t i = 0; i < chosen.size(); ++i) {
      write_obj(staged.file(output_name(input.names[i])), target.shapes[chosen[i]], target.F);
      results.push_back({{"input", input.names[i]},
                         {"output", output_name(input.names[i])},
                         {"chosen", target.names[chosen[i]]},
                         {"lfd", distances[i]}});
    }
  } else {
    const ShapeSet source = load_shape_set(args.required("source"));
    if (input.vertex_count() != source.vertex_count())
      throw Error("input " + input_path + " has " + std::to_string(input.vertex_count()) + " vertices per shape, the source set " +
                  args.required("source") + " has " + std::to_string(source.vertex_count()) +
                  " (the input must have the source's connectivity)");
    const int components = static_cast<int>(args.get_int("components", 0, 0, 100000));
    const eval::PcaTransfer pca(source, target, components, threads);
    for (int i = 0; i < input.size(); ++i) {
      cancel.throw_if_cancelled();
      write_obj(staged.file(output_name(input.names[i])), pca.transfer(input.shapes[i]), target.F);
      results.push_back({{"input", input.names[i]}, {"output", output_name(input.names[i])}});
    }
    if (!args.has("json"))
      std::printf("pca: %d weights copied (source set %d directions, target set %d)\n", pca.components(),
                  pca.source_pca().size(), pca.target_pca().size());
  }
  staged.commit();
  if (args.has("json")) {
    std::cout << nlohmann::json{{"method", method}, {"output", output}, {"shapes", results}}.dump() << "\n";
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
    "reference transfers to compare with: nearest-lfd, pca, rest-pose",
    "usage: autodt baseline nearest-lfd --target SET --input SET --output DIR [--threads N] [--json]\n"
    "       autodt baseline pca --source SET --target SET --input SET --output DIR [--components K]\n"
    "                           [--threads N] [--json]\n"
    "       autodt baseline rest-pose --target SET --input SET --output DIR [--json]\n\n"
    "Each writes one target-connectivity OBJ per input mesh into DIR, named like the input (with .obj),\n"
    "so that `autodt evaluate --pred DIR --truth ...` scores it. The comparisons of Fig. 20 of the paper:\n"
    "  nearest-lfd  for each input, the target set's shape with the smallest light field distance to it\n"
    "               (retrieval: it cannot make a new shape). Input and target may differ in connectivity.\n"
    "  pca          PCA of each set's ACAP features (relative to its first shape); the input's\n"
    "               standardised weights on the source directions are copied onto the target's and the\n"
    "               result reconstructed on the target rest mesh. The input needs the source's\n"
    "               connectivity.\n"
    "  rest-pose    the target's first (rest) shape for every input: the error of doing nothing.\n\n"
    "  --source SET      the source training set (pca)\n"
    "  --target SET      the target training set\n"
    "  --input SET       the shapes to transfer (a folder or one mesh)\n"
    "  --output DIR      where to write (files of the same name are replaced, others kept)\n"
    "  --components K    principal directions per set (default 0: all)\n"
    "  --threads N       worker threads (default: all cores)\n"
    "  --json            a JSON summary: method, output, shapes [{input, output, chosen, lfd}]\n",
    {{"source"}, {"target"}, {"input"}, {"output"}, {"components"}, {"threads"}, {"json", false}},
    1,
    1,
    run_baseline}));

}  // namespace autodt::cli
