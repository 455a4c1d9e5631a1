// autodt: automatic unpaired deformation transfer, command-line entry point.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include "autodt/core/error.h"
#include "autodt/io/staged_output.h"
#include "command.h"

namespace {

void print_overview() {
  std::cout << "usage: autodt COMMAND [ARGS] [--help]\n\n"
               "Automatic unpaired deformation transfer (Gao et al. 2018, VC-GAN).\n\ncommands:\n";
  for (const auto& [name, spec] : autodt::cli::commands()) {
    std::printf("  %-16s %s\n", name.c_str(), spec.summary.c_str());
  }
  std::cout << "\nRun 'autodt COMMAND --help' for a command's arguments.\n";
}

}  // namespace

int main(int argc, char** argv) {
  // Waiting OpenMP threads spin by default, taking the cores from the threads doing the work whenever
  // the machine is shared (a CycleGAN iteration at load 6: 5.2 s spinning, 2.1 s passive). OpenMP
  // reads the policy when the library loads, before main, so the process restarts itself once with
  // it set; a policy the user chose is kept, and a failed restart goes on with the default.
  if (std::getenv("OMP_WAIT_POLICY") == nullptr) {
    setenv("OMP_WAIT_POLICY", "passive", 1);
    execv("/proc/self/exe", argv);
  }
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
    return spec.run(args);
  } catch (const autodt::UsageError& e) {
    std::cerr << "autodt " << name << ": " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "autodt " << name << ": " << e.what() << "\n";
    return 1;
  }
}
