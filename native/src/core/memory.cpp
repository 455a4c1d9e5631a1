#include "autodt/core/memory.h"

#include <dlfcn.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <new>
#include <vector>

namespace autodt {
namespace {

constexpr std::size_t kMB = std::size_t{1} << 20;
// OpenBLAS's buffer (BUFFER_SIZE of its x86-64 build, 128 MB) and the page it adds.
constexpr std::size_t kBlasBuffer = 128 * kMB + 4096;

std::mutex g_activity_mutex;
std::string g_activity = "starting";

std::string current_activity() {
  const std::lock_guard<std::mutex> lock(g_activity_mutex);
  return g_activity;
}

std::size_t mapped_bytes() {
  long pages = 0;
  if (FILE* statm = std::fopen("/proc/self/statm", "r")) {
    if (std::fscanf(statm, "%ld", &pages) != 1) pages = 0;
    std::fclose(statm);
  }
  return static_cast<std::size_t>(pages) * static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
}

// What is mapped when the message is made, after the failed step let go of its memory, plus the
// request: an estimate from below.
std::string needs_text(std::size_t request_bytes) {
  const std::size_t needs = (mapped_bytes() + request_bytes) / kMB + 1;
  rlimit limit{};
  if (getrlimit(RLIMIT_AS, &limit) != 0 || limit.rlim_cur == RLIM_INFINITY)
    return "needs about " + std::to_string(needs) + " MB";
  const std::size_t allowed = static_cast<std::size_t>(limit.rlim_cur) / kMB;
  if (needs <= allowed)
    return "needs more than the " + std::to_string(allowed) + " MB of address space the limit (ulimit -v) allows";
  return "needs about " + std::to_string(needs) + " MB of address space, the limit (ulimit -v) is " +
         std::to_string(allowed) + " MB";
}

std::string message_for(std::size_t request_bytes, const std::string& activity) {
  return "out of memory while " + activity + ": " + needs_text(request_bytes);
}

// libtorch's "you tried to allocate 123 bytes", or 0.
std::size_t torch_request(const std::string& what) {
  const std::string key = "tried to allocate ";
  const std::size_t at = what.find(key);
  return at == std::string::npos ? 0 : std::strtoull(what.c_str() + at + key.size(), nullptr, 10);
}

}  // namespace

OutOfMemory::OutOfMemory(std::size_t request_bytes) : Error(message_for(request_bytes, current_activity())) {}
OutOfMemory::OutOfMemory(std::size_t request_bytes, const std::string& activity)
    : Error(message_for(request_bytes, activity)) {}

void note_activity(const std::string& activity) {
  const std::lock_guard<std::mutex> lock(g_activity_mutex);
  g_activity = activity;
}

std::string out_of_memory_message(const std::exception& e) {
  if (dynamic_cast<const OutOfMemory*>(&e) != nullptr) return e.what();
  if (dynamic_cast<const std::bad_alloc*>(&e) != nullptr) return message_for(0, current_activity());
  const std::string what = e.what();
  // libtorch's DefaultCPUAllocator: "can't allocate memory: you tried to allocate N bytes".
  if (what.find("can't allocate memory") != std::string::npos) return message_for(torch_request(what), current_activity());
  return "";
}

bool address_space_allows(std::size_t bytes) {
  void* room = mmap(nullptr, bytes, PROT_NONE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
  if (room == MAP_FAILED) return false;
  munmap(room, bytes);
  return true;
}

void prepare_blas_buffers() {
  static std::once_flag once;
  std::call_once(once, [] {
    rlimit limit{};
    if (getrlimit(RLIMIT_AS, &limit) != 0 || limit.rlim_cur == RLIM_INFINITY) return;
    using Sgemm = void (*)(const char*, const char*, const int*, const int*, const int*, const float*, const float*,
                           const int*, const float*, const int*, const float*, float*, const int*);
    const auto sgemm = reinterpret_cast<Sgemm>(dlsym(RTLD_DEFAULT, "sgemm_"));
    if (sgemm == nullptr || dlsym(RTLD_DEFAULT, "openblas_get_config") == nullptr) return;
    if (!address_space_allows(kBlasBuffer)) throw OutOfMemory(kBlasBuffer);
    // One multiplication, large enough for OpenBLAS's general path (small ones have kernels of
    // their own), which maps the buffer; it is kept for the later ones.
    const int n = 128;
    const std::vector<float> a(n * n, 1.0f);
    std::vector<float> c(n * n, 0.0f);
    const float one = 1.0f, zero = 0.0f;
    sgemm("N", "N", &n, &n, &n, &one, a.data(), &n, a.data(), &n, &zero, c.data(), &n);
  });
}

}  // namespace autodt
