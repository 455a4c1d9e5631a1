// autodt lfd A B: the light field distance between two meshes (or cached descriptors).
#include <array>
#include <filesystem>
#include <iostream>
#include <vector>

#include <nlohmann/json.hpp>

#include "command.h"
#include "autodt/lfd/lfd.h"
#include "autodt/mesh/mesh.h"

namespace autodt::cli {
namespace {

int run_lfd(const Args& args) {
  // Meshes are described in parallel; cached descriptors are only read.
  std::vector<Mesh> meshes;
  std::array<LfdDescriptor, 2> d;
  std::array<int, 2> slot{-1, -1};
  for (int i = 0; i < 2; ++i) {
    const std::filesystem::path p = args.positional[static_cast<std::size_t>(i)];
    if (p.extension() == ".lfd") {
      d[i] = read_lfd_descriptor(p);
    } else {
      slot[i] = static_cast<int>(meshes.size());
      meshes.push_back(read_mesh(p));
    }
  }
  const auto computed = lfd_descriptors(meshes, 2);
  for (int i = 0; i < 2; ++i)
    if (slot[i] >= 0) d[i] = computed[static_cast<std::size_t>(slot[i])];
  const int distance = lfd_distance(d[0], d[1]);
  if (args.has("json"))
    std::cout << nlohmann::json{{"lfd", distance}}.dump() << "\n";
  else
    std::cout << distance << "\n";
  return 0;
}

}  // namespace

AUTODT_REGISTER_COMMAND((CommandSpec{
    "lfd",
    "light field distance between two meshes (Chen et al. 2003, as 3DRetrieval v1.8)",
    "usage: autodt lfd A B [--json]\n\n"
    "A and B are mesh files (.obj .off .ply .stl) or descriptor files written by lfd-descriptor (.lfd).\n"
    "Prints the integer light field distance: 0 for a shape against itself, about 1,000 for similar\n"
    "shapes, 8,000 to 18,000 for different objects. Invariant to translation and uniform scale, only\n"
    "roughly to rotation (as the original program).\n\n"
    "  --json   print {\"lfd\": N}\n",
    {{"json", false}},
    2,
    2,
    run_lfd}));

}  // namespace autodt::cli
