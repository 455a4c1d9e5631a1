// autodt render SET_OR_FILES... --output sheet.png: a contact sheet of shaded meshes.
#include <cstdio>
#include <sstream>

#include "autodt/core/error.h"
#include "autodt/eval/contact_sheet.h"
#include "autodt/mesh/shape_set.h"
#include "autodt/render/renderer.h"
#include "command.h"

namespace fs = std::filesystem;

namespace autodt::cli {
namespace {

Eigen::Vector3d parse_view(const std::string& text) {
  std::stringstream in(text);
  Eigen::Vector3d v;
  char c1 = 0, c2 = 0;
  if (!(in >> v.x() >> c1 >> v.y() >> c2 >> v.z()) || c1 != ',' || c2 != ',' || !in.eof() || v.norm() == 0 ||
      !v.allFinite())
    throw UsageError("--view needs a non-zero direction X,Y,Z, got '" + text + "'");
  return v;
}

int run_render(const Args& args) {
  const std::string output = args.required("output");
  const int columns = static_cast<int>(args.get_int("columns", 8, 1, 1000));
  eval::SheetOptions options;
  options.cell = static_cast<int>(args.get_int("cell", 192, 32, 4096));
  if (args.has("flat")) options.shading = Shading::Flat;
  if (auto view = args.get("view")) options.view = parse_view(*view);
  const auto& labels = args.all("label");

  // A folder is a row (its first `columns` meshes); consecutive mesh files share a row.
  std::vector<eval::SheetRow> rows;
  bool last_was_file = false;
  for (const auto& argument : args.positional) {
    const fs::path path(argument);
    if (!fs::exists(path)) throw Error(argument + ": no such file or folder");
    if (fs::is_directory(path)) {
      std::vector<fs::path> files;
      for (const auto& entry : fs::directory_iterator(path))
        if (entry.is_regular_file() && is_mesh_file(entry.path())) files.push_back(entry.path());
      if (files.empty()) throw Error(argument + ": folder holds no mesh files");
      std::sort(files.begin(), files.end(),
                [](const fs::path& a, const fs::path& b) { return natural_less(a.filename().string(), b.filename().string()); });
      eval::SheetRow row;
      row.label = path.lexically_normal().string();
      if (static_cast<int>(files.size()) > columns)
        row.label += " (first " + std::to_string(columns) + " of " + std::to_string(files.size()) + ")";
      for (int i = 0; i < std::min<int>(columns, static_cast<int>(files.size())); ++i) {
        row.meshes.push_back(read_mesh(files[i]));
        row.captions.push_back(files[i].filename().string());
      }
      rows.push_back(std::move(row));
      last_was_file = false;
    } else {
      if (!is_mesh_file(path)) throw Error(argument + ": not a mesh file (.obj .off .ply .stl)");
      if (!last_was_file || static_cast<int>(rows.back().meshes.size()) >= columns) rows.push_back({"files", {}, {}});
      rows.back().meshes.push_back(read_mesh(path));
      rows.back().captions.push_back(path.filename().string());
      last_was_file = true;
    }
  }
  if (labels.size() > rows.size())
    throw UsageError(std::to_string(labels.size()) + " --label values for " + std::to_string(rows.size()) + " rows");
  for (std::size_t i = 0; i < labels.size(); ++i) rows[i].label = labels[i];
  auto renderer = make_renderer();
  const Image sheet = eval::contact_sheet(rows, *renderer, options);
  write_png(output, sheet);
  std::printf("wrote %s (%d x %d, %zu rows)\n", output.c_str(), sheet.width, sheet.height, rows.size());
  return 0;
}

}  // namespace

AUTODT_REGISTER_COMMAND((CommandSpec{
    "render",
    "a contact sheet (PNG) of shaded meshes, one row per set",
    "usage: autodt render SET_OR_FILES... --output SHEET.png [--columns N] [--cell PX] [--flat]\n"
    "                     [--view X,Y,Z] [--label TEXT]...\n\n"
    "Each folder becomes a row of its first N meshes (natural order); consecutive mesh files given one\n"
    "by one share a row. Every row has one fixed orthographic camera framing all its meshes, so rows of\n"
    "source, truth and each method's output line up for comparison. Rendered offscreen (OSMesa).\n\n"
    "  --output FILE   the PNG to write (required)\n"
    "  --columns N     meshes per row (default 8)\n"
    "  --cell PX       pixels per mesh (default 192)\n"
    "  --flat          flat shading (default smooth)\n"
    "  --view X,Y,Z    direction towards the camera (default 0.45,0.35,1: from +z, a little from the\n"
    "                  front (+x) and above (+y))\n"
    "  --label TEXT    row labels in order (default: the folder names); repeatable\n",
    {{"output"}, {"columns"}, {"cell"}, {"flat", false}, {"view"}, {"label", true, true}},
    1,
    -1,
    run_render}));

}  // namespace autodt::cli
