// Shows the progress events of a long command, the one progress printer of the CLI: a one-line bar
// on a terminal, JSON lines with --json, plain lines (a stage's start and end) otherwise, or nothing
// off a terminal for commands whose output is their file; and turns Ctrl-C into a cancellation.
#pragma once

#include <string>

#include "autodt/core/cancel.h"

namespace autodt::cli {

class ProgressDisplay {
public:
  // terminal: stderr is a terminal (the bar); lines_off_terminal: without one, print a line when a
  // stage starts and ends (false: print nothing).
  ProgressDisplay(bool json, bool terminal, bool lines_off_terminal = true)
      : json_(json), terminal_(terminal), lines_(lines_off_terminal) {}
  ProgressCallback callback();
  // Ends an open progress line.
  void finish();

private:
  void show(const ProgressEvent& e);
  bool json_, terminal_, lines_;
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
