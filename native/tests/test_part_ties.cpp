// Ties between the parts of a mesh (autodt/mesh/part_ties.h) and its rigid pieces
// (autodt/mesh/rigid_parts.h).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <numeric>

#include "autodt/core/error.h"
#include "autodt/mesh/part_ties.h"
#include "autodt/mesh/rigid_parts.h"
#include "acap_fixtures.h"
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

// Four touching spheres in a square, A B below, D C above; in the examples the upper two rise
// together, parting from the lower ones. The ties within each row stay, those across the gap that
// opens go, but for the least stretching pair of parts that keeps the graph one piece.
TEST(PartTies, TiesThatStretchInTheExamplesAreLeftOutButTheGraphStaysOnePiece) {
  const Mesh sphere = autodt::test::icosphere(2);
  const Mesh four = parts(sphere, {{0, 0, 0}, {1.95, 0, 0}, {1.95, 1.95, 0}, {0, 1.95, 0}});
  const PartTies all = autodt::part_ties(four.V, four.F);
  ASSERT_EQ(all.parts, 4);
  const int n = static_cast<int>(sphere.V.rows());
  auto pair_of = [&](const PartTies& t, Eigen::Index e) {
    return std::make_pair(std::min(t.part(t.edges(e, 0)), t.part(t.edges(e, 1))),
                          std::max(t.part(t.edges(e, 0)), t.part(t.edges(e, 1))));
  };
  auto count = [&](const PartTies& t, int a, int b) {
    int c = 0;
    for (Eigen::Index e = 0; e < t.edges.rows(); ++e) c += pair_of(t, e) == std::make_pair(a, b);
    return c;
  };
  ASSERT_GT(count(all, 0, 1), 0);
  ASSERT_GT(count(all, 1, 2), 0);
  ASSERT_GT(count(all, 2, 3), 0);
  ASSERT_GT(count(all, 0, 3), 0);
  std::vector<MatrixX3d> examples = {four.V, four.V};
  examples[1].middleRows(2 * n, n).rowwise() += Eigen::RowVector3d(0.1, 0.4, 0);  // C
  examples[1].middleRows(3 * n, n).rowwise() += Eigen::RowVector3d(0.1, 0.4, 0);  // D
  examples[1].middleRows(2 * n, n).col(1).array() += 0.05;                          // C a little more

  PartTies steady = all;
  autodt::keep_steady_ties(steady, four.V, examples, 0.02);
  EXPECT_TRUE(connected(steady));
  EXPECT_EQ(count(steady, 0, 1), count(all, 0, 1));
  EXPECT_EQ(count(steady, 2, 3), count(all, 2, 3));
  // A and D part the least (C rose further): their ties join the rows, B and C's go.
  EXPECT_GT(count(steady, 0, 3), 0);
  EXPECT_EQ(count(steady, 1, 2), 0);
  EXPECT_EQ(steady.unsteady, all.edges.rows() - steady.edges.rows());
  EXPECT_GT(steady.unsteady, 0);
  EXPECT_NO_THROW(autodt::check_ties(steady.edges, static_cast<int>(four.V.rows()), "ties"));
  EXPECT_NE(autodt::describe_parts(steady).find(std::to_string(steady.unsteady) + " more stretch in the examples"),
            std::string::npos) << autodt::describe_parts(steady);

  // Nothing moves apart, a limit of 0, no examples: every tie stays.
  for (const auto& [shapes, limit] : {std::make_pair(std::vector<MatrixX3d>{four.V, four.V}, 0.02),
                                      std::make_pair(examples, 0.0), std::make_pair(std::vector<MatrixX3d>{}, 0.02)}) {
    PartTies same = all;
    autodt::keep_steady_ties(same, four.V, shapes, limit);
    EXPECT_EQ(same.edges, all.edges);
    EXPECT_EQ(same.unsteady, 0);
  }
  PartTies bad = all;
  EXPECT_THROW(autodt::keep_steady_ties(bad, four.V, examples, -1.0), autodt::UsageError);
  try {
    autodt::keep_steady_ties(bad, four.V, {sphere.V}, 0.02, "set X");
    ADD_FAILURE() << "took an example of another vertex count";
  } catch (const autodt::Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("set X", 0), 0u) << e.what();
  }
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

// A body (162 vertices, radius 1), a piece of 42 vertices sitting on its +x side and one of 12 on its
// -x side, in that vertex order (parts 0, 1, 2).
Mesh body_and_pieces() {
  const Mesh body = autodt::test::icosphere(2), piece = autodt::test::icosphere(1), bolt = autodt::test::icosphere(0);
  Mesh m;
  const Eigen::Index nb = body.V.rows(), np = piece.V.rows(), nt = bolt.V.rows();
  m.V.resize(nb + np + nt, 3);
  m.V.topRows(nb) = body.V;
  m.V.middleRows(nb, np) = (0.3 * piece.V).rowwise() + Eigen::RowVector3d(1.28, 0, 0);
  m.V.bottomRows(nt) = (0.2 * bolt.V).rowwise() + Eigen::RowVector3d(-1.18, 0, 0);
  m.F.resize(body.F.rows() + piece.F.rows() + bolt.F.rows(), 3);
  m.F.topRows(body.F.rows()) = body.F;
  m.F.middleRows(body.F.rows(), piece.F.rows()) = piece.F.array() + static_cast<int>(nb);
  m.F.bottomRows(bolt.F.rows()) = bolt.F.array() + static_cast<int>(nb + np);
  return m;
}

Eigen::Matrix3d rotation_z(double angle) {
  return Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

std::vector<int> rows_of_part(const PartTies& t, int part) {
  std::vector<int> rows;
  for (Eigen::Index i = 0; i < t.part.size(); ++i)
    if (t.part(i) == part) rows.push_back(static_cast<int>(i));
  return rows;
}

// The piece that moves rigidly in every example and the one of few vertices are rigid; the body that
// stretches, and a mesh of one part, are not.
TEST(RigidParts, SmallPartsAndPartsThatNeverBendAreRigid) {
  const Mesh m = body_and_pieces();
  const PartTies t = autodt::part_ties(m.V, m.F);
  ASSERT_EQ(t.parts, 3);
  std::vector<MatrixX3d> examples;
  for (int k = 1; k <= 3; ++k) {
    MatrixX3d V = m.V;
    V.col(0) *= 1.0 + 0.1 * k;                               // everything stretches ...
    const std::vector<int> piece = rows_of_part(t, 1);      // ... but the piece turns and moves
    for (int i : piece) V.row(i) = m.V.row(i) * rotation_z(0.2 * k).transpose() + Eigen::RowVector3d(0.1 * k, 0, 0);
    examples.push_back(V);
  }
  EXPECT_LT(autodt::part_bend(m.V, examples, rows_of_part(t, 1)), 1e-12);
  EXPECT_GT(autodt::part_bend(m.V, examples, rows_of_part(t, 0)), 0.01);
  EXPECT_EQ(autodt::find_rigid_parts(m.V, examples, t, {12, 0.005}), (std::vector<int>{1, 2}));
  EXPECT_EQ(autodt::find_rigid_parts(m.V, examples, t, {0, 0.005}), (std::vector<int>{1}));
  EXPECT_EQ(autodt::find_rigid_parts(m.V, examples, t, {12, 0}), (std::vector<int>{2}));
  EXPECT_TRUE(autodt::find_rigid_parts(m.V, examples, t, {0, 0}).empty());
  const Mesh sphere = autodt::test::icosphere(1);
  EXPECT_TRUE(autodt::find_rigid_parts(sphere.V, {sphere.V}, autodt::part_ties(sphere.V, sphere.F), {1000, 1}).empty());
  EXPECT_THROW(autodt::find_rigid_parts(m.V, examples, t, {-1, 0.005}), autodt::UsageError);
  EXPECT_THROW(autodt::find_rigid_parts(m.V, examples, t, {12, 2}), autodt::UsageError);
  EXPECT_THROW(autodt::find_rigid_parts(m.V, {sphere.V}, t, {12, 0.005}), autodt::Error);
  EXPECT_EQ(autodt::describe_rigid_parts({1, 2}, t.part), "2 rigid pieces of 54 vertices");
  EXPECT_EQ(autodt::describe_rigid_parts({}, t.part), "no rigid pieces");
}

// Three bars in a row: the last two turn together about the first one's end in every example, so
// they are one rigid group and the first is another; without examples, or with max_bend 0, each part
// is a group of its own.
TEST(RigidParts, TiedPartsThatMoveAsOneBodyAreOneGroup) {
  const Mesh bar = autodt::test::capped_bar(8, 6, 1.0, 0.15);
  const Mesh m = parts(bar, {{0, 0, 0}, {1.02, 0, 0}, {2.04, 0, 0}});
  const PartTies t = autodt::part_ties(m.V, m.F);
  ASSERT_EQ(t.parts, 3);
  std::vector<MatrixX3d> examples;
  for (int k = 1; k <= 3; ++k) {
    MatrixX3d V = m.V;
    for (Eigen::Index i = bar.V.rows(); i < V.rows(); ++i)
      V.row(i) = (m.V.row(i) - Eigen::RowVector3d(1.01, 0, 0)) * rotation_z(0.3 * k).transpose() + Eigen::RowVector3d(1.01, 0, 0);
    examples.push_back(V);
  }
  const Eigen::VectorXi groups = autodt::rigid_groups(m.V, examples, t, 0.005);
  ASSERT_EQ(groups.size(), m.V.rows());
  EXPECT_EQ(groups.maxCoeff(), 1);
  for (Eigen::Index i = 0; i < groups.size(); ++i) EXPECT_EQ(groups(i), t.part(i) == 0 ? 0 : 1) << i;
  EXPECT_EQ(autodt::rigid_groups(m.V, examples, t, 0), t.part);
  EXPECT_EQ(autodt::rigid_groups(m.V, {}, t, 0.005), t.part);
  EXPECT_EQ(autodt::rigid_groups(m.V, {m.V}, t, 0.005), Eigen::VectorXi::Zero(m.V.rows()));  // nothing moves
  EXPECT_THROW(autodt::rigid_groups(m.V, examples, t, 2), autodt::UsageError);
  EXPECT_THROW(autodt::rigid_groups(m.V, {bar.V}, t, 0.005), autodt::Error);
}

// A rigid motion of the whole is kept; a rigid piece the reconstruction bent is put back as its rest
// shape moved by the rigid motion of best fit; the parts that are not rigid are left as they are.
TEST(RigidParts, RigidPiecesArePutBackAsRigidBodies) {
  const Mesh m = body_and_pieces();
  const PartTies t = autodt::part_ties(m.V, m.F);
  const autodt::RigidPartCarrier carrier(m.V, t.part, {1, 2});
  EXPECT_EQ(carrier.size(), 2);
  const Eigen::Matrix3d R = rotation_z(0.7);
  const Eigen::RowVector3d shift(0.3, -2, 1);
  const MatrixX3d moved = (m.V * R.transpose()).rowwise() + shift;
  MatrixX3d V = moved;
  carrier.carry(V);
  EXPECT_LT((V - moved).cwiseAbs().maxCoeff(), 1e-12);
  // The piece squashed in its own frame and turned about its centre; the body stretched.
  const std::vector<int> piece = rows_of_part(t, 1);
  Eigen::RowVector3d centre = Eigen::RowVector3d::Zero();
  for (int i : piece) centre += m.V.row(i) / static_cast<double>(piece.size());
  const Eigen::Matrix3d turn = rotation_z(0.3);
  V = m.V;
  V.topRows(162).col(1) *= 1.2;
  for (int i : piece) {
    const Eigen::RowVector3d squashed = (m.V.row(i) - centre).cwiseProduct(Eigen::RowVector3d(0.5, 1.5, 1));
    V.row(i) = centre + squashed * turn.transpose();
  }
  const MatrixX3d bent = V;
  carrier.carry(V);
  for (int i : piece) {
    const Eigen::RowVector3d want = centre + (m.V.row(i) - centre) * turn.transpose();
    EXPECT_LT((V.row(i) - want).norm(), 1e-9) << i;
  }
  EXPECT_TRUE(V.topRows(162) == bent.topRows(162));
  MatrixX3d wrong(3, 3);
  EXPECT_THROW(carrier.carry(wrong), autodt::Error);
  EXPECT_THROW(autodt::RigidPartCarrier(m.V, t.part, {2, 1}), autodt::Error);
  EXPECT_THROW(autodt::RigidPartCarrier(m.V, t.part, {3}), autodt::Error);
  EXPECT_TRUE(autodt::RigidPartCarrier(m.V, t.part, {}).empty());
  V = bent;
  autodt::RigidPartCarrier().carry(V);  // none: a model of an older format
  EXPECT_TRUE(V == bent);
}

TEST(RigidParts, RigidFilesRoundTripAndRefuseWhatIsNotAPartList) {
  autodt::test::TempDir dir;
  autodt::write_rigid_parts(dir / "r.npy", {1, 2});
  EXPECT_EQ(autodt::read_rigid_parts(dir / "r.npy", 3), (std::vector<int>{1, 2}));
  try {
    autodt::read_rigid_parts(dir / "r.npy", 2);
    FAIL() << "part 2 of a mesh of 2 parts was read";
  } catch (const autodt::Error& e) {
    EXPECT_NE(std::string(e.what()).find("r.npy"), std::string::npos) << e.what();
  }
  autodt::write_rigid_parts(dir / "e.npy", {});
  EXPECT_TRUE(autodt::read_rigid_parts(dir / "e.npy", 1).empty());
  EXPECT_THROW(autodt::read_rigid_parts(dir / "missing.npy", 3), autodt::Error);
}

}  // namespace
