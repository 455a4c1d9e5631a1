// Arguments shared by the ACAP commands: `--rest FILE|INDEX` and the feature options.
#pragma once

#include <filesystem>
#include <string>

#include "autodt/acap/acap.h"
#include "autodt/core/error.h"
#include "autodt/mesh/shape_set.h"
#include "command.h"

namespace autodt::cli {

// The rest shape named by --rest: a member of the set (index or file name; default the first
// shape) or another mesh file with the set's connectivity. `label` describes it in messages.
inline MatrixX3d rest_shape(const Args& args, const ShapeSet& set, std::string* label = nullptr) {
  const std::string choice = args.get_or("rest", "0");
  int index = -1;
  try {
    index = resolve_rest_index(set, choice);
  } catch (const UsageError&) {
    if (!std::filesystem::is_regular_file(choice)) throw;
  }
  if (index >= 0) {
    if (label) *label = set.names[index];
    check_rest_shape(set.shapes[index], set.F,
                     "rest shape " + (index < static_cast<int>(set.paths.size()) ? set.paths[index].string() : set.names[index]));
    return set.shapes[index];
  }
  const Mesh mesh = read_mesh(choice);
  if (mesh.V.rows() != set.vertex_count())
    throw Error(choice + ": rest shape has " + std::to_string(mesh.V.rows()) + " vertices, the set " +
                std::to_string(set.vertex_count()));
  if (mesh.F != set.F) throw Error(choice + ": rest shape's face list differs from the set's");
  check_rest_shape(mesh.V, mesh.F, "rest shape " + choice);
  if (label) *label = choice;
  return mesh.V;
}

// AcapOptions from --sweeps, --normal-edge-scale, --refine and --consistency vectors|paper.
inline AcapOptions acap_options(const Args& args) {
  AcapOptions options;
  options.max_refinement_sweeps = static_cast<int>(args.get_int("sweeps", options.max_refinement_sweeps, 0, 1000000));
  options.normal_edge_scale = args.get_double("normal-edge-scale", options.normal_edge_scale);
  if (!(options.normal_edge_scale > 0.0) || options.normal_edge_scale > 1e3)
    throw UsageError("--normal-edge-scale must be a positive number");
  options.refine_integrable = args.has("refine");
  const std::string consistency = args.get_or("consistency", "vectors");
  if (consistency == "paper")
    options.consistency = AcapConsistency::kAxesThenCycles;
  else if (consistency != "vectors")
    throw UsageError("--consistency must be 'vectors' or 'paper', got '" + consistency + "'");
  return options;
}

}  // namespace autodt::cli
