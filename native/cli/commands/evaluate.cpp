// autodt evaluate --pred DIR --truth DIR: mean per-vertex error of a transfer against ground truth;
// with --sequence, also the jitter of a transferred animation against its source.
#include <cstdio>
#include <iostream>
#include <optional>

#include <nlohmann/json.hpp>

#include "autodt/core/error.h"
#include "autodt/eval/evaluate.h"
#include "autodt/mesh/shape_set.h"
#include "autodt/io/json_text.h"
#include "command.h"

namespace autodt::cli {
namespace {

// The rest shape that scales a sequence's jitter: the mesh named by --OPTION, else the sequence's
// first frame in natural order.
MatrixX3d rest_of(const Args& args, const std::string& option, const std::string& sequence) {
  if (const auto file = args.get(option)) return read_mesh(*file).V;
  return load_shape_set(sequence, ShapeSetOptions{1}).shapes.front();
}

int run_evaluate(const Args& args) {
  const std::string pred = args.required("pred");
  const std::optional<std::string> truth = args.get("truth"), sequence = args.get("sequence");
  if (!truth && !sequence) throw UsageError("missing --truth (or --sequence, to measure jitter only)");
  if (!sequence && (args.has("source-rest") || args.has("target-rest")))
    throw UsageError("--source-rest and --target-rest go with --sequence");
  std::optional<eval::Evaluation> e;
  if (truth) e = eval::evaluate_folders(pred, *truth);
  std::optional<eval::SequenceJitter> jitter, truth_jitter;
  if (sequence) {
    const MatrixX3d source_rest = rest_of(args, "source-rest", *sequence);
    const MatrixX3d target_rest = rest_of(args, "target-rest", pred);
    jitter = eval::evaluate_sequence(pred, *sequence, source_rest, target_rest);
    if (truth) truth_jitter = eval::evaluate_sequence(*truth, *sequence, source_rest, target_rest);
  }
  if (args.has("json")) {
    nlohmann::json j = nlohmann::json::object();
    if (e) {
      nlohmann::json per_shape = nlohmann::json::array();
      for (const auto& s : e->per_shape) {
        per_shape.push_back({{"name", s.name}, {"error", s.error}, {"error_rigid", s.error_rigid}});
        if (!s.part_error_rigid.empty()) per_shape.back()["part_error_rigid"] = s.part_error_rigid;
      }
      j = {{"shapes", e->per_shape.size()},
           {"mean_error", e->mean_error},
           {"mean_error_rigid", e->mean_error_rigid},
           {"per_shape", per_shape},
           {"unmatched_predictions", e->unmatched_predictions}};
      if (!e->part_mean_error_rigid.empty()) {
        j["part_mean_error_rigid"] = e->part_mean_error_rigid;
        j["part_neighbour_error_rigid"] = e->part_neighbour_error_rigid;
      }
    }
    if (jitter) {
      j["jitter"] = {{"frames", jitter->frames},
                     {"prediction", jitter->prediction},
                     {"source", jitter->source},
                     {"ratio", jitter->ratio}};
      if (truth_jitter) j["jitter"]["truth"] = truth_jitter->prediction;
    }
    std::cout << json_text(j) << "\n";
    return 0;
  }
  if (e) {
    std::printf("%-24s %12s %12s\n", "shape", "error", "rigid error");
    for (const auto& s : e->per_shape) std::printf("%-24s %12.6f %12.6f\n", s.name.c_str(), s.error, s.error_rigid);
    std::printf("%-24s %12.6f %12.6f\n", ("mean of " + std::to_string(e->per_shape.size())).c_str(), e->mean_error,
                e->mean_error_rigid);
    if (!e->part_mean_error_rigid.empty()) {
      // Below the table (scripts find its "mean of" line by how it starts).
      std::printf("rigid error per part (of %zu):", e->part_mean_error_rigid.size());
      for (double x : e->part_mean_error_rigid) std::printf(" %.6f", x);
      std::printf("\n");
      std::size_t worst = 0, above = 0;
      const auto drift = [&](std::size_t k) {
        const double n = e->part_neighbour_error_rigid[k];
        return n > 0 ? e->part_mean_error_rigid[k] / n : 1.0;
      };
      for (std::size_t k = 0; k < e->part_neighbour_error_rigid.size(); ++k) {
        if (drift(k) > drift(worst)) worst = k;
        above += drift(k) > 2.0;
      }
      std::printf("drift per part (its rigid error over that of the %d nearest vertices of other parts): at most "
                  "%.2f (part %zu), %zu of %zu above 2\n",
                  eval::kPartNeighbours, drift(worst), worst, above, e->part_neighbour_error_rigid.size());
    }
    if (!e->unmatched_predictions.empty())
      std::printf("note: %zu prediction files have no truth and were ignored (first: %s)\n",
                  e->unmatched_predictions.size(), e->unmatched_predictions.front().c_str());
  }
  if (jitter) {
    std::printf("jitter of %d frames: prediction %.6f  source %.6f  ratio %.3f", jitter->frames, jitter->prediction,
                jitter->source, jitter->ratio);
    if (truth_jitter) std::printf("  truth %.6f", truth_jitter->prediction);
    std::printf("\n");
  }
  return 0;
}

}  // namespace

AUTODT_REGISTER_COMMAND((CommandSpec{
    "evaluate",
    "mean per-vertex error of predicted shapes against ground truth; jitter of an animation",
    "usage: autodt evaluate --pred DIR --truth DIR [--json]\n"
    "       autodt evaluate --pred DIR [--truth DIR] --sequence SOURCE_DIR [--source-rest MESH]\n"
    "                       [--target-rest MESH] [--json]\n\n"
    "Every mesh in --truth is compared with the mesh of the same name (extension aside) in --pred;\n"
    "both must have the same vertex count and order. Both are scaled so that the truth fits a unit\n"
    "cube (1 / largest side of the truth's bounding box, per shape), then the mean vertex distance is\n"
    "measured (a) after moving the prediction's centroid onto the truth's ('error') and (b) after the\n"
    "least-squares rigid motion of the prediction (Kabsch) ('rigid error'). Prints each shape and the\n"
    "means. Predictions without a truth are ignored (and listed). A truth of several parts (connected\n"
    "components: eyes, boots) also gets each part's mean rigid error, its vertices after the whole's\n"
    "rigid motion ('rigid error per part'; --json: part_mean_error_rigid, per shape part_error_rigid),\n"
    "and the same error of its neighbours, the 100 vertices of other parts nearest to it in the first\n"
    "truth (--json: part_neighbour_error_rigid): a part drifting from the surface it sits on has a\n"
    "larger error than its neighbours ('drift per part', the largest ratio and how many exceed 2).\n\n"
    "With --sequence, --pred is the transfer of the animation SOURCE_DIR (its frames in natural order\n"
    "of the file names, each predicted under the same name), and the jitter of both is reported: the\n"
    "mean over interior frames and vertices of |x[t-1] - 2 x[t] + x[t+1]|, divided by the bounding-box\n"
    "diagonal of that character's rest shape, and the ratio prediction / source (1: as smooth as the\n"
    "source). With --truth as well, also the truth's jitter (what a perfect transfer would show).\n\n"
    "  --pred DIR          predicted meshes (e.g. the output of autodt transfer or a baseline)\n"
    "  --truth DIR         ground truth meshes (e.g. target_truth/ of autodt generate)\n"
    "  --sequence DIR      the source animation --pred was transferred from (e.g. source_walk/)\n"
    "  --source-rest MESH  the source character's rest shape (default: the first source frame)\n"
    "  --target-rest MESH  the target character's rest shape (default: the first predicted frame)\n"
    "  --json              one JSON object: shapes, mean_error, mean_error_rigid, per_shape [{name,\n"
    "                      error, error_rigid}], unmatched_predictions (with --truth); jitter {frames,\n"
    "                      prediction, source, ratio[, truth]} (with --sequence)\n",
    {{"pred"}, {"truth"}, {"sequence"}, {"source-rest"}, {"target-rest"}, {"json", false}},
    0,
    0,
    run_evaluate}));

}  // namespace autodt::cli
