// The lfd, lfd-matrix, lfd-descriptor and lfd-views commands.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "test_data.h"

namespace fs = std::filesystem;
using autodt::test::run_cli;

namespace {

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Two small shape sets: spheres stretched along x by different amounts.
void make_sets(const autodt::test::TempDir& tmp) {
  fs::create_directories(tmp / "a");
  fs::create_directories(tmp / "b");
  autodt::Mesh m = autodt::test::icosphere(2);
  for (int i = 0; i < 2; ++i) {
    autodt::Mesh s = m;
    s.V.col(0) *= 1.0 + i;
    autodt::test::write_fixture(tmp / "a" / (std::to_string(i) + ".obj"), s);
  }
  for (int i = 0; i < 3; ++i) {
    autodt::Mesh s = m;
    s.V.col(1) *= 1.0 + 0.5 * i;
    autodt::test::write_fixture(tmp / "b" / ("s" + std::to_string(i) + ".obj"), s);
  }
}

}  // namespace

TEST(LfdCli, DistanceJsonDescriptorFileAndViews) {
  autodt::test::TempDir tmp;
  make_sets(tmp);
  const fs::path a0 = tmp / "a" / "0.obj", a1 = tmp / "a" / "1.obj";
  auto self = run_cli("lfd " + q(a0) + " " + q(a0) + " --json");
  ASSERT_EQ(self.exit_code, 0) << self.err;
  EXPECT_EQ(nlohmann::json::parse(self.out)["lfd"], 0);
  auto plain = run_cli("lfd " + q(a0) + " " + q(a1));
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  const int d = std::stoi(plain.out);
  EXPECT_GT(d, 0);

  auto desc = run_cli("lfd-descriptor " + q(a1) + " --output " + q(tmp / "a1.lfd"));
  ASSERT_EQ(desc.exit_code, 0) << desc.err;
  EXPECT_EQ(fs::file_size(tmp / "a1.lfd"), 4716u);
  auto cached = run_cli("lfd " + q(a0) + " " + q(tmp / "a1.lfd"));
  ASSERT_EQ(cached.exit_code, 0) << cached.err;
  EXPECT_EQ(std::stoi(cached.out), d);

  auto views = run_cli("lfd-views " + q(a1) + " --output " + q(tmp / "views"));
  ASSERT_EQ(views.exit_code, 0) << views.err;
  int pngs = 0;
  for (const auto& e : fs::directory_iterator(tmp / "views")) pngs += e.path().extension() == ".png";
  EXPECT_EQ(pngs, 100);
  EXPECT_TRUE(fs::exists(tmp / "views" / "lf9_view9.png"));
}

TEST(LfdCli, MatrixCsv) {
  autodt::test::TempDir tmp;
  make_sets(tmp);
  auto r = run_cli("lfd-matrix " + q(tmp / "a") + " " + q(tmp / "b") + " --output " + q(tmp / "m.csv") +
                   " --threads 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream csv(slurp(tmp / "m.csv"));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, ",s0.obj,s1.obj,s2.obj");
  std::getline(csv, line);
  EXPECT_EQ(line.substr(0, 6), "0.obj,");
  EXPECT_EQ(std::count(line.begin(), line.end(), ','), 3);
  EXPECT_EQ(line.substr(6, 2), "0,") << "a/0.obj and b/s0.obj are the same sphere";
  std::getline(csv, line);
  EXPECT_EQ(line.substr(0, 6), "1.obj,");
  EXPECT_FALSE(std::getline(csv, line));
}

TEST(LfdCli, BadInput) {
  autodt::test::TempDir tmp;
  make_sets(tmp);
  const fs::path a0 = tmp / "a" / "0.obj";
  auto missing = run_cli("lfd " + q(a0) + " /nonexistent/x.obj");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("/nonexistent/x.obj"), std::string::npos) << missing.err;
  {
    std::ofstream out(tmp / "bad.lfd");
    out << "garbage";
  }
  auto bad = run_cli("lfd " + q(a0) + " " + q(tmp / "bad.lfd"));
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("bad.lfd"), std::string::npos) << bad.err;
  EXPECT_EQ(run_cli("lfd " + q(a0)).exit_code, 2);
  EXPECT_EQ(run_cli("lfd-descriptor " + q(a0)).exit_code, 2) << "--output is required";
  EXPECT_EQ(run_cli("lfd-views " + q(a0)).exit_code, 2);
  EXPECT_EQ(run_cli("lfd-matrix " + q(tmp / "a") + " " + q(tmp / "b")).exit_code, 2);
  EXPECT_EQ(run_cli("lfd-matrix " + q(tmp / "a") + " " + q(tmp / "b") + " --output " + q(tmp / "m.csv") +
                    " --threads 0")
                .exit_code,
            2);
  auto noset = run_cli("lfd-matrix " + q(tmp / "a") + " /nonexistent/set --output " + q(tmp / "m.csv"));
  EXPECT_EQ(noset.exit_code, 1);
  EXPECT_NE(noset.err.find("/nonexistent/set"), std::string::npos) << noset.err;
  EXPECT_FALSE(fs::exists(tmp / "m.csv"));
  auto nomesh = run_cli("lfd-views /nonexistent/x.obj --output " + q(tmp / "v"));
  EXPECT_EQ(nomesh.exit_code, 1);
  EXPECT_FALSE(fs::exists(tmp / "v"));
  for (const char* c : {"lfd", "lfd-matrix", "lfd-descriptor", "lfd-views"})
    EXPECT_EQ(run_cli(std::string(c) + " --help").exit_code, 0) << c;
}
