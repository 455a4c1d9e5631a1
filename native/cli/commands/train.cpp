// autodt train: trains a VC-GAN model of a source set -> a target set into a model folder.
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>

#include "autodt/core/error.h"
#include "autodt/mesh/shape_set.h"
#include "autodt/vcgan/model.h"
#include "autodt/vcgan/train.h"
#include "autodt/io/json_text.h"
#include "command.h"
#include "progress_display.h"

namespace autodt::cli {
namespace {

std::vector<std::pair<std::string, std::string>> read_pairs(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw UsageError("cannot read the pairs file " + path);
  std::vector<std::pair<std::string, std::string>> pairs;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    const auto comma = line.find(',');
    if (comma == std::string::npos || comma == 0 || comma + 1 == line.size()) {
      throw UsageError("pairs file " + path + " line " + std::to_string(number) + ": expected source_file,target_file");
    }
    pairs.push_back({line.substr(0, comma), line.substr(comma + 1)});
  }
  if (pairs.empty()) throw UsageError("pairs file " + path + " lists no pairs");
  return pairs;
}

// The parameter table as text columns, or as the Markdown table README.md holds (--markdown).
// What a cancelled training kept, truthfully: the model folder is made only once both sets are
// prepared (a cancel before that saves nothing), and a stage is kept only once it finished.
std::string cancelled_message(const std::string& model) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(fs::path(model) / "manifest.json", ec))
    return "cancelled before any stage finished: nothing was saved (" + model +
           (fs::exists(model, ec) ? " holds no model)" : " was not created)");
  std::vector<std::string> finished;
  try {
    finished = read_model_info(model).finished_stages;
  } catch (const Error& e) {
    return std::string("cancelled; ") + e.what();
  }
  if (finished.empty())
    return "cancelled before any stage finished: " + model + " holds its rest meshes only (continue with --resume)";
  std::string stages;
  for (const auto& name : finished) stages += (stages.empty() ? "" : ", ") + name;
  return "cancelled; the stages finished are saved in " + model + " (" + stages + "; continue with --resume)";
}

void print_params(bool markdown) {
  const TrainConfig fast = preset_config(Preset::fast), paper = preset_config(Preset::paper),
                    tiny = preset_config(Preset::tiny);
  if (markdown) {
    std::printf("| key | fast | paper | tiny | allowed | meaning |\n|---|---|---|---|---|---|\n");
    for (const auto& p : parameters()) {
      std::printf("| `%s` | %s | %s | %s | %s | %s |\n", p.key.c_str(), format_parameter(fast, p.key).c_str(),
                  format_parameter(paper, p.key).c_str(), format_parameter(tiny, p.key).c_str(),
                  allowed_values(p).c_str(), p.meaning.c_str());
    }
    return;
  }
  std::printf("%-22s %8s %8s %8s  %-36s %s\n", "key", "fast", "paper", "tiny", "allowed", "meaning");
  for (const auto& p : parameters()) {
    std::printf("%-22s %8s %8s %8s  %-36s %s\n", p.key.c_str(), format_parameter(fast, p.key).c_str(),
                format_parameter(paper, p.key).c_str(), format_parameter(tiny, p.key).c_str(),
                allowed_values(p).c_str(), p.meaning.c_str());
  }
}

int run_train(const Args& args) {
  if (args.has("list-params")) {
    print_params(args.has("markdown"));
    return 0;
  }
  TrainOptions options;
  options.config = preset_config(parse_preset(args.get_or("preset", "fast")));
  for (const auto& kv : args.all("set")) apply_override(options.config, kv);
  options.seed = static_cast<unsigned long>(args.get_int("seed", 0, 0));
  options.threads = thread_count(args);
  if (args.has("pairs")) options.semantic_pairs = read_pairs(*args.get("pairs"));
  const std::string model = args.required("model");

  const bool json = args.has("json");
  ProgressDisplay display(json, isatty(STDERR_FILENO) != 0);
  ScopedInterrupt interrupt;
  try {
    // Reading sets of thousands of files takes seconds: shown, and Ctrl-C obeyed, as in training.
    const ShapeSet source = load_shape_set(args.required("source"), {}, display.callback(), &interrupt.token());
    const ShapeSet target = load_shape_set(args.required("target"), {}, display.callback(), &interrupt.token());
    options.rest_source = resolve_rest_index(source, args.get_or("rest-source", "0"));
    options.rest_target = resolve_rest_index(target, args.get_or("rest-target", "0"));
    const TrainResult r = train_model(source, target, model, options, display.callback(), &interrupt.token(),
                                      args.has("resume"));
    display.finish();
    if (json) {
      nlohmann::json j = {{"event", "done"},
                          {"model", model},
                          {"stages_run", r.stages_run},
                          {"networks_left_out", r.networks_left_out},
                          {"transfer_method", r.transfer_method},
                          {"candidate_errors", r.candidate_errors},
                          {"candidate_agreement", r.candidate_agreement},
                          {"choice_by_agreement", r.choice_by_agreement},
                          {"choice_refines", r.choice_refines},
                          {"validation_pairs", r.validation_pairs},
                          {"stage_seconds", r.stage_seconds},
                          {"final_losses", r.final_losses}};
      std::cout << json_text(j) << std::endl;
    } else {
      for (const auto& s : r.stages_run) std::printf("%-12s %8.1f s\n", s.c_str(), r.stage_seconds.at(s));
      if (!r.candidate_errors.empty()) {
        const std::string refined = "error against " + r.choice_refines + ", which it refines where " +
                                    r.choice_refines + " misses the examples' motion (the agreement chose " + r.choice_refines + ")";
        std::printf("\nchoice on %d held-out pairs, by %s:\n  %-10s %9s %9s\n", r.validation_pairs,
                    !r.choice_refines.empty() ? refined.c_str()
                    : r.choice_by_agreement   ? "agreement (no other candidate's results agree as well with their sources, "
                                                "or of those that do, the one fitted to no partner)"
                                              : "error (among the candidates whose agreement is the best up to chance)",
                    "candidate", "error", "agreement");
        for (const auto& [name, error] : r.candidate_errors) {
          const auto agreement = r.candidate_agreement.find(name);
          std::printf("  %-10s %9.5f %9.2f%s\n", name.c_str(), error,
                      agreement == r.candidate_agreement.end() ? 0.0 : agreement->second,
                      name == r.transfer_method ? "  <- chosen" : "");
        }
        std::printf("  (error: mean rigid error against each source shape's partner; agreement: how the results'\n"
                    "   views changed from rest against the sources', the partners' 1)\n");
      }
      if (r.networks_left_out) {
        std::printf("the networks were left out (direct transfer fits, direct.networks 0; --resume --set "
                    "direct.networks=1 adds them)\n");
      }
      if (r.stages_run.empty()) {
        std::printf("nothing to do: every stage of %s is finished\n", model.c_str());
      }
      std::printf("model: %s (transfer goes %s)\n", model.c_str(), r.transfer_method.c_str());
    }
  } catch (const Cancelled&) {
    display.finish();
    throw Error(cancelled_message(model));
  }
  return 0;
}

}  // namespace

AUTODT_REGISTER_COMMAND((CommandSpec{
    "train",
    "train a deformation-transfer model (VAEs, SimNet, CycleGAN) from two shape sets",
    "usage: autodt train --source SET --target SET --model DIR [options]\n\n"
    "Trains VC-GAN (Gao et al. 2018) from two unpaired shape sets, each a folder of meshes with one\n"
    "connectivity: a VAE per set, SimNet on light field distances, then the latent CycleGAN. Each\n"
    "finished stage is saved in DIR at once; Ctrl-C cancels and keeps what was finished.\n\n"
    "  --source SET         the source shapes (folder, natural order)\n"
    "  --target SET         the target shapes\n"
    "  --model DIR          the model folder to create (must be new or empty unless --resume)\n"
    "  --preset NAME        fast (default: minutes on a laptop CPU), paper (the paper's iteration\n"
    "                       counts and batch sizes), tiny (tests)\n"
    "  --set KEY=VALUE      override one hyperparameter (repeatable; VALUE a number, or auto where\n"
    "                       --list-params says so); --list-params lists them all with their ranges\n"
    "  --seed N             random seed (default 0); the same seed and --threads give the same model\n"
    "  --threads N          worker threads (default: all cores)\n"
    "  --rest-source I|FILE the rest shape of the source set (index or file name, default 0)\n"
    "  --rest-target I|FILE the rest shape of the target set (default 0)\n"
    "  --pairs FILE         semantic transfer: lines 'source_file,target_file' naming corresponding\n"
    "                       shapes (section 5.3); replaces the light field distances\n"
    "  --resume             continue the model in DIR after its last finished stage (same sets and\n"
    "                       options required)\n"
    "  --json               JSON lines on stdout: {\"event\":\"progress\",stage,iteration,total,losses,\n"
    "                       elapsed_s,eta_s}, {\"event\":\"message\",stage,message}, then {\"event\":\"done\"}\n"
    "  --list-params        print every hyperparameter with its preset values and allowed values, and\n"
    "                       exit (with --markdown: as the table in README.md)\n",
    {{"source"},
     {"target"},
     {"model"},
     {"preset"},
     {"set", true, true},
     {"seed"},
     {"threads"},
     {"rest-source"},
     {"rest-target"},
     {"pairs"},
     {"resume", false},
     {"json", false},
     {"list-params", false},
     {"markdown", false}},
    0,
    0,
    run_train}));

}  // namespace autodt::cli
