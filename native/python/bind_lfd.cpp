#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "autodt/lfd/lfd.h"
#include "autodt/mesh/shape_set.h"
#include "bindings.h"
#include "convert.h"

namespace autodt::python {
namespace {

LfdDescriptor to_descriptor(const py::bytes& b) {
  const std::string s = b;
  if (s.size() != static_cast<std::size_t>(kLfdDescriptorBytes))
    throw py::value_error("LFD descriptor: expected " + std::to_string(kLfdDescriptorBytes) + " bytes, got " +
                          std::to_string(s.size()));
  LfdDescriptor d;
  std::copy(s.begin(), s.end(), d.bytes.begin());
  return d;
}

std::vector<LfdDescriptor> to_descriptors(const std::vector<py::bytes>& list) {
  std::vector<LfdDescriptor> out;
  out.reserve(list.size());
  for (const auto& b : list) out.push_back(to_descriptor(b));
  return out;
}

py::bytes from_descriptor(const LfdDescriptor& d) {
  return py::bytes(reinterpret_cast<const char*>(d.bytes.data()), d.bytes.size());
}

}  // namespace

void bind_lfd(py::module_& m) {
  m.attr("LFD_DESCRIPTOR_BYTES") = kLfdDescriptorBytes;
  m.def("lfd_descriptors",
        [](const ShapeSet& set, int threads, py::object progress, CancelToken* cancel) {
          NativeCall call(std::move(progress), cancel);
          const auto descriptors = call.run([&] {
            return lfd_descriptors(set.shapes, set.F, threads, call.progress(), call.token());
          });
          py::list out;
          for (const auto& d : descriptors) out.append(from_descriptor(d));
          return out;
        },
        py::arg("set"), py::arg("threads") = 0, py::arg("progress") = py::none(), py::arg("cancel") = nullptr,
        "Light field descriptors (bytes of LFD_DESCRIPTOR_BYTES each) of every shape of `set`.");
  m.def("lfd_distance",
        [](const py::bytes& a, const py::bytes& b) { return lfd_distance(to_descriptor(a), to_descriptor(b)); },
        py::arg("a"), py::arg("b"), "The integer light field distance of two descriptors.");
  m.def("lfd_distance_matrix",
        [](const std::vector<py::bytes>& a, const std::vector<py::bytes>& b, int threads, CancelToken* cancel) {
          const auto da = to_descriptors(a);
          const auto db = to_descriptors(b);
          NativeCall call(py::none(), cancel);
          return call.run([&] { return lfd_distance_matrix(da, db, threads, call.token()); });
        },
        py::arg("a"), py::arg("b"), py::arg("threads") = 0, py::arg("cancel") = nullptr,
        "distances[i][j] = lfd_distance(a[i], b[j]).");
}

}  // namespace autodt::python
