#include <gtest/gtest.h>

#include <fstream>

#include "autodt/core/error.h"
#include "autodt/io/npy.h"
#include "autodt/mesh/mesh_report.h"
#include "autodt/mesh/shape_set.h"
#include "test_data.h"

namespace fs = std::filesystem;
using namespace autodt;

namespace {

void write_text(const fs::path& p, const std::string& s) { std::ofstream(p) << s; }

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(NaturalSort, NumbersCompareByValue) {
  EXPECT_TRUE(natural_less("2.obj", "10.obj"));
  EXPECT_FALSE(natural_less("10.obj", "2.obj"));
  EXPECT_TRUE(natural_less("a9b", "a10a"));
  EXPECT_TRUE(natural_less("frame_1.obj", "frame_1a.obj"));
  EXPECT_FALSE(natural_less("x.obj", "x.obj"));
}

TEST(MeshIO, ObjRoundTripKeepsVertexOrderAndFloat32Values) {
  test::TempDir tmp;
  Mesh m = test::icosphere(1);
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) m.V.row(i) = m.V.row(i).cast<float>().cast<double>();
  write_obj(tmp / "a.obj", m.V, m.F);
  Mesh r = read_mesh(tmp / "a.obj");
  ASSERT_EQ(r.V.rows(), m.V.rows());
  ASSERT_EQ(r.F, m.F);
  // Written with 9 significant digits, every float32 coordinate reads back as the same float32.
  EXPECT_EQ(r.V.cast<float>(), m.V.cast<float>());
}

TEST(MeshIO, QuadsAreFanTriangulatedAndUnusedVerticesKept) {
  test::TempDir tmp;
  // Vertex 4 is unreferenced and a halfedge mesh would drop or reorder nothing here, but an edge
  // shared by three faces (non-manifold) would make OpenMesh's own mesh duplicate vertices.
  write_text(tmp / "q.obj",
             "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 5 5 5\nv 0.5 0.5 1\nv 0.5 0.5 -1\n"
             "f 1 2 3 4\nf 1 2 6\nf 1 2 7\n");
  Mesh r = read_mesh(tmp / "q.obj");
  ASSERT_EQ(r.V.rows(), 7);
  ASSERT_EQ(r.F.rows(), 4);
  EXPECT_EQ(r.F.row(0), Eigen::RowVector3i(0, 1, 2));
  EXPECT_EQ(r.F.row(1), Eigen::RowVector3i(0, 2, 3));
  EXPECT_DOUBLE_EQ(r.V(4, 0), 5.0);
  MeshReport rep = mesh_report(r.V, r.F);
  EXPECT_EQ(rep.nonmanifold_edges, 1);
  EXPECT_EQ(rep.unreferenced_vertices, 1);
  EXPECT_EQ(rep.components, 1);
}

TEST(MeshIO, ReadsOffAndPly) {
  test::TempDir tmp;
  write_text(tmp / "t.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n");
  write_text(tmp / "t.ply",
             "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
             "element face 2\nproperty list uchar int vertex_indices\nend_header\n"
             "0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n");
  for (const char* name : {"t.off", "t.ply"}) {
    Mesh r = read_mesh(tmp / name);
    EXPECT_EQ(r.V.rows(), 4) << name;
    EXPECT_EQ(r.F.rows(), 2) << name;
    EXPECT_DOUBLE_EQ(r.V(2, 1), 1.0) << name;
  }
}

TEST(MeshIO, BadFilesGiveErrorsNamingTheFile) {
  test::TempDir tmp;
  write_text(tmp / "empty.obj", "");
  write_text(tmp / "nofaces.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  write_text(tmp / "nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
  EXPECT_NE(error_of([&] { read_mesh(tmp / "missing.obj"); }).find("missing.obj: no such file"), std::string::npos);
  EXPECT_NE(error_of([&] { read_mesh(tmp / "empty.obj"); }).find("empty.obj: the file is empty"), std::string::npos);
  EXPECT_NE(error_of([&] { read_mesh(tmp / "nofaces.obj"); }).find("no faces"), std::string::npos);
  const std::string nan_error = error_of([&] { read_mesh(tmp / "nan.obj"); });
  EXPECT_NE(nan_error.find("nan.obj"), std::string::npos) << nan_error;
  EXPECT_NE(nan_error.find("non-finite"), std::string::npos) << nan_error;
}

TEST(ShapeSet, FolderInNaturalOrderAndConnectivityChecks) {
  test::TempDir tmp;
  fs::create_directories(tmp / "set");
  Mesh m = test::icosphere(1);
  for (int i : {10, 2, 1}) {
    Mesh s = m;
    s.V *= i;
    test::write_fixture(tmp / "set" / (std::to_string(i) + ".obj"), s);
  }
  ShapeSet set = load_shape_set(tmp / "set");
  ASSERT_EQ(set.size(), 3);
  EXPECT_EQ(set.names[0], "1.obj");
  EXPECT_EQ(set.names[1], "2.obj");
  EXPECT_EQ(set.names[2], "10.obj");
  EXPECT_EQ(resolve_rest_index(set, "2.obj"), 1);
  EXPECT_EQ(resolve_rest_index(set, "2"), 2);
  EXPECT_THROW(resolve_rest_index(set, "7"), UsageError);

  Mesh other = test::icosphere(2);
  test::write_fixture(tmp / "set" / "11.obj", other);
  const std::string count_error = error_of([&] { load_shape_set(tmp / "set"); });
  EXPECT_NE(count_error.find("11.obj has 162 vertices but"), std::string::npos) << count_error;

  Mesh swapped = m;
  swapped.F.row(5) = swapped.F.row(5).reverse().eval();
  test::write_fixture(tmp / "set" / "11.obj", swapped);
  const std::string face_error = error_of([&] { load_shape_set(tmp / "set"); });
  EXPECT_NE(face_error.find("11.obj: triangle 6"), std::string::npos) << face_error;
}

// Reading a set reports the files read from 0.2 s on and obeys a cancel (issue 25: two sets of 2000
// small shapes took 17 s before a training's first word); a set read at once says nothing, so an
// error in it stays one line.
TEST(ShapeSet, ReadingReportsProgressAndObeysCancel) {
  test::TempDir tmp;
  fs::create_directories(tmp / "set");
  int files = 0;
  const auto add = [&](int count) {
    for (int k = 0; k < count; ++k, ++files)
      test::write_fixture(tmp / "set" / (std::to_string(files) + ".obj"), test::icosphere(4));
  };
  std::vector<ProgressEvent> events;
  const auto record = [&](const ProgressEvent& e) { events.push_back(e); };
  add(2);
  EXPECT_EQ(load_shape_set(tmp / "set", {}, record).size(), 2);
  EXPECT_TRUE(events.empty());
  // Files of 2,562 vertices until the reading takes over 0.2 s (a few dozen here).
  while (events.empty() && files < 1000) {
    add(files);
    load_shape_set(tmp / "set", {}, record);
  }
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.front().stage, "reading");
  EXPECT_GE(events.front().elapsed_s, 0.2);
  EXPECT_EQ(events.back().iteration, files);
  EXPECT_EQ(events.back().total, files);
  CancelToken cancelled;
  cancelled.cancel();
  EXPECT_THROW(load_shape_set(tmp / "set", {}, {}, &cancelled), Cancelled);
}

TEST(ShapeSet, OneShapeAndEmptyFolderAreErrors) {
  test::TempDir tmp;
  fs::create_directories(tmp / "one");
  fs::create_directories(tmp / "none");
  test::write_fixture(tmp / "one" / "a.obj", test::icosphere(0));
  EXPECT_NE(error_of([&] { load_shape_set(tmp / "one"); }).find("has 1 shape;"), std::string::npos);
  EXPECT_NO_THROW(load_shape_set(tmp / "one", ShapeSetOptions{1}));
  EXPECT_NE(error_of([&] { load_shape_set(tmp / "none"); }).find("has no mesh files"), std::string::npos);
}

TEST(MeshReport, CountsComponentsAndBoundaries) {
  Mesh a = test::icosphere(0);
  Mesh two;
  two.V.resize(a.V.rows() * 2, 3);
  two.V << a.V, (a.V.array() + 3.0).matrix();
  two.F.resize(a.F.rows() * 2 - 1, 3);
  two.F << a.F, (a.F.bottomRows(a.F.rows() - 1).array() + static_cast<int>(a.V.rows())).matrix();
  MeshReport r = mesh_report(two.V, two.F);
  EXPECT_EQ(r.components, 2);
  EXPECT_EQ(r.boundary_edges, 3);
  EXPECT_EQ(r.nonmanifold_edges, 0);
  EXPECT_NEAR(r.bbox_diagonal(), (two.V.colwise().maxCoeff() - two.V.colwise().minCoeff()).norm(), 1e-12);
}

TEST(Npy, RoundTripAndHeaderIsNumpyCompatible) {
  test::TempDir tmp;
  std::vector<float> data(2 * 3 * 9);
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<float>(i) * 0.5f;
  write_npy(tmp / "f.npy", data, {2, 3, 9});
  NpyArray r = read_npy(tmp / "f.npy");
  EXPECT_EQ(r.shape, (std::vector<std::size_t>{2, 3, 9}));
  EXPECT_EQ(r.data, data);
  std::ifstream in(tmp / "f.npy", std::ios::binary);
  std::string head(128, '\0');
  in.read(head.data(), 128);
  EXPECT_NE(head.find("'shape': (2,3,9)"), std::string::npos);
  EXPECT_EQ(fs::file_size(tmp / "f.npy") % 1, 0u);
  EXPECT_EQ((fs::file_size(tmp / "f.npy") - data.size() * 4) % 64, 0u);
  EXPECT_THROW(read_npy(tmp / "missing.npy"), Error);
}
