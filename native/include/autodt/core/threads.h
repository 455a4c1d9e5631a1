// How many worker threads a call uses: the one resolution of every `threads` argument (the CLI's
// --threads, the Python module's threads=, TrainOptions / TransferOptions / the ACAP and LFD calls).
#pragma once

namespace autodt {

// The most threads any call accepts: more than that only costs (start-up, contention), never helps.
constexpr int kMaxThreads = 256;

// `requested` threads, or all cores for 0. Throws autodt::UsageError for a negative count or one
// above kMaxThreads.
int resolve_thread_count(int requested);

}  // namespace autodt
