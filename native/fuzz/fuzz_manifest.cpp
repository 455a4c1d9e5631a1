// libFuzzer target: the model manifest's reader (parse_manifest, what read_manifest runs on
// manifest.json's text).
#include <string>

#include "autodt/core/error.h"
#include "vcgan/model_files.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    (void)autodt::vcgan::parse_manifest(std::string(reinterpret_cast<const char*>(data), size), "manifest.json");
  } catch (const autodt::Error&) {
  }
  return 0;
}
