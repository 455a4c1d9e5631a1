// The CPU silhouette rasteriser (make_renderer()) against OSMesa (make_osmesa_renderer()), the
// reference it reproduces: pixel for pixel, except the documented few pixels along the edges of
// faces that cross the border of the view (GL clips those).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "autodt/core/error.h"
#include "autodt/lfd/lfd.h"
#include "autodt/mesh/shape_set.h"
#include "autodt/render/renderer.h"
#include "test_data.h"

using namespace autodt;

namespace {

struct Agreement {
  long differing = 0;  // pixels where the backends disagree
  long covered = 0;    // OSMesa's foreground pixels
};

Agreement compare(const std::vector<Image>& got, const std::vector<Image>& want) {
  Agreement a;
  EXPECT_EQ(got.size(), want.size());
  for (std::size_t k = 0; k < std::min(got.size(), want.size()); ++k) {
    EXPECT_EQ(got[k].width, want[k].width);
    EXPECT_EQ(got[k].pixels.size(), want[k].pixels.size());
    for (std::size_t i = 0; i < std::min(got[k].pixels.size(), want[k].pixels.size()); ++i) {
      a.differing += got[k].pixels[i] != want[k].pixels[i];
      a.covered += want[k].pixels[i] != 0;
    }
  }
  return a;
}

Agreement both(const MatrixX3d& V, const MatrixX3i& F, const std::vector<OrthoCamera>& cams, int size) {
  static thread_local auto soft = make_renderer();
  static thread_local auto gl = make_osmesa_renderer();
  return compare(soft->silhouettes(V, F, cams, size), gl->silhouettes(V, F, cams, size));
}

std::vector<OrthoCamera> random_cameras(int n, double distance, double half_extent, std::mt19937& rng) {
  std::normal_distribution<double> g;
  std::vector<OrthoCamera> cams;
  for (int i = 0; i < n; ++i) {
    OrthoCamera c;
    c.eye = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized() * distance;
    c.half_extent = half_extent;
    cams.push_back(c);
  }
  return cams;
}

// A flat n x n grid in the plane z = 0, side 1, centred at the origin.
Mesh grid(int n) {
  Mesh m;
  m.V.resize((n + 1) * (n + 1), 3);
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) m.V.row(i * (n + 1) + j) << double(j) / n - 0.5, double(i) / n - 0.5, 0;
  m.F.resize(2 * n * n, 3);
  for (int i = 0, f = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const int a = i * (n + 1) + j;
      m.F.row(f++) << a, a + 1, a + n + 2;
      m.F.row(f++) << a, a + n + 2, a + n + 1;
    }
  return m;
}

}  // namespace

TEST(RenderRaster, IcosphereMatchesOsMesaFromEveryDirection) {
  std::mt19937 rng(7);
  const Mesh sphere = test::icosphere(3);
  MatrixX3d V = sphere.V;
  V.col(0) *= 0.8;  // not a sphere: silhouettes differ with the direction
  const MatrixX3i reversed = sphere.F.rowwise().reverse();
  // Sizes and extents chosen so that the viewport scale is not a power of two (its rounding matters).
  for (const auto& [size, half_extent] : {std::pair{256, 1.0}, std::pair{200, 1.37}, std::pair{97, 1.1}}) {
    const auto cams = random_cameras(12, 3.0, half_extent, rng);
    for (const MatrixX3i* F : {&sphere.F, &reversed}) {
      const Agreement a = both(V, *F, cams, size);
      EXPECT_GT(a.covered, 1000);
      EXPECT_EQ(a.differing, 0) << "size " << size;
    }
  }
}

TEST(RenderRaster, SingleTrianglesMatchOsMesa) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-0.55, 0.55);  // within the view from any direction
  MatrixX3i F(1, 3);
  F << 0, 1, 2;
  long differing = 0, covered = 0;
  for (int t = 0; t < 600; ++t) {
    MatrixX3d V(3, 3);
    for (int i = 0; i < 3; ++i) V.row(i) << u(rng), u(rng), u(rng);
    if (t % 3 == 0) V.row(2) = V.row(0) + 0.01 * (V.row(1) - V.row(0)) + Eigen::RowVector3d(1e-3, 0, 0);  // slivers
    const auto cams = random_cameras(1, 2.0, 1.0, rng);
    const Agreement a = both(V, F, cams, t % 2 ? 256 : 131);
    differing += a.differing;
    covered += a.covered;
  }
  EXPECT_GT(covered, 100000);
  EXPECT_EQ(differing, 0);
}

TEST(RenderRaster, FlatMeshMatchesOsMesaIncludingEdgeOn) {
  std::mt19937 rng(3);
  const Mesh g = grid(24);
  auto cams = random_cameras(16, 2.0, 1.0, rng);
  OrthoCamera edge_on;  // the plane seen edge-on: zero-area faces, nothing drawn by either
  edge_on.eye = {2, 0, 0};
  cams.push_back(edge_on);
  const Agreement a = both(g.V, g.F, cams, 256);
  EXPECT_GT(a.covered, 10000);
  EXPECT_EQ(a.differing, 0);
  EXPECT_EQ(test::count_nonzero(make_renderer()->silhouette(g.V, g.F, edge_on, 256)), 0);
}

// Vertices exactly on pixel centres and pixel corners, so that many pixel centres lie exactly on
// edges and vertices: only the fill convention decides them.
TEST(RenderRaster, PixelCentresOnEdgesFollowGlFillConvention) {
  std::mt19937 rng(5);
  const int size = 64;  // a pixel is 2 / 64 of the view
  std::uniform_int_distribution<int> half_pixel(8, 2 * size - 8);
  OrthoCamera front;
  front.eye = {0, 0, 2};
  long differing = 0, covered = 0;
  for (int t = 0; t < 300; ++t) {
    const int n = 6;
    MatrixX3d V(n, 3);
    for (int i = 0; i < n; ++i) V.row(i) << (half_pixel(rng) / 2.0) / size * 2 - 1, (half_pixel(rng) / 2.0) / size * 2 - 1, 0;
    MatrixX3i F(4, 3);
    F << 0, 1, 2, 2, 1, 3, 3, 4, 5, 0, 2, 5;  // neighbours sharing edges, both orientations
    const Agreement a = both(V, F, {front}, size);
    differing += a.differing;
    covered += a.covered;
  }
  // A closed square grid on pixel centres: every shared edge passes through pixel centres.
  const Mesh g = grid(8);
  MatrixX3d V = g.V * (16.0 / 32.0);  // vertices 2 pixels apart, on pixel corners...
  const Agreement corners = both(V, g.F, {front}, size);
  V.array() += 1.0 / size;  // ...and shifted by half a pixel onto pixel centres
  const Agreement centres = both(V, g.F, {front}, size);
  EXPECT_GT(covered, 10000);
  EXPECT_EQ(differing, 0);
  EXPECT_EQ(corners.differing, 0);
  EXPECT_EQ(centres.differing, 0);
  EXPECT_EQ(centres.covered, 16 * 16);  // each pixel centre of the 16 x 16 square exactly once
}

// GL clips faces that cross the border of the view; the clipped edges move by float rounding.
TEST(RenderRaster, FacesCrossingTheBorderDifferInAFewPixelsAtMost) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> u(-0.9, 0.9);
  const int n = 2000;
  MatrixX3d V(3 * n, 3);
  MatrixX3i F(n, 3);
  for (int i = 0; i < 3 * n; ++i) V.row(i) << u(rng), u(rng), u(rng);
  for (int i = 0; i < n; ++i) F.row(i) << 3 * i, 3 * i + 1, 3 * i + 2;
  long differing = 0, covered = 0;
  for (int t = 0; t < n; t += 5) {
    const Agreement a = both(V, F.middleRows(t, 1), random_cameras(1, 2.0, 1.0, rng), 256);
    differing += a.differing;
    covered += a.covered;
  }
  EXPECT_GT(covered, 500000);
  EXPECT_LE(differing * 1e6, 30.0 * covered) << differing << " of " << covered;  // measured 12 of 1.5 million
}

TEST(RenderRaster, FacesFarOutsideTheViewAreClipped) {
  // A triangle reaching 10^7 pixels out covers the whole view; one of its corners lies inside.
  MatrixX3d V(3, 3);
  V << -1e5, -1e5, 0, 1e5, -1e5, 0, -0.5, 1e5, 0;
  MatrixX3i F(1, 3);
  F << 0, 1, 2;
  OrthoCamera front;
  front.eye = {0, 0, 2};
  const Agreement a = both(V, F, {front}, 128);
  EXPECT_EQ(a.differing, 0);
  EXPECT_EQ(a.covered, 128 * 128);
  MatrixX3d corner = V;
  corner.row(2) << 0.25, 0.25, 0;  // a vertex inside the view, two far away
  const Image im = make_renderer()->silhouette(corner, F, front, 128);
  EXPECT_EQ(im.at(100, 100)[0], 255);  // lower right, inside
  EXPECT_EQ(im.at(100, 20)[0], 0);     // above the corner's edges
}

TEST(RenderRaster, BadInputAndNonFiniteVertices) {
  auto r = make_renderer();
  MatrixX3d V(4, 3);
  V << 0, 0, 0, 0.5, 0, 0, 0, 0.5, 0, std::numeric_limits<double>::quiet_NaN(), 0, 0;
  MatrixX3i F(2, 3);
  F << 0, 1, 2, 0, 1, 3;
  OrthoCamera front;
  front.eye = {0, 0, 2};
  const Image im = r->silhouette(V, F, front, 64);  // the face with the NaN vertex is not drawn
  EXPECT_GT(test::count_nonzero(im), 100);
  EXPECT_EQ(im.at(40, 40)[0], 0);
  EXPECT_THROW(r->silhouette(V, F, front, 16385), Error);
  EXPECT_THROW(r->silhouette(V, F, front, 0), Error);
  EXPECT_TRUE(r->silhouettes(V, F, {}, 64).empty());
}

// The LFD's 100 views of real meshes: the same pixels as OSMesa's, both with the faces each backend
// skips and with every face drawn (the faces plus their reversed copies are no oriented surface).
// Frame 18 has a sliver whose orientation flips when GL snaps its vertices.
TEST(RenderRaster, HorseAndFaceLfdViewsMatchOsMesa) {
  AUTODT_REQUIRE_SET(gallop, "horse-gallop");
  AUTODT_REQUIRE_SET(faces, "face-poses");
  auto soft = make_renderer();
  auto gl = make_osmesa_renderer();
  for (const auto& path : {gallop / "0001.obj", gallop / "0018.obj", faces / "1.obj"}) {
    const Mesh m = read_mesh(path);
    MatrixX3i every(2 * m.F.rows(), 3);
    every.topRows(m.F.rows()) = m.F;
    every.bottomRows(m.F.rows()) = m.F.rowwise().reverse();
    const auto got = lfd_silhouettes(m.V, m.F, *soft);
    const Agreement a = compare(got, lfd_silhouettes(m.V, m.F, *gl));
    EXPECT_GT(a.covered, 100000) << path;
    EXPECT_EQ(a.differing, 0) << path;
    EXPECT_EQ(compare(got, lfd_silhouettes(m.V, every, *gl)).differing, 0) << path << ", every face drawn";
  }
}

// Descriptors (and so distances) computed through either backend are the same bytes.
TEST(RenderRaster, LfdThroughEitherBackendIsIdentical) {
  AUTODT_REQUIRE_SET(gallop, "horse-gallop");
  AUTODT_REQUIRE_SET(cat, "cat-poses");
  const ShapeSet h = load_shape_set(gallop, ShapeSetOptions{1});
  const ShapeSet c = load_shape_set(cat, ShapeSetOptions{1});
  auto soft = make_renderer();
  auto gl = make_osmesa_renderer();
  std::vector<LfdDescriptor> a, b;
  for (int i : {0, 17, 33}) {
    a.push_back(lfd_descriptor(h.shapes[static_cast<std::size_t>(i)], h.F, *soft));
    b.push_back(lfd_descriptor(h.shapes[static_cast<std::size_t>(i)], h.F, *gl));
  }
  for (int i : {0, 5}) {
    a.push_back(lfd_descriptor(c.shapes[static_cast<std::size_t>(i)], c.F, *soft));
    b.push_back(lfd_descriptor(c.shapes[static_cast<std::size_t>(i)], c.F, *gl));
  }
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].bytes, b[i].bytes) << "shape " << i;
  EXPECT_EQ(lfd_distance_matrix(a, a), lfd_distance_matrix(b, b));
  EXPECT_GT(lfd_distance(a[0], a[3]), 0);
}
