// The `autodt` CLI's command registry and argument parsing.
//
// Each command lives in commands/<name>.cpp and registers itself with AUTODT_REGISTER_COMMAND; the
// commands are compiled into the executable itself (not a static library), so registration always
// runs. Exit codes: 0 success, 2 usage error (autodt::UsageError, bad arguments), 1 any other failure.
#pragma once

#include <climits>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace autodt::cli {

struct OptionSpec {
  std::string name;         // without the leading "--"
  bool takes_value = true;  // false: a flag
  bool repeatable = false;  // may be given several times (values collected in order)
};

class Args {
public:
  std::vector<std::string> positional;

  bool has(const std::string& name) const { return values_.count(name) > 0; }
  // The option's value, or nullopt when it was not given.
  std::optional<std::string> get(const std::string& name) const;
  std::string get_or(const std::string& name, const std::string& fallback) const;
  // The value as an integer or number; throws UsageError naming the option when it is not one or
  // lies outside [min, max].
  long get_int(const std::string& name, long fallback, long min = LONG_MIN, long max = LONG_MAX) const;
  double get_double(const std::string& name, double fallback) const;
  // The option's value; throws UsageError when the option is missing.
  std::string required(const std::string& name) const;
  const std::vector<std::string>& all(const std::string& name) const;

  void add(const std::string& name, std::string value) { values_[name].push_back(std::move(value)); }

private:
  std::map<std::string, std::vector<std::string>> values_;
};

struct CommandSpec {
  std::string name;
  std::string summary;  // one line for `autodt --help`
  std::string usage;    // the full `--help` text: synopsis, arguments, options
  std::vector<OptionSpec> options;
  int min_positional = 0;
  int max_positional = 0;  // -1: unlimited
  std::function<int(const Args&)> run;
};

bool register_command(CommandSpec spec);
const std::map<std::string, CommandSpec>& commands();

// Parses argv (after the command name) against the spec; throws UsageError.
Args parse_args(const CommandSpec& spec, const std::vector<std::string>& argv);

// The number of worker threads for `--threads N` (default: all cores); also applied to libtorch and
// OpenMP where they are used.
int thread_count(const Args& args);

// The file each input shape's result is written as: its name with the extension .obj, one per
// input, in order. Throws autodt::UsageError naming both inputs when two would be written as one file
// (a/001.obj and b/001.obj, or 001.ply beside 001.obj), before any work is done.
//   paths  the inputs' paths (for the message; may be empty), names  their file names
std::vector<std::string> obj_output_names(const std::vector<std::filesystem::path>& paths,
                                          const std::vector<std::string>& names);

}  // namespace autodt::cli

#define AUTODT_CLI_CONCAT_(a, b) a##b
#define AUTODT_CLI_CONCAT(a, b) AUTODT_CLI_CONCAT_(a, b)
// Registers the CommandSpec returned by the expression at program start.
#define AUTODT_REGISTER_COMMAND(spec_expression)                                        \
  static const bool AUTODT_CLI_CONCAT(autodt_command_registered_, __LINE__) =          \
      ::autodt::cli::register_command(spec_expression)
