// autodt info SET: what a shape set is made of.
#include <cstdio>
#include <iostream>

#include <nlohmann/json.hpp>

#include "autodt/core/error.h"
#include "autodt/mesh/mesh_report.h"
#include "autodt/mesh/part_ties.h"
#include "autodt/mesh/rigid_parts.h"
#include "autodt/mesh/shape_set.h"
#include "autodt/io/json_text.h"
#include "command.h"

namespace autodt::cli {
namespace {

int run_info(const Args& args) {
  const ShapeSet set = load_shape_set(args.positional[0], ShapeSetOptions{1});
  const MeshReport r = mesh_report(set.shapes[0], set.F);
  // How training would tie the parts, or why it refuses them (a vertex of no face, a degenerate part).
  PartTies ties;
  std::string refused;
  try {
    ties = part_ties(set.shapes[0], set.F, {}, set.names.front());
  } catch (const Error& e) {
    refused = e.what();
  }
  // The rigid pieces training would find with the default parts.rigid_vertices and parts.rigid_bend.
  const std::vector<int> rigid = refused.empty() ? find_rigid_parts(set.shapes[0], set.shapes, ties) : std::vector<int>{};
  std::string warning;
  if (!refused.empty())
    warning = refused + " (training refuses it)";
  else if (!ties.all_within_reach()) {
    char line[200];
    std::snprintf(line, sizeof line,
                  "%d of the %d parts touch no other part within reach (%g%% of the diagonal): each is tied to the "
                  "nearest surface instead", ties.floating, ties.parts, 100 * PartTieOptions{}.reach);
    warning = line;
  }
  if (args.has("json")) {
    nlohmann::json j = {{"shapes", set.size()},
                        {"vertices", r.vertices},
                        {"faces", r.faces},
                        {"edges", r.edges},
                        {"components", r.components},
                        {"unreferenced_vertices", r.unreferenced_vertices},
                        {"boundary_edges", r.boundary_edges},
                        {"nonmanifold_edges", r.nonmanifold_edges},
                        {"degenerate_faces", r.degenerate_faces},
                        {"bbox_min", {r.bbox_min.x(), r.bbox_min.y(), r.bbox_min.z()}},
                        {"bbox_max", {r.bbox_max.x(), r.bbox_max.y(), r.bbox_max.z()}},
                        {"bbox_diagonal", r.bbox_diagonal()},
                        {"parts", refused.empty() ? ties.parts : r.components},
                        {"ties", static_cast<int>(ties.edges.rows())},
                        {"floating_parts", ties.floating},
                        {"rigid_parts", static_cast<int>(rigid.size())}};
    if (!warning.empty()) j["warning"] = warning;
    std::cout << json_text(j) << "\n";
    return 0;
  }
  std::printf("shapes               %d (first: %s)\n", set.size(), set.names.front().c_str());
  std::printf("vertices             %d\n", r.vertices);
  std::printf("faces                %d\n", r.faces);
  std::printf("edges                %d\n", r.edges);
  std::printf("components           %d\n", r.components);
  if (refused.empty() && ties.parts > 1)
    std::printf("parts                %s; %s\n", describe_parts(ties).c_str(), describe_rigid_parts(rigid, ties.part).c_str());
  else if (refused.empty())
    std::printf("parts                %s\n", describe_parts(ties).c_str());
  std::printf("unreferenced vertices %d\n", r.unreferenced_vertices);
  std::printf("boundary edges       %d\n", r.boundary_edges);
  std::printf("non-manifold edges   %d\n", r.nonmanifold_edges);
  std::printf("degenerate faces     %d\n", r.degenerate_faces);
  std::printf("bounding box         [%g %g %g] .. [%g %g %g] (diagonal %g)\n", r.bbox_min.x(), r.bbox_min.y(),
              r.bbox_min.z(), r.bbox_max.x(), r.bbox_max.y(), r.bbox_max.z(), r.bbox_diagonal());
  if (!warning.empty()) std::printf("warning: %s\n", warning.c_str());
  return 0;
}

}  // namespace

AUTODT_REGISTER_COMMAND((CommandSpec{
    "info",
    "vertex, face and component counts of a shape set (or one mesh)",
    "usage: autodt info SET [--json]\n\n"
    "SET is a folder of meshes (.obj .off .ply .stl, natural sort order) or one mesh file.\n"
    "Prints the shape count and, for the first shape, vertex/face/edge counts, connected components,\n"
    "boundary and non-manifold edges, degenerate faces and the bounding box. Every shape of the set is\n"
    "read and checked (same connectivity, finite coordinates). A mesh of several parts (connected\n"
    "components) also gets how training ties them into one body (parts, ties), and one warning line\n"
    "when a part touches no other within reach (it is tied to the nearest surface) or cannot be tied\n"
    "(a vertex of no face, a part of zero area: training refuses the set), and how many parts are\n"
    "rigid pieces by training's default parts.rigid_vertices and parts.rigid_bend over the set's shapes\n"
    "(they follow a transfer as rigid bodies; --json: rigid_parts).\n\n"
    "  --json   one JSON object instead of the table\n",
    {{"json", false}},
    1,
    1,
    run_info}));

}  // namespace autodt::cli
