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

struct CommandResult {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};

// Runs the built `autodt` CLI with the given argument string (shell-quoted by the caller).
CommandResult run_cli(const std::string& arguments);

// Writes a mesh as OBJ (test fixtures).
void write_fixture(const std::filesystem::path& path, const Mesh& mesh);

// A closed, manifold UV sphere-like test mesh (an icosphere subdivided `levels` times), radius 1.
Mesh icosphere(int levels);

// The number of non-zero bytes of an image (covered pixels of a silhouette).
long count_nonzero(const Image& image);

}  // namespace autodt::test
