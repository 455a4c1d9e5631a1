#include "autodt/io/npy.h"

#include <cstring>
#include <fstream>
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
  char magic[10];
  in.read(magic, 10);
  if (!in || std::memcmp(magic, "\x93NUMPY", 6) != 0)
    throw Error(path.string() + " is not a .npy file");
  std::size_t header_len;
  if (magic[6] == 1) {
    header_len = static_cast<unsigned char>(magic[8]) | (static_cast<unsigned char>(magic[9]) << 8);
  } else {
    char more[2];
    in.read(more, 2);
    header_len = static_cast<unsigned char>(magic[8]) | (static_cast<unsigned char>(magic[9]) << 8) |
                 (static_cast<unsigned char>(more[0]) << 16) | (static_cast<unsigned char>(more[1]) << 24);
  }
  std::string header(header_len, '\0');
  in.read(header.data(), static_cast<std::streamsize>(header_len));
  if (!in) throw Error(path.string() + ": truncated .npy header");
  const std::string descr = header_value(header, "descr");
  if (header_value(header, "fortran_order") != "False")
    throw Error(path.string() + ": Fortran-ordered arrays are not supported");
  const bool is_f4 = descr == "'<f4'";
  const bool is_f8 = descr == "'<f8'";
  if (!is_f4 && !is_f8) throw Error(path.string() + ": dtype " + descr + " is not float32 or float64");
  NpyArray array;
  std::string dims = header_value(header, "shape");
  for (char& c : dims)
    if (c == '(' || c == ')' || c == ',') c = ' ';
  std::istringstream ds(dims);
  std::size_t d;
  while (ds >> d) array.shape.push_back(d);
  const std::size_t n = element_count(array.shape);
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
