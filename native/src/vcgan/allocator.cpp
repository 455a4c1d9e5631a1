#include "vcgan/allocator.h"

#include <c10/core/Allocator.h>
#include <c10/core/CPUAllocator.h>

#include <sys/mman.h>

#include "autodt/core/memory.h"

#include <cstdlib>
#include <map>
#include <mutex>
#include <new>
#include <unordered_map>

namespace autodt::vcgan {
namespace {

constexpr size_t kCachedFrom = 1 << 20;           // smaller blocks go straight to malloc
constexpr size_t kGranule = 1 << 16;              // cached sizes are rounded up to 64 KB
constexpr size_t kMaxCached = size_t(3) << 30;    // free cached bytes kept at most
constexpr size_t kHugePage = size_t(2) << 20;     // blocks from this size go on transparent huge pages

class CachingCpuAllocator final : public c10::Allocator {
public:
  c10::DataPtr allocate(size_t bytes) const override {
    void* p = acquire(bytes);
    return {p, p, &release, c10::Device(c10::DeviceType::CPU)};
  }
  c10::DeleterFnPtr raw_deleter() const override { return &release; }

private:
  struct State {
    std::mutex mutex;
    std::multimap<size_t, void*> free_blocks;      // size -> block
    std::unordered_map<void*, size_t> block_size;  // every cached-size block handed out or free
    size_t free_bytes = 0;
  };
  static State& state() {
    static State* s = new State;  // never destroyed: tensors may be freed during static destruction
    return *s;
  }
  // A page fault costs microseconds (several on a virtual machine), so the first touch of a large
  // block of 4 KB pages costs more than the arithmetic done on it: large blocks are aligned to and
  // advised for 2 MB pages (where the kernel offers them; otherwise the advice is ignored). Null when the memory is not there.
  static void* try_raw(size_t bytes) {
    void* p = nullptr;
    const bool huge = bytes >= kHugePage;
    if (posix_memalign(&p, huge ? kHugePage : 64, bytes == 0 ? 64 : bytes) != 0) return nullptr;
#ifdef MADV_HUGEPAGE
    if (huge) madvise(p, bytes / kHugePage * kHugePage, MADV_HUGEPAGE);
#endif
    return p;
  }
  // Frees the cached blocks (s.mutex held): under an address-space limit they may be what keeps a
  // block of another size from being made.
  static void drop_cache(State& s) {
    for (const auto& [size, p] : s.free_blocks) {
      s.block_size.erase(p);
      std::free(p);
    }
    s.free_blocks.clear();
    s.free_bytes = 0;
  }
  // A block of `bytes`, from the cache emptied if need be; throws autodt::OutOfMemory naming the size.
  static void* raw(State& s, size_t bytes) {
    if (void* p = try_raw(bytes)) return p;
    drop_cache(s);
    if (void* p = try_raw(bytes)) return p;
    throw OutOfMemory(bytes);
  }
  static void* acquire(size_t bytes) {
    if (bytes < kCachedFrom) {
      if (void* p = try_raw(bytes)) return p;
      State& s = state();
      std::lock_guard<std::mutex> lock(s.mutex);
      return raw(s, bytes);
    }
    const size_t size = (bytes + kGranule - 1) / kGranule * kGranule;
    State& s = state();
    std::lock_guard<std::mutex> lock(s.mutex);
    auto it = s.free_blocks.find(size);
    if (it != s.free_blocks.end()) {
      void* p = it->second;
      s.free_blocks.erase(it);
      s.free_bytes -= size;
      return p;
    }
    void* p = raw(s, size);
    s.block_size[p] = size;
    return p;
  }
  static void release(void* p) {
    if (!p) return;
    State& s = state();
    std::lock_guard<std::mutex> lock(s.mutex);
    auto it = s.block_size.find(p);
    if (it == s.block_size.end()) {
      std::free(p);
      return;
    }
    const size_t size = it->second;
    if (s.free_bytes + size > kMaxCached) {
      s.block_size.erase(it);
      std::free(p);
      return;
    }
    s.free_blocks.emplace(size, p);
    s.free_bytes += size;
  }
};

}  // namespace

void install_caching_allocator() {
  prepare_blas_buffers();
  static CachingCpuAllocator* allocator = [] {
    auto* a = new CachingCpuAllocator;
    c10::SetCPUAllocator(a, /*priority=*/10);
    return a;
  }();
  (void)allocator;
}

}  // namespace autodt::vcgan
