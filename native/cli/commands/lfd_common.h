// Helpers shared by the lfd* commands: progress on stderr.
#pragma once

#include <unistd.h>

#include <cstdio>
#include "autodt/lfd/lfd.h"
#include "autodt/mesh/mesh.h"

namespace autodt::cli {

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
