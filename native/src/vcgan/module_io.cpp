// save_module / load_module of vcgan/model_files.h: libtorch's archives, made and read in memory.
#include <torch/torch.h>

#include <fstream>
#include <sstream>

#include "autodt/core/error.h"
#include "autodt/io/staged_output.h"
#include "vcgan/model_files.h"

namespace fs = std::filesystem;

namespace autodt::vcgan {

std::uint32_t save_module(const std::shared_ptr<torch::nn::Module>& module, const fs::path& path) {
  std::ostringstream bytes;
  try {
    torch::serialize::OutputArchive archive;
    module->save(archive);
    archive.save_to(bytes);
  } catch (const std::exception& e) {
    throw Error("could not write model weights " + path.string() + ": " + e.what());
  }
  const std::string data = bytes.str();
  write_file_atomically(path, data);
  return bytes_crc32(data);
}

void load_module(const std::shared_ptr<torch::nn::Module>& module, const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw Error("model weights " + path.string() + " are missing");
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in) throw Error("model weights " + path.string() + " could not be read");
  std::istringstream bytes(text.str());
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(bytes);
    module->load(archive);
  } catch (const std::exception&) {
    throw Error("model weights " + path.string() + " could not be read (damaged or from another network size)");
  }
}

}  // namespace autodt::vcgan
