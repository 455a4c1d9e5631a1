#include "command.h"

#include <climits>
#include <map>

#include "autodt/core/error.h"
#include "autodt/core/threads.h"

namespace autodt::cli {
namespace {

std::map<std::string, CommandSpec>& registry() {
  static std::map<std::string, CommandSpec> instance;
  return instance;
}

}  // namespace

bool register_command(CommandSpec spec) {
  const std::string name = spec.name;
  registry().emplace(name, std::move(spec));
  return true;
}

const std::map<std::string, CommandSpec>& commands() { return registry(); }

std::optional<std::string> Args::get(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end() || it->second.empty()) return std::nullopt;
  return it->second.back();
}

std::string Args::get_or(const std::string& name, const std::string& fallback) const {
  return get(name).value_or(fallback);
}

long Args::get_int(const std::string& name, long fallback, long min, long max) const {
  auto value = get(name);
  if (!value) return fallback;
  std::size_t used = 0;
  long parsed = 0;
  try {
    parsed = std::stol(*value, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != value->size()) throw UsageError("--" + name + " needs an integer, got '" + *value + "'");
  if (parsed < min || parsed > max)
    throw UsageError("--" + name + " must be between " + std::to_string(min) + " and " + std::to_string(max) +
                     ", got " + *value);
  return parsed;
}

double Args::get_double(const std::string& name, double fallback) const {
  auto value = get(name);
  if (!value) return fallback;
  std::size_t used = 0;
  double parsed = 0;
  try {
    parsed = std::stod(*value, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != value->size()) throw UsageError("--" + name + " needs a number, got '" + *value + "'");
  return parsed;
}

std::string Args::required(const std::string& name) const {
  auto value = get(name);
  if (!value) throw UsageError("missing --" + name);
  return *value;
}

const std::vector<std::string>& Args::all(const std::string& name) const {
  static const std::vector<std::string> none;
  auto it = values_.find(name);
  return it == values_.end() ? none : it->second;
}

Args parse_args(const CommandSpec& spec, const std::vector<std::string>& argv) {
  Args args;
  bool options_done = false;
  for (std::size_t i = 0; i < argv.size(); ++i) {
    const std::string& token = argv[i];
    if (!options_done && token == "--") {
      options_done = true;
      continue;
    }
    if (options_done || token.size() < 3 || token.compare(0, 2, "--") != 0) {
      args.positional.push_back(token);
      continue;
    }
    std::string name = token.substr(2);
    std::optional<std::string> inline_value;
    if (auto eq = name.find('='); eq != std::string::npos) {
      inline_value = name.substr(eq + 1);
      name = name.substr(0, eq);
    }
    const OptionSpec* option = nullptr;
    for (const auto& o : spec.options)
      if (o.name == name) option = &o;
    if (!option) throw UsageError("unknown option --" + name + " (see autodt " + spec.name + " --help)");
    if (!option->repeatable && args.has(name)) throw UsageError("--" + name + " given twice");
    if (!option->takes_value) {
      if (inline_value) throw UsageError("--" + name + " takes no value");
      args.add(name, "1");
    } else if (inline_value) {
      args.add(name, *inline_value);
    } else {
      if (i + 1 >= argv.size()) throw UsageError("--" + name + " needs a value");
      args.add(name, argv[++i]);
    }
  }
  const int n = static_cast<int>(args.positional.size());
  if (n < spec.min_positional) throw UsageError("missing arguments (see autodt " + spec.name + " --help)");
  if (spec.max_positional >= 0 && n > spec.max_positional)
    throw UsageError("unexpected argument '" + args.positional[spec.max_positional] + "' (see autodt " +
                     spec.name + " --help)");
  return args;
}

int thread_count(const Args& args) {
  return resolve_thread_count(static_cast<int>(args.get_int("threads", 0, 1, kMaxThreads)));
}

std::vector<std::string> obj_output_names(const std::vector<std::filesystem::path>& paths,
                                          const std::vector<std::string>& names) {
  std::map<std::string, std::size_t> first;
  std::vector<std::string> out;
  const auto input = [&](std::size_t k) { return k < paths.size() ? paths[k].string() : names[k]; };
  for (std::size_t k = 0; k < names.size(); ++k) {
    out.push_back(std::filesystem::path(names[k]).stem().string() + ".obj");
    const auto [it, fresh] = first.emplace(out.back(), k);
    if (!fresh) {
      throw UsageError("inputs " + input(it->second) + " and " + input(k) + " would both be written as " + out.back() +
                       " (rename one, or transfer them in two runs)");
    }
  }
  return out;
}

}  // namespace autodt::cli
