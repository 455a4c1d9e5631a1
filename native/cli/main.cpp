// autodt: automatic unpaired deformation transfer, command-line entry point.
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <iostream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "autodt/core/error.h"
#include "autodt/core/memory.h"
#include "autodt/io/staged_output.h"
#include "command.h"

namespace {

bool address_space_limited() {
  rlimit limit{};
  return getrlimit(RLIMIT_AS, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY;
}

// OpenBLAS (0.3.21) maps a buffer of 128 MB for each of its threads when it loads, and one more at
// the first multiplication; when a map fails it retries forever. Under an address-space limit
// (ulimit -v) that was a hang before main or in training, so OpenBLAS gets one thread there (with
// one it never maps more for more OpenMP threads), the room for its buffer and for the libraries'
// start-up (measured 171 MB in all, from here to main, on Debian 12's libtorch) is checked before
// any library initialises, and the networks make the buffer for multiplications before their first
// use (autodt::prepare_blas_buffers).
constexpr std::size_t kMB = std::size_t{1} << 20;
constexpr std::size_t kRoomToStart = 192 * kMB;

// The entry of `envp` that sets the variable `entry` names ("NAME=value"), or nullptr.
char** environment_entry(char** envp, std::string_view entry) {
  const std::string_view name = entry.substr(0, entry.find('='));
  for (char** e = envp; *e != nullptr; ++e)
    if (std::strncmp(*e, name.data(), name.size()) == 0 && (*e)[name.size()] == '=') return e;
  return nullptr;
}

// Runs before the libraries' initialisers (the executable's .preinit_array): libgomp and OpenBLAS
// read the environment when they load. A variable set here would be lost (libc's initialisation,
// which comes next, takes the environment the process started with), so the process starts again
// with them, before any library has initialised; a failed restart goes on without them.
void prepare_environment(int, char** argv, char** envp) {
  const bool limited = address_space_limited();
  if (limited) {
    void* room = mmap(nullptr, kRoomToStart, PROT_NONE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
    if (room == MAP_FAILED) {
      rlimit limit{};
      getrlimit(RLIMIT_AS, &limit);
      long pages = 0;
      if (FILE* statm = std::fopen("/proc/self/statm", "r")) {
        if (std::fscanf(statm, "%ld", &pages) != 1) pages = 0;
        std::fclose(statm);
      }
      const std::size_t mapped = static_cast<std::size_t>(pages) * static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
      std::fprintf(stderr,
                   "autodt: out of memory while starting: needs about %zu MB of address space, the limit (ulimit -v) "
                   "is %zu MB\n",
                   (mapped + kRoomToStart) / kMB + 1, static_cast<std::size_t>(limit.rlim_cur / kMB));
      _exit(1);
    }
    munmap(room, kRoomToStart);
  }
  // Waiting OpenMP threads spin by default, taking the cores from the threads doing the work whenever
  // the machine is shared (a CycleGAN iteration at load 6: 5.2 s spinning, 2.1 s passive).
  // OpenBLAS's OpenMP build sizes its start-up buffers by OMP_NUM_THREADS; the commands set their
  // OpenMP thread count themselves (--threads), so only OpenBLAS keeps one. The wait policy the user
  // set is kept; under a limit the thread counts are 1 whatever was set (OMP_NUM_THREADS=2, as the
  // test command exports, hung at 0.9 GB).
  static char wait_policy[] = "OMP_WAIT_POLICY=passive";
  static char blas_threads[] = "OPENBLAS_NUM_THREADS=1";
  static char omp_threads[] = "OMP_NUM_THREADS=1";
  const std::pair<char*, bool> wanted[] = {{wait_policy, false}, {blas_threads, true}, {omp_threads, true}};
  std::size_t count = 0;
  while (envp[count] != nullptr) ++count;
  char** environment = static_cast<char**>(std::calloc(count + 4, sizeof(char*)));
  if (environment == nullptr) return;
  std::memcpy(environment, envp, count * sizeof(char*));
  bool changed = false;
  for (const auto& [entry, only_limited] : wanted) {
    if (only_limited && !limited) continue;
    char** existing = environment_entry(environment, entry);
    if (existing == nullptr) {
      environment[count++] = entry;
      changed = true;
    } else if (only_limited && std::strcmp(*existing, entry) != 0) {
      *existing = entry;
      changed = true;
    }
  }
  if (changed) execve("/proc/self/exe", argv, environment);
  std::free(environment);
}

__attribute__((section(".preinit_array"), used)) void (*const prepare_environment_first)(int, char**, char**) =
    prepare_environment;

void print_overview() {
  std::cout << "usage: autodt COMMAND [ARGS] [--help]\n\n"
               "Automatic unpaired deformation transfer (Gao et al. 2018, VC-GAN).\n\ncommands:\n";
  for (const auto& [name, spec] : autodt::cli::commands()) {
    std::printf("  %-16s %s\n", name.c_str(), spec.summary.c_str());
  }
  std::cout << "\nRun 'autodt COMMAND --help' for a command's arguments.\n";
}

}  // namespace

// An exception that escaped where it cannot be caught (an OpenMP region, a destructor): out of
// memory is still one line; anything else aborts as before, with its message.
[[noreturn]] void on_uncaught_exception() {
  std::string line = "internal error";
  try {
    if (const std::exception_ptr e = std::current_exception()) std::rethrow_exception(e);
  } catch (const std::exception& e) {
    const std::string oom = autodt::out_of_memory_message(e);
    if (!oom.empty()) {
      std::fprintf(stderr, "autodt: %s\n", oom.c_str());
      std::_Exit(1);
    }
    line = e.what();
  } catch (...) {
  }
  std::fprintf(stderr, "autodt: internal error: %s\n", line.c_str());
  std::abort();
}

int main(int argc, char** argv) {
  std::set_terminate(on_uncaught_exception);
  autodt::remove_temporaries_on_termination();
  std::vector<std::string> rest(argv + std::min(argc, 2), argv + argc);
  if (argc < 2) {
    print_overview();
    return 2;
  }
  const std::string name = argv[1];
  if (name == "--help" || name == "-h" || name == "help") {
    print_overview();
    return 0;
  }
  const auto& all = autodt::cli::commands();
  auto it = all.find(name);
  if (it == all.end()) {
    std::cerr << "autodt: unknown command '" << name << "' (see autodt --help)\n";
    return 2;
  }
  const auto& spec = it->second;
  for (const auto& token : rest) {
    if (token == "--") break;
    if (token == "--help" || token == "-h") {
      std::cout << spec.usage;
      if (!spec.usage.empty() && spec.usage.back() != '\n') std::cout << '\n';
      return 0;
    }
  }
  try {
    const auto args = autodt::cli::parse_args(spec, rest);
    autodt::note_activity("running " + name);
    return spec.run(args);
  } catch (const autodt::UsageError& e) {
    std::cerr << "autodt " << name << ": " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    const std::string oom = autodt::out_of_memory_message(e);
    std::cerr << "autodt " << name << ": " << (oom.empty() ? e.what() : oom) << "\n";
    return 1;
  }
}
