// The `_autodt` extension module: autodt's library for Python (Blender's included). The bindings only
// convert types; validation and errors come from the C++ library. autodt::Error and its subclasses
// arrive as autodt.Error / UsageError / Cancelled with the library's message unchanged; out of memory
// as MemoryError with its one line.
#include <pybind11/pybind11.h>

#include "autodt/core/cancel.h"
#include "autodt/core/error.h"
#include "autodt/core/memory.h"
#include "bindings.h"

namespace py = pybind11;

PYBIND11_MODULE(_autodt, m) {
  m.doc() = "autodt: automatic unpaired shape deformation transfer (Gao et al. 2018, VC-GAN)";

  // Translators run most recently registered first, so the base class comes first.
  static py::exception<autodt::Error> error(m, "Error", PyExc_RuntimeError);
  static py::exception<autodt::UsageError> usage_error(m, "UsageError", error.ptr());
  static py::exception<autodt::Cancelled> cancelled(m, "Cancelled", error.ptr());
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const autodt::Cancelled& e) {
      cancelled(e.what());
    } catch (const autodt::UsageError& e) {
      usage_error(e.what());
    } catch (const autodt::Error& e) {
      error(e.what());
    }
  });
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const std::exception& e) {
      // Out of memory (autodt::OutOfMemory, std::bad_alloc, libtorch's allocation failure) is a
      // MemoryError with the one-line message; anything else is left to the translators registered before.
      const std::string line = autodt::out_of_memory_message(e);
      if (line.empty()) throw;
      PyErr_SetString(PyExc_MemoryError, line.c_str());
    }
  });

  py::class_<autodt::CancelToken, std::shared_ptr<autodt::CancelToken>>(
      m, "CancelToken",
      "A flag that cancels a running train / lfd call from another thread; the call then raises "
      "autodt.Cancelled at its next safe point.")
      .def(py::init<>())
      .def("cancel", &autodt::CancelToken::cancel, "Asks the operation to stop (thread-safe).")
      .def_property_readonly("cancelled", &autodt::CancelToken::cancelled);

  autodt::python::bind_mesh(m);
  autodt::python::bind_lfd(m);
  autodt::python::bind_vcgan(m);
}
