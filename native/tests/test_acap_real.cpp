// ACAP round trips on the real shape sets of ../shared/data (skipped when absent).
//
// Bounds: horse-gallop and scape from the issue (an independent numpy implementation of the spec
// measured horse-gallop mean 1.2-1.5e-3, max 1.5-2.2e-2; scape mean 0.55-0.62e-3); horse-collapse and
// crane have no outside reference, their bounds sit a margin above what this implementation measured
// (scripts/bench-acap.sh), as regression guards.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>

#include "autodt/acap/acap.h"
#include "autodt/acap/roundtrip.h"
#include "autodt/core/error.h"
#include "autodt/mesh/shape_set.h"
#include "test_data.h"

namespace fs = std::filesystem;

namespace {

// Every `step`-th of the first `count` meshes of a set folder, in natural order (the large sets are
// thinned to keep the suite fast).
autodt::ShapeSet thinned(const fs::path& folder, int step, std::size_t count = SIZE_MAX) {
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(folder))
    if (autodt::is_mesh_file(entry.path())) files.push_back(entry.path());
  std::sort(files.begin(), files.end(), [](const fs::path& a, const fs::path& b) {
    return autodt::natural_less(a.filename().string(), b.filename().string());
  });
  std::vector<fs::path> kept;
  for (std::size_t k = 0; k < std::min(count, files.size()); k += step) kept.push_back(files[k]);
  return autodt::load_shape_set(kept);
}

autodt::AcapRoundTrip round_trip(const autodt::ShapeSet& set) {
  return autodt::acap_round_trip(set.shapes, set.F, set.shapes.front(), 2);
}

// How many neighbour pairs per shape, and how many vertices per pair of consecutive frames, have
// rotation vectors more than pi apart (a wrapped angle or a flipped axis).
struct Jumps {
  double spatial = 0.0, temporal = 0.0;
};
Jumps jumps_above_pi(const autodt::ShapeSet& set) {
  const autodt::AcapExtractor extractor(set.shapes.front(), set.F);
  const auto features = extractor.features(set.shapes, 2);
  const auto edges = autodt::acap_edge_weights(set.shapes.front(), set.F).edges;
  auto r = [](const autodt::AcapFeatures& f, int i) { return Eigen::Vector3d(-f(i, 2), f(i, 1), -f(i, 0)); };
  long spatial = 0, temporal = 0;
  for (std::size_t s = 0; s < features.size(); ++s) {
    for (Eigen::Index e = 0; e < edges.rows(); ++e)
      spatial += (r(features[s], edges(e, 0)) - r(features[s], edges(e, 1))).norm() > M_PI;
    if (s > 0)
      for (int i = 0; i < set.vertex_count(); ++i) temporal += (r(features[s], i) - r(features[s - 1], i)).norm() > M_PI;
  }
  return {static_cast<double>(spatial) / features.size(), static_cast<double>(temporal) / (features.size() - 1)};
}

TEST(AcapReal, HorseGallop) {
  AUTODT_REQUIRE_SET(folder, "horse-gallop");
  const auto set = autodt::load_shape_set(folder);
  const auto r = round_trip(set);
  EXPECT_EQ(r.shapes, 48);
  EXPECT_LE(r.mean_error, 1.5e-3);
  EXPECT_LE(r.max_error, 2.5e-2);
  EXPECT_LT(r.shape_max_error.front(), 1e-9);  // the rest shape itself
  // Consistency over the mesh and over the gallop: the authors' scheme (AcapConsistency::kAxesThenCycles)
  // leaves ~18 neighbour pairs per shape and ~17 vertices per frame step more than pi apart here,
  // the rotation-vector scheme ~4 and ~0.2.
  const Jumps jumps = jumps_above_pi(set);
  EXPECT_LT(jumps.spatial, 10.0);
  EXPECT_LT(jumps.temporal, 2.0);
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
  // Along the animation (consecutive frames; measured ~0.1 vertices per step over all 175).
  EXPECT_LT(jumps_above_pi(thinned(folder, 1, 30)).temporal, 5.0);
}

}  // namespace

// An animation taken in pieces, each piece given the last features of the one before, has the
// features of the whole (transfer streams long animations this way).
TEST(AcapReal, SequenceInPiecesEqualsTheWhole) {
  AUTODT_REQUIRE_SET(folder, "horse-gallop");
  const auto set = thinned(folder, 2, 24);
  const autodt::AcapExtractor extractor(set.shapes.front(), set.F);
  const auto whole = extractor.features(set.shapes, 2);
  const std::vector<autodt::MatrixX3d> first(set.shapes.begin(), set.shapes.begin() + 5),
      second(set.shapes.begin() + 5, set.shapes.end());
  const auto a = extractor.features(first, 2);
  const auto b = extractor.features(second, 2, {}, nullptr, &a.back());
  ASSERT_EQ(a.size() + b.size(), whole.size());
  for (std::size_t s = 0; s < whole.size(); ++s) {
    const auto& piece = s < a.size() ? a[s] : b[s - a.size()];
    EXPECT_EQ((piece - whole[s]).cwiseAbs().maxCoeff(), 0.0) << "frame " << s;
  }
  const autodt::AcapFeatures wrong = autodt::identity_features(3);
  EXPECT_THROW(extractor.features(second, 2, {}, nullptr, &wrong), autodt::Error);
}
