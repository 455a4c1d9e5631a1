// autodt match SOURCE_SET TARGET_SET --output M.csv: the pose correspondence training uses.
#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "autodt/acap/acap.h"
#include "autodt/core/error.h"
#include "autodt/direct/direct_match.h"
#include "autodt/io/staged_output.h"
#include "autodt/match/correspondence.h"
#include "autodt/mesh/shape_set.h"
#include "autodt/vcgan/config.h"
#include "autodt/io/json_text.h"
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
  const double max_rank = args.get_double("direct-max-rank", DirectConfig{}.max_rank);
  if (!(max_rank >= 0 && max_rank <= 1)) throw UsageError("--direct-max-rank must lie in [0, 1]");
  if (t.size() < 2) throw UsageError("match: the target set " + args.positional[1] + " needs at least 2 shapes");
  ProgressDisplay display(false, isatty(STDERR_FILENO) != 0, false);
  const DirectTransfer direct(s.shapes[rest_s], s.F, t.shapes[rest_t], t.F);
  const DirectCorrespondence dc =
      correspond_with_direct(direct, s.shapes, t.shapes, max_rank, threads, display.callback());
  display.finish();
  const Correspondence& c = dc.correspondence;
  std::fprintf(stderr,
               "match: direct transfer comes out nearest to the relative views' partner for %.0f%% of the source "
               "shapes (median rank %.1f of %d, %s --direct-max-rank); the distortion of the sets' pose "
               "distances: %.5f by the relative views alone, %s: %s\n",
               100 * dc.fit.top1, dc.fit.median_rank, dc.fit.target_shapes,
               dc.fit.rank_share() < max_rank ? "below" : "not below", dc.views_distortion,
               dc.summed_distortion < 0 ? "the sum not solved" : ("with the direct term " + std::to_string(dc.summed_distortion).substr(0, 7)).c_str(),
               dc.direct_term ? "its rigid errors join the cross term" : "the relative views stay alone");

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
    const nlohmann::json j = {{"alpha", c.alpha},
                              {"epsilon", c.epsilon},
                              {"hubness", CorrespondenceOptions{}.hubness},
                              {"direct_term", dc.direct_term},
                              {"direct_fit", {{"median_rank", dc.fit.median_rank}, {"top1", dc.fit.top1}}},
                              {"views_distortion", dc.views_distortion},
                              {"summed_distortion", dc.summed_distortion},
                              {"partners", partners},
                              {"candidates", candidates}};
    std::cout << json_text(j, 2) << "\n";
  }
  return 0;
}

}  // namespace

AUTODT_REGISTER_COMMAND((CommandSpec{
    "match",
    "which target shape answers which source shape: the pose correspondence training uses (CSV)",
    "usage: autodt match SOURCE_SET TARGET_SET --output M.csv [--json] [--rest-source FILE|INDEX]\n"
    "                    [--rest-target FILE|INDEX] [--direct-max-rank R] [--threads N]\n\n"
    "Pairs the poses of two characters that share nothing (no correspondences, landmarks or paired\n"
    "shapes): a fused Gromov-Wasserstein coupling of the two sets' own pose distances (ACAP features,\n"
    "each set against its rest shape) and a cross-character term, how each shape's light field\n"
    "views changed from its own rest shape, compared at the same cameras (double-centred), the\n"
    "weight of that term chosen for this pair by an unsupervised criterion (the distortion of the\n"
    "sets' own pose distances by the partner map). The rest meshes are then mapped onto each other\n"
    "and each source shape carried across (see autodt baseline direct); the rigid errors of those\n"
    "transfers against the target shapes join the cross term, the coupling solved again, where\n"
    "direct transfer fits the pair (each source shape carried across comes out near its partner)\n"
    "or where the sum distorts the pose distances no more than the views alone. Writes the matrix in\n"
    "lfd-matrix's CSV format: a header row with an empty first cell and the target's file names,\n"
    "then one row per source file: its name, then its distances to the target shapes (lower is more\n"
    "alike; a source shape's partner is its row's minimum). Both sets should face the same way.\n\n"
    "  --output M.csv      the file to write (replaced atomically)\n"
    "  --json              print each source shape's chosen partner, the chosen weight (alpha) and\n"
    "                      entropic epsilon, the direct fit, both distortions, whether the\n"
    "                      direct term joined, and every candidate tried, as one JSON object\n"
    "  --direct-max-rank R the direct fit's median rank, as a share of the target shapes, below\n"
    "                      which the direct term joins whatever the distortions (default:\n"
    "                      training's direct.max_rank 0.1; 0: relative views alone)\n"
    "  --rest-source, --rest-target   each set's rest shape (index or file name; default the first)\n"
    "  --threads N         worker threads (default: all cores)\n",
    {{"output", true},
     {"json", false},
     {"rest-source", true},
     {"rest-target", true},
     {"direct-max-rank", true},
     {"threads", true}},
    2,
    2,
    run_match}));

}  // namespace autodt::cli
