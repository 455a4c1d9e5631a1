#include "autodt/io/npy.h"

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <numeric>
#include <sstream>

#include "autodt/core/error.h"
#include "autodt/io/staged_output.h"

namespace fs = std::filesystem;

namespace autodt {
namespace {

std::size_t element_count(const std::vector<std::size_t>& shape) {
  return std::accumulate(shape.begin(), shape.end(), std::size_t{1}, std::multiplies<>());
}

std::string header_value(const std::string& header, const std::string& key) {
  const auto k = header.find("'" + key + "'");
  if (k == std::string::npos) return {};
  auto colon = header.find(':', k);
  if (colon == std::string::npos) return {};
  auto start = header.find_first_not_of(' ', colon + 1);
  if (start == std::string::npos) return {};
  if (header[start] == '(') return header.substr(start, header.find(')', start) - start + 1);
  auto end = header.find_first_of(",}", start);
  return header.substr(start, end - start);
}

}  // namespace

void write_npy(const fs::path& path, const std::vector<float>& data,
               const std::vector<std::size_t>& shape) {
  if (element_count(shape) != data.size())
    throw Error("write_npy " + path.string() + ": data size does not match shape");
  std::ostringstream dict;
  dict << "{'descr': '<f4', 'fortran_order': False, 'shape': (";
  for (std::size_t i = 0; i < shape.size(); ++i) dict << shape[i] << (shape.size() == 1 || i + 1 < shape.size() ? "," : "");
  dict << "), }";
  std::string header = dict.str();
  const std::size_t unpadded = 10 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header.push_back('\n');
  std::string out("\x93NUMPY\x01\x00", 8);
  const auto len = static_cast<std::uint16_t>(header.size());
  out.push_back(static_cast<char>(len & 0xff));
  out.push_back(static_cast<char>(len >> 8));
  out += header;
  out.append(reinterpret_cast<const char*>(data.data()), data.size() * sizeof(float));
  write_file_atomically(path, out);
}

NpyArray read_npy(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot open " + path.string() + ": no such file or not readable");
  std::error_code ec;
  const std::uintmax_t file_bytes = fs::file_size(path, ec);
  if (ec) throw Error("cannot read " + path.string() + ": " + ec.message());
  char magic[10];
  in.read(magic, 10);
  if (!in || std::memcmp(magic, "\x93NUMPY", 6) != 0)
    throw Error(path.string() + " is not a .npy file");
  const int major = static_cast<unsigned char>(magic[6]);
  if (major < 1 || major > 3)
    throw Error(path.string() + ": .npy format version " + std::to_string(major) + " is not supported (1 to 3)");
  std::size_t header_len = static_cast<unsigned char>(magic[8]) | (static_cast<unsigned char>(magic[9]) << 8);
  std::uintmax_t prefix = 10;
  if (major >= 2) {
    char more[2];
    in.read(more, 2);
    if (!in) throw Error(path.string() + ": truncated .npy header");
    header_len |= (static_cast<std::size_t>(static_cast<unsigned char>(more[0])) << 16) |
                  (static_cast<std::size_t>(static_cast<unsigned char>(more[1])) << 24);
    prefix = 12;
  }
  // Sizes the file claims are checked against its real size before anything is allocated.
  if (header_len > file_bytes - prefix)
    throw Error(path.string() + ": truncated .npy header (it claims " + std::to_string(header_len) +
                " bytes, the file holds " + std::to_string(file_bytes - prefix) + ")");
  std::string header(header_len, '\0');
  in.read(header.data(), static_cast<std::streamsize>(header_len));
  if (!in) throw Error(path.string() + ": truncated .npy header");
  const std::string descr = header_value(header, "descr");
  if (header_value(header, "fortran_order") != "False")
    throw Error(path.string() + ": Fortran-ordered arrays are not supported");
  const bool is_f4 = descr == "'<f4'";
  const bool is_f8 = descr == "'<f8'";
  if (!is_f4 && !is_f8) throw Error(path.string() + ": dtype " + descr + " is not float32 or float64");
  const std::size_t item_bytes = is_f4 ? 4 : 8;
  const std::uintmax_t data_bytes = file_bytes - prefix - header_len;

  NpyArray array;
  const std::string dims = header_value(header, "shape");
  if (dims.size() < 2 || dims.front() != '(' || dims.back() != ')')
    throw Error(path.string() + ": the .npy header has no readable shape");
  // Each dimension a plain non-negative integer; the product may not exceed what the file holds (an
  // array with a zero dimension, such as an empty list of pairs (0, 2), holds nothing at all).
  const std::uintmax_t max_values = data_bytes / item_bytes;
  const auto too_much = [&] {
    return Error(path.string() + ": the .npy shape " + dims + " needs more data than the file's " +
                 std::to_string(data_bytes) + " bytes (truncated or damaged)");
  };
  for (std::size_t i = 1; i + 1 < dims.size();) {
    const char c = dims[i];
    if (c == ' ' || c == ',') {
      ++i;
      continue;
    }
    if (!std::isdigit(static_cast<unsigned char>(c)))
      throw Error(path.string() + ": the .npy shape " + dims + " is not a tuple of non-negative integers");
    std::uintmax_t d = 0;
    for (; i + 1 < dims.size() && std::isdigit(static_cast<unsigned char>(dims[i])); ++i) {
      if (d > std::numeric_limits<std::uint32_t>::max()) throw too_much();  // no file holds that many
      d = d * 10 + static_cast<unsigned>(dims[i] - '0');
    }
    array.shape.push_back(static_cast<std::size_t>(d));
  }
  std::size_t n = 1;
  if (std::find(array.shape.begin(), array.shape.end(), 0) != array.shape.end()) {
    n = 0;
  } else {
    for (const std::size_t d : array.shape) {
      if (d > max_values || n > max_values / d) throw too_much();
      n *= d;
    }
  }
  if (static_cast<std::uintmax_t>(n) * item_bytes > data_bytes)
    throw Error(path.string() + ": truncated .npy data (expected " + std::to_string(n) + " values, the file holds " +
                std::to_string(data_bytes / item_bytes) + ")");
  array.data.resize(n);
  if (is_f4) {
    in.read(reinterpret_cast<char*>(array.data.data()), static_cast<std::streamsize>(n * 4));
  } else {
    std::vector<double> tmp(n);
    in.read(reinterpret_cast<char*>(tmp.data()), static_cast<std::streamsize>(n * 8));
    for (std::size_t i = 0; i < n; ++i) array.data[i] = static_cast<float>(tmp[i]);
  }
  if (!in) throw Error(path.string() + ": truncated .npy data (expected " + std::to_string(n) + " values)");
  return array;
}

}  // namespace autodt
