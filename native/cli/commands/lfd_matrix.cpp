// autodt lfd-matrix SET_A SET_B --output M.csv: light field distances between two shape sets.
#include <unistd.h>

#include <sstream>

#include "autodt/core/error.h"
#include "autodt/io/staged_output.h"
#include "autodt/mesh/shape_set.h"
#include "command.h"
#include "autodt/lfd/lfd.h"
#include "matrix_csv.h"
#include "progress_display.h"

namespace autodt::cli {
namespace {

int run_lfd_matrix(const Args& args) {
  const std::string output = args.required("output");
  const int threads = thread_count(args);
  const ShapeSet a = load_shape_set(args.positional[0], ShapeSetOptions{1});
  const ShapeSet b = load_shape_set(args.positional[1], ShapeSetOptions{1});
  ProgressDisplay display(false, isatty(STDERR_FILENO) != 0, false);
  const auto da = lfd_descriptors(a.shapes, a.F, threads, display.callback());
  const auto db = lfd_descriptors(b.shapes, b.F, threads, display.callback());
  display.finish();
  const auto d = lfd_distance_matrix(da, db, threads);
  write_file_atomically(output, matrix_csv(a.names, b.names, [&](std::size_t i, std::size_t j) { return std::to_string(d[i][j]); }));
  return 0;
}

}  // namespace

AUTODT_REGISTER_COMMAND((CommandSpec{
    "lfd-matrix",
    "light field distances between every shape of one set and every shape of another (CSV)",
    "usage: autodt lfd-matrix SET_A SET_B --output M.csv [--threads N]\n\n"
    "SET_A and SET_B are folders of meshes (natural sort order; the shapes of a set share one face\n"
    "list) or single mesh files. Computes each shape's light field descriptor once (in parallel), then\n"
    "all N_A x N_B distances, and writes a CSV: a header row with an empty first cell and B's file\n"
    "names, then one row per file of A: its name, then its integer distances to B's shapes.\n\n"
    "  --output M.csv   the file to write (replaced atomically)\n"
    "  --threads N      worker threads (default: all cores)\n",
    {{"output", true}, {"threads", true}},
    2,
    2,
    run_lfd_matrix}));

}  // namespace autodt::cli
