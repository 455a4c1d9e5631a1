// Proxies (autodt/proxy/proxy.h): simplification, the map onto the proxy, carrying shapes both ways.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <utility>

#include "acap_fixtures.h"
#include "autodt/acap/acap.h"
#include "autodt/core/error.h"
#include "autodt/io/npy.h"
#include "autodt/proxy/proxy.h"
#include "test_data.h"

namespace fs = std::filesystem;
using namespace autodt;

namespace {

double diagonal(const MatrixX3d& V) { return (V.colwise().maxCoeff() - V.colwise().minCoeff()).norm(); }

// A closed bar along x with fine radial ripples (detail a smooth proxy cannot represent), 10,242 vertices.
Mesh rippled_bar() {
  Mesh m = test::capped_bar(64, 160, 4.0, 0.3);
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    const double x = m.V(i, 0), angle = std::atan2(m.V(i, 2), m.V(i, 1));
    const double r = std::hypot(m.V(i, 1), m.V(i, 2));
    const double scale = 1.0 + 0.04 * std::sin(40.0 * x) * std::cos(8.0 * angle);
    m.V(i, 1) = r * scale * std::cos(angle);
    m.V(i, 2) = r * scale * std::sin(angle);
  }
  return m;
}

// Bends the bar about the z axis along a circle of radius `radius` (x becomes arc length).
MatrixX3d bend(const MatrixX3d& V, double radius) {
  MatrixX3d out = V;
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    const double phi = V(i, 0) / radius, r = radius - V(i, 1);
    out(i, 0) = r * std::sin(phi);
    out(i, 1) = radius - r * std::cos(phi);
  }
  return out;
}

// Carries a full shape to the proxy and back: proxy positions, the proxy's ACAP features, full reconstruction.
MatrixX3d round_trip(const Proxy& proxy, const Mesh& full_rest, const MatrixX3d& full_shape) {
  const AcapExtractor proxy_extractor(proxy_shape(proxy, full_rest.V), proxy.F);
  const AcapReconstructor full(full_rest.V, full_rest.F);
  const Eigen::RowVector3d c = full_shape.colwise().mean();
  return reconstruct_full(proxy, full, proxy_extractor.features(proxy_shape(proxy, full_shape)), &c);
}

}  // namespace

TEST(Proxy, MeshAtOrBelowTheSizeIsItsOwnProxy) {
  const Mesh bar = test::capped_bar(8, 10, 1.0, 0.2);
  for (const int size : {0, static_cast<int>(bar.V.rows()), 6000}) {
    const Proxy p = make_proxy(bar.V, bar.F, {size});
    ASSERT_TRUE(p.is_identity());
    EXPECT_EQ(p.F, bar.F);
    EXPECT_EQ(proxy_shape(p, bar.V), bar.V);
    for (int v = 0; v < p.full_vertices; ++v) {
      EXPECT_EQ(p.corners.row(v), Eigen::RowVector3i::Constant(v));
      EXPECT_EQ(p.weights.row(v), Eigen::RowVector3d(1, 0, 0));
    }
    AcapFeatures f = identity_features(p.vertex_count());
    f(3, 0) = 0.25;
    EXPECT_EQ(full_features(p, f), f);
  }
}

TEST(Proxy, ClosedManifoldStaysClosedAtTheRequestedSize) {
  const Mesh bar = rippled_bar();
  const Proxy p = make_proxy(bar.V, bar.F, {1000});
  EXPECT_GE(p.vertex_count(), 1000);
  EXPECT_LE(p.vertex_count(), 1010);
  // Every edge in exactly two triangles, once in each direction (closed, manifold, consistently
  // oriented), and the Euler characteristic of a sphere.
  std::map<std::pair<int, int>, int> directed;
  for (Eigen::Index f = 0; f < p.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) ++directed[{p.F(f, k), p.F(f, (k + 1) % 3)}];
  for (const auto& [edge, count] : directed) {
    ASSERT_EQ(count, 1) << "edge " << edge.first << "-" << edge.second;
    ASSERT_EQ(directed.count({edge.second, edge.first}), 1u) << "boundary edge " << edge.first << "-" << edge.second;
  }
  EXPECT_EQ(p.vertex_count() - static_cast<int>(directed.size()) / 2 + static_cast<int>(p.F.rows()), 2);
  // The proxy keeps full vertices in place; each full vertex maps onto a nearby point of the proxy.
  const MatrixX3d proxy_rest = proxy_shape(p, bar.V);
  double worst = 0;
  for (int v = 0; v < p.full_vertices; ++v) {
    EXPECT_GE(p.weights.row(v).minCoeff(), 0.0);
    EXPECT_NEAR(p.weights.row(v).sum(), 1.0, 1e-12);
    Eigen::RowVector3d x = Eigen::RowVector3d::Zero();
    for (int k = 0; k < 3; ++k) x += p.weights(v, k) * proxy_rest.row(p.corners(v, k));
    worst = std::max(worst, (x - bar.V.row(v)).norm());
  }
  EXPECT_LT(worst, 0.01 * diagonal(bar.V));  // measured 0.0046
  for (int k = 0; k < p.vertex_count(); ++k) {
    EXPECT_EQ(p.corners(p.kept[k], 0), k);
    EXPECT_EQ(p.weights(p.kept[k], 0), 1.0);
  }
}

TEST(Proxy, RigidMotionCarriedToTheFullMeshExactly) {
  const Mesh bar = rippled_bar();
  const Proxy p = make_proxy(bar.V, bar.F, {1500});
  const Eigen::Matrix3d R = Eigen::AngleAxisd(2.0, Eigen::Vector3d(1, 2, -0.5).normalized()).toRotationMatrix();
  const MatrixX3d moved = (bar.V * R.transpose()).rowwise() + Eigen::RowVector3d(0.3, -1.0, 2.0);
  const MatrixX3d carried = round_trip(p, bar, moved);
  EXPECT_LT((carried - moved).rowwise().norm().maxCoeff(), 1e-8 * diagonal(bar.V));
  const ShapeSet set = proxy_shape_set(p, make_shape_set({bar.V, moved}, bar.F, {"a.obj", "b.obj"}));
  EXPECT_EQ(set.F, p.F);
  EXPECT_EQ(set.names[1], "b.obj");
  EXPECT_EQ(set.shapes[1], proxy_shape(p, moved));
}

TEST(Proxy, BentShapeCarriedWithItsDetail) {
  const Mesh bar = rippled_bar();
  const Proxy p = make_proxy(bar.V, bar.F, {1500});
  const MatrixX3d bent = bend(bar.V, 4.0 / (0.5 * M_PI));  // a quarter circle
  const MatrixX3d carried = round_trip(p, bar, bent);
  const double diag = diagonal(bar.V);
  const double acap_mean = (carried - bent).rowwise().norm().mean() / diag;
  // Interpolating the proxy's positions instead loses the ripples between proxy vertices.
  const MatrixX3d proxy_bent = proxy_shape(p, bent);
  MatrixX3d interpolated(bent.rows(), 3);
  for (int v = 0; v < p.full_vertices; ++v) {
    interpolated.row(v).setZero();
    for (int k = 0; k < 3; ++k) interpolated.row(v) += p.weights(v, k) * proxy_bent.row(p.corners(v, k));
  }
  const double position_mean = (interpolated - bent).rowwise().norm().mean() / diag;
  // Measured: 7.3e-5 against 5.7e-4 of the bounding-box diagonal.
  EXPECT_LT(acap_mean, 3e-4);
  EXPECT_LT(acap_mean, 0.25 * position_mean);
}

TEST(Proxy, BadInput) {
  const Mesh bar = test::capped_bar(8, 10, 1.0, 0.2);
  EXPECT_THROW(make_proxy(bar.V, bar.F, {-1}), UsageError);
  EXPECT_THROW(make_proxy(bar.V, bar.F, {3}), UsageError);
  MatrixX3i out_of_range = bar.F;
  out_of_range(5, 1) = static_cast<int>(bar.V.rows());
  EXPECT_THROW(make_proxy(bar.V, out_of_range, {20}), Error);
  MatrixX3d nan = bar.V;
  nan(3, 2) = std::nan("");
  EXPECT_THROW(make_proxy(nan, bar.F, {20}), Error);
  // A third triangle on an edge of the bar: not a manifold.
  Mesh fin = bar;
  fin.V.conservativeResize(bar.V.rows() + 1, 3);
  fin.V.row(bar.V.rows()) << 0.5, 1.0, 1.0;
  fin.F.conservativeResize(bar.F.rows() + 1, 3);
  fin.F.row(bar.F.rows()) << bar.F(0, 0), bar.F(0, 1), static_cast<int>(bar.V.rows());
  try {
    make_proxy(fin.V, fin.F, {20});
    ADD_FAILURE() << "no error for a non-manifold mesh";
  } catch (const UsageError&) {
    ADD_FAILURE() << "a usage error for bad data";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not manifold at triangle " + std::to_string(bar.F.rows())), std::string::npos)
        << e.what();
  }
  const Proxy p = make_proxy(bar.V, bar.F, {20});
  EXPECT_THROW(proxy_shape(p, bar.V.topRows(10)), Error);
  const Mesh other = test::capped_bar(4, 3, 1.0, 0.2);
  EXPECT_THROW(proxy_shape_set(p, make_shape_set({other.V, other.V}, other.F)), Error);
  EXPECT_THROW(full_features(p, identity_features(p.vertex_count() + 1)), Error);
}

TEST(Proxy, FilesRoundTripAndRefuseDamage) {
  const Mesh bar = rippled_bar();
  const Proxy p = make_proxy(bar.V, bar.F, {800});
  const fs::path dir = fs::path(testing::TempDir()) / "autodt_proxy_files";
  fs::remove_all(dir);
  fs::create_directories(dir);
  EXPECT_FALSE(has_proxy_files(dir, "target"));
  write_proxy_files(dir, "target", p, bar.V);
  ASSERT_TRUE(has_proxy_files(dir, "target"));
  const Proxy q = read_proxy_files(dir, "target", p.full_vertices);
  EXPECT_EQ(q.kept, p.kept);
  EXPECT_EQ(q.F, p.F);
  EXPECT_EQ(q.corners, p.corners);
  EXPECT_LT((q.weights - p.weights).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_THROW(read_proxy_files(dir, "target", p.full_vertices + 1), Error);
  // A map whose weights no longer sum to one.
  NpyArray map = read_npy(dir / "target_proxy_map.npy");
  map.data[3 + 6 * 17] += 0.5f;
  write_npy(dir / "target_proxy_map.npy", map.data, map.shape);
  try {
    read_proxy_files(dir, "target", p.full_vertices);
    ADD_FAILURE() << "a damaged map was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("target_proxy_map.npy"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(Proxy, ProxyCommand) {
  test::TempDir tmp;
  const std::string pair = (tmp / "bars").string();
  ASSERT_EQ(test::run_cli("generate bars --output '" + pair + "' --train 3 --test 1 --density 4").exit_code, 0);
  const std::string set = pair + "/target_train";
  const auto ok = test::run_cli("proxy '" + set + "' --vertices 800 --threads 1 --json --output '" + (tmp / "p").string() + "'");
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  const auto j = nlohmann::json::parse(ok.out);
  EXPECT_GT(j["vertices"].get<int>(), 2000);
  EXPECT_NEAR(j["proxy_vertices"].get<int>(), 800, 10);
  EXPECT_EQ(j["shapes"], 3);
  // The rest shape comes back exactly; bent ones within a fraction of a percent of the diagonal.
  EXPECT_LT(j["per_shape"][0]["max_error"].get<double>(), 1e-9);
  EXPECT_LT(j["mean_error"].get<double>(), 5e-3);
  EXPECT_TRUE(has_proxy_files(tmp / "p", "set"));
  EXPECT_EQ(test::run_cli("proxy '" + set + "' --vertices 2").exit_code, 2);
}

// Training on proxies and transferring at full resolution, through the CLI (tiny preset).
TEST(Proxy, TrainOnProxiesTransferAtFullResolution) {
  test::TempDir tmp;
  const std::string pair = (tmp / "bars").string(), model = (tmp / "model").string();
  ASSERT_EQ(test::run_cli("generate bars --output '" + pair + "' --train 8 --test 3").exit_code, 0);
  const auto trained = test::run_cli("train --source '" + pair + "/source_train' --target '" + pair + "/target_train' --model '" +
                                     model + "' --preset tiny --seed 3 --threads 1 --set proxy.vertices=400 --json"
                                     // short schedules: this test is about the files and meshes, not quality
                                     " --set vae.iterations=30 --set simnet.iterations=20 --set simnet.iterations2=10"
                                     " --set gan.iterations=10");
  ASSERT_EQ(trained.exit_code, 0) << trained.err;
  EXPECT_NE(trained.out.find("training on a proxy of 400 vertices"), std::string::npos);
  const auto manifest = nlohmann::json::parse(std::ifstream(tmp / "model" / "manifest.json"));
  EXPECT_EQ(manifest["source"]["vertices"], 822);
  EXPECT_EQ(manifest["source"]["proxy_vertices"], 400);
  EXPECT_EQ(manifest["target"]["proxy_vertices"], 400);
  for (const char* role : {"source", "target"}) EXPECT_TRUE(has_proxy_files(tmp / "model", role)) << role;

  const auto moved = test::run_cli("transfer --model '" + model + "' --input '" + pair + "/source_test' --output '" +
                                   (tmp / "out").string() + "' --threads 1");
  ASSERT_EQ(moved.exit_code, 0) << moved.err;
  const ShapeSet out = load_shape_set(tmp / "out");
  const ShapeSet target = load_shape_set(tmp / "bars" / "target_train");
  ASSERT_EQ(out.size(), 3);
  EXPECT_EQ(out.vertex_count(), target.vertex_count());
  EXPECT_EQ(out.F, target.F);

  // Both ways of transferring decode on the proxy and come back at full resolution.
  for (const char* method : {"vcgan", "direct"}) {
    const std::string dir = (tmp / (std::string("out-") + method)).string();
    const auto r = test::run_cli("transfer --model '" + model + "' --input '" + pair + "/source_test' --output '" + dir +
                                 "' --threads 1 --method " + method);
    ASSERT_EQ(r.exit_code, 0) << method << ": " << r.err;
    const ShapeSet o = load_shape_set(dir);
    EXPECT_EQ(o.F, target.F) << method;
  }
  // So do both sides' VAEs through autoencode (it read the full meshes' features into the proxies'
  // networks and crashed).
  for (const auto& [side, set] : {std::pair{"target", "target_train"}, std::pair{"source", "source_test"}}) {
    const std::string dir = (tmp / (std::string("ae-") + side)).string();
    const auto r = test::run_cli("autoencode --model '" + model + "' --side " + side + " --input '" + pair + "/" + set +
                                 "' --output '" + dir + "' --threads 1");
    ASSERT_EQ(r.exit_code, 0) << side << ": " << r.err;
    const ShapeSet given = load_shape_set(tmp / "bars" / set), o = load_shape_set(dir);
    EXPECT_EQ(o.size(), given.size()) << side;
    EXPECT_EQ(o.F, given.F) << side;
  }

  // The proxy files are checksummed (format 4): an edited one is refused, naming it, and --resume
  // writes it again from the set.
  {
    std::fstream f(tmp / "model" / "source_proxy.obj", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(40);
    f.put('7');
  }
  const auto edited = test::run_cli("transfer --model '" + model + "' --input '" + pair + "/source_test' --output '" +
                                    (tmp / "out3").string() + "' --threads 1");
  EXPECT_EQ(edited.exit_code, 1);
  EXPECT_NE(edited.err.find("source_proxy.obj is damaged"), std::string::npos) << edited.err;
  const auto resumed = test::run_cli("train --source '" + pair + "/source_train' --target '" + pair + "/target_train' --model '" +
                                     model + "' --preset tiny --seed 3 --threads 1 --set proxy.vertices=400 --resume --json"
                                     " --set vae.iterations=30 --set simnet.iterations=20 --set simnet.iterations2=10"
                                     " --set gan.iterations=10");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_NE(resumed.out.find("source_proxy.obj is missing or damaged"), std::string::npos) << resumed.out;
  EXPECT_EQ(test::run_cli("transfer --model '" + model + "' --input '" + pair + "/source_test' --output '" +
                          (tmp / "out3").string() + "' --threads 1").exit_code, 0);

  // A model whose map is gone is refused, naming the file.
  fs::remove(tmp / "model" / "target_proxy_map.npy");
  const auto refused = test::run_cli("transfer --model '" + model + "' --input '" + pair + "/source_test' --output '" +
                                     (tmp / "out2").string() + "' --threads 1");
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_NE(refused.err.find("target_proxy_map.npy"), std::string::npos) << refused.err;
  EXPECT_FALSE(fs::exists(tmp / "out2"));
}
