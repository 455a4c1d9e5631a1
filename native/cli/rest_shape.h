// The `--rest FILE|INDEX` choice shared by the ACAP commands.
#pragma once

#include <filesystem>
#include <string>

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
    return set.shapes[index];
  }
  const Mesh mesh = read_mesh(choice);
  if (mesh.V.rows() != set.vertex_count())
    throw Error(choice + ": rest shape has " + std::to_string(mesh.V.rows()) + " vertices, the set " +
                std::to_string(set.vertex_count()));
  if (mesh.F != set.F) throw Error(choice + ": rest shape's face list differs from the set's");
  if (label) *label = choice;
  return mesh.V;
}

}  // namespace autodt::cli
