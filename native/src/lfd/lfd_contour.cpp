// The contour part of a silhouette's LFD features, as 3DRetrieval v1.8 computes it
// (shared/specs/lfd.md, section 3): Pavlidis contour tracing, the merging of multi-part silhouettes
// by growing, filling and thinning, and the Fourier magnitudes of the traced outer contour.
#include <algorithm>
#include <cmath>
#include <cstring>

#include "lfd_features.h"

namespace autodt::lfd_detail {
namespace {

constexpr double kPi = 3.14159265358979323846;

// The window of a view in which the Fourier stage works: the silhouette's box grown by 4 pixels
// (the merging grows it by 3 at most), clamped to the image. Nothing outside it is ever foreground,
// so every operation below is restricted to it and gives the full-image result.
struct Window {
  int x0, y0, x1, y1;  // inclusive
};

Window window_of(const ViewGeometry& g, int size) {
  return {std::max(0, g.min_x - 4), std::max(0, g.min_y - 4), std::min(size - 1, g.max_x + 4),
          std::min(size - 1, g.max_y + 4)};
}

// Contour tracing: the program's square tracer (Pavlidis' algorithm) starting at the first
// foreground pixel in raster order and facing down (+y). Directions: 0 +y, 1 +x, 2 -y, 3 -x. In
// each direction it tries the pixels front-left, front, front-right; stepping front-left turns
// left. Pixels outside the image count as background.
struct Point {
  int x, y;
};

class Tracer {
public:
  explicit Tracer(int size) : size_(size), on_contour_(static_cast<std::size_t>(size) * size, 0) {}

  // Traces the contour of `img` into points(); returns the point count (the start point counted
  // again on return), or -1 when there is no foreground, the start pixel is isolated, or the trace
  // does not close.
  int trace(const std::vector<std::uint8_t>& img) {
    for (const Point& p : points_) on_contour_[static_cast<std::size_t>(p.y) * size_ + p.x] = 0;
    points_.clear();
    const void* hit = std::memchr(img.data(), 1, img.size());
    if (!hit) return -1;
    const int start = static_cast<int>(static_cast<const std::uint8_t*>(hit) - img.data());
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

// Buffers reused across views.
struct Scratch {
  std::vector<std::uint8_t> outside, merged, flag, before;
  std::vector<int> stack, removed;
  std::vector<double> signal, cosines, sines;
};

// True when more than 5% of the foreground lies outside the last traced contour: the pixels that
// the image frame reaches through 4-connected non-contour pixels. Within the window: its border
// lies outside the contour's box (or on the image frame), so it is all outside.
bool is_multi_part(const std::vector<std::uint8_t>& on_contour, const std::vector<std::uint8_t>& img, int size,
                   const Window& w, Scratch& s) {
  s.outside.assign(img.size(), 0);
  s.stack.clear();
  for (int y = w.y0; y <= w.y1; ++y)
    for (int x = w.x0; x <= w.x1; ++x)
      if (x == w.x0 || y == w.y0 || x == w.x1 || y == w.y1) {
        s.outside[static_cast<std::size_t>(y) * size + x] = 1;
        s.stack.push_back(y * size + x);
      }
  while (!s.stack.empty()) {
    const int i = s.stack.back();
    s.stack.pop_back();
    const int x = i % size, y = i / size;
    const int nb[4][2] = {{x - 1, y}, {x + 1, y}, {x, y - 1}, {x, y + 1}};
    for (const auto& n : nb) {
      if (n[0] <= w.x0 || n[1] <= w.y0 || n[0] >= w.x1 || n[1] >= w.y1) continue;
      const std::size_t j = static_cast<std::size_t>(n[1]) * size + n[0];
      if (s.outside[j] || on_contour[j]) continue;
      s.outside[j] = 1;
      s.stack.push_back(static_cast<int>(j));
    }
  }
  long inside = 0, out = 0;
  for (int y = w.y0; y <= w.y1; ++y)
    for (int x = w.x0; x <= w.x1; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * size + x;
      if (img[i]) (s.outside[i] ? out : inside) += 1;
    }
  return !(static_cast<double>(inside) / static_cast<double>(inside + out) > 0.95);
}

// Grows the foreground by a structuring element (offsets), away from a 2-pixel frame as the
// original does.
void grow(std::vector<std::uint8_t>& img, int size, const Window& w, const std::vector<Point>& element,
          Scratch& s) {
  s.before = img;
  for (int y = std::max(2, w.y0); y <= std::min(size - 3, w.y1); ++y)
    for (int x = std::max(2, w.x0); x <= std::min(size - 3, w.x1); ++x) {
      std::uint8_t& p = img[static_cast<std::size_t>(y) * size + x];
      if (p) continue;
      for (const Point& e : element)
        if (s.before[static_cast<std::size_t>(y + e.y) * size + x + e.x]) {
          p = 1;
          break;
        }
    }
}

const std::vector<Point>& square_3x3() {
  static const std::vector<Point> e = [] {
    std::vector<Point> v;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) v.push_back({dx, dy});
    return v;
  }();
  return e;
}

const std::vector<Point>& disc_5x5() {  // 5 x 5 without its corners
  static const std::vector<Point> e = [] {
    std::vector<Point> v;
    for (int dy = -2; dy <= 2; ++dy)
      for (int dx = -2; dx <= 2; ++dx)
        if (std::abs(dx) + std::abs(dy) < 4) v.push_back({dx, dy});
    return v;
  }();
  return e;
}

void fill_bounding_box(std::vector<std::uint8_t>& img, int size, const ViewGeometry& g) {
  for (int y = g.min_y; y <= g.max_y; ++y)
    for (int x = g.min_x; x <= g.max_x; ++x) img[static_cast<std::size_t>(y) * size + x] = 1;
}

// Neighbourhood codes: bit k set when ring neighbour k is foreground, ring order E, NE, N, NW, W,
// SW, S, SE. The original program's deletion rule (its 256-entry table, re-derived): a pixel may be
// thinned away when it has no foreground neighbour; never when it has exactly one (an end point);
// otherwise when none of its neighbours is a 4-neighbour, or when it is simple for 4-connected
// foreground and 8-connected background: its foreground 4-neighbours are one 4-connected component
// within the neighbourhood and its background neighbours one 8-connected component. (The table
// also allows a pixel with all 8 neighbours; such a pixel is never on a border, so never asked.)
const std::array<std::uint8_t, 256>& deletable_table() {
  static const auto table = [] {
    static const int ring[8][2] = {{1, 0}, {1, -1}, {0, -1}, {-1, -1}, {-1, 0}, {-1, 1}, {0, 1}, {1, 1}};
    // Components of the ring cells with (code >> k & 1) == want; `four`: 4- else 8-adjacency. Only
    // components containing a 4-neighbour of the centre count when `touching4` is set.
    auto components = [](int code, int want, bool four, bool touching4) {
      int seen = 0, count = 0;
      for (int start = 0; start < 8; ++start) {
        if (((code >> start) & 1) != want || (seen >> start & 1)) continue;
        int stack[8], top = 0;
        stack[top++] = start;
        seen |= 1 << start;
        bool has4 = false;
        while (top) {
          const int a = stack[--top];
          has4 |= a % 2 == 0;
          for (int b = 0; b < 8; ++b) {
            if (((code >> b) & 1) != want || (seen >> b & 1)) continue;
            const int dx = std::abs(ring[a][0] - ring[b][0]), dy = std::abs(ring[a][1] - ring[b][1]);
            if (four ? dx + dy == 1 : std::max(dx, dy) == 1) {
              seen |= 1 << b;
              stack[top++] = b;
            }
          }
        }
        count += !touching4 || has4;
      }
      return count;
    };
    std::array<std::uint8_t, 256> t{};
    for (int code = 0; code < 256; ++code) {
      int neighbours = 0, four = 0;
      for (int k = 0; k < 8; ++k) {
        neighbours += (code >> k) & 1;
        if (k % 2 == 0) four += (code >> k) & 1;
      }
      if (neighbours == 0) t[code] = 1;
      else if (neighbours == 1) t[code] = 0;
      else if (four == 0) t[code] = 1;
      else t[code] = components(code, 1, true, true) == 1 && components(code, 0, false, false) == 1;
    }
    return t;
  }();
  return table;
}

// Thins the merged foreground `img` back towards the silhouette `silhouette` without changing its
// topology: repeated passes from the four sides (-y, +y, -x, +x), each deleting in parallel the
// border pixels that are deletable and background in the silhouette.
void thin_towards(std::vector<std::uint8_t>& img, const std::vector<std::uint8_t>& silhouette, int size,
                  const Window& w, Scratch& s) {
  const auto& deletable = deletable_table();
  const int ring[8] = {1, 1 - size, -size, -size - 1, -1, size - 1, size, size + 1};
  const int sides[4] = {-size, size, -1, 1};
  s.flag = img;
  const int y0 = std::max(1, w.y0), y1 = std::min(size - 2, w.y1);
  const int x0 = std::max(1, w.x0), x1 = std::min(size - 2, w.x1);
  bool change = true;
  while (change) {
    change = false;
    for (const int side : sides) {
      s.removed.clear();
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
          const int i = y * size + x;
          if (!s.flag[i] || s.flag[i + side] || silhouette[i]) continue;
          int code = 0;
          for (int k = 0; k < 8; ++k) code |= s.flag[i + ring[k]] << k;
          if (deletable[code]) s.removed.push_back(i);
        }
      for (const int i : s.removed) img[i] = s.flag[i] = 0;
      if (!s.removed.empty()) change = true;
    }
  }
}

void fourier(const Mask& m, const ViewGeometry& g, Tracer& tracer, Scratch& s, std::uint8_t* out) {
  std::fill(out, out + kLfdFourierBytes, 0);
  if (g.empty) return;
  const Window w = window_of(g, m.size);
  int n = tracer.trace(m.fg);
  if (is_multi_part(tracer.on_contour(), m.fg, m.size, w, s)) {
    std::vector<std::uint8_t>& merged = s.merged;
    merged = m.fg;
    grow(merged, m.size, w, square_3x3(), s);
    tracer.trace(merged);
    if (is_multi_part(tracer.on_contour(), merged, m.size, w, s)) {
      grow(merged, m.size, w, disc_5x5(), s);
      tracer.trace(merged);
      if (is_multi_part(tracer.on_contour(), merged, m.size, w, s)) {
        merged = m.fg;
        fill_bounding_box(merged, m.size, g);
      }
    }
    thin_towards(merged, m.fg, m.size, w, s);
    n = tracer.trace(merged);
  }
  if (n < 8) return;
  // Centroid distance signal and its DFT magnitudes |X_k|, k = 0..10 (k <= n/2 only), from one
  // table of the n-th roots of unity.
  const auto& pts = tracer.points();
  s.signal.resize(static_cast<std::size_t>(n));
  s.cosines.resize(static_cast<std::size_t>(n));
  s.sines.resize(static_cast<std::size_t>(n));
  double dc = 0;
  for (int i = 0; i < n; ++i) {
    s.signal[i] = std::hypot(pts[i].x - g.cx, pts[i].y - g.cy);
    dc += s.signal[i];
    s.cosines[i] = std::cos(2 * kPi * i / n);
    s.sines[i] = std::sin(2 * kPi * i / n);
  }
  for (int k = 1; k <= kLfdFourierBytes && k < n / 2 + 1; ++k) {
    double re = 0, im = 0;
    for (int i = 0, j = 0; i < n; ++i) {
      re += s.signal[i] * s.cosines[j];
      im -= s.signal[i] * s.sines[j];
      j += k;
      if (j >= n) j -= n;
    }
    out[k - 1] = quantise(std::hypot(re, im) / dc, 512);
  }
}

}  // namespace

void contour_fourier(const Mask& m, const ViewGeometry& g, std::uint8_t* out) {
  thread_local Tracer tracer(m.size);
  thread_local Scratch scratch;
  if (tracer.on_contour().size() != m.fg.size()) tracer = Tracer(m.size);
  fourier(m, g, tracer, scratch, out);
}

}  // namespace autodt::lfd_detail
