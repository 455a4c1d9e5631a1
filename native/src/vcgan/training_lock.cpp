#include "vcgan/training_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <chrono>
#include <mutex>
#include <string>
#include <thread>

#include "autodt/core/error.h"
#include "autodt/io/staged_output.h"

namespace fs = std::filesystem;

namespace autodt::vcgan {
namespace {

// This process's one training slot.
std::mutex g_slot_mutex;  // guards the four below
bool g_slot_taken = false;
std::thread::id g_slot_thread;
std::string g_slot_folder, g_slot_since;

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm u{};
  gmtime_r(&t, &u);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%d %H:%M:%S UTC", &u);
  return text;
}

void take_slot(const fs::path& model_dir) {
  const std::lock_guard<std::mutex> guard(g_slot_mutex);
  if (g_slot_taken) {
    if (g_slot_thread == std::this_thread::get_id())
      throw Error("cannot train into " + model_dir.string() + " from within the training into " + g_slot_folder +
                  " (a train called from its progress callback): trainings of one process run one at a time; "
                  "start it after that one returns");
    throw Error("cannot train into " + model_dir.string() + ": this process trains into " + g_slot_folder + " since " +
                g_slot_since + " in another thread, and trainings of one process run one at a time (they share "
                "torch's random generator and thread count); wait for it to return, or train in another process");
  }
  g_slot_taken = true;
  g_slot_thread = std::this_thread::get_id();
  g_slot_folder = model_dir.string();
  g_slot_since = utc_now();
}

void release_slot() {
  const std::lock_guard<std::mutex> guard(g_slot_mutex);
  g_slot_taken = false;
}

// What the lock file says of its holder ("pid N on host H since T"); the holder writes it just after
// taking the lock, so it may not be there yet.
std::string holder_of(int fd) {
  char text[256] = {};
  const ssize_t n = ::pread(fd, text, sizeof text - 1, 0);
  std::string holder = n > 0 ? std::string(text, static_cast<std::size_t>(n)) : "";
  while (!holder.empty() && (holder.back() == '\n' || holder.back() == '\0')) holder.pop_back();
  return holder.empty() ? "starting" : holder;
}

// ".NAME.lock" beside the model folder, from its absolute, normalised path.
fs::path lock_path_of(const fs::path& model_dir) {
  std::error_code ec;
  fs::path folder = fs::weakly_canonical(fs::absolute(model_dir), ec);
  if (ec || folder.filename().empty()) folder = fs::absolute(model_dir).lexically_normal();
  if (folder.filename().empty()) folder = folder.parent_path();
  return folder.parent_path() / ("." + folder.filename().string() + ".lock");
}

// Whether the open file fd is the one `path` names (a lock file removed and made again is another).
bool names(const fs::path& path, int fd) {
  struct stat held {}, named {};
  return ::fstat(fd, &held) == 0 && ::stat(path.c_str(), &named) == 0 && held.st_ino == named.st_ino &&
         held.st_dev == named.st_dev;
}

}  // namespace

TrainingLock::TrainingLock(const fs::path& model_dir) {
  take_slot(model_dir);
  try {
    std::error_code ec;
    path_ = lock_path_of(model_dir);
    const fs::path parent = path_.parent_path();
    fs::create_directories(parent, ec);
    if (ec || !fs::is_directory(parent))
      throw Error("cannot create " + parent.string() + " for model folder " + model_dir.string() + ": " +
                  (ec ? ec.message() : "it is not a folder"));
    // The holder removes the file when it ends: a file opened just before that is no longer the lock,
    // so the lock taken is checked to be on the file the path names.
    for (int attempt = 0, busy = 0; fd_ < 0; ++attempt) {
      const int fd = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
      if (fd < 0)
        throw Error("cannot lock model folder " + model_dir.string() + ": cannot create " + path_.string() + ": " +
                    std::strerror(errno));
      if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
        const int why = errno;
        if (why != EWOULDBLOCK) {
          // A file system without locks (ENOLCK): train unlocked, as before locks existed.
          ::close(fd);
          path_.clear();
          return;
        }
        const std::string holder = holder_of(fd);
        ::close(fd);
        // remove_stale_training_lock holds a dead training's file for a moment while it removes it.
        if (++busy < 3) {
          std::this_thread::sleep_for(std::chrono::milliseconds(20));
          continue;
        }
        throw Error("model folder " + model_dir.string() + " is being trained by another process (" + holder +
                    "; lock " + path_.string() + "): wait for it to finish, or train into another folder");
      }
      if (names(path_, fd)) {
        fd_ = fd;
      } else {
        ::close(fd);
        if (attempt > 100) throw Error("cannot lock model folder " + model_dir.string() + ": " + path_.string() +
                                       " keeps being replaced");
      }
    }
    remove_on_termination(path_);  // SIGTERM (the CLI's handler) ends the training without the destructor
    char host[256] = {};
    ::gethostname(host, sizeof host - 1);
    const std::string holder = "pid " + std::to_string(::getpid()) + " on host " + host + " since " + utc_now() + "\n";
    // Best effort: without its text, a refused training says the holder is "starting".
    if (::ftruncate(fd_, 0) == 0) (void)!::pwrite(fd_, holder.data(), holder.size(), 0);
  } catch (...) {
    release_slot();
    throw;
  }
}

TrainingLock::~TrainingLock() {
  if (fd_ >= 0) {
    // Forgotten first: the handler must not remove a file another training makes once this one is gone.
    forget_on_termination(path_);
    ::unlink(path_.c_str());
    ::close(fd_);
  }
  release_slot();
}

bool remove_stale_training_lock(const fs::path& model_dir) {
  const fs::path path = lock_path_of(model_dir);
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  // Locked here, the file is no live training's. A training that opened it just before locks it after
  // this and finds the path naming no file, and makes a new one.
  const bool removed = ::flock(fd, LOCK_EX | LOCK_NB) == 0 && names(path, fd) && ::unlink(path.c_str()) == 0;
  ::close(fd);
  return removed;
}

}  // namespace autodt::vcgan
