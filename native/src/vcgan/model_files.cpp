#include "vcgan/model_files.h"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "autodt/core/error.h"
#include "autodt/io/file_bytes.h"
#include "autodt/core/threads.h"
#include "autodt/io/json_text.h"
#include "autodt/io/npy.h"
#include "autodt/io/staged_output.h"
#include "autodt/proxy/proxy.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace autodt::vcgan {
namespace {

json set_json(const SetRecord& s) {
  return {{"rest_name", s.rest_name}, {"rest_index", s.rest_index}, {"vertices", s.vertices},
          {"proxy_vertices", s.proxy_vertices}, {"shapes", s.shapes},       {"augmented", s.augmented},   {"fingerprint", std::to_string(s.fingerprint)},
          {"feature_lo", s.lo},       {"feature_hi", s.hi}, {"parts", s.parts}, {"ties", s.ties}, {"rigid_parts", s.rigid_parts}};
}

// A field that holds an impossible value: the manifest was damaged or edited.
struct Impossible {
  std::string what;
};

// A whole-number field within [min, max]. nlohmann converts a floating-point value (8e+32, say) to an
// integer type without a range check, which is undefined behaviour; here it is an impossible value.
long long integer_at(const json& j, const std::string& key, long long min, long long max) {
  const json& v = j.at(key);
  long long x = 0;
  if (v.is_number_unsigned()) {
    if (v.get<unsigned long long>() > static_cast<unsigned long long>(max)) throw Impossible{key + " is out of range"};
    x = static_cast<long long>(v.get<unsigned long long>());
  } else if (v.is_number_integer()) {
    x = v.get<long long>();
  } else {
    throw Impossible{key + " is not a whole number"};
  }
  if (x < min || x > max) throw Impossible{key + " " + std::to_string(x) + " is outside " + std::to_string(min) + ".." + std::to_string(max)};
  return x;
}

SetRecord set_from(const json& j, const std::string& role) {
  SetRecord s;
  s.rest_name = j.at("rest_name").get<std::string>();
  constexpr long long kMost = std::numeric_limits<int>::max();
  s.rest_index = static_cast<int>(integer_at(j, "rest_index", -kMost, kMost));
  s.vertices = static_cast<int>(integer_at(j, "vertices", -kMost, kMost));
  // Absent before proxies existed: none.
  s.proxy_vertices = j.contains("proxy_vertices") ? static_cast<int>(integer_at(j, "proxy_vertices", 0, kMost)) : 0;
  s.shapes = static_cast<int>(integer_at(j, "shapes", -kMost, kMost));
  s.augmented = static_cast<int>(integer_at(j, "augmented", -kMost, kMost));
  const std::string fingerprint = j.at("fingerprint").get<std::string>();
  if (fingerprint.empty() || fingerprint.size() > 20 ||
      !std::all_of(fingerprint.begin(), fingerprint.end(), [](unsigned char c) { return std::isdigit(c); }))
    throw Impossible{role + ".fingerprint '" + fingerprint + "' is not a number"};
  try {
    s.fingerprint = std::stoull(fingerprint);
  } catch (const std::exception&) {
    throw Impossible{role + ".fingerprint '" + fingerprint + "' is out of range"};
  }
  // Absent before format 10: not recorded.
  if (j.contains("parts")) {
    s.parts = static_cast<int>(integer_at(j, "parts", 1, kMost));
    s.ties = static_cast<int>(integer_at(j, "ties", 0, kMost));
    s.rigid_parts = static_cast<int>(integer_at(j, "rigid_parts", 0, s.parts));
  }
  s.lo = j.at("feature_lo").get<std::array<double, 9>>();
  s.hi = j.at("feature_hi").get<std::array<double, 9>>();
  if (s.vertices < 3) throw Impossible{role + ".vertices " + std::to_string(s.vertices) + " is below 3"};
  if (s.shapes < 2) throw Impossible{role + ".shapes " + std::to_string(s.shapes) + " is below 2"};
  if (s.rest_index < 0 || s.rest_index >= s.shapes)
    throw Impossible{role + ".rest_index " + std::to_string(s.rest_index) + " is outside its " +
                     std::to_string(s.shapes) + " shapes"};
  if (s.augmented < 0) throw Impossible{role + ".augmented is negative"};
  for (int c = 0; c < 9; ++c)
    if (!std::isfinite(s.lo[c]) || !std::isfinite(s.hi[c]) || !(s.lo[c] <= s.hi[c]))
      throw Impossible{role + ".feature_lo / feature_hi channel " + std::to_string(c) + " is not a finite range"};
  return s;
}

std::string hex(std::uint32_t crc) {
  char text[9];
  std::snprintf(text, sizeof text, "%08x", crc);
  return text;
}

}  // namespace

std::uint32_t bytes_crc32(const std::string& bytes) {
  uLong crc = crc32(0L, Z_NULL, 0);
  const auto* data = reinterpret_cast<const Bytef*>(bytes.data());
  for (std::size_t at = 0; at < bytes.size();) {
    const uInt n = static_cast<uInt>(std::min<std::size_t>(bytes.size() - at, 1u << 30));
    crc = crc32(crc, data + at, n);
    at += n;
  }
  return static_cast<std::uint32_t>(crc);
}

namespace {

std::string slurp(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw Error("model file " + path.string() + " is missing or unreadable");
  std::string bytes;
  if (!read_file_bytes(path, bytes)) throw Error("model file " + path.string() + " could not be read");
  return bytes;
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
    if (format_version < 4 && p.key == "direct.max_rank" && !hyper.contains(p.key)) {
      set_parameter(c, p.key, 0.0);  // before direct transfer: always through the networks
      continue;
    }
    if (format_version < 5 && p.key == "direct.align_rounds" && !hyper.contains(p.key)) {
      set_parameter(c, p.key, 0.0);  // before the aligned surface map
      continue;
    }
    if (format_version < 6 && p.key == "direct.networks" && !hyper.contains(p.key)) {
      set_parameter(c, p.key, 1.0);  // before: every stage was trained
      continue;
    }
    if (format_version < 7 && p.key == "match.direct" && !hyper.contains(p.key)) {
      set_parameter(c, p.key, 0.0);  // before: the relative views alone
      continue;
    }
    if (format_version < 8 && p.key == "choice.validation" && !hyper.contains(p.key)) {
      set_parameter(c, p.key, 0.0);  // before: the direct fit chose
      continue;
    }
    if (format_version < 13 && p.key == "direct.source_ties" && !hyper.contains(p.key)) {
      set_parameter(c, p.key, 1.0);  // before: the source's features with its ties
      continue;
    }
    if (format_version < 12 && p.key == "parts.group_bend" && !hyper.contains(p.key)) {
      set_parameter(c, p.key, 0.0);  // before: each part paired alone
      continue;
    }
    if (format_version < 11 && p.key == "parts.tie_stretch" && !hyper.contains(p.key)) {
      set_parameter(c, p.key, 0.0);  // before: every tie of the rest
      continue;
    }
    if (format_version < 10 && p.key.rfind("parts.", 0) == 0 && !hyper.contains(p.key)) {
      if (p.key == "parts.rigid") set_parameter(c, p.key, 0.0);  // before: every part as reconstructed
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

bool has_transfer_stages(const Manifest& m) {
  return (m.has("vae_source") && m.has("vae_target") && m.has("cyclegan")) || (m.direct_fits && !m.config.direct.networks);
}

const std::vector<std::string>& stage_names() {
  static const std::vector<std::string> names = {"vae_source", "vae_target", "simnet", "cyclegan", "choice"};
  return names;
}

std::vector<std::string> stage_files(const Manifest& m, const std::string& stage) {
  if (stage == "vae_source" || stage == "vae_target") return {stage + ".pt"};
  if (stage == "simnet") {
    if (!m.semantic_pairs.empty()) return {"semantic.pt"};
    if (m.config.match.anchors) return {"simnet.pt", "lfd.npy", "match.npy"};
    return {"simnet.pt", "lfd.npy"};
  }
  if (stage == "cyclegan") return {"G.pt", "F.pt", "D_source.pt", "D_target.pt"};
  if (stage == "choice") return {};
  throw Error("unknown training stage '" + stage + "'");
}

std::vector<std::string> rest_files(const Manifest& m) {
  std::vector<std::string> names = {"source_rest.obj", "target_rest.obj"};
  if (m.format_version < 4) return names;
  for (const auto& [role, record] : {std::pair{"source", &m.source}, std::pair{"target", &m.target}})
    if (record->proxy_vertices > 0)
      for (const auto& name : proxy_file_names(role)) names.push_back(name);
  if (m.format_version >= 5) names.push_back("direct_map.npy");
  if (m.format_version >= 8) names.push_back("retrieval.npy");
  if (m.format_version >= 9)
    for (const auto& [role, record] : {std::pair{"source", &m.source}, std::pair{"target", &m.target}}) {
      names.push_back(std::string(role) + "_ties.npy");
      if (record->proxy_vertices > 0) names.push_back(std::string(role) + "_proxy_ties.npy");
    }
  if (m.format_version >= 10)
    for (const char* role : {"source", "target"}) names.push_back(std::string(role) + "_rigid.npy");
  return names;
}

void write_direct_map(const fs::path& dir, const Eigen::VectorXi& map) {
  // float32 holds every index below 2^24 exactly: far more vertices than a proxy has.
  const std::vector<float> entries(map.data(), map.data() + map.size());
  write_npy(dir / "direct_map.npy", entries, {entries.size()});
}

Eigen::VectorXi read_direct_map(const fs::path& dir, int target_vertices, int source_vertices) {
  const fs::path path = dir / "direct_map.npy";
  const NpyArray a = read_npy(path);
  if (a.shape.size() != 1 || static_cast<int>(a.shape[0]) != target_vertices)
    throw Error("model file " + path.string() + " does not list one source vertex per target vertex (" +
                std::to_string(target_vertices) + ")");
  Eigen::VectorXi map(target_vertices);
  for (int v = 0; v < target_vertices; ++v) {
    const float x = a.data[static_cast<size_t>(v)];
    if (!(x >= 0 && x < source_vertices) || x != std::floor(x))
      throw Error("model file " + path.string() + ": entry " + std::to_string(v) + " is not a source vertex (0.." +
                  std::to_string(source_vertices - 1) + ")");
    map(v) = static_cast<int>(x);
  }
  return map;
}

void write_retrieval_table(const fs::path& dir, const RetrievalTable& table) {
  std::vector<float> entries;
  std::size_t width = 0;
  for (std::size_t k = 0; k < table.source.size(); ++k) {
    width = static_cast<std::size_t>(table.source[k].size() + table.target[k].size());
    entries.insert(entries.end(), table.source[k].data(), table.source[k].data() + table.source[k].size());
    entries.insert(entries.end(), table.target[k].data(), table.target[k].data() + table.target[k].size());
  }
  write_npy(dir / "retrieval.npy", entries, {table.source.size(), width});
}

RetrievalTable read_retrieval_table(const fs::path& dir, int source_vertices, int target_vertices) {
  const fs::path path = dir / "retrieval.npy";
  const NpyArray a = read_npy(path);
  const std::size_t vs = static_cast<std::size_t>(source_vertices) * 9, vt = static_cast<std::size_t>(target_vertices) * 9;
  if (a.shape.size() == 2 && a.shape[0] == 0) return {};  // trained without a pose correspondence
  if (a.shape.size() != 2 || a.shape[1] != vs + vt)
    throw Error("model file " + path.string() + " does not hold rows of " + std::to_string(source_vertices) + " + " +
                std::to_string(target_vertices) + " vertices' features");
  RetrievalTable table;
  for (std::size_t k = 0; k < a.shape[0]; ++k) {
    const float* row = a.data.data() + k * (vs + vt);
    AcapFeatures s(source_vertices, 9), t(target_vertices, 9);
    std::copy(row, row + vs, s.data());
    std::copy(row + vs, row + vs + vt, t.data());
    if (!s.allFinite() || !t.allFinite()) throw Error("model file " + path.string() + " holds non-finite features");
    table.source.push_back(std::move(s));
    table.target.push_back(std::move(t));
  }
  return table;
}

std::uint32_t file_crc32(const fs::path& path) { return bytes_crc32(slurp(path)); }

void record_file(Manifest& m, const fs::path& dir, const std::string& name) { m.files[name] = file_crc32(dir / name); }

std::string first_damaged_file(const fs::path& dir, const Manifest& m, const std::vector<std::string>& names) {
  for (const auto& name : names) {
    const auto it = m.files.find(name);
    std::error_code ec;
    if (it == m.files.end() || !fs::is_regular_file(dir / name, ec)) return name;
    try {
      if (file_crc32(dir / name) != it->second) return name;
    } catch (const Error&) {
      return name;
    }
  }
  return {};
}

void verify_model_files(const fs::path& dir, const Manifest& m) {
  if (m.format_version < 3) return;  // written before checksums were kept
  std::vector<std::string> names = rest_files(m);
  for (const auto& stage : m.finished)
    for (const auto& f : stage_files(m, stage)) names.push_back(f);
  const std::string damaged = first_damaged_file(dir, m, names);
  if (damaged.empty()) return;
  const fs::path path = dir / damaged;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw Error("model file " + path.string() + " is missing");
  throw Error("model file " + path.string() +
              " is damaged or was changed after training (its CRC-32 differs from the manifest's); "
              "autodt train --resume trains its stage again");
}

int remove_stale_temporaries(const fs::path& dir) {
  int removed = 0;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return 0;
  std::vector<fs::path> stale;
  for (const auto& entry : fs::directory_iterator(dir, ec))
    if (entry.path().filename().string().find(".tmp-") != std::string::npos) stale.push_back(entry.path());
  for (const auto& path : stale) removed += fs::remove_all(path, ec) > 0 ? 1 : 0;
  return removed;
}

void write_manifest(const fs::path& dir, const Manifest& m_in) {
  Manifest m = m_in;
  std::vector<std::string> names = rest_files(m);
  for (const auto& stage : m.finished)
    for (const auto& f : stage_files(m, stage)) names.push_back(f);
  for (const auto& name : names)
    if (!m.files.count(name)) record_file(m, dir, name);
  json files = json::object();
  for (const auto& [name, crc] : m.files) files[name] = hex(crc);
  json stages = json::object();
  for (const auto& [name, r] : m.stages) stages[name] = {{"seconds", r.seconds}, {"values", r.values}};
  json pairs = json::array();
  for (const auto& [a, b] : m.semantic_pairs) pairs.push_back({a, b});
  json validation = json::array();
  for (const auto& [a, b] : m.validation_pairs) validation.push_back({a, b});
  const json j = {{"format", "autodt-vcgan"}, {"format_version", m.format_version},
                  {"preset", preset_name(m.config.preset)}, {"seed", m.seed},
                  {"threads", m.threads},     {"hyper", config_json(m.config)},
                  {"semantic_pairs", pairs},  {"source", set_json(m.source)},
                  {"target", set_json(m.target)}, {"hubness", m.hubness}, {"match_alpha", m.match_alpha}, {"match_direct", m.match_direct},
                  {"direct_median_rank", m.direct_median_rank}, {"direct_top1", m.direct_top1},
                  {"direct_fits", m.direct_fits}, {"transfer_method", m.transfer_method},
                  {"validation_pairs", validation}, {"candidate_errors", m.candidate_errors},
                  {"candidate_agreement", m.candidate_agreement}, {"choice_by_agreement", m.choice_by_agreement},
                  {"choice_refines", m.choice_refines},
                  {"lfd_min", m.lfd_min},
                  {"lfd_max", m.lfd_max},     {"finished_stages", m.finished},
                  {"stages", stages},         {"files", files}};
  write_file_atomically(dir / "manifest.json", j.dump(2) + "\n");
}

Manifest read_manifest(const fs::path& dir) {
  const fs::path path = dir / "manifest.json";
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw Error("model folder " + dir.string() + " does not exist");
  std::string text;
  if (!fs::is_regular_file(path, ec) || !read_file_bytes(path, text))
    throw Error("model folder " + dir.string() + " has no manifest.json (not an autodt model)");
  return parse_manifest(text, path);
}

Manifest parse_manifest(const std::string& text, const fs::path& path) {
  json j;
  try {
    j = json::parse(text);
  } catch (const std::exception& e) {
    throw Error("model manifest " + path.string() + " is not valid JSON: " + e.what());
  }
  try {
    if (!j.is_object() || j.value("format", "") != "autodt-vcgan")
      throw Error("model manifest " + path.string() + " is not an autodt VC-GAN model");
    Manifest m;
    m.format_version = static_cast<int>(integer_at(j, "format_version", 0, std::numeric_limits<int>::max()));
    if (m.format_version < 1 || m.format_version > kFormatVersion) {
      throw Error("model " + path.string() + " has format version " + std::to_string(m.format_version) +
                  "; this autodt reads versions 1 to " + std::to_string(kFormatVersion) + " (train the model again)");
    }
    try {
      m.config = config_from(j.at("preset"), j.at("hyper"), m.format_version, path);
    } catch (const UsageError& e) {
      throw Error("model manifest " + path.string() + ": " + e.what());
    }
    m.seed = static_cast<unsigned long>(integer_at(j, "seed", 0, std::numeric_limits<long long>::max()));
    m.threads = static_cast<int>(integer_at(j, "threads", -1000000, 1000000));
    if (m.threads < 1 || m.threads > kMaxThreads)
      throw Impossible{"threads " + std::to_string(m.threads) + " is outside 1.." + std::to_string(kMaxThreads)};
    for (const auto& p : j.at("semantic_pairs")) m.semantic_pairs.push_back({p.at(0).get<std::string>(), p.at(1).get<std::string>()});
    m.source = set_from(j.at("source"), "source");
    m.target = set_from(j.at("target"), "target");
    m.hubness = j.value("hubness", 0.0);  // absent before it existed: no correction
    m.match_alpha = j.value("match_alpha", -1.0);
    m.match_direct = j.value("match_direct", false);
    m.direct_median_rank = j.value("direct_median_rank", -1.0);
    m.direct_top1 = j.value("direct_top1", -1.0);
    m.transfer_method = j.value("transfer_method", "vcgan");
    const bool since_8 = m.transfer_method == "retrieval" || m.transfer_method == "examples" || m.transfer_method == "blend";
    if (m.transfer_method != "vcgan" && m.transfer_method != "direct" && (m.format_version < 8 || !since_8))
      throw Impossible{"transfer_method '" + m.transfer_method + "' is not vcgan, direct, retrieval, examples or blend"};
    // Before format 8 the fit alone chose: direct where it fit.
    m.direct_fits = m.format_version >= 8 ? j.at("direct_fits").get<bool>() : m.transfer_method == "direct";
    if (m.format_version >= 8) {
      for (const auto& p : j.at("validation_pairs")) m.validation_pairs.push_back({p.at(0).get<std::string>(), p.at(1).get<std::string>()});
      m.candidate_errors = j.at("candidate_errors").get<std::map<std::string, double>>();
      for (const auto& [name, error] : m.candidate_errors)
        if ((name != "vcgan" && name != "direct" && name != "retrieval" && name != "examples" && name != "blend") ||
            !std::isfinite(error) || error < 0)
          throw Impossible{"candidate_errors holds '" + name + "' of error " + std::to_string(error)};
      m.candidate_agreement = j.value("candidate_agreement", std::map<std::string, double>{});
      for (const auto& [name, agreement] : m.candidate_agreement)
        if (!m.candidate_errors.count(name) || !std::isfinite(agreement) || agreement < 0)
          throw Impossible{"candidate_agreement holds '" + name + "' of " + std::to_string(agreement)};
      m.choice_by_agreement = j.value("choice_by_agreement", false);
      m.choice_refines = j.value("choice_refines", std::string());
      if (!m.choice_refines.empty() && !m.candidate_errors.count(m.choice_refines))
        throw Impossible{"choice_refines names '" + m.choice_refines + "', which is no candidate"};
    }
    if (!std::isfinite(m.direct_median_rank) || !std::isfinite(m.direct_top1) || m.direct_top1 > 1)
      throw Impossible{"direct_median_rank / direct_top1 are not finite or direct_top1 exceeds 1"};
    m.lfd_min = j.at("lfd_min").get<double>();
    m.lfd_max = j.at("lfd_max").get<double>();
    if (!std::isfinite(m.hubness) || !std::isfinite(m.lfd_min) || !std::isfinite(m.lfd_max) || m.lfd_min > m.lfd_max)
      throw Impossible{"hubness / lfd_min / lfd_max are not finite or lfd_min exceeds lfd_max"};
    m.finished = j.at("finished_stages").get<std::vector<std::string>>();
    // Finished stages are a prefix of the training order, except that the two VAEs are independent.
    const auto& order = stage_names();
    for (std::size_t k = 0; k < m.finished.size(); ++k) {
      if (std::find(order.begin(), order.end(), m.finished[k]) == order.end())
        throw Impossible{"finished stage '" + m.finished[k] + "' is not a stage"};
      if (std::count(m.finished.begin(), m.finished.end(), m.finished[k]) != 1)
        throw Impossible{"finished stage '" + m.finished[k] + "' is listed twice"};
    }
    if ((m.has("simnet") && !(m.has("vae_source") && m.has("vae_target"))) || (m.has("cyclegan") && !m.has("simnet")))
      throw Impossible{"finished stages are not in training order"};
    for (const auto& [name, r] : j.at("stages").items()) {
      m.stages[name] = StageRecord{r.at("seconds").get<double>(), r.at("values").get<std::map<std::string, double>>()};
    }
    // Checksums since version 3; older models have none to verify.
    const json no_files = json::object();
    for (const auto& [name, crc] : (m.format_version >= 3 ? j.at("files") : no_files).items()) {
      const std::string text_crc = crc.get<std::string>();
      if (text_crc.size() != 8 ||
          !std::all_of(text_crc.begin(), text_crc.end(), [](unsigned char c) { return std::isxdigit(c); }))
        throw Impossible{"the checksum of " + name + " is not 8 hex digits"};
      m.files[name] = static_cast<std::uint32_t>(std::stoul(text_crc, nullptr, 16));
    }
    return m;
  } catch (const json::exception& e) {
    throw Error("model manifest " + path.string() + " is incomplete or damaged: " + e.what());
  } catch (const Impossible& e) {
    throw Error("model manifest " + path.string() + " is damaged: " + e.what);
  }
}

void check_manifest_names(const std::vector<std::string>& names, const std::vector<fs::path>& paths) {
  for (std::size_t k = 0; k < names.size(); ++k) {
    if (is_utf8(names[k])) continue;
    const std::string file = k < paths.size() ? paths[k].string() : names[k];
    throw Error("file name " + printable_name(file) +
                " is not UTF-8, which the model's manifest (JSON) cannot record: rename it (convmv, say)");
  }
}

}  // namespace autodt::vcgan
