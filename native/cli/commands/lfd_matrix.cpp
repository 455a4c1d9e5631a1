// autodt lfd-matrix SET_A SET_B --output M.csv: light field distances between two shape sets.
#include <unistd.h>

#include <sstream>

#include "autodt/core/error.h"
#include "autodt/io/staged_output.h"
#include "autodt/mesh/shape_set.h"
#include "command.h"
#include "autodt/lfd/lfd.h"
#include "progress_display.h"

namespace autodt::cli {
namespace {

// CSV fields are file names: quote those that need it.
std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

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
  std::ostringstream csv;
  for (const auto& name : b.names) csv << "," << csv_field(name);
  csv << "\n";
  for (std::size_t i = 0; i < d.size(); ++i) {
    csv << csv_field(a.names[i]);
    for (int v : d[i]) csv << "," << v;
    csv << "\n";
  }
  write_file_atomically(output, csv.str());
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
