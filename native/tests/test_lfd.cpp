// Light field distance: camera tables, descriptor, distance, batches, cache file.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <set>

#include "autodt/core/error.h"
#include "autodt/lfd/lfd.h"
#include "test_data.h"

using namespace autodt;

namespace {

// An ellipsoid and a "dumbbell" (two spheres on a bar): clearly different synthetic shapes.
Mesh ellipsoid() {
  Mesh m = test::icosphere(3);
  m.V.col(0) *= 2.0;
  m.V.col(2) *= 0.6;
  return m;
}

Mesh dumbbell() {
  const Mesh s = test::icosphere(2);
  Mesh m;
  const Eigen::Index n = s.V.rows(), f = s.F.rows();
  m.V.resize(3 * n, 3);
  m.F.resize(3 * f, 3);
  for (int k = 0; k < 3; ++k) {
    MatrixX3d part = s.V;
    if (k == 2) {
      part.col(1) *= 0.25;
      part.col(2) *= 0.25;
      part.col(0) *= 1.5;
    } else {
      part.col(0).array() += k == 0 ? -1.6 : 1.6;
    }
    m.V.middleRows(k * n, n) = part;
    m.F.middleRows(k * f, f) = s.F.array() + static_cast<int>(k * n);
  }
  return m;
}

MatrixX3d rotated(const MatrixX3d& V, const Eigen::Matrix3d& R) { return (V * R.transpose()).eval(); }

Eigen::Matrix3d random_rotation(unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n;
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized().toRotationMatrix();
}

LfdDescriptor describe(const MatrixX3d& V, const MatrixX3i& F) {
  auto r = make_renderer();
  return lfd_descriptor(V, F, *r);
}

// The distance as spec section 4 writes it, without vectorisation.
int reference_distance(const LfdDescriptor& a, const LfdDescriptor& b) {
  int best = INT32_MAX;
  for (int la = 0; la < kLfdLightFields; ++la)
    for (int lb = 0; lb < kLfdLightFields; ++lb)
      for (int r = 0; r < kLfdRotations; ++r) {
        int s = 0;
        for (int m = 0; m < kLfdViews; ++m)
          s += lfd_view_cost(&a.bytes[(la * kLfdViews + m) * kLfdBytesPerView],
                             &b.bytes[(lb * kLfdViews + lfd_rotations()[r][m]) * kLfdBytesPerView]);
        best = std::min(best, s);
      }
  return best;
}

}  // namespace

TEST(LfdCameras, TenRenderedViewsOnePerAntipodalPair) {
  const auto& identity = lfd_rotations()[0];
  for (int m = 0; m < kLfdViews; ++m) EXPECT_EQ(identity[m], m);
  for (int lf = 0; lf < kLfdLightFields; ++lf) {
    for (int c = 0; c < kLfdCameras; ++c) EXPECT_NEAR(lfd_camera(lf, c).norm(), 1.0705, 2e-3) << lf << " " << c;
    for (int i = 0; i < kLfdViews; ++i)
      for (int j = 0; j < kLfdViews; ++j)
        EXPECT_GT((lfd_camera(lf, i) + lfd_camera(lf, j)).norm(), 0.1) << "views " << i << ", " << j << " antipodal";
    for (int c = kLfdViews; c < kLfdCameras; ++c) {
      const int view = identity[c];
      EXPECT_LT((lfd_camera(lf, c) + lfd_camera(lf, view)).norm(), 1e-3) << "light field " << lf << " camera " << c;
    }
  }
  EXPECT_THROW(lfd_camera(10, 0), UsageError);
  EXPECT_THROW(lfd_camera(0, 20), UsageError);
}

// Rotation r is a proper rotation R of the dodecahedron such that camera c of A faces the camera k of
// B with R * camera(c) = camera(k), where rotations[r][c] is k's rendered view.
TEST(LfdCameras, SixtyDistinctProperRotationsMappingCamerasOntoThemselves) {
  const auto& rot = lfd_rotations();
  const auto& view_of = rot[0];
  for (int lf = 0; lf < kLfdLightFields; ++lf) {
    std::vector<Eigen::Matrix3d> found;
    for (int r = 0; r < kLfdRotations; ++r) {
      bool ok = false;
      Eigen::Matrix3d R_ok;
      const Eigen::Vector3d c0 = lfd_camera(lf, 0), c1 = lfd_camera(lf, 1);
      for (int k0 = 0; k0 < kLfdCameras && !ok; ++k0)
        for (int k1 = 0; k1 < kLfdCameras && !ok; ++k1) {
          if (view_of[k0] != rot[r][0] || view_of[k1] != rot[r][1]) continue;
          const Eigen::Vector3d d0 = lfd_camera(lf, k0), d1 = lfd_camera(lf, k1);
          Eigen::Matrix3d S, D;
          S << c0.normalized(), c0.cross(c1).normalized(), c0.cross(c0.cross(c1)).normalized();
          D << d0.normalized(), d0.cross(d1).normalized(), d0.cross(d0.cross(d1)).normalized();
          const Eigen::Matrix3d R = D * S.transpose();
          bool all = std::abs(R.determinant() - 1) < 1e-3;
          for (int c = 0; c < kLfdCameras && all; ++c) {
            const Eigen::Vector3d image = R * lfd_camera(lf, c);
            int match = -1;
            for (int k = 0; k < kLfdCameras; ++k)
              if ((image - lfd_camera(lf, k)).norm() < 2e-3) match = k;
            all = match >= 0 && view_of[match] == rot[r][c];
          }
          if (all) {
            ok = true;
            R_ok = R;
          }
        }
      ASSERT_TRUE(ok) << "light field " << lf << ": rotation " << r << " is no rotation of the cameras";
      for (const auto& other : found) EXPECT_GT((other - R_ok).norm(), 1e-2) << "rotation " << r << " repeats";
      found.push_back(R_ok);
    }
  }
}

TEST(Lfd, NormalizeCentresAndScalesTheUsedVertices) {
  MatrixX3d V(4, 3);
  V << 1, 1, 1, 3, 2, 1.5, 2, 5, 1, 100, 100, 100;  // the last vertex is used by no face
  MatrixX3i F(1, 3);
  F << 0, 1, 2;
  const MatrixX3d N = lfd_normalize(V, F);
  EXPECT_NEAR(N(0, 1), -0.5, 1e-12);
  EXPECT_NEAR(N(2, 1), 0.5, 1e-12);
  EXPECT_NEAR(N(0, 0), -0.25, 1e-12);
  EXPECT_THROW(lfd_normalize(V, MatrixX3i(0, 3)), Error);
}

TEST(Lfd, SelfDistanceZeroSymmetricInvariantToTranslationAndScale) {
  const Mesh a = ellipsoid(), b = dumbbell();
  const LfdDescriptor da = describe(a.V, a.F), db = describe(b.V, b.F);
  EXPECT_EQ(lfd_distance(da, da), 0);
  const int ab = lfd_distance(da, db);
  EXPECT_EQ(ab, lfd_distance(db, da));
  EXPECT_GT(ab, 1500);
  MatrixX3d moved = a.V * 3.7;
  moved.rowwise() += Eigen::RowVector3d(10.25, -4.5, 0.125);
  const int moved_d = lfd_distance(da, describe(moved, a.F));
  EXPECT_LT(moved_d, ab / 20) << "translation and scale should change (almost) nothing";
}

TEST(Lfd, DescriptorOfASphereIsRoundInEveryView) {
  const Mesh s = test::icosphere(3);
  const LfdDescriptor d = describe(s.V, s.F);
  for (int v = 0; v < kLfdLightFields * kLfdViews; ++v) {
    const std::uint8_t* b = &d.bytes[v * kLfdBytesPerView];
    // A digital disc's 8-neighbour boundary is 4-connected, about 4/pi longer than the circle: its
    // circularity is pi^2 / 16, byte 157.
    EXPECT_NEAR(b[kLfdArtBytes + kLfdFourierBytes], 157, 4) << "circularity, view " << v;
    EXPECT_LT(b[kLfdArtBytes + kLfdFourierBytes + 1], 8) << "eccentricity, view " << v;
    for (int k = 0; k < kLfdFourierBytes; ++k) EXPECT_LT(b[kLfdArtBytes + k], 8) << "Fourier " << k << ", view " << v;
    // ART of a disc: only angular order 0 responds.
    for (int k = 2; k < kLfdArtBytes; ++k) EXPECT_LT(b[k], 12) << "ART " << k << ", view " << v;
    EXPECT_GT(b[0], 30) << "ART (0, 1), view " << v;
  }
}

TEST(Lfd, RotatedCopyNearerThanADifferentShape) {
  const Mesh a = ellipsoid(), b = dumbbell();
  const LfdDescriptor da = describe(a.V, a.F), db = describe(b.V, b.F);
  const int different = lfd_distance(da, db);
  for (unsigned seed : {1u, 2u, 3u}) {
    const int d = lfd_distance(da, describe(rotated(a.V, random_rotation(seed)), a.F));
    EXPECT_LT(d, different) << "seed " << seed;
  }
}

TEST(Lfd, DistanceMatchesTheUnvectorisedDefinition) {
  std::mt19937 rng(7);
  std::vector<LfdDescriptor> ds(4);
  for (int i = 0; i < 4; ++i) {
    // Mixed magnitudes, including extreme bytes whose sums exceed 16 bits.
    std::uniform_int_distribution<int> byte(0, i < 2 ? 60 : 255);
    for (auto& x : ds[i].bytes) x = static_cast<std::uint8_t>(byte(rng));
  }
  for (auto& x : ds[3].bytes) x = x > 127 ? 255 : 0;
  LfdDescriptor zero;
  ds.push_back(zero);
  for (const auto& a : ds)
    for (const auto& b : ds) EXPECT_EQ(lfd_distance(a, b), reference_distance(a, b));
  const auto m = lfd_distance_matrix(ds, {ds[1], ds[4]}, 2);
  ASSERT_EQ(m.size(), ds.size());
  for (std::size_t i = 0; i < ds.size(); ++i) {
    EXPECT_EQ(m[i][0], lfd_distance(ds[i], ds[1]));
    EXPECT_EQ(m[i][1], lfd_distance(ds[i], ds[4]));
  }
}

TEST(Lfd, ViewCostWeights) {
  std::uint8_t a[kLfdBytesPerView] = {}, b[kLfdBytesPerView] = {};
  b[0] = 3;                                  // ART: weight 1
  b[kLfdArtBytes] = 5;                       // Fourier: weight 2
  b[kLfdArtBytes + kLfdFourierBytes] = 7;    // circularity: weight 2
  b[kLfdArtBytes + kLfdFourierBytes + 1] = 11;  // eccentricity: weight 1
  EXPECT_EQ(lfd_view_cost(a, b), 3 + 10 + 14 + 11);
}

TEST(Lfd, DegenerateMeshesGiveFiniteDescriptors) {
  auto r = make_renderer();
  // A flat square: edge-on views are thin or empty.
  MatrixX3d V(4, 3);
  V << -1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0;
  MatrixX3i F(2, 3);
  F << 0, 1, 2, 0, 2, 3;
  const LfdDescriptor flat = lfd_descriptor(V, F, *r);
  EXPECT_EQ(lfd_distance(flat, flat), 0);
  // One triangle, and one with all corners in one point (renders nothing at all: all zeros).
  const LfdDescriptor tri = lfd_descriptor(V, F.topRows(1), *r);
  EXPECT_EQ(lfd_distance(tri, tri), 0);
  MatrixX3d P = MatrixX3d::Ones(3, 3);
  const LfdDescriptor point = lfd_descriptor(P, F.topRows(1), *r);
  for (auto x : point.bytes) ASSERT_EQ(x, 0);
  EXPECT_GT(lfd_distance(point, flat), 0);
  // Empty silhouettes give zeros; wrong image counts are refused.
  std::vector<Image> empty(100);
  for (auto& im : empty) {
    im.width = im.height = 64;
    im.pixels.assign(64 * 64, 0);
  }
  for (auto x : lfd_descriptor_from_silhouettes(empty).bytes) ASSERT_EQ(x, 0);
  empty.pop_back();
  EXPECT_THROW(lfd_descriptor_from_silhouettes(empty), Error);
}

TEST(Lfd, MultiPartSilhouettesAreMergedIntoOneContour) {
  // Two separate blobs (a dumbbell without its bar): most views show two parts.
  const Mesh s = test::icosphere(2);
  Mesh m;
  m.V.resize(2 * s.V.rows(), 3);
  m.F.resize(2 * s.F.rows(), 3);
  m.V.topRows(s.V.rows()) = s.V;
  m.V.bottomRows(s.V.rows()) = s.V;
  m.V.bottomRows(s.V.rows()).col(0).array() += 2.6;
  m.F.topRows(s.F.rows()) = s.F;
  m.F.bottomRows(s.F.rows()) = s.F.array() + static_cast<int>(s.V.rows());
  const LfdDescriptor d = describe(m.V, m.F);
  // The merged contour of two discs side by side has strong even harmonics: a traced single disc
  // (the failure mode) would give near-zero Fourier bytes.
  int strong = 0;
  for (int v = 0; v < kLfdLightFields * kLfdViews; ++v) strong += d.bytes[v * kLfdBytesPerView + kLfdArtBytes + 1] > 40;
  EXPECT_GT(strong, 50);
}

TEST(Lfd, BatchMatchesSingleDescriptorsWithProgressAndCancel) {
  const Mesh a = ellipsoid();
  std::vector<MatrixX3d> shapes = {a.V, rotated(a.V, random_rotation(4)), a.V * 2.0};
  std::vector<long> seen;
  const auto batch = lfd_descriptors(shapes, a.F, 2, [&](const ProgressEvent& e) {
    EXPECT_EQ(e.stage, "lfd");
    EXPECT_EQ(e.total, 3);
    seen.push_back(e.iteration);
  });
  ASSERT_EQ(batch.size(), 3u);
  std::sort(seen.begin(), seen.end());
  EXPECT_EQ(seen, (std::vector<long>{1, 2, 3}));
  EXPECT_EQ(batch[1].bytes, describe(shapes[1], a.F).bytes);
  const auto meshes = lfd_descriptors(std::vector<Mesh>{a, dumbbell()}, 1);
  EXPECT_EQ(meshes[0].bytes, batch[0].bytes);
  CancelToken cancel;
  cancel.cancel();
  EXPECT_THROW(lfd_descriptors(shapes, a.F, 2, {}, &cancel), Cancelled);
  EXPECT_THROW(lfd_distance_matrix(batch, batch, 2, &cancel), Cancelled);
  MatrixX3i bad = a.F;
  bad(0, 0) = static_cast<int>(a.V.rows());
  EXPECT_THROW(lfd_descriptors(shapes, bad, 2), Error);
}

TEST(Lfd, CacheFileRoundTripAndErrors) {
  test::TempDir tmp;
  LfdDescriptor d;
  for (std::size_t i = 0; i < d.bytes.size(); ++i) d.bytes[i] = static_cast<std::uint8_t>(i * 7);
  write_lfd_descriptor(tmp / "d.lfd", d);
  EXPECT_EQ(std::filesystem::file_size(tmp / "d.lfd"), 4716u);
  EXPECT_EQ(read_lfd_descriptor(tmp / "d.lfd").bytes, d.bytes);
  try {
    read_lfd_descriptor(tmp / "missing.lfd");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.lfd"), std::string::npos);
  }
  std::filesystem::resize_file(tmp / "d.lfd", 1000);
  EXPECT_THROW(read_lfd_descriptor(tmp / "d.lfd"), Error);
  {
    std::ofstream out(tmp / "x.lfd");
    out << "this is not a descriptor at all";
  }
  EXPECT_THROW(read_lfd_descriptor(tmp / "x.lfd"), Error);
}
