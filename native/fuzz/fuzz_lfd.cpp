// libFuzzer target: read_lfd_descriptor (the .lfd cache file).
#include "autodt/lfd/lfd.h"
#include "fuzz_file_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return autodt::fuzz::read_as_file(data, size, ".lfd", [](const std::filesystem::path& p) {
    const autodt::LfdDescriptor d = autodt::read_lfd_descriptor(p);
    (void)autodt::lfd_distance(d, d);
  });
}
