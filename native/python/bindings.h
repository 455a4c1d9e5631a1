// The binding files of the `_autodt` module, one per library area.
#pragma once

#include <pybind11/pybind11.h>

namespace autodt::python {

void bind_mesh(pybind11::module_& m);   // ShapeSet, meshes, mesh reports
void bind_lfd(pybind11::module_& m);    // light field descriptors and distances
void bind_vcgan(pybind11::module_& m);  // training options, train, TransferModel

}  // namespace autodt::python
