// The ACAP commands: features, reconstruct, roundtrip, each with its bad inputs.
#include <gtest/gtest.h>

#include <fstream>

#include <nlohmann/json.hpp>

#include "autodt/acap/acap.h"
#include "autodt/io/npy.h"
#include "autodt/mesh/shape_set.h"
#include "test_data.h"

namespace fs = std::filesystem;
using autodt::test::run_cli;
using autodt::test::TempDir;

namespace {

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

// Three shapes of an icosphere: rest, stretched, bent.
fs::path write_set(const TempDir& tmp) {
  const auto sphere = autodt::test::icosphere(2);
  const fs::path dir = tmp / "set";
  fs::create_directories(dir);
  autodt::test::write_fixture(dir / "1.obj", sphere);
  autodt::Mesh m = sphere;
  m.V.col(0) *= 1.3;
  autodt::test::write_fixture(dir / "2.obj", m);
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) m.V(i, 2) += 0.3 * m.V(i, 0) * m.V(i, 0);
  autodt::test::write_fixture(dir / "10.obj", m);
  return dir;
}

TEST(AcapCli, FeaturesReconstructRoundTrip) {
  TempDir tmp;
  const fs::path set = write_set(tmp);
  auto r = run_cli("features " + q(set) + " --output " + q(tmp / "f.npy") + " --names " + q(tmp / "names.txt"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto array = autodt::read_npy(tmp / "f.npy");
  ASSERT_EQ(array.shape, (std::vector<std::size_t>{3, 162, 9}));
  EXPECT_NEAR(array.data[3], 1.0f, 1e-6);  // shape 0 is the rest: S00 = 1
  EXPECT_NEAR(array.data[0], 0.0f, 1e-6);

  r = run_cli("reconstruct --rest " + q(set / "1.obj") + " --features " + q(tmp / "f.npy") + " --output " +
              q(tmp / "out") + " --names " + q(tmp / "names.txt"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* name : {"1.obj", "2.obj", "10.obj"}) EXPECT_TRUE(fs::exists(tmp / "out" / name)) << name;
  const auto original = autodt::read_mesh(set / "2.obj");
  const auto rebuilt = autodt::read_mesh(tmp / "out" / "2.obj");
  EXPECT_EQ(rebuilt.F, original.F);
  // (Not exact: the normal edge does not transform like a tangent edge under a non-uniform stretch.)
  EXPECT_LT((rebuilt.V - original.V).cwiseAbs().maxCoeff(), 1e-2);

  r = run_cli("reconstruct --rest " + q(set / "1.obj") + " --features " + q(tmp / "f.npy") + " --output " +
              q(tmp / "numbered") + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(tmp / "numbered" / "0.obj"));
  EXPECT_TRUE(fs::exists(tmp / "numbered" / "2.obj"));

  r = run_cli("roundtrip " + q(set) + " --json --threads 1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key : {"shapes", "vertices", "mean_error", "max_error", "ms_features_per_shape",
                          "ms_reconstruct_per_shape"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["shapes"], 3);
  EXPECT_EQ(j["vertices"], 162);
  EXPECT_LT(j["max_error"].get<double>(), 1e-2);
  EXPECT_EQ(j["rest"], "1.obj");
  r = run_cli("roundtrip " + q(set) + " --json --refine --consistency paper --normal-edge-scale 0.1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_LT(nlohmann::json::parse(r.out)["max_error"].get<double>(), 1e-9);

  // --rest by file name and by index give the same features.
  ASSERT_EQ(run_cli("features " + q(set) + " --output " + q(tmp / "g.npy") + " --rest 2.obj --quiet").exit_code, 0);
  ASSERT_EQ(run_cli("features " + q(set) + " --output " + q(tmp / "h.npy") + " --rest 1 --quiet").exit_code, 0);
  EXPECT_EQ(autodt::read_npy(tmp / "g.npy").data, autodt::read_npy(tmp / "h.npy").data);
  // --rest may also name a mesh outside the set with its connectivity.
  fs::copy_file(set / "2.obj", tmp / "outside.obj");
  ASSERT_EQ(run_cli("features " + q(set) + " --output " + q(tmp / "o.npy") + " --rest " + q(tmp / "outside.obj") +
                    " --quiet").exit_code, 0);
  EXPECT_EQ(autodt::read_npy(tmp / "o.npy").data, autodt::read_npy(tmp / "g.npy").data);
}

TEST(AcapCli, FeaturesBadInput) {
  TempDir tmp;
  const fs::path set = write_set(tmp);
  EXPECT_EQ(run_cli("features --help").exit_code, 0);
  EXPECT_EQ(run_cli("features " + q(set)).exit_code, 2);  // no --output
  auto r = run_cli("features " + q(set) + " --output " + q(tmp / "f.npy") + " --rest 7");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("out of range"), std::string::npos) << r.err;
  r = run_cli("features /nonexistent/set --output " + q(tmp / "f.npy"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("/nonexistent/set"), std::string::npos) << r.err;
  // A shape with another vertex count: the error names the file, nothing is written.
  autodt::test::write_fixture(set / "3.obj", autodt::test::icosphere(1));
  r = run_cli("features " + q(set) + " --output " + q(tmp / "f.npy"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("3.obj"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(tmp / "f.npy"));
  EXPECT_EQ(run_cli("features " + q(set) + " --output x.npy --threads 0").exit_code, 2);
  // An outside rest mesh with another vertex count.
  fs::remove(set / "3.obj");
  autodt::test::write_fixture(tmp / "small.obj", autodt::test::icosphere(1));
  r = run_cli("features " + q(set) + " --output " + q(tmp / "f.npy") + " --rest " + q(tmp / "small.obj"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("small.obj"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(tmp / "f.npy"));
}

TEST(AcapCli, ReconstructBadInput) {
  TempDir tmp;
  const fs::path set = write_set(tmp);
  ASSERT_EQ(run_cli("features " + q(set) + " --output " + q(tmp / "f.npy") + " --quiet").exit_code, 0);
  EXPECT_EQ(run_cli("reconstruct --help").exit_code, 0);
  EXPECT_EQ(run_cli("reconstruct --rest " + q(set / "1.obj") + " --output " + q(tmp / "out")).exit_code, 2);
  // Features of another vertex count than the rest mesh.
  autodt::test::write_fixture(tmp / "small.obj", autodt::test::icosphere(1));
  auto r = run_cli("reconstruct --rest " + q(tmp / "small.obj") + " --features " + q(tmp / "f.npy") + " --output " +
                   q(tmp / "out"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("f.npy"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(tmp / "out"));
  // Not an .npy file; an array of the wrong rank; NaN features.
  std::ofstream(tmp / "junk.npy") << "hello";
  r = run_cli("reconstruct --rest " + q(set / "1.obj") + " --features " + q(tmp / "junk.npy") + " --output " +
              q(tmp / "out"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("junk.npy"), std::string::npos) << r.err;
  autodt::write_npy(tmp / "flat.npy", std::vector<float>(162 * 9), {162, 9});
  EXPECT_EQ(run_cli("reconstruct --rest " + q(set / "1.obj") + " --features " + q(tmp / "flat.npy") + " --output " +
                    q(tmp / "out")).exit_code, 1);
  auto data = autodt::read_npy(tmp / "f.npy");
  data.data[162 * 9 + 40] = std::numeric_limits<float>::quiet_NaN();
  autodt::write_npy(tmp / "nan.npy", data.data, data.shape);
  r = run_cli("reconstruct --rest " + q(set / "1.obj") + " --features " + q(tmp / "nan.npy") + " --output " +
              q(tmp / "out"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("NaN"), std::string::npos) << r.err;
  // A names file with the wrong count; an existing output folder keeps its files on failure.
  std::ofstream(tmp / "names.txt") << "a.obj\nb.obj\n";
  fs::create_directories(tmp / "keep");
  std::ofstream(tmp / "keep" / "mine.txt") << "mine";
  r = run_cli("reconstruct --rest " + q(set / "1.obj") + " --features " + q(tmp / "f.npy") + " --output " +
              q(tmp / "keep") + " --names " + q(tmp / "names.txt"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("names.txt"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(tmp / "keep" / "mine.txt"));
  EXPECT_EQ(std::distance(fs::directory_iterator(tmp / "keep"), fs::directory_iterator()), 1);
  EXPECT_EQ(run_cli("reconstruct --rest /nonexistent.obj --features " + q(tmp / "f.npy") + " --output " +
                    q(tmp / "out")).exit_code, 1);
}

TEST(AcapCli, RoundtripBadInput) {
  TempDir tmp;
  EXPECT_EQ(run_cli("roundtrip --help").exit_code, 0);
  EXPECT_EQ(run_cli("roundtrip").exit_code, 2);
  auto r = run_cli("roundtrip /nonexistent/set --json");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("/nonexistent/set"), std::string::npos) << r.err;
  // A set of one shape has nothing to round-trip against.
  fs::create_directories(tmp / "one");
  autodt::test::write_fixture(tmp / "one" / "0.obj", autodt::test::icosphere(1));
  EXPECT_EQ(run_cli("roundtrip " + q(tmp / "one")).exit_code, 1);
  const fs::path set = write_set(tmp);
  EXPECT_EQ(run_cli("roundtrip " + q(set) + " --rest nothere.obj").exit_code, 2);
  EXPECT_EQ(run_cli("roundtrip " + q(set) + " --bogus").exit_code, 2);
  auto bad = run_cli("roundtrip " + q(set) + " --consistency magic");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--consistency"), std::string::npos) << bad.err;
  EXPECT_EQ(run_cli("roundtrip " + q(set) + " --normal-edge-scale -1").exit_code, 2);
  EXPECT_EQ(run_cli("roundtrip " + q(set) + " --sweeps many").exit_code, 2);
}

}  // namespace
