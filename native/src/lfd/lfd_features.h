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

// What the features of a view need of its silhouette, measured once: bounding box, pixel count and
// row extents.
struct ViewGeometry {
  bool empty = true;
  double cx = 0, cy = 0;  // middle of the silhouette's pixel bounding box
  long count = 0;
  int min_x = 0, max_x = -1, min_y = 0, max_y = -1;
  std::vector<int> first, last;  // per row of the box: extreme foreground columns (first > last: none)
};

// value * scale cast to a byte as the original program casts it (negative and NaN give 0, at most 255).
std::uint8_t quantise(double value, double scale);

// The kLfdFourierBytes Fourier magnitudes of the view's outer contour (lfd_contour.cpp): the
// program's contour tracer, its merging of multi-part silhouettes (growing, filling, thinning back),
// then the magnitudes of the centroid-distance signal relative to its DC term. Thread-safe (each
// thread keeps its own buffers).
void contour_fourier(const Mask& m, const ViewGeometry& g, std::uint8_t* out);

// The 10 x 47 bytes of one light field from its 10 silhouettes (ART shares one disc radius across
// the light field, so the views are described together). `out` receives view-major bytes.
void describe_light_field(const std::array<Mask, kLfdViews>& views, std::uint8_t* out);

}  // namespace autodt::lfd_detail
