#include <algorithm>

#include <pybind11/stl.h>
#include <climits>
#include <cmath>

#include "autodt/core/error.h"
#include "autodt/core/threads.h"
#include "autodt/mesh/shape_set.h"
#include "autodt/vcgan/model.h"
#include "autodt/vcgan/train.h"
#include "bindings.h"
#include "convert.h"

namespace autodt::python {
namespace {

py::dict info_to_dict(const ModelInfo& info) {
  py::dict d;
  d["format_version"] = info.format_version;
  d["source_vertices"] = info.source_vertices;
  d["target_vertices"] = info.target_vertices;
  d["finished_stages"] = info.finished_stages;
  d["transfer_method"] = transfer_method_name(info.transfer_method);
  d["candidate_errors"] = info.candidate_errors;
  d["candidate_agreement"] = info.candidate_agreement;
  d["choice_by_agreement"] = info.choice_by_agreement;
  d["choice_refines"] = info.choice_refines;
  d["validation_pairs"] = info.validation_pairs;
  d["direct_fits"] = info.direct_fits;
  d["has_networks"] = info.has_networks;
  d["direct_median_rank"] = info.direct_median_rank;
  d["direct_top1"] = info.direct_top1;
  d["source_parts"] = info.source_parts;
  d["source_ties"] = info.source_ties;
  d["source_rigid_parts"] = info.source_rigid_parts;
  d["target_parts"] = info.target_parts;
  d["target_ties"] = info.target_ties;
  d["target_rigid_parts"] = info.target_rigid_parts;
  return d;
}

// TrainOptions <-> one flat dict: preset, seed, threads, rest_source, rest_target, semantic_pairs, and
// every hyperparameter by key (int, float, bool for a flag, "auto" where training chooses).
py::object parameter_to_python(const TrainConfig& config, const Parameter& p) {
  const std::optional<double> v = parameter_value(config, p.key);
  if (!v) return py::str("auto");
  switch (p.type) {
    case ParameterType::integer: return py::int_(static_cast<long long>(*v));
    case ParameterType::flag: return py::bool_(*v != 0);
    default: return py::float_(*v);
  }
}

py::dict options_to_dict(const TrainOptions& o) {
  py::dict d;
  d["preset"] = preset_name(o.config.preset);
  d["seed"] = o.seed;
  d["threads"] = o.threads;
  d["rest_source"] = o.rest_source;
  d["rest_target"] = o.rest_target;
  d["semantic_pairs"] = o.semantic_pairs;
  for (const auto& p : parameters()) d[py::str(p.key)] = parameter_to_python(o.config, p);
  return d;
}

// A whole number from Python (an int, or a float without a fraction; not a bool, not a string);
// throws UsageError naming `what`.
long long whole_number(const py::handle& v, const std::string& what, long long min, long long max) {
  if (py::isinstance<py::bool_>(v) ||
      (!py::isinstance<py::int_>(v) && !(py::isinstance<py::float_>(v) && v.cast<double>() == std::floor(v.cast<double>())))) {
    throw UsageError(what + " must be an integer, got " + std::string(py::str(py::repr(v))));
  }
  const double x = v.cast<double>();
  if (x < static_cast<double>(min) || x > static_cast<double>(max)) {
    throw UsageError(what + " must be between " + std::to_string(min) + " and " + std::to_string(max) + ", got " +
                     std::string(py::str(py::repr(v))));
  }
  return static_cast<long long>(x);
}

// The one resolution of Python options: the preset named in `d` (default "fast"), then every other
// key applied and checked. A rest shape may be given by index or by a member's name (only with the
// sets at hand; `source` / `target` may be null where they are not).
TrainOptions options_from_dict(const py::dict& d, const ShapeSet* source, const ShapeSet* target) {
  TrainOptions o;
  if (d.contains("preset")) {
    if (!py::isinstance<py::str>(d["preset"])) throw UsageError("the option 'preset' must be a name (fast, paper or tiny)");
    o.config = preset_config(parse_preset(d["preset"].cast<std::string>()));
  } else {
    o.config = preset_config(Preset::fast);
  }
  auto rest = [](const ShapeSet* set, const py::handle& v, const std::string& what) {
    if (py::isinstance<py::str>(v)) {
      if (!set) throw UsageError("the option '" + what + "' names a shape, which needs the set");
      return resolve_rest_index(*set, v.cast<std::string>());
    }
    return static_cast<int>(whole_number(v, "the option '" + what + "'", 0, INT32_MAX));
  };
  for (const auto& [key_handle, value] : d) {
    if (!py::isinstance<py::str>(key_handle)) throw UsageError("option names must be strings, got " + std::string(py::str(py::repr(key_handle))));
    const std::string key = py::str(key_handle);
    if (key == "preset") continue;
    if (key == "seed") o.seed = static_cast<unsigned long>(whole_number(value, "the option 'seed'", 0, LLONG_MAX));
    else if (key == "threads") o.threads = static_cast<int>(whole_number(value, "the option 'threads'", 0, kMaxThreads));
    else if (key == "rest_source") o.rest_source = rest(source, value, key);
    else if (key == "rest_target") o.rest_target = rest(target, value, key);
    else if (key == "semantic_pairs") {
      try {
        o.semantic_pairs = value.cast<std::vector<std::pair<std::string, std::string>>>();
      } catch (const py::cast_error&) {
        throw UsageError("the option 'semantic_pairs' must be a list of (source file, target file) pairs");
      }
    } else {
      // Typed as the table says, as seed and threads are: a bool only for a flag, a string only
      // for "auto" (latent="32" was read as a number while seed="1" was refused).
      parameter_value(o.config, key);  // an unknown key is named as such first
      const auto& table = parameters();
      const Parameter& p = *std::find_if(table.begin(), table.end(), [&](const Parameter& q) { return q.key == key; });
      const bool is_bool = py::isinstance<py::bool_>(value);
      const bool is_number = !is_bool && (py::isinstance<py::int_>(value) || py::isinstance<py::float_>(value));
      if (p.type == ParameterType::real_or_auto && py::isinstance<py::str>(value) && value.cast<std::string>() == "auto") {
        apply_override(o.config, key + "=auto");
      } else if (is_number || (is_bool && p.type == ParameterType::flag)) {
        set_parameter(o.config, key, value.cast<double>());
      } else {
        throw UsageError("hyperparameter '" + key + "' must be " + allowed_values(p) + ", got " +
                         std::string(py::str(py::repr(value))));
      }
    }
  }
  return o;
}

py::list parameter_table() {
  const TrainConfig fast = preset_config(Preset::fast), paper = preset_config(Preset::paper),
                    tiny = preset_config(Preset::tiny);
  py::list out;
  for (const auto& p : parameters()) {
    py::dict d;
    d["key"] = p.key;
    d["meaning"] = p.meaning;
    d["type"] = p.type == ParameterType::integer ? "integer"
                : p.type == ParameterType::flag  ? "flag"
                : p.type == ParameterType::real  ? "real"
                                                 : "real_or_auto";
    d["min"] = p.min;
    d["max"] = p.max;
    d["allowed"] = allowed_values(p);
    d["fast"] = parameter_to_python(fast, p);
    d["paper"] = parameter_to_python(paper, p);
    d["tiny"] = parameter_to_python(tiny, p);
    out.append(d);
  }
  return out;
}

}  // namespace

void bind_vcgan(py::module_& m) {
  m.def("preset_options", [](const py::object& preset) {
          TrainOptions o;
          o.config = preset_config(parse_preset(to_string(preset, "preset")));
          return options_to_dict(o);
        },
        py::arg("preset") = "fast",
        "Every training option of a preset (\"fast\", \"paper\", \"tiny\") as one flat dict.");

  m.def("resolve_options",
        [](const py::object& options) {
          return options_to_dict(options_from_dict(to_dict_argument(options, "options"), nullptr, nullptr));
        },
        py::arg("options"),
        "Resolves training options once: the dict's \"preset\" (default fast) with its other keys applied\n"
        "and checked. Returns every option (the form train() takes and a model's manifest records).\n"
        "Raises autodt.UsageError naming the key and its allowed values; rest shapes by name need the\n"
        "sets, so only indices are accepted here.");

  m.def("parameters", &parameter_table,
        "The parameter table: [{key, meaning, type, min, max, allowed, fast, paper, tiny}] (the presets'\n"
        "values; type integer, real, flag or real_or_auto).");

  m.def("read_model_info",
        [](const py::object& dir) { return info_to_dict(read_model_info(to_path(dir, "model_dir"))); },
        py::arg("model_dir"),
        "What a model folder holds, without loading weights (also for a cancelled or running training):\n"
        "{format_version, source_vertices, target_vertices, finished_stages, transfer_method, candidate_errors,\n"
        "candidate_agreement, choice_by_agreement, choice_refines, validation_pairs, direct_fits, has_networks,\n"
        "direct_median_rank, direct_top1, source_parts, source_ties, source_rigid_parts, target_parts, target_ties, target_rigid_parts}\n"
        "(parts 0: not recorded, before model format 10).");

  m.def("train",
        [](const py::object& source_object, const py::object& target_object, const py::object& model_dir_object,
           const py::object& options, py::object progress, const py::object& cancel, const py::object& resume_object) {
          const ShapeSet& source = to_shape_set(source_object, "source");
          const ShapeSet& target = to_shape_set(target_object, "target");
          const std::filesystem::path model_dir = to_path(model_dir_object, "model_dir");
          const bool resume = to_bool(resume_object, "resume");
          const TrainOptions o = options_from_dict(to_dict_argument(options, "options"), &source, &target);
          NativeCall call(std::move(progress), to_cancel_token(cancel, "cancel"));
          const TrainResult r = call.run(
              [&] { return train_model(source, target, model_dir, o, call.progress(), call.token(), resume); });
          py::dict d;
          d["stages_run"] = r.stages_run;
          d["stage_seconds"] = r.stage_seconds;
          d["final_losses"] = r.final_losses;
          d["networks_left_out"] = r.networks_left_out;
          d["transfer_method"] = r.transfer_method;
          d["candidate_errors"] = r.candidate_errors;
          d["candidate_agreement"] = r.candidate_agreement;
          d["choice_by_agreement"] = r.choice_by_agreement;
          d["choice_refines"] = r.choice_refines;
          d["validation_pairs"] = r.validation_pairs;
          return d;
        },
        py::arg("source"), py::arg("target"), py::arg("model_dir"), py::arg("options") = py::none(),
        py::arg("progress") = py::none(), py::arg("cancel") = py::none(), py::arg("resume") = false,
        "Trains a source -> target model into model_dir (see autodt train --help). options: a dict as\n"
        "resolve_options() returns (any subset; \"preset\" picks the base). progress(event: dict) is called\n"
        "with the GIL held; an exception it raises cancels training and is re-raised. Returns\n"
        "{stages_run, stage_seconds, final_losses, networks_left_out, transfer_method, candidate_errors,\n"
        "candidate_agreement, choice_by_agreement, choice_refines, validation_pairs}. Raises autodt.Cancelled\n"
        "when cancelled.");

  py::class_<TransferModel>(m, "TransferModel", "A trained model folder, loaded for transfer.")
      .def_static("load",
                  [](const py::object& dir) {
                    const std::filesystem::path path = to_path(dir, "model_dir");
                    py::gil_scoped_release release;
                    return TransferModel::load(path);
                  },
                  py::arg("model_dir"))
      .def_property_readonly("info", [](const TransferModel& t) { return info_to_dict(t.info()); })
      .def("source_rest", [](const TransferModel& t) { return from_vertices(t.source_rest()); })
      .def("source_faces", [](const TransferModel& t) { return from_faces(t.source_faces()); })
      .def("target_rest", [](const TransferModel& t) { return from_vertices(t.target_rest()); })
      .def("target_faces", [](const TransferModel& t) { return from_faces(t.target_faces()); })
      .def("transfer",
           [](const TransferModel& t, const py::object& frames, const py::object& root_motion,
              const py::object& threads, const py::object& method, const py::object& progress) {
             const std::vector<MatrixX3d> input = to_vertex_list(frames, "frames");
             TransferOptions o;
             const std::string m = to_string(method, "method");
             try {
               o.method = parse_transfer_method(m);
             } catch (const UsageError&) {
               throw UsageError("method: expected 'chosen', 'vcgan', 'direct', 'retrieval', 'examples' or 'blend', got '" + m + "'");
             }
             o.root_motion = to_bool(root_motion, "root_motion");
             o.threads = static_cast<int>(to_integer(threads, "threads", 0, kMaxThreads));
             NativeCall call(progress, nullptr);
             o.progress = call.progress();
             o.cancel = call.token();
             const std::vector<MatrixX3d> out = call.run([&] { return t.transfer(input, o); });
             py::list result;
             for (const auto& V : out) result.append(from_vertices(V));
             return result;
           },
           py::arg("frames"), py::arg("root_motion") = true, py::arg("threads") = 0, py::arg("method") = "chosen",
           py::arg("progress") = py::none(),
           "Transfers animation frames (buffers of the source's #V*3 coordinates, in time order) to the\n"
           "target: one array('f') of the target's #V*3 coordinates per frame. method: 'chosen' (as\n"
           "training chose, info['transfer_method']), 'vcgan' (through the networks), 'direct', 'retrieval',\n"
           "'examples' (direct, corrected by the training pairs) or 'blend' (direct, and the networks where\n"
           "direct transfer misses the motion of the target's examples). progress(event: dict) is called\n"
           "with the GIL held after each piece of 16 frames ({stage: 'transfer', iteration: frames done,\n"
           "total, eta_s, ...}); an exception it raises stops the transfer and is re-raised.");
}

}  // namespace autodt::python
