// The 47 bytes of a silhouette, as 3DRetrieval v1.8 computes them (shared/specs/lfd.md, section 3):
// MPEG-7 angular radial transform magnitudes sampled from a 101 x 101 table, Fourier magnitudes of
// the traced outer contour (with the program's merging of multi-part silhouettes; lfd_contour.cpp),
// circularity and eccentricity, each quantised to a byte.
#include "lfd_features.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace autodt::lfd_detail {
namespace {

constexpr double kPi = 3.14159265358979323846;

// ---------------------------------------------------------------------------------------------
// ART. The basis cos(pi r rho) exp(-i p phi), p = 0..11, r = 0..2, is tabulated on a 101 x 101
// grid over the unit disc (radius 50 cells, zero outside) and read with bilinear interpolation.
// Interpolation is linear in the table, so instead of interpolating 36 complex values per pixel we
// splat each pixel's four bilinear weights into a grid and take one dot product per coefficient
// with the table: the same sums, at a cost independent of the pixel count.
constexpr int kArtAngular = 12;
constexpr int kArtRadial = 3;
constexpr int kArtLutRadius = 50;
constexpr int kArtLutSize = 2 * kArtLutRadius + 1;  // 101
constexpr int kArtGrid = kArtLutSize + 1;           // padded: index 101 is reached with weight 0
constexpr int kArtValues = kArtAngular * kArtRadial * 2;  // real and imaginary parts

struct ArtTable {
  // values[(x * kArtGrid + y) * kArtValues + (p * kArtRadial + r) * 2 + {0 real, 1 imaginary}]
  std::vector<double> values;
  ArtTable() : values(static_cast<std::size_t>(kArtGrid) * kArtGrid * kArtValues, 0.0) {
    for (int x = 0; x < kArtLutSize; ++x)
      for (int y = 0; y < kArtLutSize; ++y) {
        const double radius = std::hypot(x - kArtLutRadius, y - kArtLutRadius);
        if (!(radius < kArtLutRadius)) continue;
        const double angle = std::atan2(y - kArtLutRadius, x - kArtLutRadius);
        double* cell = &values[(static_cast<std::size_t>(x) * kArtGrid + y) * kArtValues];
        for (int p = 0; p < kArtAngular; ++p)
          for (int r = 0; r < kArtRadial; ++r) {
            const double radial = std::cos(radius * kPi * r / kArtLutRadius);
            cell[(p * kArtRadial + r) * 2 + 0] = radial * std::cos(angle * p);
            cell[(p * kArtRadial + r) * 2 + 1] = radial * std::sin(angle * p);
          }
      }
  }
};

const ArtTable& art_table() {
  static const ArtTable table;
  return table;
}

// Bounding box, pixel count and row extents in one pass; all later loops stay inside the box.
void measure(const Mask& m, ViewGeometry& g) {
  g.empty = true;
  g.count = 0;
  g.min_y = m.size;
  g.max_y = -1;
  g.min_x = m.size;
  g.max_x = -1;
  g.first.assign(static_cast<std::size_t>(m.size), m.size);
  g.last.assign(static_cast<std::size_t>(m.size), -1);
  for (int y = 0; y < m.size; ++y) {
    const std::uint8_t* row = &m.fg[static_cast<std::size_t>(y) * m.size];
    const void* hit = std::memchr(row, 1, static_cast<std::size_t>(m.size));
    if (!hit) continue;
    const int first = static_cast<int>(static_cast<const std::uint8_t*>(hit) - row);
    int last = m.size - 1;
    while (!row[last]) --last;
    long count = 0;
    for (int x = first; x <= last; ++x) count += row[x];
    g.first[y] = first;
    g.last[y] = last;
    g.count += count;
    g.min_y = std::min(g.min_y, y);
    g.max_y = y;
    g.min_x = std::min(g.min_x, first);
    g.max_x = std::max(g.max_x, last);
  }
  if (g.count == 0) return;
  g.empty = false;
  g.cx = (g.min_x + g.max_x) / 2.0;
  g.cy = (g.min_y + g.max_y) / 2.0;
}

// The largest distance from a view's centre to its foreground, over the light field. Along a row
// the distance is convex in x, so each row's extreme pixels suffice.
double light_field_radius(const std::array<ViewGeometry, kLfdViews>& g) {
  double radius = 0;
  for (const ViewGeometry& v : g) {
    if (v.empty) continue;
    for (int y = v.min_y; y <= v.max_y; ++y) {
      if (v.first[y] > v.last[y]) continue;
      radius = std::max(radius, std::hypot(v.first[y] - v.cx, y - v.cy));
      radius = std::max(radius, std::hypot(v.last[y] - v.cx, y - v.cy));
    }
  }
  return radius;
}

void art(const Mask& m, const ViewGeometry& g, double to_table, std::vector<double>& weight, std::uint8_t* out) {
  if (g.empty) {
    std::fill(out, out + kLfdArtBytes, 0);
    return;
  }
  weight.assign(static_cast<std::size_t>(kArtGrid) * kArtGrid, 0.0);
  int lo_x = kArtGrid, hi_x = -1, lo_y = kArtGrid, hi_y = -1;
  for (int y = g.min_y; y <= g.max_y; ++y) {
    const std::uint8_t* row = &m.fg[static_cast<std::size_t>(y) * m.size];
    const double ty = (y - g.cy) * to_table + kArtLutRadius;
    const int iy = std::clamp(static_cast<int>(ty), 0, kArtLutSize - 1);
    const double fy = ty - iy;
    for (int x = g.first[y]; x <= g.last[y]; ++x) {
      if (!row[x]) continue;
      const double tx = (x - g.cx) * to_table + kArtLutRadius;
      const int ix = std::clamp(static_cast<int>(tx), 0, kArtLutSize - 1);
      const double fx = tx - ix;
      double* w = &weight[static_cast<std::size_t>(ix) * kArtGrid + iy];
      w[0] += (1 - fx) * (1 - fy);
      w[1] += (1 - fx) * fy;
      w[kArtGrid] += fx * (1 - fy);
      w[kArtGrid + 1] += fx * fy;
      lo_x = std::min(lo_x, ix);
      hi_x = std::max(hi_x, ix + 1);
      lo_y = std::min(lo_y, iy);
      hi_y = std::max(hi_y, iy + 1);
    }
  }
  double sum[kArtValues] = {};
  const double* table = art_table().values.data();
  for (int x = lo_x; x <= hi_x; ++x)
    for (int y = lo_y; y <= hi_y; ++y) {
      const double w = weight[static_cast<std::size_t>(x) * kArtGrid + y];
      if (w == 0) continue;
      const double* cell = table + (static_cast<std::size_t>(x) * kArtGrid + y) * kArtValues;
      for (int k = 0; k < kArtValues; ++k) sum[k] += w * cell[k];
    }
  double magnitude[kArtAngular][kArtRadial];
  for (int p = 0; p < kArtAngular; ++p)
    for (int r = 0; r < kArtRadial; ++r)
      magnitude[p][r] = std::hypot(sum[(p * kArtRadial + r) * 2] / g.count, sum[(p * kArtRadial + r) * 2 + 1] / g.count);
  const double norm = magnitude[0][0];
  int k = 0;
  for (int r = 1; r < kArtRadial; ++r) out[k++] = quantise(magnitude[0][r] / norm, 256);
  for (int p = 1; p < kArtAngular; ++p)
    for (int r = 0; r < kArtRadial; ++r) out[k++] = quantise(magnitude[p][r] / norm, 256);
}


std::uint8_t circularity(const Mask& m, const ViewGeometry& g) {
  if (g.empty) return 0;
  long perimeter = 0;
  const int s = m.size;
  for (int y = g.min_y; y <= g.max_y; ++y)
    for (int x = g.first[y]; x <= g.last[y]; ++x) {
      if (!m.fg[static_cast<std::size_t>(y) * s + x]) continue;
      bool edge = false;
      for (int dy = -1; dy <= 1 && !edge; ++dy)
        for (int dx = -1; dx <= 1 && !edge; ++dx) {
          const int nx = x + dx, ny = y + dy;
          if (nx < 0 || ny < 0 || nx >= s || ny >= s) continue;  // the frame is not background
          edge = !m.fg[static_cast<std::size_t>(ny) * s + nx];
        }
      perimeter += edge;
    }
  if (perimeter == 0) return 0;
  const double c = std::min(1.0, 4 * kPi * static_cast<double>(g.count) / (static_cast<double>(perimeter) * perimeter));
  return quantise(c, 256);
}

std::uint8_t eccentricity(const Mask& m, const ViewGeometry& g) {
  if (g.count < 2) return 0;
  double i11 = 0, i02 = 0, i20 = 0;
  for (int y = g.min_y; y <= g.max_y; ++y)
    for (int x = g.first[y]; x <= g.last[y]; ++x)
      if (m.fg[static_cast<std::size_t>(y) * m.size + x]) {
        const double dx = x - g.cx, dy = y - g.cy;
        i02 += dy * dy;
        i11 += dx * dy;
        i20 += dx * dx;
      }
  const double e = std::min(1.0, ((i20 - i02) * (i20 - i02) + 4 * i11 * i11) / ((i20 + i02) * (i20 + i02)));
  return quantise(e, 256);
}

}  // namespace

std::uint8_t quantise(double value, double scale) {
  const double scaled = scale * value;
  if (!(scaled >= 0)) return 0;  // NaN (a degenerate normalisation) gives 0, as the original's cast
  return scaled >= 255 ? 255 : static_cast<std::uint8_t>(static_cast<int>(scaled));
}

void describe_light_field(const std::array<Mask, kLfdViews>& views, std::uint8_t* out) {
  thread_local std::array<ViewGeometry, kLfdViews> g;
  thread_local std::vector<double> art_weight;
  for (int v = 0; v < kLfdViews; ++v) measure(views[v], g[v]);
  const double radius = light_field_radius(g);
  // A light field of single pixels has radius 0: every pixel then sits at the table's centre.
  const double to_table = radius > 0 ? kArtLutRadius / radius : 0.0;
  for (int v = 0; v < kLfdViews; ++v) {
    std::uint8_t* o = out + v * kLfdBytesPerView;
    art(views[v], g[v], to_table, art_weight, o);
    contour_fourier(views[v], g[v], o + kLfdArtBytes);
    o[kLfdArtBytes + kLfdFourierBytes] = circularity(views[v], g[v]);
    o[kLfdArtBytes + kLfdFourierBytes + 1] = eccentricity(views[v], g[v]);
  }
}

}  // namespace autodt::lfd_detail
