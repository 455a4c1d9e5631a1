#include "vcgan/model_files.h"

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "autodt/core/error.h"
#include "autodt/io/staged_output.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace autodt::vcgan {
namespace {

json set_json(const SetRecord& s) {
  return {{"rest_name", s.rest_name}, {"rest_index", s.rest_index}, {"vertices", s.vertices},
          {"proxy_vertices", s.proxy_vertices}, {"shapes", s.shapes},       {"augmented", s.augmented},   {"fingerprint", std::to_string(s.fingerprint)},
          {"feature_lo", s.lo},       {"feature_hi", s.hi}};
}

SetRecord set_from(const json& j) {
  SetRecord s;
  s.rest_name = j.at("rest_name").get<std::string>();
  s.rest_index = j.at("rest_index").get<int>();
  s.vertices = j.at("vertices").get<int>();
  s.proxy_vertices = j.value("proxy_vertices", 0);  // absent before proxies existed: none
  s.shapes = j.at("shapes").get<int>();
  s.augmented = j.at("augmented").get<int>();
  s.fingerprint = std::stoull(j.at("fingerprint").get<std::string>());
  s.lo = j.at("feature_lo").get<std::array<double, 9>>();
  s.hi = j.at("feature_hi").get<std::array<double, 9>>();
  return s;
}

json config_json(const TrainConfig& c) {
  json j = json::object();
  for (const auto& p : parameters()) {
    const std::optional<double> v = parameter_value(c, p.key);
    if (!v) j[p.key] = "auto";
    else if (p.type == ParameterType::real || p.type == ParameterType::real_or_auto) j[p.key] = *v;
    else j[p.key] = static_cast<long long>(*v);
  }
  return j;
}

// Every key of the table must be present: a manifest is written whole.
TrainConfig config_from(const json& preset, const json& hyper, int format_version, const fs::path& path) {
  TrainConfig c = preset_config(parse_preset(preset.get<std::string>()));
  for (const auto& [key, value] : hyper.items()) parameter_value(c, key);  // unknown keys throw
  for (const auto& p : parameters()) {
    if (format_version < 3 && p.key == "proxy.vertices" && !hyper.contains(p.key)) {
      set_parameter(c, p.key, 0.0);  // before proxies: every set trained on its own mesh
      continue;
    }
    const json& v = hyper.at(p.key);
    std::optional<double> value;
    if (v.is_string()) {
      if (v.get<std::string>() != "auto") throw Error("model manifest " + path.string() + ": hyperparameter '" + p.key + "' is not a number");
    } else {
      value = v.get<double>();
      if (format_version == 1 && p.type == ParameterType::real_or_auto && (*value < p.min || *value > p.max)) value.reset();
    }
    set_parameter(c, p.key, value);
  }
  return c;
}

}  // namespace

bool Manifest::has(const std::string& stage) const {
  for (const auto& s : finished)
    if (s == stage) return true;
  return false;
}

void write_manifest(const fs::path& dir, const Manifest& m) {
  json stages = json::object();
  for (const auto& [name, r] : m.stages) stages[name] = {{"seconds", r.seconds}, {"values", r.values}};
  json pairs = json::array();
  for (const auto& [a, b] : m.semantic_pairs) pairs.push_back({a, b});
  const json j = {{"format", "autodt-vcgan"}, {"format_version", m.format_version},
                  {"preset", preset_name(m.config.preset)}, {"seed", m.seed},
                  {"threads", m.threads},     {"hyper", config_json(m.config)},
                  {"semantic_pairs", pairs},  {"source", set_json(m.source)},
                  {"target", set_json(m.target)}, {"hubness", m.hubness}, {"match_alpha", m.match_alpha}, {"lfd_min", m.lfd_min},
                  {"lfd_max", m.lfd_max},     {"finished_stages", m.finished},
                  {"stages", stages}};
  write_file_atomically(dir / "manifest.json", j.dump(2) + "\n");
}

Manifest read_manifest(const fs::path& dir) {
  const fs::path path = dir / "manifest.json";
  if (!fs::is_directory(dir)) throw Error("model folder " + dir.string() + " does not exist");
  std::ifstream in(path);
  if (!in) throw Error("model folder " + dir.string() + " has no manifest.json (not an autodt model)");
  json j;
  try {
    in >> j;
  } catch (const std::exception& e) {
    throw Error("model manifest " + path.string() + " is not valid JSON: " + e.what());
  }
  try {
    if (j.value("format", "") != "autodt-vcgan") throw Error("model manifest " + path.string() + " is not an autodt VC-GAN model");
    Manifest m;
    m.format_version = j.at("format_version").get<int>();
    if (m.format_version < 1 || m.format_version > kFormatVersion) {
      throw Error("model " + path.string() + " has format version " + std::to_string(m.format_version) +
                  "; this autodt reads versions 1 to " + std::to_string(kFormatVersion));
    }
    try {
      m.config = config_from(j.at("preset"), j.at("hyper"), m.format_version, path);
    } catch (const UsageError& e) {
      throw Error("model manifest " + path.string() + ": " + e.what());
    }
    m.seed = j.at("seed").get<unsigned long>();
    m.threads = j.at("threads").get<int>();
    for (const auto& p : j.at("semantic_pairs")) m.semantic_pairs.push_back({p.at(0).get<std::string>(), p.at(1).get<std::string>()});
    m.source = set_from(j.at("source"));
    m.target = set_from(j.at("target"));
    m.hubness = j.value("hubness", 0.0);  // absent before it existed: no correction
    m.match_alpha = j.value("match_alpha", -1.0);
    m.lfd_min = j.at("lfd_min").get<double>();
    m.lfd_max = j.at("lfd_max").get<double>();
    m.finished = j.at("finished_stages").get<std::vector<std::string>>();
    for (const auto& [name, r] : j.at("stages").items()) {
      m.stages[name] = StageRecord{r.at("seconds").get<double>(), r.at("values").get<std::map<std::string, double>>()};
    }
    return m;
  } catch (const json::exception& e) {
    throw Error("model manifest " + path.string() + " is incomplete or damaged: " + e.what());
  }
}

void save_module(const std::shared_ptr<torch::nn::Module>& module, const fs::path& path) {
  const fs::path tmp = temporary_sibling(path);
  try {
    torch::serialize::OutputArchive archive;
    module->save(archive);
    archive.save_to(tmp.string());
    fs::rename(tmp, path);
  } catch (const std::exception& e) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw Error("could not write model weights " + path.string() + ": " + e.what());
  }
}

void load_module(const std::shared_ptr<torch::nn::Module>& module, const fs::path& path) {
  if (!fs::exists(path)) throw Error("model weights " + path.string() + " are missing");
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(path.string());
    module->load(archive);
  } catch (const std::exception& e) {
    throw Error("model weights " + path.string() + " could not be read (damaged or from another network size)");
  }
}

}  // namespace autodt::vcgan
