#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "test_data.h"

namespace fs = std::filesystem;
using autodt::test::run_cli;

TEST(Cli, OverviewAndUnknownCommand) {
  auto help = run_cli("--help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("info"), std::string::npos);
  auto unknown = run_cli("frobnicate");
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.err.find("unknown command 'frobnicate'"), std::string::npos);
}

TEST(Cli, InfoReportsCountsAsJson) {
  autodt::test::TempDir tmp;
  fs::create_directories(tmp / "set");
  autodt::test::write_fixture(tmp / "set" / "0.obj", autodt::test::icosphere(1));
  auto r = run_cli("info '" + (tmp / "set").string() + "' --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["shapes"], 1);
  EXPECT_EQ(j["vertices"], 42);
  EXPECT_EQ(j["faces"], 80);
  EXPECT_EQ(j["components"], 1);
  EXPECT_EQ(j["boundary_edges"], 0);
  EXPECT_EQ(j["parts"], 1);
  EXPECT_EQ(j["ties"], 0);
  EXPECT_FALSE(j.contains("warning"));
}

TEST(Cli, InfoSaysHowPartsAreTied) {
  // Two spheres far apart: 2 parts, tied to the nearest surface, with one warning line.
  autodt::test::TempDir tmp;
  fs::create_directories(tmp / "set");
  const autodt::Mesh sphere = autodt::test::icosphere(1);
  autodt::Mesh two;
  two.V.resize(2 * sphere.V.rows(), 3);
  two.V << sphere.V, sphere.V.rowwise() + Eigen::RowVector3d(5, 0, 0);
  two.F.resize(2 * sphere.F.rows(), 3);
  two.F << sphere.F, sphere.F.array() + static_cast<int>(sphere.V.rows());
  autodt::test::write_fixture(tmp / "set" / "0.obj", two);
  auto r = run_cli("info '" + (tmp / "set").string() + "' --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["parts"], 2);
  EXPECT_GT(j["ties"], 0);
  EXPECT_EQ(j["floating_parts"], 2);
  r = run_cli("info '" + (tmp / "set").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("parts                2 parts, "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("warning: 2 of the 2 parts touch no other part within reach"), std::string::npos) << r.out;
}

TEST(Cli, InfoBadInput) {
  auto missing = run_cli("info /nonexistent/set");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("/nonexistent/set: no such file"), std::string::npos) << missing.err;
  auto usage = run_cli("info");
  EXPECT_EQ(usage.exit_code, 2);
  auto option = run_cli("info x --bogus");
  EXPECT_EQ(option.exit_code, 2);
  EXPECT_NE(option.err.find("unknown option --bogus"), std::string::npos);
  EXPECT_EQ(run_cli("info --help").exit_code, 0);
}
