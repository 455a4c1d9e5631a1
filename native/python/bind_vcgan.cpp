#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "autodt/core/error.h"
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
// unknown name reaches training, which rejects it.
TrainOptions options_from_dict(const py::dict& d, const ShapeSet& source, const ShapeSet& target) {
  TrainOptions o = preset_options(d.contains("preset") ? d["preset"].cast<std::string>() : std::string("fast"));
  auto rest = [](const ShapeSet& set, const py::handle& v) {
    if (py::isinstance<py::str>(v)) return resolve_rest_index(set, v.cast<std::string>());
    return v.cast<int>();
  };
  for (const auto& [key_handle, value] : d) {
    const std::string key = py::str(key_handle);
    if (key == "preset") continue;
    if (key == "seed") o.seed = value.cast<unsigned long>();
    else if (key == "threads") o.threads = value.cast<int>();
    else if (key == "rest_source") o.rest_source = rest(source, value);
    else if (key == "rest_target") o.rest_target = rest(target, value);
    else if (key == "semantic_pairs") o.semantic_pairs = value.cast<std::vector<std::pair<std::string, std::string>>>();
    else o.hyper[key] = value.cast<double>();
  }
  return o;
}

}  // namespace

void bind_vcgan(py::module_& m) {
  m.def("preset_options", [](const std::string& preset) { return options_to_dict(preset_options(preset)); },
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

  m.def("read_model_info", [](const std::filesystem::path& dir) { return info_to_dict(read_model_info(dir)); },
        py::arg("model_dir"),
        "What a model folder holds, without loading weights (also for a cancelled or running training):\n"
        "{format_version, source_vertices, target_vertices, finished_stages}.");

  m.def("train",
        [](const ShapeSet& source, const ShapeSet& target, const std::filesystem::path& model_dir,
           const py::object& options, py::object progress, CancelToken* cancel, bool resume) {
          const TrainOptions o = options.is_none() ? preset_options("fast")
                                                   : options_from_dict(options.cast<py::dict>(), source, target);
          NativeCall call(std::move(progress), cancel);
          const TrainResult r = call.run(
              [&] { return train_model(source, target, model_dir, o, call.progress(), call.token(), resume); });
          py::dict d;
          d["stages_run"] = r.stages_run;
          d["stage_seconds"] = r.stage_seconds;
          d["final_losses"] = r.final_losses;
          return d;
        },
        py::arg("source"), py::arg("target"), py::arg("model_dir"), py::arg("options") = py::none(),
        py::arg("progress") = py::none(), py::arg("cancel") = nullptr, py::arg("resume") = false,
        "Trains a source -> target model into model_dir (see autodt train --help). options: a dict as\n"
        "preset_options() returns (any subset; \"preset\" picks the base). progress(event: dict) is called\n"
        "with the GIL held; an exception it raises cancels training and is re-raised. Returns\n"
        "{stages_run, stage_seconds, final_losses}. Raises autodt.Cancelled when cancelled.");

  py::class_<TransferModel>(m, "TransferModel", "A trained model folder, loaded for transfer.")
      .def_static("load", &TransferModel::load, py::arg("model_dir"), py::call_guard<py::gil_scoped_release>())
      .def_property_readonly("info", [](const TransferModel& t) { return info_to_dict(t.info()); })
      .def("source_rest", [](const TransferModel& t) { return from_vertices(t.source_rest()); })
      .def("source_faces", [](const TransferModel& t) { return from_faces(t.source_faces()); })
      .def("target_rest", [](const TransferModel& t) { return from_vertices(t.target_rest()); })
      .def("target_faces", [](const TransferModel& t) { return from_faces(t.target_faces()); })
      .def("transfer",
           [](const TransferModel& t, const py::object& frames, bool root_motion, int threads) {
             const std::vector<MatrixX3d> input = to_vertex_list(frames, "frames");
             TransferOptions o;
             o.root_motion = root_motion;
             o.threads = threads;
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
