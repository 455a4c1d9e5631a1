// Out of memory as one line: "out of memory while <activity>: needs about N MB", from every entry
// point, instead of an abort (an uncaught std::bad_alloc) or a file blamed for it.
#pragma once

#include <cstddef>
#include <exception>
#include <string>

#include "autodt/core/error.h"

namespace autodt {

// An allocation of `request_bytes` failed. The message names the activity noted last
// (note_activity), the address space the process would need (what it has mapped plus the request)
// and, under one, the limit (ulimit -v).
class OutOfMemory : public Error {
public:
  explicit OutOfMemory(std::size_t request_bytes);
  // The same, naming `activity` ("reading F") instead of the one noted last.
  OutOfMemory(std::size_t request_bytes, const std::string& activity);
};

// What the process is doing, for an out-of-memory message ("training stage vae_target", "reading
// F"); the last noted wins (thread-safe).
void note_activity(const std::string& activity);

// The one-line message when `e` is an out-of-memory failure (OutOfMemory, std::bad_alloc, or
// libtorch's allocation failure, whose size it reads from the text); empty otherwise.
std::string out_of_memory_message(const std::exception& e);

// True when `bytes` more of address space can be mapped now (a probe, not a reservation).
bool address_space_allows(std::size_t bytes);

// OpenBLAS (0.3.21) retries forever when it cannot map one of its 128 MB buffers, so under an
// address-space limit the buffer it keeps for multiplications is made here, at the start, after
// checking the room for it: throws OutOfMemory when there is none. Without a limit, or without
// OpenBLAS, nothing is done. Call once before the first use of the networks (both entry points do).
void prepare_blas_buffers();

}  // namespace autodt
