// autodt lfd-descriptor MESH --output D.lfd: the 4,700-byte light field descriptor of a mesh.
#include "autodt/core/error.h"
#include "command.h"
#include "autodt/lfd/lfd.h"
#include "autodt/mesh/mesh.h"

namespace autodt::cli {
namespace {

int run_lfd_descriptor(const Args& args) {
  const std::string output = args.required("output");
  const Mesh mesh = read_mesh(args.positional[0]);
  auto renderer = make_renderer();
  write_lfd_descriptor(output, lfd_descriptor(mesh.V, mesh.F, *renderer));
  return 0;
}

}  // namespace

AUTODT_REGISTER_COMMAND((CommandSpec{
    "lfd-descriptor",
    "write the light field descriptor of a mesh (a .lfd cache file)",
    "usage: autodt lfd-descriptor MESH --output D.lfd\n\n"
    "Renders the mesh's 100 silhouettes (10 light fields x 10 views, 256 x 256) and writes their\n"
    "descriptor: 4,700 bytes (per view 35 ART, 10 Fourier, circularity, eccentricity) after a 16-byte\n"
    "header (\"AUTODTLF\", format version, byte count). `autodt lfd` accepts the file in place of the mesh.\n\n"
    "  --output D.lfd   the file to write (replaced atomically)\n",
    {{"output", true}},
    1,
    1,
    run_lfd_descriptor}));

}  // namespace autodt::cli
