// libFuzzer target: read_mesh on one format (AUTODT_FUZZ_EXTENSION: ".obj", ".off", ".ply" or ".stl").
#include "autodt/mesh/mesh.h"
#include "fuzz_file_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return autodt::fuzz::read_as_file(data, size, AUTODT_FUZZ_EXTENSION, [](const std::filesystem::path& p) {
    const autodt::Mesh mesh = autodt::read_mesh(p);
    // What read_mesh promises: faces within the vertices, finite coordinates.
    if (mesh.F.rows() == 0 || mesh.F.minCoeff() < 0 || mesh.F.maxCoeff() >= mesh.V.rows() || !mesh.V.allFinite())
      __builtin_trap();
  });
}
