// Silhouettes without GL: the union of the triangles, rasterised the way Mesa's llvmpipe (what
// OSMesa runs on) rasterises them, so that the images equal OSMesa's pixel for pixel.
//
// The rule, in gallium's window coordinates (x right, y down, pixel (i, j) centred at (i + 1/2,
// j + 1/2)):
// - Vertex positions follow GL's float arithmetic step by step (each step was told apart from its
//   alternatives by triangles whose coverage flips with a one-unit change of a snapped vertex):
//   the fixed-function vertex shader computes x_clip = ((x m0 + y m1) + z m2) + m3 in float,
//   without fused multiply-adds, from the rows m = float(projection) * float(modelview) that
//   glLoadMatrixd stores (w = 1); the viewport transform is one fused multiply-add,
//   x_win = fma(x_clip, size / 2, size / 2), and y_win = fma(y_clip, -size / 2, size / 2).
// - llvmpipe snaps (x_win - 1/2) * 256 to the nearest integer, ties to even (8 sub-pixel bits), so
//   pixel centres lie on multiples of 256 and everything after is exact integer arithmetic.
// - A triangle of zero snapped area draws nothing. Otherwise, oriented so that its area is
//   positive, each edge function w = dcdx (x_i - X) - dcdy (y_i - Y) with dcdx = y_i - y_j, dcdy =
//   x_i - x_j (edge i -> j) must be positive at the pixel centre; on an edge (w = 0) the pixel
//   counts when the edge is a left one (dcdx < 0) or a horizontal one with dcdy < 0 (GL's
//   bottom-left convention in gallium's top-down rows). That equals testing the point moved by an
//   infinitesimal (+e, -e^2), so neighbouring triangles never both or neither cover a shared edge.
//
// What is skipped: as in the OSMesa backend, on an oriented surface a back face outside every
// boundary loop's box always has a front face over it (render_common.h), which is exact here too:
// the winding argument holds for snapped vertices and the perturbed pixel centres. A closed mesh
// thus draws only its front faces.
//
// Where the agreement ends: GL clips a triangle that crosses the edge of the view, and the new
// vertices, computed in float, move its edges inside the view by rounding: pixels along such edges
// can differ (measured: about 8 per million covered pixels of random triangles crossing it). LFD
// views never cross (the normalised model lies within 0.87 of the centre of the [-1, 1]^2 view).
// Faces with a vertex more than 2^21 pixels out (beyond the range of the integer edge functions)
// are clipped here to a box 2^20 pixels out, in double, before snapping.
#include "silhouette_rasterizer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#if defined(__SSE__) || defined(__x86_64__)
#include <xmmintrin.h>
#endif

#include "autodt/core/error.h"

namespace autodt::render_detail {
namespace {

constexpr int kMaxSize = 16384;
// |fixed-point coordinate| < 2^29 keeps every edge function below 2^61 in int64.
constexpr float kGuard = 536870912.0f;    // 2^29, in 1/256 pixel
constexpr double kClipBox = 268435456.0;  // 2^28: where far faces are clipped

// Round to nearest, ties to even, as llvmpipe's cvtps2dq under the default rounding mode.
inline std::int32_t snap(float v) {
#if defined(__SSE__) || defined(__x86_64__)
  return _mm_cvtss_si32(_mm_set_ss(v));
#else
  return static_cast<std::int32_t>(std::nearbyint(v));
#endif
}

struct Box {
  std::int32_t x0, x1, y0, y1;  // closed, fixed point
};

// Sets the pixels (255) whose centres the triangle covers, within the pixel rectangle [px0, px1] x
// [py0, py1] (already clipped to the image). Vertices in fixed point, positive area.
void fill(const std::int64_t* x, const std::int64_t* y, int px0, int px1, int py0, int py1, Image& image) {
  std::int64_t u[3], sx[3], sy[3];
  const std::int64_t X0 = static_cast<std::int64_t>(px0) * 256, Y0 = static_cast<std::int64_t>(py0) * 256;
  for (int i = 0; i < 3; ++i) {
    const int j = i == 2 ? 0 : i + 1;
    const std::int64_t dcdx = y[i] - y[j], dcdy = x[i] - x[j];
    const std::int64_t on_edge_counts = dcdx < 0 || (dcdx == 0 && dcdy < 0);
    // covered iff w > 0 (or w = 0 on an edge that counts) iff u = w + on_edge_counts - 1 >= 0
    u[i] = dcdx * (x[i] - X0) - dcdy * (y[i] - Y0) + on_edge_counts - 1;
    sx[i] = -dcdx * 256;
    sy[i] = dcdy * 256;
  }
  for (int py = py0; py <= py1; ++py) {
    std::uint8_t* row = image.at(0, py);
    std::int64_t a = u[0], b = u[1], c = u[2];
    for (int px = px0; px <= px1; ++px) {
      row[px] |= static_cast<std::uint8_t>(~((a | b | c) >> 63));
      a += sx[0];
      b += sx[1];
      c += sx[2];
    }
    u[0] += sy[0];
    u[1] += sy[1];
    u[2] += sy[2];
  }
}

// The pixels whose centres the (perturbed) triangle can cover: X in [minX, maxX), Y in (minY, maxY].
// False when there are none.
bool pixel_range(const std::int64_t* x, const std::int64_t* y, int size, int& px0, int& px1, int& py0, int& py1) {
  const std::int64_t lo_x = std::min(x[0], std::min(x[1], x[2])), hi_x = std::max(x[0], std::max(x[1], x[2]));
  const std::int64_t lo_y = std::min(y[0], std::min(y[1], y[2])), hi_y = std::max(y[0], std::max(y[1], y[2]));
  px0 = static_cast<int>(std::max<std::int64_t>(0, (lo_x + 255) >> 8));
  px1 = static_cast<int>(std::min<std::int64_t>(size - 1, (hi_x - 1) >> 8));
  py0 = static_cast<int>(std::max<std::int64_t>(0, (lo_y >> 8) + 1));
  py1 = static_cast<int>(std::min<std::int64_t>(size - 1, hi_y >> 8));
  return px0 <= px1 && py0 <= py1;
}

inline std::int32_t min3(std::int32_t a, std::int32_t b, std::int32_t c) {
  const std::int32_t m = a < b ? a : b;
  return m < c ? m : c;
}
inline std::int32_t max3(std::int32_t a, std::int32_t b, std::int32_t c) {
  const std::int32_t m = a > b ? a : b;
  return m > c ? m : c;
}

// Twice the signed area in llvmpipe's sense: positive for GL's front faces (counter-clockwise
// with y up, the default glFrontFace).
inline std::int64_t area(const std::int64_t* x, const std::int64_t* y) {
  return (x[0] - x[1]) * (y[2] - y[0]) - (x[2] - x[0]) * (y[0] - y[1]);
}

// Draws a triangle of either orientation.
void draw_triangle(std::int64_t* x, std::int64_t* y, int size, Image& image) {
  const std::int64_t a = area(x, y);
  if (a == 0) return;
  if (a < 0) {
    std::swap(x[0], x[1]);
    std::swap(y[0], y[1]);
  }
  int px0, px1, py0, py1;
  if (pixel_range(x, y, size, px0, px1, py0, py1)) fill(x, y, px0, px1, py0, py1, image);
}

// The vertices' window positions in GL's arithmetic (see the top of this file): snapped cells
// into `out`, unrounded fixed-point positions into wx, wy, and per vertex 0, 1 (beyond the guard
// band) or 2 (not finite) into `far`. Returns whether any vertex is far. Compiled also for x86-64-v3,
// where the fused multiply-add is one instruction instead of a libm call (the same rounding).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("arch=x86-64-v3", "default")))
#endif
bool project_vertices(const float* xyz, std::size_t nv, const float* mx, const float* my, float half,
                      SilhouetteRasterizer::Projected* out, float* wx_out, float* wy_out, std::uint8_t* far) {
  bool any_far = false;
  for (std::size_t i = 0; i < nv; ++i) {
    const float* p = &xyz[3 * i];
    // This file is compiled with -ffp-contract=off: these must stay separate roundings.
    const float cx = ((p[0] * mx[0] + p[1] * mx[1]) + p[2] * mx[2]) + mx[3];
    const float cy = ((p[0] * my[0] + p[1] * my[1]) + p[2] * my[2]) + my[3];
    const float wx = (std::fma(cx, half, half) - 0.5f) * 256.0f;
    const float wy = (std::fma(cy, -half, half) - 0.5f) * 256.0f;
    wx_out[i] = wx;
    wy_out[i] = wy;
    const bool inside = std::abs(wx) < kGuard && std::abs(wy) < kGuard;  // false for NaN too
    far[i] = inside ? 0 : std::isfinite(wx) && std::isfinite(wy) ? 1 : 2;
    any_far |= !inside;
    const std::int32_t x = inside ? snap(wx) : 0, y = inside ? snap(wy) : 0;
    out[i] = {x, y, (x + 255) >> 8, (x - 1) >> 8, (y >> 8) + 1, y >> 8};
  }
  return any_far;
}

}  // namespace

std::vector<Image> SilhouetteRasterizer::silhouettes(const MatrixX3d& V, const MatrixX3i& F,
                                                     const std::vector<OrthoCamera>& cameras, int size) {
  check_mesh(V, F);
  if (size < 1 || size > kMaxSize)
    throw Error("renderer: image size " + std::to_string(size) + " is outside [1, " + std::to_string(kMaxSize) + "]");
  for (const OrthoCamera& camera : cameras) view_basis(camera);  // reject bad cameras before any work
  upload(V, F);
  std::vector<Image> images(cameras.size());
  for (std::size_t k = 0; k < cameras.size(); ++k) {
    project(cameras[k], size);
    Image& image = images[k];
    image.width = image.height = size;
    image.channels = 1;
    image.pixels.assign(static_cast<std::size_t>(size) * size, 0);
    draw(size, image);
  }
  return images;
}

void SilhouetteRasterizer::upload(const MatrixX3d& V, const MatrixX3i& F) {
  xyz_.resize(static_cast<std::size_t>(V.rows()) * 3);
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    for (int c = 0; c < 3; ++c) xyz_[static_cast<std::size_t>(i) * 3 + c] = static_cast<float>(V(i, c));
  // The boundary analysis sorts every edge: skip it when the faces are those of the last call (a
  // batch of shapes sharing one face list).
  bool same = index_.size() == static_cast<std::size_t>(F.rows()) * 3;
  if (same)
    for (Eigen::Index i = 0; i < F.rows() && same; ++i)
      for (int c = 0; c < 3; ++c) same &= index_[static_cast<std::size_t>(i) * 3 + c] == static_cast<std::uint32_t>(F(i, c));
  if (same && !index_.empty()) return;
  index_.resize(static_cast<std::size_t>(F.rows()) * 3);
  for (Eigen::Index i = 0; i < F.rows(); ++i)
    for (int c = 0; c < 3; ++c) index_[static_cast<std::size_t>(i) * 3 + c] = static_cast<std::uint32_t>(F(i, c));
  boundary_ = surface_boundary(index_);
}

void SilhouetteRasterizer::project(const OrthoCamera& camera, int size) {
  const ViewBasis b = view_basis(camera);
  // glLoadMatrixd's floats: the projection's scale 2 / (r - l) and the modelview rows.
  const double h = camera.half_extent;
  const float scale = static_cast<float>(2 / (h - -h));
  std::array<float, 4> mx{}, my{};
  for (int c = 0; c < 3; ++c) {
    mx[c] = scale * static_cast<float>(b.right(c));
    my[c] = scale * static_cast<float>(b.up(c));
  }
  mx[3] = scale * static_cast<float>(-b.right.dot(camera.eye));
  my[3] = scale * static_cast<float>(-b.up.dot(camera.eye));
  const float half = 0.5f * static_cast<float>(size);
  const std::size_t nv = xyz_.size() / 3;
  projected_.resize(nv);
  fx_.resize(nv);
  fy_.resize(nv);
  far_.resize(nv);
  any_far_ = project_vertices(xyz_.data(), nv, mx.data(), my.data(), half, projected_.data(), fx_.data(),
                              fy_.data(), far_.data());
}

void SilhouetteRasterizer::draw(int size, Image& image) {
  // Back faces are needed only near the boundary loops (see the top of this file); with many
  // loops, one box around all of them (still a superset).
  bool cull = boundary_.oriented;
  std::vector<Box> boxes;
  for (const auto& loop : boundary_.loops) {
    const Projected& p0 = projected_[loop[0]];
    Box q{p0.x, p0.x, p0.y, p0.y};
    for (const std::uint32_t v : loop) {
      cull &= far_[v] == 0;  // a loop reaching out of the guard band: draw every back face
      const Projected& p = projected_[v];
      q = {std::min(q.x0, p.x), std::max(q.x1, p.x), std::min(q.y0, p.y), std::max(q.y1, p.y)};
    }
    boxes.push_back(q);
  }
  if (boxes.size() > 8) {
    Box all = boxes[0];
    for (const Box& q : boxes) all = {std::min(all.x0, q.x0), std::max(all.x1, q.x1), std::min(all.y0, q.y0), std::max(all.y1, q.y1)};
    boxes.assign(1, all);
  }
  const std::size_t nf = index_.size() / 3;
  const std::int32_t last = size - 1;
  // The pixel rectangle of a face, from its vertices' cells (see pixel_range).
  struct Rect {
    std::int32_t x0, x1, y0, y1;
  };
  auto rect = [&](const Projected& p0, const Projected& p1, const Projected& p2) {
    return Rect{std::max(0, min3(p0.cx, p1.cx, p2.cx)), std::min(last, max3(p0.fx, p1.fx, p2.fx)),
                std::max(0, min3(p0.cy, p1.cy, p2.cy)), std::min(last, max3(p0.fy, p1.fy, p2.fy))};
  };
  // Pass 1 picks the faces to fill: those whose rectangle holds a pixel centre (few, on a dense
  // mesh) that face the camera, or back faces near a boundary loop. Branch-free: the tests are
  // unpredictable, and mispredicted branches would cost more than the work.
  kept_.resize(nf);
  std::size_t n = 0;
  for (std::size_t f = 0; f < nf; ++f) {
    const std::uint32_t* t = &index_[3 * f];
    const Projected &p0 = projected_[t[0]], &p1 = projected_[t[1]], &p2 = projected_[t[2]];
    const Rect r = rect(p0, p1, p2);
    const std::int64_t x[3] = {p0.x, p1.x, p2.x}, y[3] = {p0.y, p1.y, p2.y};
    const std::int64_t a = area(x, y);
    bool back_needed = !cull;
    if (a < 0 && !boxes.empty()) {  // neighbouring faces mostly share their orientation: predictable
      const std::int32_t lo_x = min3(p0.x, p1.x, p2.x), hi_x = max3(p0.x, p1.x, p2.x);
      const std::int32_t lo_y = min3(p0.y, p1.y, p2.y), hi_y = max3(p0.y, p1.y, p2.y);
      for (const Box& q : boxes) back_needed |= (lo_x <= q.x1) & (hi_x >= q.x0) & (lo_y <= q.y1) & (hi_y >= q.y0);
    }
    bool keep = (r.x0 <= r.x1) & (r.y0 <= r.y1) & ((a > 0) | ((a < 0) & back_needed));
    if (any_far_) keep &= (far_[t[0]] | far_[t[1]] | far_[t[2]]) == 0;  // drawn below
    kept_[n] = static_cast<std::uint32_t>(f);
    n += keep;
  }
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t* t = &index_[3 * static_cast<std::size_t>(kept_[i])];
    const Projected &p0 = projected_[t[0]], &p1 = projected_[t[1]], &p2 = projected_[t[2]];
    const Rect r = rect(p0, p1, p2);
    std::int64_t x[3] = {p0.x, p1.x, p2.x}, y[3] = {p0.y, p1.y, p2.y};
    if (area(x, y) < 0) {
      std::swap(x[0], x[1]);
      std::swap(y[0], y[1]);
    }
    fill(x, y, r.x0, r.x1, r.y0, r.y1, image);
  }
  if (any_far_)
    for (std::size_t f = 0; f < nf; ++f)
      if (far_[index_[3 * f]] | far_[index_[3 * f + 1]] | far_[index_[3 * f + 2]]) draw_far_face(f, size, image);
}

// A face with a vertex beyond the guard band: clipped to the box |X|, |Y| <= 2^28 (Sutherland-
// Hodgman, in double), then drawn as a fan of snapped triangles. Faces with a non-finite vertex are
// not drawn.
void SilhouetteRasterizer::draw_far_face(std::size_t f, int size, Image& image) {
  const std::uint32_t* t = &index_[3 * f];
  if ((far_[t[0]] | far_[t[1]] | far_[t[2]]) & 2) return;
  std::vector<std::array<double, 2>> poly;
  for (int k = 0; k < 3; ++k) poly.push_back({fx_[t[k]], fy_[t[k]]});
  for (int axis = 0; axis < 2; ++axis)
    for (const double side : {-1.0, 1.0}) {
      std::vector<std::array<double, 2>> out;
      for (std::size_t i = 0; i < poly.size(); ++i) {
        const auto& p = poly[i];
        const auto& q = poly[(i + 1) % poly.size()];
        const double dp = side * p[axis] - kClipBox, dq = side * q[axis] - kClipBox;  // <= 0 inside
        if (dp <= 0) out.push_back(p);
        if ((dp < 0 && dq > 0) || (dp > 0 && dq < 0)) {
          const double s = dp / (dp - dq);
          out.push_back({p[0] + s * (q[0] - p[0]), p[1] + s * (q[1] - p[1])});
        }
      }
      poly = std::move(out);
      if (poly.size() < 3) return;
    }
  for (std::size_t i = 1; i + 1 < poly.size(); ++i) {
    std::int64_t x[3], y[3];
    for (int k = 0; k < 3; ++k) {
      const auto& p = poly[k == 0 ? 0 : i + k - 1];
      x[k] = std::llrint(p[0]);
      y[k] = std::llrint(p[1]);
    }
    draw_triangle(x, y, size, image);
  }
}

}  // namespace autodt::render_detail
