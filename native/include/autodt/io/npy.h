// NumPy .npy files (format 1.0, little-endian float32, C order), so any tool can read our arrays.
#pragma once

#include <cstddef>
#include <filesystem>
#include <vector>

namespace autodt {

struct NpyArray {
  std::vector<std::size_t> shape;
  std::vector<float> data;  // product(shape) values, C order
};

// Writes `data` (product(shape) floats) atomically (temporary file, then rename).
// Throws autodt::Error on an I/O failure or when data.size() does not match shape.
void write_npy(const std::filesystem::path& path, const std::vector<float>& data,
               const std::vector<std::size_t>& shape);

// Reads a float32 (or float64, converted) C-order .npy file (format 1.0 to 3.0). Throws autodt::Error
// naming the file when it is missing, not an .npy file, Fortran-ordered, of another dtype, its shape
// unreadable, or truncated; the sizes the header claims are checked against the file's size before
// anything is allocated, so a damaged header cannot ask for gigabytes.
NpyArray read_npy(const std::filesystem::path& path);

}  // namespace autodt
