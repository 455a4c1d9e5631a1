#include "test_data.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <csignal>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <vector>

#include "autodt/core/error.h"

namespace fs = std::filesystem;

namespace autodt::test {

std::optional<fs::path> real_set(const std::string& name) {
  const fs::path archives = AUTODT_SHARED_DATA_DIR;
  if (!fs::exists(archives / (name + ".tar.xz"))) return std::nullopt;
  const fs::path cache = AUTODT_TEST_DATA_CACHE;
  fs::create_directories(cache);
  // ctest runs tests in parallel and unpack.sh reuses one staging folder per set: serialise.
  const int lock = ::open((cache / ".unpack.lock").c_str(), O_CREAT | O_RDWR, 0644);
  if (lock < 0 || ::flock(lock, LOCK_EX) != 0) throw Error("cannot lock " + (cache / ".unpack.lock").string());
  struct Unlock {
    int fd;
    ~Unlock() { ::close(fd); }
  } unlock{lock};
  if (!fs::exists(cache / name / ".complete")) {
    const std::string command = "bash '" + (archives / "unpack.sh").string() + "' '" + cache.string() + "' " +
                                name + " >/dev/null";
    if (std::system(command.c_str()) != 0) throw Error("unpacking " + name + " failed");
  }
  return cache / name;
}

TempDir::TempDir() {
  static std::mt19937_64 rng(std::random_device{}());
  path_ = fs::temp_directory_path() / ("autodt-test-" + std::to_string(rng()));
  fs::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

FileSizeLimit::FileSizeLimit(unsigned long bytes) {
  previous_signal_ = std::signal(SIGXFSZ, SIG_IGN);
  rlimit limit{};
  getrlimit(RLIMIT_FSIZE, &limit);
  previous_ = limit.rlim_cur;
  limit.rlim_cur = bytes;
  setrlimit(RLIMIT_FSIZE, &limit);
}

FileSizeLimit::~FileSizeLimit() {
  rlimit limit{};
  getrlimit(RLIMIT_FSIZE, &limit);
  limit.rlim_cur = previous_;
  setrlimit(RLIMIT_FSIZE, &limit);
  std::signal(SIGXFSZ, previous_signal_);
}

CommandResult run_cli(const std::string& arguments, long file_size_blocks, long address_space_kb) {
  TempDir tmp;
  std::string limit =
      file_size_blocks >= 0 ? "trap '' XFSZ; ulimit -f " + std::to_string(file_size_blocks) + "; " : std::string();
  // timeout runs outside the limit; the shell it starts sets it for autodt alone.
  if (address_space_kb >= 0) limit += "timeout 120 sh -c 'ulimit -v " + std::to_string(address_space_kb) + "; exec \"$0\" \"$@\"' ";
  const std::string command = limit + "'" + AUTODT_CLI_PATH + "' " + arguments + " >'" +
                              (tmp / "out").string() + "' 2>'" + (tmp / "err").string() + "'";
  CommandResult result;
  const int status = std::system(command.c_str());
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  auto slurp = [](const fs::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  result.out = slurp(tmp / "out");
  result.err = slurp(tmp / "err");
  return result;
}

std::string cli_path() { return AUTODT_CLI_PATH; }

void write_fixture(const fs::path& path, const Mesh& mesh) { write_obj(path, mesh.V, mesh.F); }

Mesh icosphere(int levels) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                                    {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<int, 3>> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                       {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                       {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                       {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (auto& p : v) p.normalize();
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<int, int>, int> midpoint;
    auto mid = [&](int a, int b) {
      auto key = std::minmax(a, b);
      auto it = midpoint.find(key);
      if (it != midpoint.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      return midpoint[key] = static_cast<int>(v.size()) - 1;
    };
    std::vector<std::array<int, 3>> next;
    for (const auto& tri : f) {
      const int a = mid(tri[0], tri[1]), b = mid(tri[1], tri[2]), c = mid(tri[2], tri[0]);
      next.push_back({tri[0], a, c});
      next.push_back({tri[1], b, a});
      next.push_back({tri[2], c, b});
      next.push_back({a, b, c});
    }
    f = std::move(next);
  }
  Mesh mesh;
  mesh.V.resize(static_cast<Eigen::Index>(v.size()), 3);
  for (std::size_t i = 0; i < v.size(); ++i) mesh.V.row(static_cast<Eigen::Index>(i)) = v[i].transpose();
  mesh.F.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (std::size_t i = 0; i < f.size(); ++i)
    mesh.F.row(static_cast<Eigen::Index>(i)) << f[i][0], f[i][1], f[i][2];
  return mesh;
}

long count_nonzero(const Image& image) {
  long n = 0;
  for (auto p : image.pixels) n += p != 0;
  return n;
}

}  // namespace autodt::test
