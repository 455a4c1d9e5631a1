#include "autodt/io/staged_output.h"

#include <dirent.h>
#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <fstream>
#include <mutex>
#include <set>
#include <system_error>

#include "autodt/core/error.h"

namespace fs = std::filesystem;

namespace autodt {
namespace {

// The temporaries this process is writing, for the termination handler, which can only read them:
// a slot is claimed under the mutex and published by its flag.
struct LiveTemporary {
  std::atomic<bool> used{false};
  char path[PATH_MAX];
};
constexpr int kLiveSlots = 64;
LiveTemporary g_live[kLiveSlots];
std::mutex g_live_mutex;

// Removes the file or folder `name` in `dirfd` with async-signal-safe calls only.
void remove_tree_in_handler(int dirfd, const char* name, int depth) {
  if (unlinkat(dirfd, name, 0) == 0 || errno == ENOENT || depth > 8) return;
  const int fd = openat(dirfd, name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) return;
  alignas(dirent64) char buffer[4096];
  for (;;) {
    const ssize_t n = getdents64(fd, buffer, sizeof buffer);
    if (n <= 0) break;
    for (ssize_t offset = 0; offset < n;) {
      const auto* entry = reinterpret_cast<const dirent64*>(buffer + offset);
      if (std::strcmp(entry->d_name, ".") != 0 && std::strcmp(entry->d_name, "..") != 0)
        remove_tree_in_handler(fd, entry->d_name, depth + 1);
      offset += entry->d_reclen;
    }
  }
  close(fd);
  unlinkat(dirfd, name, AT_REMOVEDIR);
}

void on_termination(int signal_number) {
  for (auto& slot : g_live)
    if (slot.used.load(std::memory_order_acquire)) remove_tree_in_handler(AT_FDCWD, slot.path, 0);
  std::signal(signal_number, SIG_DFL);
  std::raise(signal_number);
}

// The process id in a temporary's name "<name>.tmp-<pid>-<n>", or 0 when `name` is not one.
pid_t temporary_owner(const std::string& name) {
  const std::size_t at = name.rfind(".tmp-");
  if (at == std::string::npos) return 0;
  const char* p = name.c_str() + at + 5;
  long pid = 0;
  int digits = 0;
  for (; *p >= '0' && *p <= '9' && digits < 10; ++p, ++digits) pid = pid * 10 + (*p - '0');
  if (digits == 0 || *p != '-' || pid <= 0 || pid > INT_MAX) return 0;
  for (++p, digits = 0; *p >= '0' && *p <= '9'; ++p) ++digits;
  return digits > 0 && *p == '\0' ? static_cast<pid_t>(pid) : 0;
}

bool process_runs(pid_t pid) { return pid == ::getpid() || ::kill(pid, 0) == 0 || errno == EPERM; }

// The folder a temporary for `target` is made in, once per process.
void remove_dead_temporaries_once(const fs::path& folder) {
  static std::mutex mutex;
  static std::set<std::string> done;
  std::error_code ec;
  const std::string key = fs::absolute(folder, ec).lexically_normal().string();
  {
    const std::lock_guard<std::mutex> lock(mutex);
    if (!done.insert(key).second) return;
  }
  remove_dead_temporaries(folder);
}

}  // namespace

void remove_on_termination(const fs::path& path) {
  const std::string text = fs::absolute(path).string();
  if (text.size() >= PATH_MAX) return;  // left to the next run's removal of dead temporaries
  const std::lock_guard<std::mutex> lock(g_live_mutex);
  for (auto& slot : g_live) {
    if (slot.used.load(std::memory_order_relaxed)) continue;
    std::memcpy(slot.path, text.c_str(), text.size() + 1);
    slot.used.store(true, std::memory_order_release);
    return;
  }
}

void forget_on_termination(const fs::path& path) {
  const std::string text = fs::absolute(path).string();
  const std::lock_guard<std::mutex> lock(g_live_mutex);
  for (auto& slot : g_live)
    if (slot.used.load(std::memory_order_relaxed) && text == slot.path) slot.used.store(false, std::memory_order_release);
}

int remove_dead_temporaries(const fs::path& folder) {
  std::error_code ec;
  std::vector<fs::path> dead;
  for (fs::directory_iterator it(folder.empty() ? fs::path(".") : folder, ec), end; !ec && it != end; it.increment(ec)) {
    const pid_t owner = temporary_owner(it->path().filename().string());
    if (owner != 0 && !process_runs(owner)) dead.push_back(it->path());
  }
  int removed = 0;
  for (const auto& path : dead) removed += fs::remove_all(path, ec) > 0 ? 1 : 0;
  return removed;
}

void remove_temporaries_on_termination() {
  struct sigaction action {};
  action.sa_handler = on_termination;
  sigemptyset(&action.sa_mask);
  sigaction(SIGTERM, &action, nullptr);
  sigaction(SIGINT, &action, nullptr);
}

fs::path temporary_sibling(const fs::path& target) {
  static std::atomic<int> counter{0};
  remove_dead_temporaries_once(target.parent_path());
  fs::path name = target.filename();
  return target.parent_path() / (name.string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                                 std::to_string(counter.fetch_add(1)));
}

void write_file_atomically(const fs::path& path, const std::string& contents) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw Error("cannot write " + path.string() + ": it is a folder, not a file");
  const fs::path tmp = temporary_sibling(path);
  remove_on_termination(tmp);
  struct Untrack {
    const fs::path& path;
    ~Untrack() { forget_on_termination(path); }
  } untrack_when_done{tmp};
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
  remove_on_termination(files_.back().second);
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
    forget_on_termination(tmp);
  }
  files_.clear();
}

StagedFiles::~StagedFiles() {
  for (const auto& [dest, tmp] : files_) {
    std::error_code ec;
    fs::remove(tmp, ec);
    forget_on_termination(tmp);
  }
}

StagedDirectory::StagedDirectory(fs::path destination, EarlierContents earlier)
    : destination_(std::move(destination)), earlier_(earlier) {
  if (destination_.empty()) throw UsageError("output folder is empty");
  target_ = fs::absolute(destination_).lexically_normal();
  if (!target_.has_filename()) target_ = target_.parent_path();  // "out/"
  const fs::path parent = target_.parent_path();
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) throw Error("cannot create " + parent.string() + ": " + ec.message());
  if (fs::exists(target_) && !fs::is_directory(target_))
    throw Error("output " + destination_.string() + " exists and is not a folder");
  // Inside an existing destination, so that moving the files in never crosses file systems.
  const fs::path beside = fs::is_directory(target_) ? target_ : parent;
  staging_ = temporary_sibling(beside / ("." + target_.filename().string()));
  fs::create_directories(staging_, ec);
  if (ec) throw Error("cannot create " + staging_.string() + ": " + ec.message());
  remove_on_termination(staging_);
}

StagedDirectory::~StagedDirectory() {
  std::error_code ec;
  if (!committed_) fs::remove_all(staging_, ec);
  forget_on_termination(staging_);
}

fs::path StagedDirectory::file(const std::string& name) const { return staging_ / name; }

void StagedDirectory::commit() {
  std::error_code ec;
  if (staging_.parent_path() != target_) {
    // Staged beside a destination that did not exist: one rename makes it appear whole.
    fs::rename(staging_, target_, ec);
    if (!ec) {
      committed_ = true;
      return;
    }
    if (!fs::is_directory(target_)) throw Error("cannot write " + destination_.string() + ": " + ec.message());
    // Made by someone else meanwhile: the files move in as into any existing folder.
  }
  move_entries_in();
  fs::remove_all(staging_, ec);
  committed_ = true;
}

void StagedDirectory::move_entries_in() {
  std::vector<fs::path> staged;
  for (const auto& entry : fs::directory_iterator(staging_)) staged.push_back(entry.path());
  // A rename that would fail is found before any file moves, so the folder never gets half of them.
  if (earlier_ == EarlierContents::kept) {
    std::error_code absent;
    for (const auto& path : staged)
      if (fs::is_directory(target_ / path.filename(), absent) && !fs::is_directory(path, absent))
        throw Error("cannot write " + (destination_ / path.filename()).string() + ": it is a folder, not a file");
  }
  // What the folder held moves aside first (inside it, so it too is a rename), and back on failure.
  std::error_code ec;
  std::vector<fs::path> earlier;
  fs::path aside;
  if (earlier_ == EarlierContents::replaced) {
    aside = temporary_sibling(target_ / ("." + target_.filename().string() + ".old"));
    fs::create_directories(aside, ec);
    if (ec) throw Error("cannot replace " + destination_.string() + ": " + ec.message());
    remove_on_termination(aside);
    for (const auto& entry : fs::directory_iterator(target_)) {
      const fs::path& path = entry.path();
      if (path == staging_ || path == aside || temporary_owner(path.filename().string()) != 0) continue;
      earlier.push_back(path.filename());
    }
    for (const auto& name : earlier) {
      fs::rename(target_ / name, aside / name, ec);
      if (ec) break;
    }
  }
  std::vector<fs::path> moved;
  if (!ec) {
    for (const auto& path : staged) {
      fs::rename(path, target_ / path.filename(), ec);
      if (ec) break;
      moved.push_back(path.filename());
    }
  }
  if (ec) {
    const std::string why = ec.message();
    if (earlier_ == EarlierContents::replaced) {
      std::error_code ignored;
      for (const auto& name : moved) fs::remove_all(target_ / name, ignored);
      for (const auto& name : earlier) fs::rename(aside / name, target_ / name, ignored);
      fs::remove_all(aside, ignored);
      forget_on_termination(aside);
    }
    throw Error("cannot move into " + destination_.string() + ": " + why);
  }
  if (!aside.empty()) {
    fs::remove_all(aside, ec);
    forget_on_termination(aside);
  }
}

}  // namespace autodt
