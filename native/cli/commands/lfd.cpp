// autodt lfd A B: the light field distance between two meshes (or cached descriptors).
#include <iostream>

#include <nlohmann/json.hpp>

#include "command.h"
#include "lfd_common.h"

namespace autodt::cli {
namespace {

int run_lfd(const Args& args) {
  auto renderer = make_renderer();
  const LfdDescriptor a = lfd_descriptor_of(args.positional[0], *renderer);
  const LfdDescriptor b = lfd_descriptor_of(args.positional[1], *renderer);
  const int d = lfd_distance(a, b);
  if (args.has("json"))
    std::cout << nlohmann::json{{"lfd", d}}.dump() << "\n";
  else
    std::cout << d << "\n";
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
