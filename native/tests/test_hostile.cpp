// Hostile input (issue 13): files whose headers lie, values that do not parse, degenerate shapes,
// absurd arguments, and outputs that fail half-way. Each case must end in one autodt::Error naming
// the file (or a UsageError), quickly and without a large allocation, and leave nothing written.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <fstream>
#include <functional>

#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include "autodt/acap/acap.h"
#include "autodt/core/error.h"
#include "autodt/core/threads.h"
#include "autodt/io/json_text.h"
#include "autodt/io/npy.h"
#include "autodt/io/staged_output.h"
#include "autodt/lfd/lfd.h"
#include "autodt/mesh/mesh_report.h"
#include "autodt/mesh/shape_set.h"
#include "autodt/synth/synthetic.h"
#include "test_data.h"

namespace fs = std::filesystem;
using namespace autodt;

namespace {

void write_bytes(const fs::path& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; }

// The message of the autodt::Error f throws ("" when it throws none; another exception fails).
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// Fails unless reading `p` throws an autodt::Error naming it and containing `words`, within 2 s.
void expect_read_error(const fs::path& p, const std::string& words) {
  const auto start = std::chrono::steady_clock::now();
  const std::string e = error_of([&] { read_mesh(p); });
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_NE(e.find(p.string()), std::string::npos) << "message does not name the file: '" << e << "'";
  EXPECT_NE(e.find(words), std::string::npos) << "'" << e << "' lacks '" << words << "'";
  EXPECT_LT(s, 2.0) << p;
}

const std::string kTriangleVertices = "0 0 0\n1 0 0\n0 1 0\n";

// Files (everything in a folder) whose names contain ".tmp-": temporaries left behind.
int temporaries_in(const fs::path& folder) {
  int n = 0;
  for (const auto& e : fs::recursive_directory_iterator(folder))
    if (e.path().filename().string().find(".tmp-") != std::string::npos) ++n;
  return n;
}

}  // namespace

// --- Unbounded resources: counts checked against the file's size before anything grows.

TEST(HostileMesh, HeadersClaimingAbsurdCountsFailAtOnce) {
  test::TempDir tmp;
  write_bytes(tmp / "huge.off", "OFF\n2000000000 1 0\n" + kTriangleVertices + "3 0 1 2\n");
  expect_read_error(tmp / "huge.off", "bytes");
  write_bytes(tmp / "huge.ply",
              "ply\nformat ascii 1.0\nelement vertex 2000000000\nproperty float x\nproperty float y\n"
              "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n" +
                  kTriangleVertices + "3 0 1 2\n");
  expect_read_error(tmp / "huge.ply", "bytes");
  write_bytes(tmp / "huge_binary.ply",
              "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000\nproperty float x\nproperty float y\n"
              "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n" +
                  std::string(64, '\0'));
  expect_read_error(tmp / "huge_binary.ply", "bytes");
  // Fewer vertices than the header claims: the end of the file, not uninitialised values.
  write_bytes(tmp / "short.off", "OFF\n5 1 0\n" + kTriangleVertices + "0 0 1\n");
  expect_read_error(tmp / "short.off", "ends after");
}

TEST(HostileNpy, ShapesLargerThanTheFileAreClearErrorsWithoutAllocating) {
  test::TempDir tmp;
  write_npy(tmp / "ok.npy", std::vector<float>(2 * 3 * 9, 1.0f), {2, 3, 9});
  std::ifstream in(tmp / "ok.npy", std::ios::binary);
  const std::string ok((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const std::string shape : {"(99999999, 42, 9)", "(1000000, 42, 9)", "(18446744073709551615, 2)",
                                  "(4294967296, 4294967296, 4294967296)", "(-5, 9)", "(2, x)"}) {
    std::string bad = ok;
    const auto at = bad.find("(2,3,9)");
    ASSERT_NE(at, std::string::npos);
    bad.replace(at, 7, shape);
    write_bytes(tmp / "bad.npy", bad);
    const std::string e = error_of([&] { read_npy(tmp / "bad.npy"); });
    EXPECT_NE(e.find((tmp / "bad.npy").string()), std::string::npos) << shape << ": " << e;
  }
  // A header length beyond the file.
  std::string bad = ok;
  bad[8] = '\xff';
  bad[9] = '\xff';
  write_bytes(tmp / "bad.npy", bad);
  EXPECT_NE(error_of([&] { read_npy(tmp / "bad.npy"); }).find("truncated"), std::string::npos);
  EXPECT_EQ(read_npy(tmp / "ok.npy").data.size(), 54u);
}

TEST(HostileThreads, AbsurdThreadCountsAreRefused) {
  EXPECT_THROW(resolve_thread_count(10000), UsageError);
  EXPECT_THROW(resolve_thread_count(-1), UsageError);
  EXPECT_EQ(resolve_thread_count(kMaxThreads), kMaxThreads);
  EXPECT_GE(resolve_thread_count(0), 1);
  const Mesh m = test::icosphere(1);
  EXPECT_THROW(AcapExtractor(m.V, m.F).features({m.V}, 10000), UsageError);
  const auto r = test::run_cli("features x --output z.npy --threads 10000");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("threads"), std::string::npos) << r.err;
}

// --- Silent damage: values that do not parse, degenerate faces and shapes, missing set members.

TEST(HostileMesh, UnreadableValuesAreNamedNotReadAsZeroOrGarbage) {
  test::TempDir tmp;
  write_bytes(tmp / "nan.stl",
              "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex nan 0 0\nvertex 0 1 0\nendloop\n"
              "endfacet\nendsolid x\n");
  expect_read_error(tmp / "nan.stl", "non-finite");
  write_bytes(tmp / "inf.stl",
              "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 inf 0\nendloop\n"
              "endfacet\nendsolid x\n");
  expect_read_error(tmp / "inf.stl", "non-finite");
  // "face 1 refers to vertex 1713384565 of 3" before: the NaN left the reader's stream failed.
  write_bytes(tmp / "nan.off", "OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n");
  expect_read_error(tmp / "nan.off", "line 4: vertex 2 has a non-finite");
  write_bytes(tmp / "nan.ply",
              "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
              "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n");
  expect_read_error(tmp / "nan.ply", "non-finite");
  // "4 vertex lines but 3 could be read" before: OpenMesh reads floats and dropped the vertex.
  write_bytes(tmp / "range.obj", "v 0 0 0\nv 1 0 0\nv 0 1e39 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\n");
  expect_read_error(tmp / "range.obj", "line 3: vertex 3: '1e39' is out of float range");
  write_bytes(tmp / "nan.obj", "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n");
  expect_read_error(tmp / "nan.obj", "line 2: vertex 2: 'nan' is non-finite");
  write_bytes(tmp / "index.off", "OFF\n3 1 0\n" + kTriangleVertices + "3 0 1 7\n");
  expect_read_error(tmp / "index.off", "refers to vertex '7'");
  // OpenMesh's OFF reader skips no comments: after "OFF 0#2" it read a face of 2^31 corners and
  // allocated without limit (found by fuzz_mesh_off). A comment is refused, naming its line.
  write_bytes(tmp / "comment.off", "OFF 0#2 \n0 100 00 -100 0 8");
  expect_read_error(tmp / "comment.off", "line 1: a comment");
  write_bytes(tmp / "comment2.off", "OFF\n# a comment line\n3 1 0\n" + kTriangleVertices + "3 0 1 2\n");
  expect_read_error(tmp / "comment2.off", "line 2: a comment");
  // Counts on the keyword's line, or junk after a vertex's coordinates, made OpenMesh read other
  // counts than the checks (fuzz_mesh_off again): both refused.
  write_bytes(tmp / "counts.off", "OFF 0 0 x\n3 1  53\n3 3 7 junk\n3 1 53\n3 3 7\n-30 13\n");
  expect_read_error(tmp / "counts.off", "the counts go on the next line");
  write_bytes(tmp / "junk.off", "OFF\n3 1 0\n0 0 0 junk\n1 0 0\n0 1 0\n3 0 1 2\n");
  expect_read_error(tmp / "junk.off", "line 3: vertex 1 has values other than its three coordinates");
  write_bytes(tmp / "keyword.off", "OFFFnOCOCOFF\n3 1 0\n" + kTriangleVertices + "3 0 1 2\n");
  expect_read_error(tmp / "keyword.off", "the OFF keyword 'OFFFnOCOCOFF' is not one of");
  write_bytes(tmp / "nul.off", std::string("COFF\n0 1\n\n0 33353333333") + '\0' + "\n");
  expect_read_error(tmp / "nul.off", "a control byte (code 0)");
  write_bytes(tmp / "corners.off", "OFF\n3 1 0\n" + kTriangleVertices + "2 0 1\n");
  expect_read_error(tmp / "corners.off", "line 6: face 1 has fewer than 3 corners");
  write_bytes(tmp / "split.off", "COFF\n8\n1\n3 3 5\n");
  expect_read_error(tmp / "split.off", "line 2: the counts line should hold three whole numbers");
  write_bytes(tmp / "binary.off", std::string("OFF BINARY\n") + std::string(12, '\0') + std::string(40, '\x7f'));
  expect_read_error(tmp / "binary.off", "binary OFF is not read");
  write_bytes(tmp / "colour.off", "COFF\n3 1 0\n0 0 0 1 0 0 1\n1 0 0 1 0 0 1\n0 1 0 1 0 0 1\n3 0 1 2 x\n");
  expect_read_error(tmp / "colour.off", "line 6: face 1 has values that are not numbers");
}

TEST(HostileMesh, FacesUsingOneVertexTwiceAreErrors) {
  test::TempDir tmp;
  write_bytes(tmp / "repeat.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 1 1 2\n");
  expect_read_error(tmp / "repeat.obj", "degenerate face");
  write_bytes(tmp / "repeat.off", "OFF\n3 2 0\n" + kTriangleVertices + "3 0 1 2\n3 2 2 1\n");
  expect_read_error(tmp / "repeat.off", "degenerate face");
  write_bytes(tmp / "repeat.ply",
              "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
              "element face 1\nproperty list uchar int vertex_indices\nend_header\n" +
                  kTriangleVertices + "3 0 0 1\n");
  expect_read_error(tmp / "repeat.ply", "degenerate face");
}

TEST(HostileShapeSet, DanglingLinksAndFoldersNamedLikeMeshesAreErrors) {
  test::TempDir tmp;
  fs::create_directories(tmp / "set");
  const Mesh m = test::icosphere(0);
  test::write_fixture(tmp / "set" / "0.obj", m);
  test::write_fixture(tmp / "set" / "1.obj", m);
  fs::create_symlink(tmp / "nowhere.obj", tmp / "set" / "2.obj");
  std::string e = error_of([&] { load_shape_set(tmp / "set"); });
  EXPECT_NE(e.find("2.obj"), std::string::npos) << e;
  EXPECT_NE(e.find("missing"), std::string::npos) << e;
  fs::remove(tmp / "set" / "2.obj");
  fs::create_directories(tmp / "set" / "3.obj");
  e = error_of([&] { load_shape_set(tmp / "set"); });
  EXPECT_NE(e.find("3.obj"), std::string::npos) << e;
  fs::remove(tmp / "set" / "3.obj");
  EXPECT_EQ(load_shape_set(tmp / "set").size(), 2);
}

// An exporter may list the same triangles in another order, each from another corner: the same
// surface over the same vertices, refused before as "needs the same faces". A flipped triangle is
// another surface and still refused, naming it.
TEST(HostileShapeSet, TheSameTrianglesInAnotherOrderAreOneConnectivity) {
  test::TempDir tmp;
  fs::create_directories(tmp / "set");
  const Mesh m = test::icosphere(1);
  Mesh reordered = m;
  reordered.V.col(0) *= 1.2;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const Eigen::Index g = m.F.rows() - 1 - f;
    reordered.F.row(f) << m.F(g, 1), m.F(g, 2), m.F(g, 0);
  }
  test::write_fixture(tmp / "set" / "0.obj", m);
  test::write_fixture(tmp / "set" / "1.obj", reordered);
  const ShapeSet set = load_shape_set(tmp / "set");
  EXPECT_EQ(set.size(), 2);
  EXPECT_TRUE(set.F == m.F);
  EXPECT_TRUE(same_triangles(reordered.F, m.F));
  Mesh flipped = reordered;
  std::swap(flipped.F(4, 1), flipped.F(4, 2));
  EXPECT_FALSE(same_triangles(flipped.F, m.F));
  test::write_fixture(tmp / "set" / "1.obj", flipped);
  const std::string e = error_of([&] { load_shape_set(tmp / "set"); });
  EXPECT_NE(e.find("1.obj: triangle 1 is"), std::string::npos) << e;
  EXPECT_NE(e.find("needs the same faces (in any order)"), std::string::npos) << e;
}

TEST(HostileAcap, DegenerateRestShapesAreRefusedWithAClearMessage) {
  const Mesh m = test::icosphere(1);
  MatrixX3d coincident = MatrixX3d::Ones(m.V.rows(), 3);
  std::string e = error_of([&] { AcapExtractor(coincident, m.F); });
  EXPECT_NE(e.find("all its vertices coincide"), std::string::npos) << e;
  MatrixX3d line = m.V;
  line.col(1).setZero();
  line.col(2) = 2 * line.col(0);
  e = error_of([&] { AcapReconstructor(line, m.F); });
  EXPECT_NE(e.find("every face has zero area"), std::string::npos) << e;
  // Through the CLI, naming the file (roundtrip printed mean_error null before).
  test::TempDir tmp;
  fs::create_directories(tmp / "set");
  test::write_fixture(tmp / "set" / "0.obj", Mesh{coincident, m.F});
  test::write_fixture(tmp / "set" / "1.obj", m);
  const auto r = test::run_cli("roundtrip '" + (tmp / "set").string() + "' --json");
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.err.find("0.obj"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("degenerate"), std::string::npos) << r.err;
}

// A part that cannot be tied to the others (issue 22): a vertex of no face, a part of zero area.
// Training refuses the set in one line naming the rest file, and writes nothing.
TEST(HostileParts, PartsThatCannotBeTiedAreRefusedNamingTheFile) {
  const Mesh m = test::icosphere(1);
  const int n = static_cast<int>(m.V.rows());
  Mesh loose = m;
  loose.V.conservativeResize(n + 1, 3);
  loose.V.row(n) << 3, 0, 0;
  Mesh flat = m;
  flat.V.conservativeResize(n + 3, 3);
  flat.V.bottomRows(3) << 3, 0, 0, 4, 0, 0, 5, 0, 0;
  flat.F.conservativeResize(flat.F.rows() + 1, 3);
  flat.F.bottomRows(1) << n, n + 1, n + 2;
  for (const auto& [mesh, what] : {std::pair{loose, std::string("belongs to no face")}, std::pair{flat, std::string("is degenerate")}}) {
    test::TempDir tmp;
    for (const char* set : {"source", "target"}) {
      fs::create_directories(tmp / set);
      for (int k = 0; k < 3; ++k) {
        Mesh shape = mesh;
        shape.V.topRows(n) *= 1.0 + 0.1 * k;
        test::write_fixture(tmp / set / (std::to_string(k) + ".obj"), shape);
      }
    }
    const auto r = test::run_cli("train --preset tiny --source '" + (tmp / "source").string() + "' --target '" +
                                 (tmp / "target").string() + "' --model '" + (tmp / "model").string() + "'");
    EXPECT_EQ(r.exit_code, 1) << r.out;
    EXPECT_NE(r.err.find((tmp / "source" / "0.obj").string()), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(what), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(tmp / "model"));
  }
}

// A set whose files disagree in their part structure (issue 22): 1.obj joins the separate piece of
// 0.obj and 2.obj to the body with the same vertex and face counts. Every command that reads the set
// refuses it in one line naming the file and both part counts; training writes nothing. A rest part
// collapsed to one point is degenerate, like one flattened to a line.
TEST(HostileParts, FilesThatDisagreeInTheirPartsAndCollapsedPartsAreRefused) {
  const Mesh m = test::icosphere(1);
  const int n = static_cast<int>(m.V.rows());
  Mesh two = m;
  two.V.conservativeResize(n + 4, 3);
  two.V.bottomRows(4) << 1.01, 0, 0, 1.3, 0, 0, 1.1, 0.3, 0, 1.1, 0, 0.3;
  two.F.conservativeResize(m.F.rows() + 4, 3);
  two.F.bottomRows(4) << n, n + 2, n + 1, n, n + 1, n + 3, n, n + 3, n + 2, n + 1, n + 2, n + 3;
  Mesh joined = two;
  joined.F(m.F.rows(), 0) = 0;  // one face of the piece now uses a vertex of the body: one part
  test::TempDir tmp;
  for (const char* set : {"source", "target"}) {
    fs::create_directories(tmp / set);
    for (int k = 0; k < 3; ++k) test::write_fixture(tmp / set / (std::to_string(k) + ".obj"), k == 1 && set[0] == 's' ? joined : two);
  }
  const auto train = test::run_cli("train --preset tiny --source '" + (tmp / "source").string() + "' --target '" +
                                   (tmp / "target").string() + "' --model '" + (tmp / "model").string() + "'");
  EXPECT_EQ(train.exit_code, 1) << train.out;
  EXPECT_NE(train.err.find((tmp / "source" / "1.obj").string() + " is made of 1 part"), std::string::npos) << train.err;
  EXPECT_NE(train.err.find("0.obj of 2"), std::string::npos) << train.err;
  EXPECT_EQ(std::count(train.err.begin(), train.err.end(), '\n'), 1) << train.err;
  EXPECT_FALSE(fs::exists(tmp / "model"));
  const auto info = test::run_cli("info '" + (tmp / "source").string() + "'");
  EXPECT_EQ(info.exit_code, 1) << info.out;
  EXPECT_NE(info.err.find("1.obj is made of 1 part"), std::string::npos) << info.err;
  // The piece collapsed to one point in the rest: degenerate, training refuses it and writes nothing.
  Mesh point = two;
  point.V.bottomRows(4).rowwise() = Eigen::RowVector3d(1.1, 0, 0);
  test::write_fixture(tmp / "source" / "0.obj", point);
  test::write_fixture(tmp / "source" / "1.obj", two);
  const auto collapsed = test::run_cli("train --preset tiny --source '" + (tmp / "source").string() + "' --target '" +
                                       (tmp / "target").string() + "' --model '" + (tmp / "model").string() + "'");
  EXPECT_EQ(collapsed.exit_code, 1) << collapsed.out;
  EXPECT_NE(collapsed.err.find((tmp / "source" / "0.obj").string()), std::string::npos) << collapsed.err;
  EXPECT_NE(collapsed.err.find("part 2 (from vertex " + std::to_string(n) + ", 4 vertices) is degenerate"), std::string::npos)
      << collapsed.err;
  EXPECT_EQ(std::count(collapsed.err.begin(), collapsed.err.end(), '\n'), 1) << collapsed.err;
  EXPECT_FALSE(fs::exists(tmp / "model"));
  const auto warned = test::run_cli("info '" + (tmp / "source").string() + "'");
  EXPECT_EQ(warned.exit_code, 0) << warned.err;
  EXPECT_NE(warned.out.find("warning: 0.obj: part 2"), std::string::npos) << warned.out;
}

// --- Crashes: unchecked indices.

TEST(HostileMeshReport, FaceIndicesOutsideTheVerticesAreErrors) {
  const Mesh m = test::icosphere(0);
  MatrixX3i F = m.F;
  F(3, 1) = static_cast<int>(m.V.rows());
  EXPECT_THROW(mesh_report(m.V, F), Error);
  F(3, 1) = -1;
  EXPECT_THROW(mesh_report(m.V, F), Error);
}

// --- Half-written output.

TEST(HostileOutput, SavingASetRefusesNamesThatAreNotPlainFileNames) {
  test::TempDir tmp;
  const Mesh m = test::icosphere(0);
  for (const std::string name : {"../x", "/abs", "a/b", "..", ".", ""}) {
    const ShapeSet set = make_shape_set({m.V, m.V}, m.F, {"ok", name});
    EXPECT_THROW(save_shape_set(set, tmp / "out"), UsageError) << name;
  }
  EXPECT_FALSE(fs::exists(tmp / "out"));
  EXPECT_FALSE(fs::exists(tmp / "x.obj"));
  EXPECT_THROW(save_shape_set(make_shape_set({m.V, m.V}, m.F, {"a", "a.obj"}), tmp / "out"), UsageError);
  save_shape_set(make_shape_set({m.V, m.V}, m.F, {"a", "b.obj"}), tmp / "out");
  EXPECT_TRUE(fs::exists(tmp / "out" / "a.obj"));
  EXPECT_TRUE(fs::exists(tmp / "out" / "b.obj"));
}

TEST(HostileOutput, AFailedWriteLeavesNothingAndSaysWhy) {
  test::TempDir tmp;
  fs::create_directories(tmp / "folder");
  // Writing onto a folder said "Success" before.
  std::string e = error_of([&] { write_file_atomically(tmp / "folder", "x"); });
  EXPECT_NE(e.find("is a folder"), std::string::npos) << e;
  e = error_of([&] { write_file_atomically(tmp / "missing" / "f.txt", "x"); });
  EXPECT_NE(e.find("does not exist"), std::string::npos) << e;
  // A full disk: every temporary removed, the destination as it was.
  write_bytes(tmp / "f.txt", "old");
  {
    test::FileSizeLimit limit(1000);
    e = error_of([&] { write_file_atomically(tmp / "f.txt", std::string(5000, 'x')); });
  }
  EXPECT_NE(e.find("f.txt"), std::string::npos) << e;
  std::ifstream in(tmp / "f.txt");
  std::string kept;
  in >> kept;
  EXPECT_EQ(kept, "old");
  EXPECT_EQ(temporaries_in(tmp.path()), 0);
}

TEST(HostileOutput, StagedFilesAppearTogetherOrNotAtAll) {
  test::TempDir tmp;
  {
    StagedFiles staged;
    write_file_atomically(staged.add(tmp / "names.txt"), "a\nb\n");
    const fs::path array = staged.add(tmp / "a.npy");
    test::FileSizeLimit limit(1000);
    EXPECT_THROW(write_npy(array, std::vector<float>(1000, 0.0f), {1000}), Error);
  }
  EXPECT_FALSE(fs::exists(tmp / "names.txt"));
  EXPECT_FALSE(fs::exists(tmp / "a.npy"));
  EXPECT_EQ(temporaries_in(tmp.path()), 0);
  {
    StagedFiles staged;
    write_file_atomically(staged.add(tmp / "names.txt"), "a\nb\n");
    write_npy(staged.add(tmp / "a.npy"), {1.0f}, {1});
    staged.commit();
  }
  EXPECT_TRUE(fs::exists(tmp / "names.txt"));
  EXPECT_EQ(read_npy(tmp / "a.npy").data.size(), 1u);
}

// A folder that is a file system of its own (a tmpfs, /dev/shm) as the output: a staging folder
// beside it is on another file system, so its files could not be renamed in ("Invalid cross-device
// link"), and a mount point cannot be renamed away ("Device or resource busy", generate).
TEST(HostileOutput, OutputFoldersThatAreMountPointsAreWrittenInto) {
  test::TempDir tmp;
  fs::path mount_point = tmp / "mnt";
  fs::create_directories(mount_point);
  const bool mounted = ::mount("tmpfs", mount_point.c_str(), "tmpfs", 0, "size=16m") == 0;
  struct Unmount {
    bool active;
    fs::path path;
    ~Unmount() {
      if (active) ::umount2(path.c_str(), MNT_DETACH);
    }
  } unmount{mounted, mount_point};
  if (!mounted) {
    // Not root: /dev/shm is a mount point on most Linux systems.
    std::error_code ec;
    if (!fs::is_directory("/dev/shm", ec) || ::access("/dev/shm", W_OK) != 0) GTEST_SKIP() << "no tmpfs to write into";
    mount_point = "/dev/shm";
  }
  const Mesh m = test::icosphere(0);
  const std::string a = "autodt_test_" + std::to_string(::getpid()) + "_a";
  const std::string b = "autodt_test_" + std::to_string(::getpid()) + "_b";
  save_shape_set(make_shape_set({m.V, m.V}, m.F, {a + ".obj", b + ".obj"}), mount_point);
  EXPECT_TRUE(fs::is_regular_file(mount_point / (a + ".obj")));
  EXPECT_TRUE(fs::is_regular_file(mount_point / (b + ".obj")));
  EXPECT_EQ(temporaries_in(mount_point), 0);
  fs::remove(mount_point / (a + ".obj"));
  fs::remove(mount_point / (b + ".obj"));
  if (!mounted) return;  // generate replaces the folder's contents: only on a folder of our own
  synth::PairOptions options;
  options.train = 2;
  options.test = 1;
  options.walk = 0;
  synth::write_pair(synth::make_pair("bars", options), mount_point);
  EXPECT_TRUE(fs::is_regular_file(mount_point / "synthetic.json"));
  options.seed = 2;
  options.train = 3;
  synth::write_pair(synth::make_pair("bars", options), mount_point);
  EXPECT_TRUE(fs::is_regular_file(mount_point / "source_train" / "002.obj"));
  EXPECT_EQ(temporaries_in(mount_point), 0);
}

// A killed process's temporaries ("out.tmp-<pid>-0/" of a transfer killed while writing) were never
// removed; now the next temporary made in the folder removes those whose process is gone.
TEST(HostileOutput, TemporariesOfDeadProcessesAreRemoved) {
  test::TempDir tmp;
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ASSERT_GT(child, 0);
  ::waitpid(child, nullptr, 0);
  const std::string dead = std::to_string(child), live = std::to_string(::getpid());
  fs::create_directories(tmp / (".out.tmp-" + dead + "-0"));
  write_bytes(tmp / (".out.tmp-" + dead + "-0") / "000.obj", "v 0 0 0\n");
  write_bytes(tmp / ("names.txt.tmp-" + dead + "-7"), "x");
  write_bytes(tmp / ("busy.txt.tmp-" + live + "-99999"), "x");  // this process's: still being written
  write_bytes(tmp / ("not.tmp-" + dead), "x");                   // not a temporary's name
  { StagedDirectory staged(tmp / "out"); }
  EXPECT_FALSE(fs::exists(tmp / (".out.tmp-" + dead + "-0")));
  EXPECT_FALSE(fs::exists(tmp / ("names.txt.tmp-" + dead + "-7")));
  EXPECT_TRUE(fs::exists(tmp / ("busy.txt.tmp-" + live + "-99999")));
  EXPECT_TRUE(fs::exists(tmp / ("not.tmp-" + dead)));
}

// SIGTERM while a command writes: the temporaries being written go with the process.
TEST(HostileOutput, TerminationRemovesTheTemporariesBeingWritten) {
  test::TempDir tmp;
  const pid_t child = ::fork();
  if (child == 0) {
    remove_temporaries_on_termination();
    StagedDirectory staged(tmp / "out");
    write_file_atomically(staged.file("a.txt"), "a");
    StagedFiles files;
    write_file_atomically(files.add(tmp / "b.txt"), "b");
    ::raise(SIGTERM);
    ::_exit(3);
  }
  ASSERT_GT(child, 0);
  int status = 0;
  ::waitpid(child, &status, 0);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM) << status;
  EXPECT_TRUE(fs::is_empty(tmp.path())) << fs::directory_iterator(tmp.path())->path();
}

// File names are bytes: one that is not UTF-8 made nlohmann's dump() throw ("invalid UTF-8 byte"),
// after transfer had written its outputs. JSON text escapes such bytes as Python's surrogateescape
// reads them back; the manifest, read back by a strict parser, refuses them before training.
TEST(HostileJson, NamesThatAreNotUtf8AreEscapedOrRefused) {
  EXPECT_TRUE(is_utf8("caf\xc3\xa9.obj"));
  for (const std::string bad : {"caf\xe9.obj", "\xc0\xaf", "\xed\xa0\x80", "\xf4\x90\x80\x80", "\xe2\x82"})
    EXPECT_FALSE(is_utf8(bad)) << printable_name(bad);
  EXPECT_EQ(printable_name("caf\xe9.obj"), "caf\\xE9.obj");
  const nlohmann::json j = {{"files", {"caf\xe9.obj", "a\"b\xc3\xa9"}}, {"n", 2}, {"empty", nlohmann::json::array()}};
  EXPECT_EQ(json_text(j), R"({"empty":[],"files":["caf\udce9.obj","a\"b)" "\xc3\xa9" R"("],"n":2})");
  const nlohmann::json valid = {{"a", {1, 2}}, {"b", {{"c", "d"}}}, {"e", nlohmann::json::object()}};
  EXPECT_EQ(json_text(valid), valid.dump());
  EXPECT_EQ(json_text(valid, 2), valid.dump(2));

  test::TempDir tmp;
  fs::create_directories(tmp / "set");
  const Mesh m = test::icosphere(1);
  Mesh bent = m;
  bent.V.col(0) *= 1.2;
  test::write_fixture(tmp / "set" / "caf\xe9.obj", m);
  test::write_fixture(tmp / "set" / "1.obj", bent);
  const std::string set = "'" + (tmp / "set").string() + "'";
  const auto r = test::run_cli("train --source " + set + " --target " + set + " --preset tiny --model '" +
                               (tmp / "model").string() + "'");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("caf\\xE9.obj is not UTF-8"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(tmp / "model"));
}

TEST(HostileLfd, OversizedDescriptorFilesAreNotReadWhole) {
  test::TempDir tmp;
  write_bytes(tmp / "big.lfd", "AUTODTLF" + std::string(1 << 20, '\x01'));
  const std::string e = error_of([&] { read_lfd_descriptor(tmp / "big.lfd"); });
  EXPECT_NE(e.find("big.lfd"), std::string::npos) << e;
}

// --- The README's promise for every command that writes: a failed write (a full disk) is exit 1,
// one line naming the output, and nothing of it left behind.

TEST(HostileCli, EveryWritingCommandFailsCleanlyOnAFullDisk) {
  test::TempDir tmp;
  fs::create_directories(tmp / "set");
  // Four shapes with long names, so that every output (the LFD matrix's CSV included) is larger than
  // the limit of one 512-byte block.
  const std::string name = "shape_with_a_long_file_name_so_that_the_csv_outgrows_the_limit_";
  Mesh m = test::icosphere(2);
  for (int k = 0; k < 4; ++k) {
    Mesh shape = m;
    shape.V.col(0) *= 1.0 + 0.05 * k;
    test::write_fixture(tmp / "set" / (name + std::to_string(k) + ".obj"), shape);
  }
  const std::string set = "'" + (tmp / "set").string() + "'";
  const std::string mesh = "'" + (tmp / "set" / (name + "0.obj")).string() + "'";
  ASSERT_EQ(test::run_cli("features " + set + " --output '" + (tmp / "f.npy").string() + "' --quiet").exit_code, 0);
  fs::create_directories(tmp / "out");
  const std::string out = (tmp / "out").string();
  struct Case {
    std::string arguments;
    std::string output;  // what must not exist afterwards
  };
  const std::vector<Case> cases = {
      {"features " + set + " --output '" + out + "/a.npy' --names '" + out + "/names.txt' --quiet", out + "/a.npy"},
      {"reconstruct --rest " + mesh + " --features '" + (tmp / "f.npy").string() + "' --output '" + out + "/rec'",
       out + "/rec"},
      {"lfd-descriptor " + mesh + " --output '" + out + "/d.lfd'", out + "/d.lfd"},
      {"lfd-matrix " + set + " " + set + " --output '" + out + "/m.csv'", out + "/m.csv"},
      {"lfd-views " + mesh + " --output '" + out + "/views'", out + "/views"},
      {"render " + set + " --output '" + out + "/sheet.png'", out + "/sheet.png"},
      {"generate bars --train 3 --test 2 --output '" + out + "/pair'", out + "/pair"},
      {"baseline rest-pose --target " + set + " --input " + set + " --output '" + out + "/base'", out + "/base"},
  };
  for (const auto& c : cases) {
    const auto r = test::run_cli(c.arguments, 1);
    EXPECT_EQ(r.exit_code, 1) << c.arguments << "\n" << r.err;
    EXPECT_NE(r.err.find(out), std::string::npos) << "the error does not name the output: " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(c.output)) << c.arguments;
    EXPECT_TRUE(fs::is_empty(tmp / "out")) << c.arguments << " left " << fs::directory_iterator(tmp / "out")->path();
    if (!fs::is_empty(tmp / "out")) {
      fs::remove_all(tmp / "out");
      fs::create_directories(tmp / "out");
    }
  }
  EXPECT_FALSE(fs::exists(tmp / "out" / "names.txt"));
  // An output that is a folder was reported as "cannot write fo2: Success".
  const auto r = test::run_cli("features " + set + " --output '" + out + "' --quiet");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("is a folder"), std::string::npos) << r.err;
}

// --- Memory limits (ulimit -v): out of memory is one line, never an abort or a hang. Before, at
// 1.0 GB `autodt --help` aborted (an uncaught std::bad_alloc in libtorch's start-up) and at 0.9 GB it
// spun forever in OpenBLAS's allocation of its start-up buffers, before main.
TEST(HostileMemory, UnderAnAddressSpaceLimitEveryRunEndsOrSaysOutOfMemory) {
  test::TempDir tmp;
  fs::create_directories(tmp / "set");
  const Mesh m = test::icosphere(2);
  Mesh bent = m;
  bent.V.col(0) *= 1.2;
  test::write_fixture(tmp / "set" / "0.obj", m);
  test::write_fixture(tmp / "set" / "1.obj", bent);
  const std::string features = "features '" + (tmp / "set").string() + "' --output '" + (tmp / "f.npy").string() + "'";
  int started = 0, refused = 0;
  // From below what any build needs to start to above what these commands need.
  for (const long mb : {300, 700, 900, 1000, 1100, 1300, 1600}) {
    for (const std::string& arguments : {std::string("--help"), features}) {
      const auto r = test::run_cli(arguments, -1, mb * 1024);
      const std::string what = arguments.substr(0, arguments.find(' ')) + " at " + std::to_string(mb) + " MB";
      // The loader's own refusal (a library that cannot be mapped at all, exit 127) comes before
      // any of autodt runs.
      if (r.exit_code == 127 && r.err.find("error while loading shared libraries") != std::string::npos) continue;
      ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 1) << what << ": exit " << r.exit_code << " (124: a hang)\n" << r.err;
      if (r.exit_code == 0) {
        ++started;
        continue;
      }
      ++refused;
      EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << what << ": " << r.err;
      EXPECT_NE(r.err.find("out of memory while "), std::string::npos) << what << ": " << r.err;
      EXPECT_NE(r.err.find(" MB"), std::string::npos) << what << ": " << r.err;
    }
  }
  EXPECT_GT(started, 0);
  EXPECT_GT(refused, 0);
}

// --- The training configuration's ranges (autodt/vcgan/config.h) from the CLI: a value out of range
// gave a 30-line torch trace or was accepted before; now a usage error naming the key, before any
// set is read.
TEST(HostileConfig, OutOfRangeOverridesAreUsageErrorsNamingTheKey) {
  for (const std::string kv : {"latent=0", "latent=-4", "latent=2.5", "gan.batch=0", "vae.batch=0",
                               "vae.iterations=-5", "simnet.validation=1.5", "match.direct=2", "match.direct=0.5"}) {
    const auto r = test::run_cli("train --source /no/such/set --target /no/such/set --model /no/model --set " + kv);
    EXPECT_EQ(r.exit_code, 2) << kv << ": " << r.err;
    EXPECT_NE(r.err.find(kv.substr(0, kv.find('='))), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}
