#include <pybind11/stl.h>
#include <climits>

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
  return d;
}

// TrainOptions <-> one flat dict: preset, seed, threads, rest_source, rest_target, semantic_pairs, and
// every hyperparameter by name.
py::dict options_to_dict(const TrainOptions& o) {
  py::dict d;
  d["preset"] = o.preset;
  d["seed"] = o.seed;
  d["threads"] = o.threads;
  d["rest_source"] = o.rest_source;
  d["rest_target"] = o.rest_target;
  d["semantic_pairs"] = o.semantic_pairs;
  for (const auto& [name, value] : o.hyper) d[py::str(name)] = value;
  return d;
}

// Starts from the preset named in `d` (default "fast") and applies the other keys. A rest shape may be
// given by index or by a member's name. Keys that are not fields go to `hyper` as they are, so an
// unknown name reaches training, which rejects it. A value of the wrong type is a UsageError naming
// its key.
TrainOptions options_from_dict(const py::dict& d, const ShapeSet& source, const ShapeSet& target) {
  TrainOptions o = preset_options(d.contains("preset") ? to_string(d["preset"], "options['preset']") : std::string("fast"));
  for (const auto& [key_handle, value] : d) {
    if (!py::isinstance<py::str>(key_handle))
      throw UsageError("options: keys are str, got " + std::string(py::str(py::type::handle_of(key_handle).attr("__name__"))));
    const std::string key = py::str(key_handle);
    const std::string what = "options['" + key + "']";
    auto rest = [&](const ShapeSet& set) {
      if (py::isinstance<py::str>(value)) return resolve_rest_index(set, value.cast<std::string>());
      return static_cast<int>(to_integer(value, what.c_str(), 0, set.size() - 1));
    };
    if (key == "preset") continue;
    if (key == "seed") o.seed = static_cast<unsigned long>(to_integer(value, what.c_str(), 0, LLONG_MAX));
    else if (key == "threads") o.threads = static_cast<int>(to_integer(value, what.c_str(), 0, kMaxThreads));
    else if (key == "rest_source") o.rest_source = rest(source);
    else if (key == "rest_target") o.rest_target = rest(target);
    else if (key == "semantic_pairs") {
      if (!py::isinstance<py::sequence>(value) || py::isinstance<py::str>(value))
        throw UsageError(what + ": expected a list of (source name, target name) pairs");
      o.semantic_pairs.clear();
      for (const auto& pair : py::reinterpret_borrow<py::sequence>(value)) {
        const auto names = to_string_list(pair, what.c_str());
        if (names.size() != 2) throw UsageError(what + ": each pair has two names, got " + std::to_string(names.size()));
        o.semantic_pairs.emplace_back(names[0], names[1]);
      }
    } else {
      o.hyper[key] = to_number(value, what.c_str());
    }
  }
  return o;
}

}  // namespace

void bind_vcgan(py::module_& m) {
  m.def("preset_options",
        [](const py::object& preset) { return options_to_dict(preset_options(to_string(preset, "preset"))); },
        py::arg("preset") = "fast",
        "Every training option of a preset (\"fast\", \"paper\", \"tiny\") as one flat dict.");

  m.def("hyperparameters",
        [] {
          py::list out;
          for (const auto& h : hyperparameter_docs()) {
            py::dict d;
            d["key"] = h.key;
            d["meaning"] = h.meaning;
            d["fast"] = h.fast;
            d["paper"] = h.paper;
            d["tiny"] = h.tiny;
            out.append(d);
          }
          return out;
        },
        "Every hyperparameter: [{key, meaning, fast, paper, tiny}] (the presets' values).");

  m.def("read_model_info",
        [](const py::object& dir) { return info_to_dict(read_model_info(to_path(dir, "model_dir"))); },
        py::arg("model_dir"),
        "What a model folder holds, without loading weights (also for a cancelled or running training):\n"
        "{format_version, source_vertices, target_vertices, finished_stages}.");

  m.def("train",
        [](const py::object& source_object, const py::object& target_object, const py::object& model_dir_object,
           const py::object& options, py::object progress, const py::object& cancel, const py::object& resume_object) {
          const ShapeSet& source = to_shape_set(source_object, "source");
          const ShapeSet& target = to_shape_set(target_object, "target");
          const std::filesystem::path model_dir = to_path(model_dir_object, "model_dir");
          const bool resume = to_bool(resume_object, "resume");
          const TrainOptions o = options_from_dict(to_dict_argument(options, "options"), source, target);
          NativeCall call(std::move(progress), to_cancel_token(cancel, "cancel"));
          const TrainResult r = call.run(
              [&] { return train_model(source, target, model_dir, o, call.progress(), call.token(), resume); });
          py::dict d;
          d["stages_run"] = r.stages_run;
          d["stage_seconds"] = r.stage_seconds;
          d["final_losses"] = r.final_losses;
          return d;
        },
        py::arg("source"), py::arg("target"), py::arg("model_dir"), py::arg("options") = py::none(),
        py::arg("progress") = py::none(), py::arg("cancel") = py::none(), py::arg("resume") = false,
        "Trains a source -> target model into model_dir (see autodt train --help). options: a dict as\n"
        "preset_options() returns (any subset; \"preset\" picks the base). progress(event: dict) is called\n"
        "with the GIL held; an exception it raises cancels training and is re-raised. Returns\n"
        "{stages_run, stage_seconds, final_losses}. Raises autodt.Cancelled when cancelled.");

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
              const py::object& threads) {
             const std::vector<MatrixX3d> input = to_vertex_list(frames, "frames");
             TransferOptions o;
             o.root_motion = to_bool(root_motion, "root_motion");
             o.threads = static_cast<int>(to_integer(threads, "threads", 0, kMaxThreads));
             NativeCall call(py::none(), nullptr);
             const std::vector<MatrixX3d> out = call.run([&] { return t.transfer(input, o); });
             py::list result;
             for (const auto& V : out) result.append(from_vertices(V));
             return result;
           },
           py::arg("frames"), py::arg("root_motion") = true, py::arg("threads") = 0,
           "Transfers animation frames (buffers of the source's #V*3 coordinates, in time order) to the\n"
           "target: one array('f') of the target's #V*3 coordinates per frame.");
}

}  // namespace autodt::python
