// autodt match SOURCE_SET TARGET_SET --output M.csv: the pose correspondence training uses.
#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "autodt/acap/acap.h"
#include "autodt/core/error.h"
#include "autodt/io/staged_output.h"
#include "autodt/match/correspondence.h"
#include "autodt/mesh/shape_set.h"
#include "command.h"
#include "autodt/lfd/lfd.h"
#include "matrix_csv.h"
#include "progress_display.h"

namespace autodt::cli {
namespace {

int run_match(const Args& args) {
  const std::string output = args.required("output");
  const int threads = thread_count(args);
  const ShapeSet s = load_shape_set(args.positional[0]);
  const ShapeSet t = load_shape_set(args.positional[1]);
  const int rest_s = resolve_rest_index(s, args.get_or("rest-source", "0"));
  const int rest_t = resolve_rest_index(t, args.get_or("rest-target", "0"));
  ProgressDisplay display(false, isatty(STDERR_FILENO) != 0, false);
  const Correspondence c =
      correspond_shapes(s.shapes, s.shapes[rest_s], s.F, t.shapes, t.shapes[rest_t], t.F, threads, display.callback());
  display.finish();

  write_file_atomically(output, matrix_csv(s.names, t.names, [&](std::size_t i, std::size_t j) {
                          char number[32];
                          std::snprintf(number, sizeof number, "%.6g", c.distance(i, j));
                          return std::string(number);
                        }));

  if (args.has("json")) {
    nlohmann::json partners = nlohmann::json::array(), candidates = nlohmann::json::array();
    for (int i = 0; i < s.size(); ++i) partners.push_back({{"source", s.names[i]}, {"target", t.names[c.partner[i]]}});
    for (const auto& k : c.candidates) {
      candidates.push_back({{"alpha", k.alpha}, {"epsilon", k.epsilon}, {"gw_term", k.gw_term},
                            {"linear_term", k.linear_term}, {"score", k.score}});
    }
    const nlohmann::json j = {{"alpha", c.alpha}, {"epsilon", c.epsilon}, {"hubness", CorrespondenceOptions{}.hubness},
                              {"partners", partners}, {"candidates", candidates}};
    std::cout << j.dump(2) << "\n";
  }
  return 0;
}

}  // namespace

AUTODT_REGISTER_COMMAND((CommandSpec{
    "match",
    "which target shape answers which source shape: the pose correspondence training uses (CSV)",
    "usage: autodt match SOURCE_SET TARGET_SET --output M.csv [--json] [--rest-source FILE|INDEX]\n"
    "                    [--rest-target FILE|INDEX] [--threads N]\n\n"
    "Pairs the poses of two characters that share nothing (no correspondences, landmarks or paired\n"
    "shapes): a fused Gromov-Wasserstein coupling of the two sets' own pose distances (ACAP features,\n"
    "each set against its rest shape) and a cross-character term, how each shape's light field\n"
    "views changed from its own rest shape, compared at the same cameras (double-centred), the\n"
    "weight of that term chosen for this pair by an unsupervised criterion. Writes the matrix in\n"
    "lfd-matrix's CSV format: a header row with an empty first cell and the target's file names,\n"
    "then one row per source file: its name, then its distances to the target shapes (lower is more\n"
    "alike; a source shape's partner is its row's minimum). Both sets should face the same way.\n\n"
    "  --output M.csv      the file to write (replaced atomically)\n"
    "  --json              print each source shape's chosen partner, the chosen weight (alpha) and\n"
    "                      entropic epsilon, and every candidate tried, as one JSON object\n"
    "  --rest-source, --rest-target   each set's rest shape (index or file name; default the first)\n"
    "  --threads N         worker threads (default: all cores)\n",
    {{"output", true}, {"json", false}, {"rest-source", true}, {"rest-target", true}, {"threads", true}},
    2,
    2,
    run_match}));

}  // namespace autodt::cli
