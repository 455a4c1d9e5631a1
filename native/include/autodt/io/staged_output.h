// Outputs that appear whole or not at all: a failed or cancelled command leaves no partial file and
// keeps whatever was at the destination before.
//
// Temporaries are named "<name>.tmp-<pid>-<n>" and always made in the file system of their
// destination (beside it, or inside an existing destination folder, which may be a mount point), so
// that every move into place is a rename. A temporary whose process is gone (killed) is removed the
// next time a temporary is made in its folder; remove_temporaries_on_termination() also removes the
// process's own on SIGTERM and SIGINT.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace autodt {

// A temporary sibling path for `target` (same folder, so rename is atomic): "target.tmp-<pid>-<n>".
// The first call for a folder in a process removes the temporaries there of processes that no longer
// run (remove_dead_temporaries).
std::filesystem::path temporary_sibling(const std::filesystem::path& target);

// Removes the temporaries ("*.tmp-<pid>-<n>", files or folders) directly in `folder` whose process
// <pid> no longer runs; returns how many. A temporary of a live process (this one included) is kept.
// Errors (a folder that cannot be read) are ignored: the temporaries then stay.
int remove_dead_temporaries(const std::filesystem::path& folder);

// Installs handlers for SIGTERM and SIGINT that remove the temporaries this process is writing, then
// end it by the signal as before (a handler installed later for either signal replaces this one).
// For programs (the CLI), not libraries: the Python module leaves signals to Python.
void remove_temporaries_on_termination();

// What those handlers remove: each temporary while it is written, and any other file of this process's
// that would outlive it (a training's lock file), from remove_on_termination(path) until
// forget_on_termination(path). Up to 64 at once (more are left to the next run's removal).
void remove_on_termination(const std::filesystem::path& path);
void forget_on_termination(const std::filesystem::path& path);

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

// What commit() does with what a destination folder held before.
enum class EarlierContents {
  kept,      // files of the same name are replaced, others kept
  replaced,  // everything in it is removed (the folder itself stays: it may be a mount point)
};

// Files are written into a hidden staging folder, made beside `destination` when it does not exist
// (commit() renames it into place: the folder appears whole) or inside it when it does (commit()
// moves the staged entries in, so a destination that is a mount point works). Without commit() the
// destructor removes the staging folder, so nothing half-written is left. Throws autodt::Error when
// `destination` exists and is not a folder, or a folder cannot be made.
class StagedDirectory {
public:
  explicit StagedDirectory(std::filesystem::path destination, EarlierContents earlier = EarlierContents::kept);
  ~StagedDirectory();
  StagedDirectory(const StagedDirectory&) = delete;
  StagedDirectory& operator=(const StagedDirectory&) = delete;

  // Path to write a file named `name` to (inside the staging folder).
  std::filesystem::path file(const std::string& name) const;
  const std::filesystem::path& staging() const { return staging_; }
  const std::filesystem::path& destination() const { return destination_; }
  // Throws autodt::Error naming the destination when an entry cannot be moved in; what was moved in
  // before stays, what was not is removed with the staging folder.
  void commit();

private:
  void move_entries_in();

  std::filesystem::path destination_;
  std::filesystem::path target_;  // destination_, absolute and normalised
  std::filesystem::path staging_;
  EarlierContents earlier_;
  bool committed_ = false;
};

}  // namespace autodt
