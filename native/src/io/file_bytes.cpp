#include "autodt/io/file_bytes.h"

#include <fstream>
#include <new>

#include "autodt/core/memory.h"

namespace autodt {

bool read_file_bytes(const std::filesystem::path& path, std::string& bytes) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return false;
  const std::streamoff size = in.tellg();
  if (size < 0) return false;
  try {
    bytes.assign(static_cast<std::size_t>(size), '\0');
  } catch (const std::bad_alloc&) {
    throw OutOfMemory(static_cast<std::size_t>(size), "reading " + path.string());
  }
  in.seekg(0);
  in.read(bytes.data(), size);
  return in && in.gcount() == size && in.peek() == std::char_traits<char>::eof();
}

}  // namespace autodt
