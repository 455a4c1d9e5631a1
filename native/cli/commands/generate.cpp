// autodt generate PAIR --output DIR: a synthetic character pair with ground truth.
#include <cstdio>
#include <iostream>

#include <nlohmann/json.hpp>

#include "autodt/synth/synthetic.h"
#include "autodt/io/json_text.h"
#include "command.h"

namespace autodt::cli {
namespace {

int run_generate(const Args& args) {
  synth::PairOptions options;
  options.seed = static_cast<std::uint64_t>(args.get_int("seed", 1, 0));
  options.train = static_cast<int>(args.get_int("train", 60, 2, 100000));
  options.test = static_cast<int>(args.get_int("test", 20, 1, 100000));
  options.walk = static_cast<int>(args.get_int("walk", 48, 0, 100000));
  options.density = args.get_double("density", 1.0);
  const std::string output = args.required("output");
  const synth::SyntheticPair pair = synth::make_pair(args.positional[0], options);
  synth::write_pair(pair, output);
  if (args.has("json")) {
    nlohmann::json j = {{"pair", pair.name},
                        {"seed", pair.seed},
                        {"output", output},
                        {"source_vertices", pair.source.rest.V.rows()},
                        {"target_vertices", pair.target.rest.V.rows()},
                        {"density", options.density},
                        {"train", options.train},
                        {"test", options.test},
                        {"walk", pair.walk.size()}};
    std::cout << json_text(j) << "\n";
  } else {
    std::printf("%s (seed %llu): %s %ld vertices, %s %ld vertices; %d training shapes per side, %d test shapes\n",
                pair.name.c_str(), static_cast<unsigned long long>(pair.seed), pair.source.name.c_str(),
                static_cast<long>(pair.source.rest.V.rows()), pair.target.name.c_str(),
                static_cast<long>(pair.target.rest.V.rows()), options.train, options.test);
    std::printf("wrote %s/{source_train,target_train,source_test,target_truth%s}, synthetic.json\n", output.c_str(),
                pair.walk.empty() ? "" : ",source_walk,target_walk_truth");
  }
  return 0;
}

}  // namespace

AUTODT_REGISTER_COMMAND((CommandSpec{
    "generate",
    "a synthetic character pair with ground truth (bars, quadrupeds, builds, parts, elephant)",
    "usage: autodt generate PAIR --output DIR [--seed N] [--train N] [--test N] [--walk N]\n"
    "                       [--density X] [--json]\n\n"
    "PAIR is one of\n"
    "  bars        a round tube and a square bar, bending and twisting (under 1k vertices each, instant)\n"
    "  quadrupeds  a slender long-legged and a stout short-legged animal (about 4.8k and 6.4k vertices,\n"
    "              one closed surface each), walking and galloping with random joint perturbations\n"
    "  builds      the same skeleton and poses on characters of very different build: a lanky\n"
    "              long-legged, long-necked animal (about 5k vertices) and a heavy one on short thick\n"
    "              legs with a big head, a trunk and a short tail (about 7k vertices)\n"
    "  parts       the quadrupeds made of 8 parts each: the body, two eyes set into the head, a hoof\n"
    "              around each foot and a collar around the neck, separate closed surfaces skinned to\n"
    "              the one skeleton (for characters of several parts: autodt info counts them)\n"
    "The two characters share a skeleton and a pose space but not their meshes. Writes into DIR:\n"
    "  source_train/  target_train/   training poses, drawn independently for each side (000.obj is\n"
    "                                 the rest pose of each)\n"
    "  source_test/   target_truth/   test poses: the target posed with exactly each source pose's joint\n"
    "                                 angles (the answer a transfer should give)\n"
    "  source_walk/   target_walk_truth/  (all but bars) one smooth walk cycle of --walk frames,\n"
    "                                 on both characters (for measuring jitter: autodt evaluate --sequence)\n"
    "  synthetic.json                 generator version, seed, skeletons and every pose's parameters\n"
    "DIR is replaced whole (only when empty or an earlier output of this command). Deterministic: the\n"
    "same seed gives the same files.\n\n"
    "  --output DIR  where to write (required)\n"
    "  --seed N      random seed (default 1)\n"
    "  --train N     shapes per training set (default 60, at least 2)\n"
    "  --test N      test shapes (default 20)\n"
    "  --walk N      frames of the walk cycle (default 48; 0: none)\n"
    "  --density X   vertex count relative to the default (default 1; 0.1..100): the quadrupeds reach\n"
    "                about 100k vertices each at 16 (stout) to 22 (slender); same skeletons and poses\n"
    "  --json        print a JSON summary\n",
    {{"output"}, {"seed"}, {"train"}, {"test"}, {"walk"}, {"density"}, {"json", false}},
    1,
    1,
    run_generate}));

}  // namespace autodt::cli
