// save_module / load_module of vcgan/model_files.h: libtorch's archives, made and read in memory.
#include <torch/torch.h>

#include <fstream>
#include <new>
#include <sstream>

#include "autodt/core/error.h"
#include "autodt/io/file_bytes.h"
#include "autodt/core/memory.h"
#include "autodt/io/staged_output.h"
#include "vcgan/model_files.h"

namespace fs = std::filesystem;

namespace autodt::vcgan {

std::uint32_t save_module(const std::shared_ptr<torch::nn::Module>& module, const fs::path& path) {
  // The archive's bytes go into memory reserved for them first: a stream that cannot grow fails
  // silently, and libtorch then threw from a destructor (an abort, seen under ulimit -v).
  std::size_t estimate = std::size_t{1} << 20;
  for (const auto& tensor : module->parameters()) estimate += tensor.nbytes() + 4096;
  for (const auto& tensor : module->buffers()) estimate += tensor.nbytes() + 4096;
  std::string data;
  try {
    data.reserve(estimate);
  } catch (const std::bad_alloc&) {
    throw OutOfMemory(estimate, "saving " + path.string());
  }
  bool short_of_memory = false;
  try {
    torch::serialize::OutputArchive archive;
    module->save(archive);
    archive.save_to([&](const void* bytes, std::size_t n) -> std::size_t {
      try {
        data.append(static_cast<const char*>(bytes), n);
      } catch (const std::bad_alloc&) {
        short_of_memory = true;
        return 0;
      }
      return n;
    });
  } catch (const std::exception& e) {
    if (short_of_memory) throw OutOfMemory(data.size(), "saving " + path.string());
    throw Error("could not write model weights " + path.string() + ": " + e.what());
  }
  write_file_atomically(path, data);
  return bytes_crc32(data);
}

void load_module(const std::shared_ptr<torch::nn::Module>& module, const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw Error("model weights " + path.string() + " are missing");
  std::string text;
  if (!read_file_bytes(path, text)) throw Error("model weights " + path.string() + " could not be read");
  std::istringstream bytes(std::move(text));
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(bytes);
    module->load(archive);
  } catch (const std::exception&) {
    throw Error("model weights " + path.string() + " could not be read (damaged or from another network size)");
  }
}

}  // namespace autodt::vcgan
