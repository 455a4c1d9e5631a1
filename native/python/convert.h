// Type conversions between Python objects and autodt's arrays, shared by the binding files.
//
// Blender's Python has no NumPy, so arrays travel through the buffer protocol: array.array('f'),
// memoryview, bytes cast to float, NumPy arrays where NumPy exists. Results come back as
// array.array('f') / array.array('i'), which Blender's foreach_set accepts directly.
#pragma once

#include <pybind11/pybind11.h>

#include <exception>
#include <memory>
#include <optional>
#include <vector>

#include "autodt/core/cancel.h"
#include "autodt/mesh/mesh.h"

namespace autodt::python {

namespace py = pybind11;

// A float32 or float64 buffer of #V*3 values (1-D) or #V by 3 (2-D, C order) -> #V by 3.
// Raises TypeError / ValueError naming `what` when the buffer has another type or shape.
MatrixX3d to_vertices(const py::handle& buffer, const char* what);
// A sequence of such buffers.
std::vector<MatrixX3d> to_vertex_list(const py::handle& sequence, const char* what);
// An integer buffer of #F*3 indices (1-D) or #F by 3 -> #F by 3.
MatrixX3i to_faces(const py::handle& buffer, const char* what);

// #V by 3 -> array.array('f') of #V*3 values; #F by 3 -> array.array('i').
py::object from_vertices(const MatrixX3d& V);
py::object from_faces(const MatrixX3i& F);

// ProgressEvent -> dict {stage, iteration, total, losses, elapsed_s, eta_s, message}.
py::dict to_dict(const ProgressEvent& event);

// Runs native code with the GIL released while forwarding its progress events to a Python callable
// (None: no callable). Each event reacquires the GIL, checks for pending signals (Ctrl-C) and calls
// the callable; an exception there (or KeyboardInterrupt) cancels the run through the token and is
// re-raised once the native code has returned. `token` may be null: a private token is used.
class NativeCall {
public:
  NativeCall(py::object callback, CancelToken* token);
  ~NativeCall();
  const ProgressCallback& progress() const { return progress_; }
  const CancelToken* token() const { return token_; }

  // Calls f() (which returns a value) with the GIL released; then re-raises a Python error the
  // callback raised, or else the native exception, or returns f's result.
  template <class F>
  auto run(F&& f) -> decltype(f()) {
    std::exception_ptr native_error;
    std::optional<decltype(f())> result;
    {
      py::gil_scoped_release release;
      try {
        result.emplace(f());
      } catch (...) {
        native_error = std::current_exception();
      }
    }
    rethrow_callback_error();
    if (native_error) std::rethrow_exception(native_error);
    return std::move(*result);
  }

private:
  struct State;
  void rethrow_callback_error();
  std::shared_ptr<State> state_;
  CancelToken own_token_;
  CancelToken* token_;
  ProgressCallback progress_;
};

}  // namespace autodt::python
