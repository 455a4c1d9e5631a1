// Helpers shared by the lfd* commands: reading a mesh or a cached descriptor, progress on stderr.
#pragma once

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "autodt/lfd/lfd.h"
#include "autodt/mesh/mesh.h"
#include "autodt/render/renderer.h"

namespace autodt::cli {

// A descriptor from a .lfd cache file (see lfd.h) or computed from a mesh file.
inline LfdDescriptor lfd_descriptor_of(const std::filesystem::path& path, Renderer& renderer) {
  if (path.extension() == ".lfd") return read_lfd_descriptor(path);
  const Mesh mesh = read_mesh(path);
  return lfd_descriptor(mesh.V, mesh.F, renderer);
}

// "lfd 12/96 ..." on one refreshed stderr line when stderr is a terminal; nothing otherwise.
inline ProgressCallback lfd_progress_line() {
  if (!::isatty(2)) return {};
  return [](const ProgressEvent& e) {
    std::fprintf(stderr, "\r%s: %ld/%ld %s (%.0f s left)   ", e.stage.c_str(), e.iteration, e.total,
                 e.message.c_str(), e.eta_s < 0 ? 0.0 : e.eta_s);
    if (e.iteration == e.total) std::fprintf(stderr, "\n");
  };
}

}  // namespace autodt::cli
