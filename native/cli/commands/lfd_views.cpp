// autodt lfd-views MESH --output DIR: the 100 silhouettes that the light field descriptor compares.
#include <cstdio>

#include "autodt/io/staged_output.h"
#include "command.h"
#include "autodt/lfd/lfd.h"
#include "autodt/mesh/mesh.h"

namespace autodt::cli {
namespace {

int run_lfd_views(const Args& args) {
  const std::string output = args.required("output");
  const Mesh mesh = read_mesh(args.positional[0]);
  auto renderer = make_renderer();
  const std::vector<Image> views = lfd_silhouettes(mesh.V, mesh.F, *renderer);
  StagedDirectory dir(output);
  for (int lf = 0; lf < kLfdLightFields; ++lf)
    for (int v = 0; v < kLfdViews; ++v) {
      char name[32];
      std::snprintf(name, sizeof name, "lf%d_view%d.png", lf, v);
      write_png(dir.file(name), views[static_cast<std::size_t>(lf * kLfdViews + v)]);
    }
  dir.commit();
  return 0;
}

}  // namespace

AUTODT_REGISTER_COMMAND((CommandSpec{
    "lfd-views",
    "write the 100 light field silhouettes of a mesh as PNG images",
    "usage: autodt lfd-views MESH --output DIR\n\n"
    "Writes lfK_viewM.png (K light field 0..9, M view 0..9): the 256 x 256 silhouettes of the normalised\n"
    "mesh (white = covered) exactly as the descriptor sees them, so that a person can check what is\n"
    "compared. DIR is created; files of the same names are replaced, others kept.\n\n"
    "  --output DIR   the folder to write into\n",
    {{"output", true}},
    1,
    1,
    run_lfd_views}));

}  // namespace autodt::cli
