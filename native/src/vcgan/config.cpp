// The presets and the parameter table. "paper" is section 4.2 of Gao et al. 2018; "fast" is ours,
// chosen from measurements on this project's 2-core benchmark machine (scripts/bench-train.sh):
// early stopping on held-out shapes replaces fixed VAE schedules and the later stages run far fewer
// iterations; "tiny" keeps the test suite quick.
#include "autodt/vcgan/config.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <type_traits>

#include "autodt/core/error.h"

namespace autodt {
namespace {

// A row of the table with the typed access to its field.
struct Entry {
  Parameter parameter;
  std::function<std::optional<double>(const TrainConfig&)> get;
  std::function<void(TrainConfig&, std::optional<double>)> put;  // the value already checked
};

template <class T>
constexpr ParameterType type_of() {
  if constexpr (std::is_same_v<T, int>) return ParameterType::integer;
  else if constexpr (std::is_same_v<T, bool>) return ParameterType::flag;
  else if constexpr (std::is_same_v<T, double>) return ParameterType::real;
  else {
    static_assert(std::is_same_v<T, std::optional<double>>);
    return ParameterType::real_or_auto;
  }
}

template <class Group, class T>
Entry field(std::string key, Group TrainConfig::*group, T Group::*member, double min, double max, std::string meaning) {
  Entry e;
  e.parameter = Parameter{std::move(key), std::move(meaning), type_of<T>(), min, max};
  e.get = [group, member](const TrainConfig& c) -> std::optional<double> {
    const T& v = c.*group.*member;
    if constexpr (std::is_same_v<T, std::optional<double>>) return v;
    else return static_cast<double>(v);
  };
  e.put = [group, member](TrainConfig& c, std::optional<double> v) {
    T& out = c.*group.*member;
    if constexpr (std::is_same_v<T, std::optional<double>>) out = v;
    else if constexpr (std::is_same_v<T, bool>) out = *v != 0;
    else out = static_cast<T>(*v);
  };
  return e;
}

const std::vector<Entry>& table() {
  using C = TrainConfig;
  static const std::vector<Entry> entries = {
      field("latent", &C::vae, &VaeConfig::latent, 1, 4096, "latent dimension of both VAEs"),
      field("proxy.vertices", &C::proxy, &ProxyConfig::vertices, 0, 10000000,
            "a set whose mesh has more vertices is trained on a proxy of this many (its rest mesh simplified by "
            "OpenMesh's Decimater; transfer carries the result to the full mesh through the ACAP features); 0 "
            "disables, 1 to 3 are refused"),
      field("augment.min_shapes", &C::augment, &AugmentConfig::min_shapes, 0, 100000,
            "a set with fewer shapes is augmented with blends of each shape and its nearest neighbour (in ACAP "
            "feature space) up to this count; 0 disables"),
      field("vae.iterations", &C::vae, &VaeConfig::iterations, 1, 10000000,
            "VAE training iterations (upper bound with early stopping)"),
      field("vae.batch", &C::vae, &VaeConfig::batch, 1, 1000000, "VAE batch size (the whole set when smaller)"),
      field("vae.lr", &C::vae, &VaeConfig::lr, 1e-9, 1,
            "VAE Adam learning rate (fast: 2e-4; at 1e-3 VAEs of 8-10k vertices often diverged)"),
      field("vae.kl_weight", &C::vae, &VaeConfig::kl_weight, 0, 1e6, "alpha1: weight of the KL divergence (eq. 3)"),
      field("vae.l2_weight", &C::vae, &VaeConfig::l2_weight, 0, 1e6,
            "alpha2: weight of the squared L2 norm of the VAE weights (eq. 3)"),
      field("vae.validation", &C::vae, &VaeConfig::validation, 0, 0.9,
            "fraction of each set's shapes held out to measure reconstruction of unseen shapes (early stopping); "
            "they are still used by the later stages; only with choice.validation 0 (otherwise its held-out pairs "
            "are the early-stopping set)"),
      field("vae.check_every", &C::vae, &VaeConfig::check_every, 1, 10000000, "iterations between reconstruction checks"),
      field("vae.patience", &C::vae, &VaeConfig::patience, 0, 1000000,
            "checks without 0.5% improvement before the VAE stops early (0: never)"),
      field("simnet.iterations", &C::simnet, &SimNetConfig::iterations, 1, 10000000, "SimNet iterations of the first phase"),
      field("simnet.batch", &C::simnet, &SimNetConfig::batch, 1, 1000000, "SimNet batch size, first phase (pairs)"),
      field("simnet.lr", &C::simnet, &SimNetConfig::lr, 1e-9, 1, "SimNet learning rate, first phase"),
      field("simnet.iterations2", &C::simnet, &SimNetConfig::iterations2, 0, 10000000, "SimNet iterations of the second phase"),
      field("simnet.batch2", &C::simnet, &SimNetConfig::batch2, 1, 1000000, "SimNet batch size, second phase"),
      field("simnet.lr2", &C::simnet, &SimNetConfig::lr2, 1e-9, 1, "SimNet learning rate, second phase"),
      field("simnet.l2_weight", &C::simnet, &SimNetConfig::l2_weight, 0, 1e6,
            "beta: weight of the squared L2 norm of the SimNet weights (eq. 7)"),
      field("simnet.validation", &C::simnet, &SimNetConfig::validation, 0, 0.9,
            "fraction of the (source, target) pairs held out to report SimNet's error on unseen pairs"),
      field("simnet.decoded", &C::simnet, &SimNetConfig::decoded, 0, 1,
            "1: SimNet learns the light field distances of the VAE reconstructions of the shapes; 0: of the shapes "
            "themselves (fast: 0; on the quadrupeds the VAE's blur in the distances cost 0.0011 of transfer error)"),
      field("simnet.hubness", &C::simnet, &SimNetConfig::hubness, 0, 1,
            "lambda of the hubness correction of the light field distances SimNet learns and the retrieval anchors "
            "use (distances less lambda times their row and column means); auto: chosen from 0, 0.25, ..., 1 by "
            "round-trip retrieval"),
      field("simnet.lfd_low", &C::simnet, &SimNetConfig::lfd_low, 0, 1000,
            "the smallest light field distance is scaled to this value"),
      field("simnet.lfd_high", &C::simnet, &SimNetConfig::lfd_high, 0, 1000,
            "the largest light field distance is scaled to this value (above simnet.lfd_low)"),
      field("semantic.embedding", &C::semantic, &SemanticConfig::embedding, 1, 4096,
            "embedding dimension of the semantic variant (with --pairs)"),
      field("gan.iterations", &C::gan, &CycleGanConfig::iterations, 1, 10000000, "CycleGAN iterations"),
      field("gan.batch", &C::gan, &CycleGanConfig::batch, 1, 1000000, "CycleGAN batch size"),
      field("gan.lr", &C::gan, &CycleGanConfig::lr, 1e-9, 1, "learning rate of the generators G and F"),
      field("gan.d_lr", &C::gan, &CycleGanConfig::d_lr, 1e-9, 1,
            "learning rate of the discriminators (fast: 1e-4; at 1e-3 the discriminators won and the generators' "
            "images left the anchors: quadrupeds error 0.0255 instead of 0.0077)"),
      field("gan.sim_weight", &C::gan, &CycleGanConfig::sim_weight, 0, 1e6, "weight of the visual similarity loss L_Sim (eq. 9)"),
      field("gan.cycle_weight", &C::gan, &CycleGanConfig::cycle_weight, 0, 1e6,
            "gamma1: weight of the cycle-consistency loss (eq. 9)"),
      field("gan.adv_weight", &C::gan, &CycleGanConfig::adv_weight, 0, 1e6, "gamma2: weight of the adversarial loss (eq. 9)"),
      field("gan.retrieval_weight", &C::gan, &CycleGanConfig::retrieval_weight, 0, 1e6,
            "weight of our retrieval anchor: the L1 distance of G's (F's) image of a training shape's code to its "
            "anchor, the mean code of the other set's gan.anchor_k shapes nearest to it by light field distance (0: "
            "the paper's losses only; ignored with --pairs)"),
      field("gan.anchor_k", &C::gan, &CycleGanConfig::anchor_k, 1, 1000000,
            "a retrieval anchor is the mean code of this many nearest shapes of the other set"),
      field("match.anchors", &C::match, &MatchConfig::anchors, 0, 1,
            "1: the retrieval anchors are the nearest shapes by the pose correspondence of autodt match (fused "
            "Gromov-Wasserstein of the sets' ACAP pose distances and relative light field views, its weight chosen "
            "per pair, recorded in the manifest) instead of by the hubness-corrected light field distance (fast: "
            "rigid error through the networks 0.0078 -> 0.0069 on the quadrupeds, seed 1; 0.0083 -> 0.0069, seed 2; "
            "bars 0.0066 -> 0.0062)"),
      field("match.direct", &C::match, &MatchConfig::direct, 0, 1,
            "1: the rigid errors of each training shape's direct transfer against the other set's shapes join the "
            "correspondence's cross term where direct transfer fits the pair (direct.max_rank) or the sum distorts the "
            "sets' own pose distances no more than the relative views alone, as in autodt match (only with "
            "match.anchors, direct.max_rank above 0 and networks trained)"),
      field("direct.max_rank", &C::direct, &DirectConfig::max_rank, 0, 1,
            "transfer without the networks, each target vertex taking the deformation of the source vertex its rest "
            "lies on (autodt baseline direct), when that fits the pair: each source shape transferred so, the "
            "target shapes ordered by their distance to it, and its partner by the pose correspondence ranked "
            "among them; direct when the median rank is below this share of the target shapes (chance: about "
            "0.5); 0: always through the networks (the paper); transfer --method overrides the choice"),
      field("direct.align_rounds", &C::direct, &DirectConfig::align_rounds, 0, 100,
            "rounds of non-rigid alignment of the two rest meshes before each target vertex is paired with a source "
            "vertex for direct transfer (scaled per axis onto the source's box, then moved by a smoothed "
            "displacement field; 0: only normalised): direct's rigid error 0.0377 -> 0.0265 cat -> lion, 0.0349 -> "
            "0.0209 lion -> cat, 0.0073 -> 0.0045 builds, 0.0037 -> 0.0018 quadrupeds (bench-quality)"),
      field("direct.source_ties", &C::direct, &DirectConfig::source_ties, 0, 1,
            "1: direct transfer reads each source shape's deformation with the ties between its parts in the "
            "one-rings, as the networks do; 0: with each part's own one-rings (a tie's edge carries the motion of "
            "the part at its other end, which the target may tie elsewhere): its rigid error Ybot -> Xbot 0.01208 "
            "-> 0.00877, Xbot -> Ybot 0.00908 -> 0.00910, the parts pair 0.00214 either way (bench-parts); one "
            "part: no ties, no difference"),
      field("direct.networks", &C::direct, &DirectConfig::networks, 0, 1,
            "1: the networks are trained also where direct transfer fits the pair, and the choice by error weighs "
            "them (horse -> elephant: networks 0.0108 against direct 0.0314); 0: only where it does not fit, so such "
            "a pair trains in the minutes of preparing its sets (add them later with --resume --set "
            "direct.networks=1)"),
      field("choice.validation", &C::choice, &ChoiceConfig::validation, 0, 0.5,
            "share of the source shapes held out, each with its partner by the pose correspondence, from every "
            "fitted stage; transfer uses the candidate (direct, vcgan, retrieval) whose results for them lie nearest "
            "their partners (rigid error; at least 2 pairs, 3 shapes of each set left to fit on); the held-out "
            "shapes are the VAEs' early-stopping set; 0: no choice by error, direct.max_rank decides (the paper)"),
      field("gan.residual", &C::gan, &CycleGanConfig::residual, 0, 1,
            "1: the generators add their input back (z + tanh(net(z))), as the authors' code; 0: plain MLP (the "
            "tanh bounds the residual to one standard deviation per dimension, too little to reach the retrieval "
            "anchors)"),
      field("gan.prior_fraction", &C::gan, &CycleGanConfig::prior_fraction, 0, 1,
            "share of each latent batch drawn from N(0, I); the rest are posterior samples of the sets' shapes"),
      field("parts.rigid", &C::parts, &PartsConfig::rigid, 0, 1,
            "1: the rigid pieces of a mesh of several parts (parts.rigid_vertices, parts.rigid_bend; decided once "
            "from the rest and the examples, kept in the model) follow a transfer as rigid bodies, each its rest "
            "moved by the rigid motion that best fits its reconstructed vertices (the ties keep it on the surface "
            "it sits on); 0: every part as the reconstruction leaves it"),
      field("parts.rigid_vertices", &C::parts, &PartsConfig::rigid_vertices, 0, 10000000,
            "a part of at most this many vertices is a rigid piece whatever its examples do (a bolt, a button: too "
            "few vertices to carry a deformation of their own through a proxy); 0: none by size"),
      field("parts.rigid_bend", &C::parts, &PartsConfig::rigid_bend, 0, 1,
            "a part is a rigid piece when in every example of its set its vertices lie within this share of its "
            "own bounding-box diagonal (root mean square) of its rest moved rigidly onto them; 0: none by the "
            "examples"),
      field("parts.tie_stretch", &C::parts, &PartsConfig::tie_stretch, 0, 1,
            "a tie between two parts of a mesh (virtual edges where parts meet in the rest) is left out when its "
            "length changes by more than this share of the rest's bounding-box diagonal in some example of its set "
            "(a tie across a gap, as between the thighs of a character standing with its legs together, pulls "
            "together what the examples move apart); the least stretching ties stay where the parts would come "
            "apart; decided once, kept in the model; 0: every tie of the rest"),
      field("parts.group_bend", &C::parts, &PartsConfig::group_bend, 0, 1,
            "tied parts of a mesh that move as one rigid body in every example of its set (their vertices within "
            "this share of their bounding-box diagonal, root mean square, of their rest moved rigidly onto them: "
            "a finger's segment and the joint piece it carries) are one group, and direct transfer's surface map "
            "pairs groups with groups before parts with parts: direct transfer's rigid error Ybot -> Xbot 0.01284 "
            "-> 0.01208, Xbot -> Ybot 0.00910 -> 0.00908 (bench-parts); decided once in training; 0: each part "
            "alone"),
  };
  return entries;
}

const Entry& entry(const std::string& key) {
  for (const auto& e : table())
    if (e.parameter.key == key) return e;
  throw UsageError("unknown hyperparameter '" + key + "' (see autodt train --list-params)");
}

std::string shortest(double v) {
  char text[40];
  for (int precision = 1; precision <= 17; ++precision) {
    std::snprintf(text, sizeof text, "%.*g", precision, v);
    if (std::strtod(text, nullptr) == v) break;
  }
  return text;
}

std::string allowed_text(const Parameter& p) {
  switch (p.type) {
    case ParameterType::flag: return "0 or 1";
    case ParameterType::integer:  // bounds as whole numbers: "[0, 100]", not "[0, 1e+02]"
      return "an integer in [" + std::to_string(static_cast<long long>(p.min)) + ", " +
             std::to_string(static_cast<long long>(p.max)) + "]";
    case ParameterType::real: return "a number in [" + shortest(p.min) + ", " + shortest(p.max) + "]";
    case ParameterType::real_or_auto: return "auto or a number in [" + shortest(p.min) + ", " + shortest(p.max) + "]";
  }
  return "";
}

void check(const Parameter& p, std::optional<double> v) {
  auto fail = [&](const std::string& got) {
    throw UsageError("hyperparameter '" + p.key + "' must be " + allowed_text(p) + ", got " + got);
  };
  if (!v) {
    if (p.type != ParameterType::real_or_auto) fail("auto");
    return;
  }
  if (!std::isfinite(*v)) fail(shortest(*v));
  const bool whole = std::floor(*v) == *v;
  if ((p.type == ParameterType::integer || p.type == ParameterType::flag) && !whole) fail(shortest(*v));
  if (*v < p.min || *v > p.max) fail(shortest(*v));
}

}  // namespace

const char* preset_name(Preset preset) {
  switch (preset) {
    case Preset::fast: return "fast";
    case Preset::paper: return "paper";
    case Preset::tiny: return "tiny";
  }
  return "fast";
}

Preset parse_preset(const std::string& name) {
  for (Preset p : {Preset::fast, Preset::paper, Preset::tiny})
    if (name == preset_name(p)) return p;
  throw UsageError("unknown preset '" + name + "' (choose fast, paper or tiny)");
}

TrainConfig preset_config(Preset preset) {
  TrainConfig c;  // the fast preset
  c.preset = preset;
  if (preset == Preset::paper) {
    c.vae.iterations = 5000;
    c.vae.lr = 1e-3;
    c.vae.kl_weight = 1;
    c.vae.validation = 0;
    c.vae.check_every = 100;
    c.vae.patience = 0;
    c.simnet.iterations = 2000;
    c.simnet.iterations2 = 10000;
    c.simnet.l2_weight = 0.01;
    c.simnet.hubness = 0.0;
    c.gan.iterations = 7000;
    c.gan.batch = 128;
    c.gan.d_lr = 1e-3;
    c.gan.retrieval_weight = 0;
    c.gan.anchor_k = 1;
    c.gan.residual = true;
    c.gan.prior_fraction = 1;
    c.direct.max_rank = 0;
    c.choice.validation = 0;
    c.match.anchors = false;
    c.match.direct = false;
  } else if (preset == Preset::tiny) {
    c.vae.latent = 32;
    c.augment.min_shapes = 0;
    c.vae.iterations = 150;
    c.vae.batch = 16;
    c.vae.lr = 1e-3;
    c.vae.validation = 0;
    c.vae.patience = 0;
    c.simnet.iterations = 100;
    c.simnet.batch = 128;
    c.simnet.iterations2 = 50;
    c.simnet.batch2 = 64;
    c.simnet.lr2 = 1e-4;
    c.semantic.embedding = 16;
    c.gan.iterations = 60;
    c.gan.batch = 16;
  }
  return c;
}

std::string allowed_values(const Parameter& parameter) { return allowed_text(parameter); }

const std::vector<Parameter>& parameters() {
  static const std::vector<Parameter> list = [] {
    std::vector<Parameter> out;
    for (const auto& e : table()) out.push_back(e.parameter);
    return out;
  }();
  return list;
}

std::optional<double> parameter_value(const TrainConfig& config, const std::string& key) {
  return entry(key).get(config);
}

std::string format_parameter(const TrainConfig& config, const std::string& key) {
  const std::optional<double> v = parameter_value(config, key);
  if (!v) return "auto";
  const ParameterType type = entry(key).parameter.type;
  // Whole numbers whole: "12000", not "1.2e+04".
  if (type == ParameterType::integer || type == ParameterType::flag) return std::to_string(static_cast<long long>(*v));
  return shortest(*v);
}

void set_parameter(TrainConfig& config, const std::string& key, std::optional<double> value) {
  const Entry& e = entry(key);
  check(e.parameter, value);
  e.put(config, value);
  if (config.simnet.lfd_low >= config.simnet.lfd_high) {
    throw UsageError("hyperparameter 'simnet.lfd_low' (" + shortest(config.simnet.lfd_low) +
                     ") must be below 'simnet.lfd_high' (" + shortest(config.simnet.lfd_high) + ")");
  }
}

void apply_override(TrainConfig& config, const std::string& key_equals_value) {
  const auto eq = key_equals_value.find('=');
  if (eq == std::string::npos) throw UsageError("--set expects KEY=VALUE, got '" + key_equals_value + "'");
  const std::string key = key_equals_value.substr(0, eq), text = key_equals_value.substr(eq + 1);
  const Parameter& p = entry(key).parameter;
  if (text == "auto") return set_parameter(config, key, std::nullopt);
  if (p.type == ParameterType::flag && (text == "true" || text == "false")) {
    return set_parameter(config, key, text == "true" ? 1.0 : 0.0);
  }
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0') {
    throw UsageError("hyperparameter '" + key + "' must be " + allowed_text(p) + ", got '" + text + "'");
  }
  set_parameter(config, key, value);
}

void validate(const TrainConfig& config) {
  TrainConfig copy = config;
  for (const auto& e : table()) set_parameter(copy, e.parameter.key, e.get(config));
}

}  // namespace autodt
