// Light field distance on the real shape sets (skipped when ../shared/data is absent).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <climits>

#include "autodt/lfd/lfd.h"
#include "autodt/mesh/shape_set.h"
#include "test_data.h"

using namespace autodt;

namespace {

// A few shapes of a set, spread over it (only those are read).
ShapeSet pick(const std::filesystem::path& folder, int count) {
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(folder))
    if (is_mesh_file(e.path())) files.push_back(e.path());
  std::sort(files.begin(), files.end(),
            [](const auto& a, const auto& b) { return natural_less(a.filename().string(), b.filename().string()); });
  std::vector<std::filesystem::path> chosen;
  for (int k = 0; k < count; ++k) chosen.push_back(files[static_cast<std::size_t>(k) * files.size() / count]);
  return load_shape_set(chosen, ShapeSetOptions{1});
}

int max_within(const std::vector<std::vector<int>>& d) {
  int m = 0;
  for (std::size_t i = 0; i < d.size(); ++i)
    for (std::size_t j = 0; j < d.size(); ++j)
      if (i != j) m = std::max(m, d[i][j]);
  return m;
}

int min_of(const std::vector<std::vector<int>>& d) {
  int m = INT_MAX;
  for (const auto& row : d)
    for (int v : row) m = std::min(m, v);
  return m;
}

}  // namespace

TEST(LfdData, GallopFramesNearerEachOtherThanToAnyCatAndCraneNearerCraneThanHorse) {
  AUTODT_REQUIRE_SET(gallop, "horse-gallop");
  AUTODT_REQUIRE_SET(cat, "cat-poses");
  AUTODT_REQUIRE_SET(crane, "crane");
  const ShapeSet h = pick(gallop, 4), c = pick(cat, 9), k = pick(crane, 3);
  const auto dh = lfd_descriptors(h.shapes, h.F, 2);
  const auto dc = lfd_descriptors(c.shapes, c.F, 2);
  const auto dk = lfd_descriptors(k.shapes, k.F, 2);
  const auto hh = lfd_distance_matrix(dh, dh), hc = lfd_distance_matrix(dh, dc);
  const auto kk = lfd_distance_matrix(dk, dk), kh = lfd_distance_matrix(dk, dh);
  for (std::size_t i = 0; i < dh.size(); ++i) EXPECT_EQ(hh[i][i], 0);
  EXPECT_LT(max_within(hh), min_of(hc)) << "gallop-gallop vs gallop-cat";
  EXPECT_LT(max_within(kk), min_of(kh)) << "crane-crane vs crane-horse";
  // Magnitudes of the original program: different animals 8,000-18,000.
  EXPECT_GT(min_of(hc), 6000);
  EXPECT_LT(min_of(hc), 20000);
}

TEST(LfdData, RotatedHorseStaysNearerThanACat) {
  AUTODT_REQUIRE_SET(gallop, "horse-gallop");
  AUTODT_REQUIRE_SET(cat, "cat-poses");
  const ShapeSet h = pick(gallop, 1), c = pick(cat, 3);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.9, Eigen::Vector3d(0.3, -0.5, 0.8).normalized()).toRotationMatrix();
  const Eigen::Matrix3d Z = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const std::vector<MatrixX3d> shapes = {h.shapes[0], (h.shapes[0] * R.transpose()).eval(),
                                         (h.shapes[0] * Z.transpose()).eval()};
  const auto d = lfd_descriptors(shapes, h.F, 2);
  const auto dc = lfd_descriptors(c.shapes, c.F, 2);
  const int nearest_cat = min_of(lfd_distance_matrix({d[0]}, dc));
  // The spec's figures for the original: 2,500-4,600 for a random rotation, 2,300-3,700 for 90
  // degrees about z; not 0, but clearly below a different animal.
  for (int i = 1; i < 3; ++i) {
    const int self = lfd_distance(d[0], d[i]);
    EXPECT_GT(self, 0);
    EXPECT_LT(self, nearest_cat) << "rotation " << i;
  }
}
