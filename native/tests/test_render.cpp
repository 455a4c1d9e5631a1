// The renderers (the default one, whose silhouettes come from the CPU rasteriser, and OSMesa) and
// the PNG writer. test_render_raster.cpp compares the two backends pixel by pixel.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <thread>

#include "autodt/core/error.h"
#include "autodt/render/renderer.h"
#include "test_data.h"

using namespace autodt;

namespace {

// Both silhouette backends: every silhouette property is tested on each.
using Factory = std::unique_ptr<Renderer> (*)();
const Factory kBackends[] = {make_renderer, make_osmesa_renderer};

OrthoCamera front_camera() {
  OrthoCamera c;
  c.eye = {0, 0, 3};
  c.target = {0, 0, 0};
  c.half_extent = 2.0;
  return c;
}

}  // namespace

TEST(Render, SilhouetteOfASphereIsADiscOfTheRightArea) {
  const Mesh sphere = test::icosphere(3);
  auto r = make_renderer();
  const Image im = r->silhouette(sphere.V, sphere.F, front_camera(), 200);
  ASSERT_EQ(im.width, 200);
  ASSERT_EQ(im.channels, 1);
  // Radius 1 of a half extent of 2: 50 pixels; an icosphere is slightly smaller than its sphere.
  const double area = test::count_nonzero(im), disc = M_PI * 50 * 50;
  EXPECT_GT(area, 0.95 * disc);
  EXPECT_LT(area, 1.01 * disc);
  EXPECT_EQ(im.at(100, 100)[0], 255);
  EXPECT_EQ(im.at(5, 5)[0], 0);
}

TEST(Render, ImageOrientationFollowsTheCameraUpAndRight) {
  // A triangle in the upper-right quadrant seen from +z with up +y.
  MatrixX3d V(3, 3);
  V << 0.2, 0.2, 0, 0.9, 0.2, 0, 0.2, 0.9, 0;
  MatrixX3i F(1, 3);
  F << 0, 1, 2;
  auto r = make_renderer();
  OrthoCamera c;
  c.eye = {0, 0, 1};
  const Image im = r->silhouette(V, F, c, 100);
  EXPECT_EQ(im.at(70, 30)[0], 255);  // upper right: small y (rows top to bottom), large x
  EXPECT_EQ(im.at(30, 70)[0], 0);
  EXPECT_EQ(im.at(30, 30)[0], 0);
}

TEST(Render, ViewAlongUpStillRenders) {
  const Mesh sphere = test::icosphere(2);
  auto r = make_renderer();
  OrthoCamera c;
  c.eye = {0, 5, 0};  // parallel to the default up
  c.half_extent = 2;
  const Image im = r->silhouette(sphere.V, sphere.F, c, 64);
  EXPECT_GT(test::count_nonzero(im), 400);
}

TEST(Render, BatchEqualsSingleViews) {
  const Mesh sphere = test::icosphere(2);
  MatrixX3d V = sphere.V;
  V.col(0) *= 0.5;
  std::vector<OrthoCamera> cams(3);
  cams[0].eye = {0, 0, 2};
  cams[1].eye = {2, 0.3, 0};
  cams[2].eye = {0.5, 1, 1};
  for (const Factory make : kBackends) {
    auto r = make();
    const auto batch = r->silhouettes(V, sphere.F, cams, 64);
    ASSERT_EQ(batch.size(), 3u);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(batch[i].pixels, r->silhouette(V, sphere.F, cams[i], 64).pixels);
  }
}

// Both backends skip back faces that cannot change a pixel (all of them on a closed mesh, those
// outside the holes' reach on an open one). Reference: the same faces plus their reversed copies,
// which is no oriented surface, so every face is drawn.
TEST(Render, SkippedFacesNeverChangeAPixel) {
  const Mesh sphere = test::icosphere(3);
  std::vector<OrthoCamera> cams;
  for (int i = 0; i < 12; ++i) {
    OrthoCamera c;
    c.eye = Eigen::Vector3d(std::cos(i * 0.9), std::sin(i * 1.7), std::cos(i * 2.3)).normalized() * 3;
    c.half_extent = 1.2;
    cams.push_back(c);
  }
  // A closed sphere, the sphere with holes, and a tube open at both ends (seen through along z).
  std::vector<MatrixX3i> meshes = {sphere.F};
  MatrixX3i holes(sphere.F.rows(), 3);
  Eigen::Index n = 0;
  for (Eigen::Index f = 0; f < sphere.F.rows(); ++f)
    if (sphere.V.row(sphere.F(f, 0)).x() < 0.7 && sphere.V.row(sphere.F(f, 1)).y() > -0.8) holes.row(n++) = sphere.F.row(f);
  meshes.push_back(holes.topRows(n));
  MatrixX3i tube(sphere.F.rows(), 3);
  n = 0;
  for (Eigen::Index f = 0; f < sphere.F.rows(); ++f)
    if (std::abs(sphere.V.row(sphere.F(f, 0)).z()) < 0.6 && std::abs(sphere.V.row(sphere.F(f, 1)).z()) < 0.6 &&
        std::abs(sphere.V.row(sphere.F(f, 2)).z()) < 0.6)
      tube.row(n++) = sphere.F.row(f);
  meshes.push_back(tube.topRows(n));
  OrthoCamera along;
  along.eye = {0, 0, 3};
  cams.push_back(along);
  for (const Factory make : kBackends) {
    auto r = make();
    for (const MatrixX3i& F : meshes) {
      MatrixX3i both(2 * F.rows(), 3);
      both.topRows(F.rows()) = F;
      both.bottomRows(F.rows()) = F.rowwise().reverse();
      const auto got = r->silhouettes(sphere.V, F, cams, 128);
      const auto want = r->silhouettes(sphere.V, both, cams, 128);
      for (std::size_t i = 0; i < cams.size(); ++i) EXPECT_EQ(got[i].pixels, want[i].pixels) << "camera " << i;
    }
    // Seen along its axis the tube shows a hole in the middle.
    EXPECT_EQ(r->silhouette(sphere.V, meshes[2], along, 128).at(64, 64)[0], 0);
  }
}

TEST(Render, ShadedIsLitOnBackgroundAndSmoothDiffersFromFlat) {
  const Mesh sphere = test::icosphere(2);
  auto r = make_renderer();
  ShadedStyle style;
  const Image smooth = r->shaded(sphere.V, sphere.F, front_camera(), 120, 80, style);
  ASSERT_EQ(smooth.channels, 3);
  ASSERT_EQ(smooth.width, 120);
  ASSERT_EQ(smooth.height, 80);
  const auto* corner = smooth.at(0, 0);
  EXPECT_EQ(corner[0], 255);  // white background
  const auto* centre = smooth.at(60, 40);
  EXPECT_LT(centre[0], 250);
  EXPECT_GT(centre[0], 40);
  // The key light comes from the upper left: that side is brighter than the lower right.
  EXPECT_GT(smooth.at(52, 32)[0], smooth.at(68, 48)[0]);
  style.shading = Shading::Flat;
  const Image flat = r->shaded(sphere.V, sphere.F, front_camera(), 120, 80, style);
  EXPECT_NE(flat.pixels, smooth.pixels);
}

TEST(Render, OneRendererPerThread) {
  const Mesh sphere = test::icosphere(2);
  for (const Factory make : kBackends) {
    auto reference = make()->silhouette(sphere.V, sphere.F, front_camera(), 64);
    std::vector<Image> got(3);
    std::vector<std::thread> pool;
    for (int t = 0; t < 3; ++t)
      pool.emplace_back([&, t] { got[t] = make()->silhouette(sphere.V, sphere.F, front_camera(), 64); });
    for (auto& th : pool) th.join();
    for (const auto& im : got) EXPECT_EQ(im.pixels, reference.pixels);
  }
}

TEST(Render, BadInput) {
  MatrixX3d V(3, 3);
  V.setZero();
  for (const Factory make : kBackends) {
    auto r = make();
    MatrixX3i F(1, 3);
    F << 0, 1, 3;
    EXPECT_THROW(r->silhouette(V, F, front_camera(), 32), Error);
    F << 0, 1, 2;
    EXPECT_THROW(r->silhouette(V, F, front_camera(), 0), Error);
    OrthoCamera bad;
    bad.eye = bad.target;
    EXPECT_THROW(r->silhouette(V, F, bad, 32), Error);
    // A zero-area triangle covers nothing.
    EXPECT_EQ(test::count_nonzero(r->silhouette(V, F, front_camera(), 32)), 0);
  }
}

TEST(Png, WritesAValidHeaderAndRejectsBadImages) {
  test::TempDir tmp;
  Image im;
  im.width = 7;
  im.height = 5;
  im.channels = 3;
  im.pixels.assign(7 * 5 * 3, 128);
  write_png(tmp / "a.png", im);
  std::ifstream in(tmp / "a.png", std::ios::binary);
  const std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(s.size(), 33u + 12u);
  EXPECT_EQ(s.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_EQ(s.substr(12, 4), "IHDR");
  EXPECT_EQ(static_cast<unsigned char>(s[19]), 7);   // width, big-endian
  EXPECT_EQ(static_cast<unsigned char>(s[23]), 5);   // height
  EXPECT_EQ(static_cast<unsigned char>(s[25]), 2);   // RGB
  EXPECT_EQ(s.substr(s.size() - 8, 4), "IEND");
  im.pixels.pop_back();
  EXPECT_THROW(write_png(tmp / "b.png", im), Error);
  EXPECT_FALSE(std::filesystem::exists(tmp / "b.png"));
  im.pixels.push_back(0);
  EXPECT_THROW(write_png(tmp / "no-such-folder" / "c.png", im), Error);
}
