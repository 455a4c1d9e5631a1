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
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw Error("cannot write " + path.string() + ": it is a folder, not a file");
  const fs::path tmp = temporary_sibling(path);
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) {
      const fs::path folder = fs::absolute(path).parent_path();
      throw Error("cannot write " + path.string() + ": " +
                  (fs::is_directory(folder, ec) ? "cannot create a file in its folder (permission denied?)"
                                                : "its folder " + folder.string() + " does not exist"));
    }
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.close();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw Error("cannot write " + path.string() + ": write failed (disk full?)");
    }
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    const std::string why = ec.message();
    fs::remove(tmp, ec);
    throw Error("cannot write " + path.string() + ": " + why);
  }
}

fs::path StagedFiles::add(const fs::path& destination) {
  std::error_code ec;
  if (fs::is_directory(destination, ec))
    throw Error("cannot write " + destination.string() + ": it is a folder, not a file");
  for (const auto& [dest, tmp] : files_)
    if (dest == destination) throw UsageError("two outputs are the same file " + destination.string());
  files_.emplace_back(destination, temporary_sibling(destination));
  return files_.back().second;
}

void StagedFiles::commit() {
  for (const auto& [dest, tmp] : files_) {
    std::error_code ec;
    if (!fs::is_regular_file(tmp, ec)) throw Error("cannot write " + dest.string() + ": it was not written");
  }
  for (const auto& [dest, tmp] : files_) {
    std::error_code ec;
    fs::rename(tmp, dest, ec);
    if (ec) throw Error("cannot write " + dest.string() + ": " + ec.message());
  }
  files_.clear();
}

StagedFiles::~StagedFiles() {
  for (const auto& [dest, tmp] : files_) {
    std::error_code ec;
    fs::remove(tmp, ec);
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
  // A rename that would fail is found before any file moves, so the folder never gets half of them.
  for (const auto& entry : fs::directory_iterator(staging_))
    if (fs::is_directory(destination_ / entry.path().filename(), ec) && !entry.is_directory())
      throw Error("cannot write " + (destination_ / entry.path().filename()).string() + ": it is a folder, not a file");
  for (const auto& entry : fs::directory_iterator(staging_)) {
    fs::rename(entry.path(), destination_ / entry.path().filename(), ec);
    if (ec) throw Error("cannot move into " + destination_.string() + ": " + ec.message());
  }
  committed_ = true;
}

}  // namespace autodt
