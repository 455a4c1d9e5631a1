// The lock a training holds on its model folder, and on this process's one training slot.
#pragma once

#include <filesystem>

namespace autodt::vcgan {

// Taken before a training reads or writes its model folder and held until it returns. Throws
// autodt::Error, one line, when
//   - another training holds the folder, in another process or another thread of this one (the lock
//     file names the holder: pid, host and since when), whether or not the folder exists yet, so two
//     trainings into one new folder never both write it;
//   - another training runs in this process, into any folder, or this thread is inside one (a train
//     called from another's progress callback): trainings share torch's global random generator and
//     thread count, so two at once would each give a model that neither gives alone.
// The lock is an flock(2) on ".NAME.lock" beside the folder (its parent is created if missing, as
// the folder's own creation would): the system releases it when its process dies, however it dies,
// and the file is removed when the training ends (a return, an exception, a cancel, SIGTERM). A
// process killed before that (kill -9) leaves the file unheld: the next training of the folder takes
// it, and removes it when it ends, and opening the model removes it (remove_stale_training_lock).
class TrainingLock {
public:
  explicit TrainingLock(const std::filesystem::path& model_dir);
  ~TrainingLock();
  TrainingLock(const TrainingLock&) = delete;
  TrainingLock& operator=(const TrainingLock&) = delete;

private:
  std::filesystem::path path_;
  int fd_ = -1;
};

// Removes the lock file of model_dir that no live process holds (left by a training killed with
// kill -9); one that a training holds, in this process or another, stays. Returns whether a file was
// removed. Never throws: a lock file it cannot open or lock is left as it is.
bool remove_stale_training_lock(const std::filesystem::path& model_dir);

}  // namespace autodt::vcgan
