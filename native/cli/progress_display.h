// Shows the progress events of a long command: a one-line bar on a terminal, JSON lines with --json,
// plain lines otherwise; and turns Ctrl-C into a cancellation.
#pragma once

#include <string>

#include "autodt/core/cancel.h"

namespace autodt::cli {

class ProgressDisplay {
public:
  ProgressDisplay(bool json, bool terminal) : json_(json), terminal_(terminal) {}
  ProgressCallback callback();
  // Ends an open progress line.
  void finish();

private:
  void show(const ProgressEvent& e);
  bool json_, terminal_;
  bool line_open_ = false;
  std::string last_stage_;
};

// While alive, SIGINT cancels token() (a second SIGINT ends the process as usual).
class ScopedInterrupt {
public:
  ScopedInterrupt();
  ~ScopedInterrupt();
  const CancelToken& token() const;
};

}  // namespace autodt::cli
