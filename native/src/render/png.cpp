// PNG writing (ISO/IEC 15948): one IHDR, one zlib-compressed IDAT with filter type 0 per row, IEND.
#include <zlib.h>

#include <cstdint>
#include <string>

#include "autodt/core/error.h"
#include "autodt/io/staged_output.h"
#include "autodt/render/renderer.h"

namespace autodt {
namespace {

void put_u32(std::string& out, std::uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<char>((v >> shift) & 0xff));
}

void put_chunk(std::string& out, const char type[4], const std::string& data) {
  put_u32(out, static_cast<std::uint32_t>(data.size()));
  const std::string body = std::string(type, 4) + data;
  out += body;
  put_u32(out, static_cast<std::uint32_t>(
                   crc32(0L, reinterpret_cast<const Bytef*>(body.data()), static_cast<uInt>(body.size()))));
}

}  // namespace

void write_png(const std::filesystem::path& path, const Image& image) {
  if (image.width < 1 || image.height < 1 || (image.channels != 1 && image.channels != 3) ||
      image.pixels.size() != static_cast<std::size_t>(image.width) * image.height * image.channels)
    throw Error("cannot write " + path.string() + ": the image's pixel count does not match its size");
  const std::size_t row = static_cast<std::size_t>(image.width) * image.channels;
  std::string raw;
  raw.reserve((row + 1) * image.height);
  for (int y = 0; y < image.height; ++y) {
    raw.push_back(0);  // filter: none
    raw.append(reinterpret_cast<const char*>(image.at(0, y)), row);
  }
  uLongf packed_size = compressBound(static_cast<uLong>(raw.size()));
  std::string packed(packed_size, '\0');
  if (compress2(reinterpret_cast<Bytef*>(&packed[0]), &packed_size, reinterpret_cast<const Bytef*>(raw.data()),
                static_cast<uLong>(raw.size()), 6) != Z_OK)
    throw Error("cannot write " + path.string() + ": zlib compression failed");
  packed.resize(packed_size);

  std::string header;
  put_u32(header, static_cast<std::uint32_t>(image.width));
  put_u32(header, static_cast<std::uint32_t>(image.height));
  header.push_back(8);                                  // bit depth
  header.push_back(image.channels == 3 ? 2 : 0);        // colour type: RGB or gray
  header.append(std::string("\0\0\0", 3));              // compression, filter, interlace
  std::string png("\x89PNG\r\n\x1a\n", 8);
  put_chunk(png, "IHDR", header);
  put_chunk(png, "IDAT", packed);
  put_chunk(png, "IEND", "");
  write_file_atomically(path, png);
}

}  // namespace autodt
