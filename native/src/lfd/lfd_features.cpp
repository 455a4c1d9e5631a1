// The 47 bytes of a silhouette, as 3DRetrieval v1.8 computes them (shared/specs/lfd.md, section 3):
// MPEG-7 angular radial transform magnitudes sampled from a 101 x 101 table, Fourier magnitudes of
// the traced outer contour (with the program's merging of multi-part silhouettes), circularity and
// eccentricity, each quantised to a byte.
#include "lfd_features.h"

#include <algorithm>
#include <cmath>
#include <deque>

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

std::uint8_t quantise(double value, double scale) {
  const double scaled = scale * value;
  if (!(scaled >= 0)) return 0;  // NaN (a degenerate normalisation) gives 0, as the original's cast
  return scaled >= 255 ? 255 : static_cast<std::uint8_t>(static_cast<int>(scaled));
}

struct ViewGeometry {
  bool empty = true;
  double cx = 0, cy = 0;  // middle of the silhouette's pixel bounding box
  long count = 0;
};

ViewGeometry geometry(const Mask& m) {
  ViewGeometry g;
  int min_x = m.size, max_x = -1, min_y = m.size, max_y = -1;
  for (int y = 0; y < m.size; ++y) {
    const std::uint8_t* row = &m.fg[static_cast<std::size_t>(y) * m.size];
    for (int x = 0; x < m.size; ++x)
      if (row[x]) {
        min_x = std::min(min_x, x);
        max_x = std::max(max_x, x);
        min_y = std::min(min_y, y);
        max_y = std::max(max_y, y);
        ++g.count;
      }
  }
  if (g.count == 0) return g;
  g.empty = false;
  g.cx = (min_x + max_x) / 2.0;
  g.cy = (min_y + max_y) / 2.0;
  return g;
}

// The largest distance from a view's centre to its foreground, over the light field. Along a row
// the distance is convex in x, so each row's extreme pixels suffice.
double light_field_radius(const std::array<Mask, kLfdViews>& views, const std::array<ViewGeometry, kLfdViews>& g) {
  double radius = 0;
  for (int v = 0; v < kLfdViews; ++v) {
    if (g[v].empty) continue;
    const Mask& m = views[v];
    for (int y = 0; y < m.size; ++y) {
      const std::uint8_t* row = &m.fg[static_cast<std::size_t>(y) * m.size];
      int first = -1, last = -1;
      for (int x = 0; x < m.size; ++x)
        if (row[x]) {
          if (first < 0) first = x;
          last = x;
        }
      if (first < 0) continue;
      radius = std::max(radius, std::hypot(first - g[v].cx, y - g[v].cy));
      radius = std::max(radius, std::hypot(last - g[v].cx, y - g[v].cy));
    }
  }
  return radius;
}

void art(const Mask& m, const ViewGeometry& g, double to_table, std::uint8_t* out) {
  if (g.empty) {
    std::fill(out, out + kLfdArtBytes, 0);
    return;
  }
  std::vector<double> weight(static_cast<std::size_t>(kArtGrid) * kArtGrid, 0.0);
  int lo_x = kArtGrid, hi_x = -1, lo_y = kArtGrid, hi_y = -1;
  for (int y = 0; y < m.size; ++y) {
    const std::uint8_t* row = &m.fg[static_cast<std::size_t>(y) * m.size];
    const double ty = (y - g.cy) * to_table + kArtLutRadius;
    const int iy = std::clamp(static_cast<int>(ty), 0, kArtLutSize - 1);
    const double fy = ty - iy;
    for (int x = 0; x < m.size; ++x) {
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

// ---------------------------------------------------------------------------------------------
// Contour tracing: the program's square tracer (Pavlidis' algorithm) starting at the first
// foreground pixel in raster order and facing down (+y). Directions: 0 +y, 1 +x, 2 -y, 3 -x. In
// each direction it tries the pixels front-left, front, front-right; stepping front-left turns
// left. Pixels outside the image count as background.
struct Point {
  int x, y;
};

class Tracer {
public:
  explicit Tracer(int size) : size_(size), on_contour_(static_cast<std::size_t>(size) * size) {}

  // Traces the contour of `img` into points(); returns the point count (the start point counted
  // again on return), or -1 when there is no foreground, the start pixel is isolated, or the trace
  // does not close.
  int trace(const std::vector<std::uint8_t>& img) {
    points_.clear();
    int start = -1;
    for (std::size_t i = 0; i < img.size(); ++i)
      if (img[i]) {
        start = static_cast<int>(i);
        break;
      }
    if (start < 0) return -1;
    std::fill(on_contour_.begin(), on_contour_.end(), 0);
    auto fg = [&](int x, int y) {
      return x >= 0 && y >= 0 && x < size_ && y < size_ && img[static_cast<std::size_t>(y) * size_ + x];
    };
    const int sx = start % size_, sy = start / size_;
    // The three start configurations where the trace may return to the start before visiting a
    // part reachable only through it (background below the start, foreground below-left and
    // below-right or right): do not stop when arriving back there facing +x.
    const bool may_lose = fg(sx - 1, sy + 1) && !fg(sx, sy + 1) && (fg(sx + 1, sy + 1) || fg(sx + 1, sy));
    static const int front[4][2] = {{0, 1}, {1, 0}, {0, -1}, {-1, 0}};
    int x = sx, y = sy, dir = 0;
    add(x, y);
    const std::size_t limit = static_cast<std::size_t>(size_) * size_;
    while (points_.size() < limit) {
      bool moved = false;
      for (int turn = 0; turn < 4 && !moved; ++turn) {
        const int fx = front[dir][0], fy = front[dir][1];
        const int lx = front[(dir + 3) % 4][0], ly = front[(dir + 3) % 4][1];  // left of dir
        const int cand[3][2] = {{fx + lx, fy + ly}, {fx, fy}, {fx - lx, fy - ly}};
        for (int i = 0; i < 3; ++i)
          if (fg(x + cand[i][0], y + cand[i][1])) {
            x += cand[i][0];
            y += cand[i][1];
            if (i == 0) dir = (dir + 3) % 4;
            add(x, y);
            moved = true;
            break;
          }
        if (!moved) dir = (dir + 1) % 4;
      }
      if (!moved) return -1;
      if (x == sx && y == sy && (!may_lose || dir != 1)) return static_cast<int>(points_.size());
    }
    return -1;
  }

  const std::vector<Point>& points() const { return points_; }
  const std::vector<std::uint8_t>& on_contour() const { return on_contour_; }

private:
  void add(int x, int y) {
    points_.push_back({x, y});
    on_contour_[static_cast<std::size_t>(y) * size_ + x] = 1;
  }
  int size_;
  std::vector<std::uint8_t> on_contour_;
  std::vector<Point> points_;
};

// True when more than 5% of the foreground lies outside the last traced contour: the pixels that
// the image frame reaches through 4-connected non-contour pixels.
bool is_multi_part(const std::vector<std::uint8_t>& on_contour, const std::vector<std::uint8_t>& img, int size) {
  std::vector<std::uint8_t> outside(img.size(), 0);
  std::deque<int> queue;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x)
      if (x == 0 || y == 0 || x == size - 1 || y == size - 1) {
        outside[static_cast<std::size_t>(y) * size + x] = 1;
        queue.push_back(y * size + x);
      }
  while (!queue.empty()) {
    const int i = queue.front();
    queue.pop_front();
    const int x = i % size, y = i / size;
    const int nb[4][2] = {{x - 1, y}, {x + 1, y}, {x, y - 1}, {x, y + 1}};
    for (const auto& n : nb) {
      if (n[0] < 1 || n[1] < 1 || n[0] > size - 2 || n[1] > size - 2) continue;
      const std::size_t j = static_cast<std::size_t>(n[1]) * size + n[0];
      if (outside[j] || on_contour[j]) continue;
      outside[j] = 1;
      queue.push_back(static_cast<int>(j));
    }
  }
  long inside = 0, out = 0;
  for (std::size_t i = 0; i < img.size(); ++i)
    if (img[i]) (outside[i] ? out : inside) += 1;
  return !(static_cast<double>(inside) / static_cast<double>(inside + out) > 0.95);
}

// Grows the foreground by a structuring element (offsets), away from a 2-pixel frame as the
// original does.
void grow(std::vector<std::uint8_t>& img, int size, const std::vector<Point>& element) {
  const std::vector<std::uint8_t> before = img;
  for (int y = 2; y < size - 2; ++y)
    for (int x = 2; x < size - 2; ++x) {
      std::uint8_t& p = img[static_cast<std::size_t>(y) * size + x];
      if (p) continue;
      for (const Point& e : element)
        if (before[static_cast<std::size_t>(y + e.y) * size + x + e.x]) {
          p = 1;
          break;
        }
    }
}

void grow_3x3(std::vector<std::uint8_t>& img, int size) {
  std::vector<Point> e;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) e.push_back({dx, dy});
  grow(img, size, e);
}

void grow_5x5(std::vector<std::uint8_t>& img, int size) {  // 5 x 5 without its corners
  std::vector<Point> e;
  for (int dy = -2; dy <= 2; ++dy)
    for (int dx = -2; dx <= 2; ++dx)
      if (std::abs(dx) + std::abs(dy) < 4) e.push_back({dx, dy});
  grow(img, size, e);
}

void fill_bounding_box(std::vector<std::uint8_t>& img, int size) {
  int min_x = size, max_x = -1, min_y = size, max_y = -1;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x)
      if (img[static_cast<std::size_t>(y) * size + x]) {
        min_x = std::min(min_x, x);
        max_x = std::max(max_x, x);
        min_y = std::min(min_y, y);
        max_y = std::max(max_y, y);
      }
  for (int y = min_y; y <= max_y; ++y)
    for (int x = min_x; x <= max_x; ++x) img[static_cast<std::size_t>(y) * size + x] = 1;
}

// Neighbourhood codes: bit k set when ring neighbour k is foreground, ring order E, NE, N, NW, W,
// SW, S, SE. A pixel may be thinned away when it has no foreground neighbour, or when it is simple
// (its 8-connected foreground neighbours form one component and its removal joins no background
// components: Yokoi's 8-connectivity number is 1) and is not an end point (two or more neighbours).
const std::array<std::uint8_t, 256>& deletable_table() {
  static const auto table = [] {
    std::array<std::uint8_t, 256> t{};
    for (int code = 0; code < 256; ++code) {
      auto bit = [&](int k) { return (code >> (k % 8)) & 1; };
      int neighbours = 0;
      for (int k = 0; k < 8; ++k) neighbours += bit(k);
      int yokoi = 0;  // on complements: sum over the 4-neighbours k of x'k - x'k x'k+1 x'k+2
      for (int k = 0; k < 8; k += 2) yokoi += (1 - bit(k)) - (1 - bit(k)) * (1 - bit(k + 1)) * (1 - bit(k + 2));
      t[code] = neighbours == 0 || (yokoi == 1 && neighbours >= 2);
    }
    return t;
  }();
  return table;
}

// Thins the merged foreground `img` back towards the silhouette `silhouette` without changing its
// topology: repeated passes from the four sides (-y, +y, -x, +x), each deleting in parallel the
// border pixels that are deletable and background in the silhouette.
void thin_towards(std::vector<std::uint8_t>& img, const std::vector<std::uint8_t>& silhouette, int size) {
  const auto& deletable = deletable_table();
  const int ring[8] = {1, 1 - size, -size, -size - 1, -1, size - 1, size, size + 1};
  const int sides[4] = {-size, size, -1, 1};
  std::vector<std::uint8_t> flag = img;
  std::vector<int> removed;
  bool change = true;
  while (change) {
    change = false;
    for (const int side : sides) {
      removed.clear();
      for (int y = 1; y < size - 1; ++y)
        for (int x = 1; x < size - 1; ++x) {
          const int i = y * size + x;
          if (!flag[i] || flag[i + side] || silhouette[i]) continue;
          int code = 0;
          for (int k = 0; k < 8; ++k) code |= flag[i + ring[k]] << k;
          if (deletable[code]) removed.push_back(i);
        }
      for (const int i : removed) img[i] = flag[i] = 0;
      if (!removed.empty()) change = true;
    }
  }
}

void fourier(const Mask& m, const ViewGeometry& g, Tracer& tracer, std::uint8_t* out) {
  std::fill(out, out + kLfdFourierBytes, 0);
  if (g.empty) return;
  int n = tracer.trace(m.fg);
  if (is_multi_part(tracer.on_contour(), m.fg, m.size)) {
    std::vector<std::uint8_t> merged = m.fg;
    grow_3x3(merged, m.size);
    tracer.trace(merged);
    if (is_multi_part(tracer.on_contour(), merged, m.size)) {
      grow_5x5(merged, m.size);
      tracer.trace(merged);
      if (is_multi_part(tracer.on_contour(), merged, m.size)) {
        merged = m.fg;
        fill_bounding_box(merged, m.size);
      }
    }
    thin_towards(merged, m.fg, m.size);
    n = tracer.trace(merged);
  }
  if (n < 8) return;
  // Centroid distance signal, its DFT magnitudes |X_k| for k = 0..10 (k <= n/2 only).
  const auto& pts = tracer.points();
  std::vector<double> signal(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) signal[i] = std::hypot(pts[i].x - g.cx, pts[i].y - g.cy);
  double dc = 0;
  for (double s : signal) dc += s;
  dc = std::abs(dc);
  for (int k = 1; k <= kLfdFourierBytes && k < n / 2 + 1; ++k) {
    double re = 0, im = 0;
    const double w = -2 * kPi * k / n;
    for (int i = 0; i < n; ++i) {
      re += signal[i] * std::cos(w * i);
      im += signal[i] * std::sin(w * i);
    }
    out[k - 1] = quantise(std::hypot(re, im) / dc, 512);
  }
}

std::uint8_t circularity(const Mask& m, const ViewGeometry& g) {
  if (g.empty) return 0;
  long perimeter = 0;
  const int s = m.size;
  for (int y = 0; y < s; ++y)
    for (int x = 0; x < s; ++x) {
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
  for (int y = 0; y < m.size; ++y)
    for (int x = 0; x < m.size; ++x)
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

void describe_light_field(const std::array<Mask, kLfdViews>& views, std::uint8_t* out) {
  std::array<ViewGeometry, kLfdViews> g;
  for (int v = 0; v < kLfdViews; ++v) g[v] = geometry(views[v]);
  const double radius = light_field_radius(views, g);
  // A light field of single pixels has radius 0: every pixel then sits at the table's centre.
  const double to_table = radius > 0 ? kArtLutRadius / radius : 0.0;
  Tracer tracer(views[0].size);
  for (int v = 0; v < kLfdViews; ++v) {
    std::uint8_t* o = out + v * kLfdBytesPerView;
    art(views[v], g[v], to_table, o);
    fourier(views[v], g[v], tracer, o + kLfdArtBytes);
    o[kLfdArtBytes + kLfdFourierBytes] = circularity(views[v], g[v]);
    o[kLfdArtBytes + kLfdFourierBytes + 1] = eccentricity(views[v], g[v]);
  }
}

}  // namespace autodt::lfd_detail
