// autodt evaluate --pred DIR --truth DIR: mean per-vertex error of a transfer against ground truth.
#include <cstdio>
#include <iostream>

#include <nlohmann/json.hpp>

#include "autodt/eval/evaluate.h"
#include "command.h"

namespace autodt::cli {
namespace {

int run_evaluate(const Args& args) {
  const eval::Evaluation e = eval::evaluate_folders(args.required("pred"), args.required("truth"));
  if (args.has("json")) {
    nlohmann::json per_shape = nlohmann::json::array();
    for (const auto& s : e.per_shape)
      per_shape.push_back({{"name", s.name}, {"error", s.error}, {"error_rigid", s.error_rigid}});
    nlohmann::json j = {{"shapes", e.per_shape.size()},
                        {"mean_error", e.mean_error},
                        {"mean_error_rigid", e.mean_error_rigid},
                        {"per_shape", per_shape},
                        {"unmatched_predictions", e.unmatched_predictions}};
    std::cout << j.dump() << "\n";
    return 0;
  }
  std::printf("%-24s %12s %12s\n", "shape", "error", "rigid error");
  for (const auto& s : e.per_shape) std::printf("%-24s %12.6f %12.6f\n", s.name.c_str(), s.error, s.error_rigid);
  std::printf("%-24s %12.6f %12.6f\n", ("mean of " + std::to_string(e.per_shape.size())).c_str(), e.mean_error,
              e.mean_error_rigid);
  if (!e.unmatched_predictions.empty())
    std::printf("note: %zu prediction files have no truth and were ignored (first: %s)\n",
                e.unmatched_predictions.size(), e.unmatched_predictions.front().c_str());
  return 0;
}

}  // namespace

AUTODT_REGISTER_COMMAND((CommandSpec{
    "evaluate",
    "mean per-vertex error of predicted shapes against ground truth",
    "usage: autodt evaluate --pred DIR --truth DIR [--json]\n\n"
    "Every mesh in --truth is compared with the mesh of the same name (extension aside) in --pred;\n"
    "both must have the same vertex count and order. Both are scaled so that the truth fits a unit\n"
    "cube (1 / largest side of the truth's bounding box, per shape), then the mean vertex distance is\n"
    "measured (a) after moving the prediction's centroid onto the truth's ('error') and (b) after the\n"
    "least-squares rigid motion of the prediction (Kabsch) ('rigid error'). Prints each shape and the\n"
    "means. Predictions without a truth are ignored (and listed).\n\n"
    "  --pred DIR    predicted meshes (e.g. the output of autodt transfer or a baseline)\n"
    "  --truth DIR   ground truth meshes (e.g. target_truth/ of autodt generate)\n"
    "  --json        one JSON object: shapes, mean_error, mean_error_rigid, per_shape [{name, error,\n"
    "                error_rigid}], unmatched_predictions\n",
    {{"pred"}, {"truth"}, {"json", false}},
    0,
    0,
    run_evaluate}));

}  // namespace autodt::cli
