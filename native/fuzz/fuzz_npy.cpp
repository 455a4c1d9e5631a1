// libFuzzer target: read_npy.
#include "autodt/io/npy.h"
#include "fuzz_file_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return autodt::fuzz::read_as_file(data, size, ".npy", [](const std::filesystem::path& p) {
    const autodt::NpyArray a = autodt::read_npy(p);
    std::size_t n = 1;
    for (std::size_t d : a.shape) n *= d;
    if (n != a.data.size()) __builtin_trap();
  });
}
