// Type conversions between Python objects and autodt's arrays, shared by the binding files.
//
// Blender's Python has no NumPy, so arrays travel through the buffer protocol: array.array('f'),
// memoryview, bytes cast to float, NumPy arrays where NumPy exists. Results come back as
// array.array('f') / array.array('i'), which Blender's foreach_set accepts directly.
#pragma once

#include <pybind11/pybind11.h>

#include <exception>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "autodt/core/cancel.h"
#include "autodt/mesh/mesh.h"
#include "autodt/mesh/shape_set.h"

namespace autodt::python {

namespace py = pybind11;

// Every conversion of an argument throws autodt::UsageError naming the argument (`what`) and what
// it got, so Python sees autodt.UsageError (an autodt.Error), never a bare TypeError or ValueError.
// The bindings therefore take py::object and convert here instead of letting pybind11 match types.

// A str or os.PathLike.
std::filesystem::path to_path(const py::handle& value, const char* what);
// A Python int (not bool) within [min, max].
long long to_integer(const py::handle& value, const char* what, long long min, long long max);
// A real number (int or float).
double to_number(const py::handle& value, const char* what);
bool to_bool(const py::handle& value, const char* what);
std::string to_string(const py::handle& value, const char* what);
// A sequence of str.
std::vector<std::string> to_string_list(const py::handle& value, const char* what);
// An autodt.ShapeSet (the object stays owned by Python).
const ShapeSet& to_shape_set(const py::handle& value, const char* what);
// An autodt.CancelToken or None (nullptr).
CancelToken* to_cancel_token(const py::handle& value, const char* what);
// A dict (None: empty).
py::dict to_dict_argument(const py::handle& value, const char* what);

// A float32 or float64 buffer of #V*3 values (1-D) or #V by 3 (2-D, C order) -> #V by 3.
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
