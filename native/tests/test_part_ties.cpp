// Ties between the parts of a mesh (autodt/mesh/part_ties.h).
#include <gtest/gtest.h>

#include <numeric>

#include "autodt/core/error.h"
#include "autodt/mesh/part_ties.h"
#include "test_data.h"

namespace {

using autodt::Mesh;
using autodt::MatrixX3d;
using autodt::PartTies;

// Copies of `part` moved by each offset, as one mesh.
Mesh parts(const Mesh& part, const std::vector<Eigen::RowVector3d>& offsets) {
  Mesh m;
  const Eigen::Index n = part.V.rows(), f = part.F.rows();
  const auto count = static_cast<Eigen::Index>(offsets.size());
  m.V.resize(n * count, 3);
  m.F.resize(f * count, 3);
  for (Eigen::Index k = 0; k < count; ++k) {
    m.V.middleRows(k * n, n) = part.V.rowwise() + offsets[static_cast<std::size_t>(k)];
    m.F.middleRows(k * f, f) = part.F.array() + static_cast<int>(k * n);
  }
  return m;
}

int find(std::vector<int>& parent, int x) { return parent[x] == x ? x : parent[x] = find(parent, parent[x]); }

// Whether the parts and their ties form one graph.
bool connected(const PartTies& t) {
  std::vector<int> parent(static_cast<std::size_t>(t.parts));
  std::iota(parent.begin(), parent.end(), 0);
  for (Eigen::Index e = 0; e < t.edges.rows(); ++e) parent[find(parent, t.part(t.edges(e, 0)))] = find(parent, t.part(t.edges(e, 1)));
  for (int p = 0; p < t.parts; ++p)
    if (find(parent, p) != find(parent, 0)) return false;
  return true;
}

double diagonal(const MatrixX3d& V) { return (V.colwise().maxCoeff() - V.colwise().minCoeff()).norm(); }

TEST(PartTies, OnePartHasNone) {
  const Mesh sphere = autodt::test::icosphere(2);
  const PartTies t = autodt::part_ties(sphere.V, sphere.F);
  EXPECT_EQ(t.parts, 1);
  EXPECT_EQ(t.edges.rows(), 0);
  EXPECT_TRUE(t.all_within_reach());
  ASSERT_EQ(t.part.size(), sphere.V.rows());
  EXPECT_EQ(t.part.maxCoeff(), 0);
  EXPECT_EQ(autodt::describe_parts(t), "1 part");
}

TEST(PartTies, TouchingPartsAreTiedWhereTheyMeet) {
  const Mesh sphere = autodt::test::icosphere(3);
  const Mesh two = parts(sphere, {{0, 0, 0}, {1.95, 0, 0}});  // radius 1: they overlap a little
  const autodt::PartTieOptions options;
  const PartTies t = autodt::part_ties(two.V, two.F, options);
  EXPECT_EQ(t.parts, 2);
  EXPECT_EQ(t.floating, 0);
  ASSERT_GT(t.edges.rows(), 0);
  const double reach = options.reach * diagonal(two.V);
  for (Eigen::Index e = 0; e < t.edges.rows(); ++e) {
    const int i = t.edges(e, 0), j = t.edges(e, 1);
    EXPECT_LT(i, j);
    EXPECT_NE(t.part(i), t.part(j));
    EXPECT_LE((two.V.row(i) - two.V.row(j)).norm(), reach + 1e-12);
    if (e > 0) EXPECT_LT(std::make_pair(t.edges(e - 1, 0), t.edges(e - 1, 1)), std::make_pair(i, j));
  }
  EXPECT_NO_THROW(autodt::check_ties(t.edges, static_cast<int>(two.V.rows()), "ties"));
  // Decided by the mesh alone.
  const PartTies again = autodt::part_ties(two.V, two.F, options);
  EXPECT_EQ(again.edges, t.edges);
  EXPECT_EQ(autodt::describe_parts(t), "2 parts, " + std::to_string(t.edges.rows()) + " ties");
}

TEST(PartTies, AFloatingPartIsTiedToTheNearestSurface) {
  const Mesh sphere = autodt::test::icosphere(2);
  const Mesh two = parts(sphere, {{0, 0, 0}, {4, 0, 0}});  // a gap of 2, far beyond reach
  const PartTies t = autodt::part_ties(two.V, two.F);
  EXPECT_EQ(t.parts, 2);
  EXPECT_EQ(t.floating, 2);
  EXPECT_FALSE(t.all_within_reach());
  ASSERT_GT(t.edges.rows(), 0);
  EXPECT_TRUE(connected(t));
  // Only the facing sides are tied: the vertices nearest the other sphere.
  for (Eigen::Index e = 0; e < t.edges.rows(); ++e) {
    EXPECT_GT(two.V(t.edges(e, 0), 0), 0.8);
    EXPECT_LT(two.V(t.edges(e, 1), 0), 3.2);
  }
  EXPECT_NE(autodt::describe_parts(t).find("2 parts touch no other within reach"), std::string::npos);
}

TEST(PartTies, GroupsOfPartsAreJoinedIntoOne) {
  // Two touching spheres far from two other touching spheres, and a lone one: each pair is tied
  // within itself, and the groups to each other.
  const Mesh sphere = autodt::test::icosphere(2);
  const Mesh five = parts(sphere, {{0, 0, 0}, {1.95, 0, 0}, {0, 6, 0}, {1.95, 6, 0}, {8, 3, 0}});
  const PartTies t = autodt::part_ties(five.V, five.F);
  EXPECT_EQ(t.parts, 5);
  EXPECT_EQ(t.floating, 1);
  EXPECT_TRUE(connected(t));
}

TEST(PartTies, TiesFilesRoundTripEmptyOrNot) {
  autodt::test::TempDir tmp;
  const Mesh sphere = autodt::test::icosphere(2);
  const Mesh two = parts(sphere, {{0, 0, 0}, {1.95, 0, 0}});
  const PartTies t = autodt::part_ties(two.V, two.F);
  autodt::write_ties(tmp / "ties.npy", t.edges);
  EXPECT_EQ(autodt::read_ties(tmp / "ties.npy", static_cast<int>(two.V.rows())), t.edges);
  // A mesh of one part has none: an array of shape (0, 2).
  autodt::write_ties(tmp / "none.npy", autodt::TieEdges());
  EXPECT_EQ(autodt::read_ties(tmp / "none.npy", 10).rows(), 0);
  // Indices outside the mesh, or a file of another shape, are refused naming the file.
  try {
    autodt::read_ties(tmp / "ties.npy", 10);
    FAIL() << "ties outside the mesh were read";
  } catch (const autodt::Error& e) {
    EXPECT_NE(std::string(e.what()).find("ties.npy"), std::string::npos) << e.what();
  }
}

TEST(PartTies, RefusesVertexWithoutFaceAndDegenerateParts) {
  const Mesh sphere = autodt::test::icosphere(1);
  Mesh loose = sphere;
  loose.V.conservativeResize(loose.V.rows() + 1, 3);
  loose.V.row(loose.V.rows() - 1) << 5, 5, 5;
  try {
    autodt::part_ties(loose.V, loose.F, {}, "x.obj");
    FAIL() << "a vertex of no face was accepted";
  } catch (const autodt::Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("x.obj: vertex " + std::to_string(loose.V.rows() - 1) + " belongs to no face", 0), 0u) << e.what();
  }
  // A second part whose three vertices lie on one line.
  Mesh flat = sphere;
  const int n = static_cast<int>(flat.V.rows());
  flat.V.conservativeResize(n + 3, 3);
  flat.V.bottomRows(3) << 3, 0, 0, 4, 0, 0, 5, 0, 0;
  flat.F.conservativeResize(flat.F.rows() + 1, 3);
  flat.F.bottomRows(1) << n, n + 1, n + 2;
  try {
    autodt::part_ties(flat.V, flat.F, {}, "y.obj");
    FAIL() << "a degenerate part was accepted";
  } catch (const autodt::Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("y.obj: part 2 (from vertex " + std::to_string(n) + ", 3 vertices) is degenerate", 0), 0u)
        << e.what();
  }
  autodt::PartTieOptions bad;
  bad.reach = 0;
  EXPECT_THROW(autodt::part_ties(sphere.V, sphere.F, bad), autodt::UsageError);
  bad = {};
  bad.per_vertex = 0;
  EXPECT_THROW(autodt::part_ties(sphere.V, sphere.F, bad), autodt::UsageError);
  autodt::TieEdges wrong(1, 2);
  wrong << 3, 2;
  EXPECT_THROW(autodt::check_ties(wrong, n, "ties"), autodt::Error);
}

}  // namespace
