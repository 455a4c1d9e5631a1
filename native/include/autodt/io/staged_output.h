// Outputs that appear whole or not at all: a failed or cancelled command leaves no partial file and
// keeps whatever was at the destination before.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace autodt {

// A temporary sibling path for `target` (same folder, so rename is atomic): "target.tmp-<pid>-<n>".
std::filesystem::path temporary_sibling(const std::filesystem::path& target);

// Writes `contents` to `path` through a temporary sibling and a rename. Throws autodt::Error naming
// `path` when it is a folder, its folder is missing or not writable, or the write fails (disk
// full); the temporary is removed.
void write_file_atomically(const std::filesystem::path& path, const std::string& contents);

// Several files that appear together or not at all (an array and its side file): add() gives the
// temporary sibling to write each destination to; commit() checks that every one was written, then
// renames them into place. Without commit() the destructor removes the temporaries, so a failure
// while writing any of them leaves none of them (and keeps what was at the destinations).
class StagedFiles {
public:
  StagedFiles() = default;
  ~StagedFiles();
  StagedFiles(const StagedFiles&) = delete;
  StagedFiles& operator=(const StagedFiles&) = delete;

  // Throws autodt::Error when `destination` is a folder, UsageError when it was added before.
  std::filesystem::path add(const std::filesystem::path& destination);
  void commit();

private:
  std::vector<std::pair<std::filesystem::path, std::filesystem::path>> files_;  // destination, temporary
};

// Files are written into a hidden staging folder next to `destination`; commit() moves them into
// `destination` (created if needed; files of the same name are replaced, others kept). Without
// commit() the destructor removes the staging folder, so nothing half-written is left.
class StagedDirectory {
public:
  explicit StagedDirectory(std::filesystem::path destination);
  ~StagedDirectory();
  StagedDirectory(const StagedDirectory&) = delete;
  StagedDirectory& operator=(const StagedDirectory&) = delete;

  // Path to write a file named `name` to (inside the staging folder).
  std::filesystem::path file(const std::string& name) const;
  const std::filesystem::path& staging() const { return staging_; }
  const std::filesystem::path& destination() const { return destination_; }
  void commit();

private:
  std::filesystem::path destination_;
  std::filesystem::path staging_;
  bool committed_ = false;
};

}  // namespace autodt
