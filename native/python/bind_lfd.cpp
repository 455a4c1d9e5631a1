#include <pybind11/stl.h>

#include "autodt/core/error.h"
#include "autodt/core/threads.h"
#include "autodt/lfd/lfd.h"
#include "autodt/mesh/shape_set.h"
#include "bindings.h"
#include "convert.h"

namespace autodt::python {
namespace {

LfdDescriptor to_descriptor(const py::handle& value, const std::string& what) {
  if (!py::isinstance<py::bytes>(value))
    throw UsageError(what + ": expected an LFD descriptor (bytes), got " +
                     std::string(py::str(py::type::handle_of(value).attr("__name__"))));
  const std::string s = value.cast<std::string>();
  if (s.size() != static_cast<std::size_t>(kLfdDescriptorBytes))
    throw UsageError(what + ": an LFD descriptor has " + std::to_string(kLfdDescriptorBytes) + " bytes, got " +
                     std::to_string(s.size()));
  LfdDescriptor d;
  std::copy(s.begin(), s.end(), d.bytes.begin());
  return d;
}

std::vector<LfdDescriptor> to_descriptors(const py::handle& list, const char* what) {
  if (!py::isinstance<py::sequence>(list) || py::isinstance<py::bytes>(list) || py::isinstance<py::str>(list))
    throw UsageError(std::string(what) + ": expected a list of LFD descriptors (bytes), got " +
                     std::string(py::str(py::type::handle_of(list).attr("__name__"))));
  const py::sequence seq = py::reinterpret_borrow<py::sequence>(list);
  std::vector<LfdDescriptor> out;
  out.reserve(seq.size());
  for (std::size_t i = 0; i < seq.size(); ++i) out.push_back(to_descriptor(seq[i], std::string(what) + "[" + std::to_string(i) + "]"));
  return out;
}

py::bytes from_descriptor(const LfdDescriptor& d) {
  return py::bytes(reinterpret_cast<const char*>(d.bytes.data()), d.bytes.size());
}

}  // namespace

void bind_lfd(py::module_& m) {
  m.attr("LFD_DESCRIPTOR_BYTES") = kLfdDescriptorBytes;
  m.def("lfd_descriptors",
        [](const py::object& set_object, const py::object& threads_object, py::object progress,
           const py::object& cancel) {
          const ShapeSet& set = to_shape_set(set_object, "set");
          const int threads = static_cast<int>(to_integer(threads_object, "threads", 0, kMaxThreads));
          NativeCall call(std::move(progress), to_cancel_token(cancel, "cancel"));
          const auto descriptors = call.run([&] {
            return lfd_descriptors(set.shapes, set.F, threads, call.progress(), call.token());
          });
          py::list out;
          for (const auto& d : descriptors) out.append(from_descriptor(d));
          return out;
        },
        py::arg("set"), py::arg("threads") = 0, py::arg("progress") = py::none(), py::arg("cancel") = py::none(),
        "Light field descriptors (bytes of LFD_DESCRIPTOR_BYTES each) of every shape of `set`.");
  m.def("lfd_distance",
        [](const py::object& a, const py::object& b) {
          const LfdDescriptor da = to_descriptor(a, "a");  // in order, so the first bad one is named
          const LfdDescriptor db = to_descriptor(b, "b");
          return lfd_distance(da, db);
        },
        py::arg("a"), py::arg("b"), "The integer light field distance of two descriptors.");
  m.def("lfd_distance_matrix",
        [](const py::object& a, const py::object& b, const py::object& threads_object, const py::object& cancel) {
          const auto da = to_descriptors(a, "a");
          const auto db = to_descriptors(b, "b");
          const int threads = static_cast<int>(to_integer(threads_object, "threads", 0, kMaxThreads));
          NativeCall call(py::none(), to_cancel_token(cancel, "cancel"));
          return call.run([&] { return lfd_distance_matrix(da, db, threads, call.token()); });
        },
        py::arg("a"), py::arg("b"), py::arg("threads") = 0, py::arg("cancel") = py::none(),
        "distances[i][j] = lfd_distance(a[i], b[j]).");
}

}  // namespace autodt::python
