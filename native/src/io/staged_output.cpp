#include "autodt/io/staged_output.h"

#include <atomic>
#include <fstream>
#include <system_error>
#include <unistd.h>

#include "autodt/core/error.h"

namespace fs = std::filesystem;

namespace autodt {

fs::path temporary_sibling(const fs::path& target) {
  static std::atomic<int> counter{0};
  fs::path name = target.filename();
  return target.parent_path() / (name.string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                                 std::to_string(counter.fetch_add(1)));
}

void write_file_atomically(const fs::path& path, const std::string& contents) {
  const fs::path tmp = temporary_sibling(path);
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw Error("cannot write " + path.string() + ": cannot create a file in its folder");
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.close();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw Error("cannot write " + path.string() + ": write failed (disk full?)");
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw Error("cannot write " + path.string() + ": " + ec.message());
  }
}

StagedDirectory::StagedDirectory(fs::path destination) : destination_(std::move(destination)) {
  if (destination_.empty()) throw UsageError("output folder is empty");
  fs::path parent = fs::absolute(destination_).parent_path();
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) throw Error("cannot create " + parent.string() + ": " + ec.message());
  if (fs::exists(destination_) && !fs::is_directory(destination_))
    throw Error("output " + destination_.string() + " exists and is not a folder");
  staging_ = temporary_sibling(fs::absolute(destination_).parent_path() /
                               ("." + fs::absolute(destination_).filename().string()));
  fs::create_directories(staging_, ec);
  if (ec) throw Error("cannot create " + staging_.string() + ": " + ec.message());
}

StagedDirectory::~StagedDirectory() {
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

fs::path StagedDirectory::file(const std::string& name) const { return staging_ / name; }

void StagedDirectory::commit() {
  std::error_code ec;
  fs::create_directories(destination_, ec);
  if (ec) throw Error("cannot create " + destination_.string() + ": " + ec.message());
  for (const auto& entry : fs::directory_iterator(staging_)) {
    fs::rename(entry.path(), destination_ / entry.path().filename(), ec);
    if (ec) throw Error("cannot move into " + destination_.string() + ": " + ec.message());
  }
  committed_ = true;
}

}  // namespace autodt
