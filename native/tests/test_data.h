// Helpers shared by the GoogleTest suite: the real shape sets, temporary folders, running the CLI.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "autodt/mesh/mesh.h"
#include "autodt/render/renderer.h"

namespace autodt::test {

// The unpacked folder of a real set from ../shared/data (e.g. "horse-gallop"), unpacking it into the
// build tree on first use; nullopt when the archives are absent (a user's clone). Use with
// AUTODT_REQUIRE_SET, which skips the test with a message then.
std::optional<std::filesystem::path> real_set(const std::string& name);

#define AUTODT_REQUIRE_SET(var, name)                                                       \
  const auto var##_opt = ::autodt::test::real_set(name);                                    \
  if (!var##_opt) GTEST_SKIP() << "shape set '" << name << "' not available: ../shared/data is absent"; \
  const std::filesystem::path var = *var##_opt

// A fresh empty folder under the system temp dir, removed when the object dies.
class TempDir {
public:
  TempDir();
  ~TempDir();
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

private:
  std::filesystem::path path_;
};

// While it lives, every file this process writes is limited to `bytes` (RLIMIT_FSIZE, SIGXFSZ
// ignored): a write beyond fails with EFBIG, as on a full disk, without root or a small filesystem.
class FileSizeLimit {
public:
  explicit FileSizeLimit(unsigned long bytes);
  ~FileSizeLimit();
  FileSizeLimit(const FileSizeLimit&) = delete;
  FileSizeLimit& operator=(const FileSizeLimit&) = delete;

private:
  unsigned long previous_ = 0;
  void (*previous_signal_)(int) = nullptr;
};

struct CommandResult {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};

// Runs the built `autodt` CLI with the given argument string (shell-quoted by the caller). With
// `file_size_blocks` >= 0 every file the command writes is limited to that many 512-byte blocks
// (ulimit -f, SIGXFSZ ignored), so a larger write fails as on a full disk; stdout and stderr are
// files too, so keep what they carry under the limit. With `address_space_kb` >= 0 the process's
// address space is limited to that many KB (ulimit -v), and a command that runs past 120 s is
// killed (exit_code 124: a hang).
CommandResult run_cli(const std::string& arguments, long file_size_blocks = -1, long address_space_kb = -1);
// The built `autodt` CLI's path (for tests that run it in a shell line of their own).
std::string cli_path();

// Writes a mesh as OBJ (test fixtures).
void write_fixture(const std::filesystem::path& path, const Mesh& mesh);

// A closed, manifold UV sphere-like test mesh (an icosphere subdivided `levels` times), radius 1.
Mesh icosphere(int levels);

// The number of non-zero bytes of an image (covered pixels of a silhouette).
long count_nonzero(const Image& image);

}  // namespace autodt::test
