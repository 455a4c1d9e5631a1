// Per-silhouette features of the light field descriptor (internal to autodt_lfd).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "autodt/lfd/lfd.h"

namespace autodt::lfd_detail {

// A binary image as the original program reads it from GL: index y * size + x with y = 0 the
// bottom row, 1 = foreground. Keeping its row order keeps its contour tracing identical.
struct Mask {
  int size = 0;
  std::vector<std::uint8_t> fg;
};

// The 10 x 47 bytes of one light field from its 10 silhouettes (ART shares one disc radius across
// the light field, so the views are described together). `out` receives view-major bytes.
void describe_light_field(const std::array<Mask, kLfdViews>& views, std::uint8_t* out);

}  // namespace autodt::lfd_detail
