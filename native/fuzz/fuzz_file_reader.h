// Shared by the libFuzzer targets: each input becomes a file (readers take paths), read by the
// target's reader; an autodt::Error is the expected answer to a bad file. Anything else (another
// exception, a crash, a sanitizer report, a leak, a huge allocation) is a finding.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

#include "autodt/core/error.h"

namespace autodt::fuzz {

// A per-process file under /dev/shm (memory) when it exists, else the temp folder.
inline std::filesystem::path input_file(const std::string& extension) {
  const std::filesystem::path folder =
      std::filesystem::is_directory("/dev/shm") ? std::filesystem::path("/dev/shm") : std::filesystem::temp_directory_path();
  return folder / ("autodt-fuzz-" + std::to_string(::getpid()) + extension);
}

template <class Reader>
int read_as_file(const std::uint8_t* data, std::size_t size, const std::string& extension, const Reader& reader) {
  static const std::filesystem::path path = input_file(extension);
  if (std::FILE* f = std::fopen(path.c_str(), "wb")) {
    if (size > 0) std::fwrite(data, 1, size, f);
    std::fclose(f);
  } else {
    return 0;
  }
  try {
    reader(path);
  } catch (const autodt::Error&) {
  }
  return 0;
}

}  // namespace autodt::fuzz
