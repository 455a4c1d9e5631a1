// ACAP round trips on the real shape sets of ../shared/data (skipped when absent).
//
// Bounds: horse-gallop and scape from the issue (an independent numpy implementation of the spec
// measured horse-gallop mean 1.2-1.5e-3, max 1.5-2.2e-2; scape mean 0.55-0.62e-3); horse-collapse and
// crane have no outside reference, their bounds sit a margin above what this implementation measured
// (scripts/bench-acap.sh), as regression guards.
#include <gtest/gtest.h>

#include <algorithm>

#include "autodt/acap/acap.h"
#include "autodt/acap/roundtrip.h"
#include "autodt/mesh/shape_set.h"
#include "test_data.h"

namespace fs = std::filesystem;

namespace {

// Every `step`-th mesh of a set folder, in natural order (the large sets are thinned to keep the
// suite fast).
autodt::ShapeSet thinned(const fs::path& folder, int step) {
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(folder))
    if (autodt::is_mesh_file(entry.path())) files.push_back(entry.path());
  std::sort(files.begin(), files.end(), [](const fs::path& a, const fs::path& b) {
    return autodt::natural_less(a.filename().string(), b.filename().string());
  });
  std::vector<fs::path> kept;
  for (std::size_t k = 0; k < files.size(); k += step) kept.push_back(files[k]);
  return autodt::load_shape_set(kept);
}

autodt::AcapRoundTrip round_trip(const autodt::ShapeSet& set) {
  return autodt::acap_round_trip(set.shapes, set.F, set.shapes.front(), 2);
}

// The largest jump of a rotation vector between neighbours or between consecutive frames, counted:
// how many neighbour pairs per shape differ by more than pi.
double jumps_above_pi_per_shape(const autodt::ShapeSet& set) {
  const autodt::AcapExtractor extractor(set.shapes.front(), set.F);
  const auto features = extractor.features(set.shapes, 2);
  const auto edges = autodt::acap_edge_weights(set.shapes.front(), set.F).edges;
  long count = 0;
  for (const auto& f : features)
    for (Eigen::Index e = 0; e < edges.rows(); ++e) {
      const Eigen::Vector3d a(-f(edges(e, 0), 2), f(edges(e, 0), 1), -f(edges(e, 0), 0));
      const Eigen::Vector3d b(-f(edges(e, 1), 2), f(edges(e, 1), 1), -f(edges(e, 1), 0));
      count += (a - b).norm() > M_PI;
    }
  return static_cast<double>(count) / features.size();
}

TEST(AcapReal, HorseGallop) {
  AUTODT_REQUIRE_SET(folder, "horse-gallop");
  const auto set = autodt::load_shape_set(folder);
  const auto r = round_trip(set);
  EXPECT_EQ(r.shapes, 48);
  EXPECT_LE(r.mean_error, 1.5e-3);
  EXPECT_LE(r.max_error, 2.5e-2);
  EXPECT_LT(r.shape_max_error.front(), 1e-9);  // the rest shape itself
  // Consistency: the authors' scheme leaves ~18 neighbour pairs per shape more than pi apart here.
  EXPECT_LT(jumps_above_pi_per_shape(set), 10.0);
}

TEST(AcapReal, HorseCollapse) {
  AUTODT_REQUIRE_SET(folder, "horse-collapse");
  const auto set = thinned(folder, 2);
  const auto r = round_trip(set);
  EXPECT_LE(r.mean_error, 1.0e-3);
  EXPECT_LE(r.max_error, 2.0e-2);
}

TEST(AcapReal, Scape) {
  AUTODT_REQUIRE_SET(folder, "scape");
  const auto set = autodt::load_shape_set(folder);
  const auto r = round_trip(set);
  EXPECT_EQ(r.shapes, 71);
  EXPECT_LE(r.mean_error, 7e-4);
  EXPECT_LE(r.max_error, 8e-3);
  autodt::AcapOptions refined;
  refined.refine_integrable = true;
  const auto exact = autodt::acap_round_trip(set.shapes, set.F, set.shapes.front(), 2, refined);
  EXPECT_LE(exact.max_error, 1e-9);
}

TEST(AcapReal, CraneSubset) {
  AUTODT_REQUIRE_SET(folder, "crane");
  const auto set = thinned(folder, 7);  // 25 of 175 frames
  const auto r = round_trip(set);
  EXPECT_EQ(r.vertices, 10002);
  EXPECT_LE(r.mean_error, 3e-4);
  EXPECT_LE(r.max_error, 1e-2);
}

}  // namespace
