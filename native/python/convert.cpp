#include "convert.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>

#include "autodt/core/error.h"

namespace autodt::python {
namespace {

std::string type_name(const py::handle& value) {
  return py::str(py::type::handle_of(value).attr("__name__"));
}

[[noreturn]] void wrong(const char* what, const std::string& expected, const py::handle& value) {
  throw UsageError(std::string(what) + ": expected " + expected + ", got " + type_name(value));
}

// Element count along each axis of a C-contiguous buffer of rank 1 or 2, last axis 3.
py::ssize_t rows_of_triples(const py::buffer_info& info, const char* what) {
  if (info.ndim == 1) {
    if (info.shape[0] % 3 != 0)
      throw UsageError(std::string(what) + ": length " + std::to_string(info.shape[0]) +
                            " is not a multiple of 3");
    if (info.strides[0] != info.itemsize)
      throw UsageError(std::string(what) + ": the buffer must be contiguous");
    return info.shape[0] / 3;
  }
  if (info.ndim == 2 && info.shape[1] == 3) {
    if (info.strides[1] != info.itemsize || info.strides[0] != 3 * info.itemsize)
      throw UsageError(std::string(what) + ": the buffer must be C-contiguous");
    return info.shape[0];
  }
  throw UsageError(std::string(what) + ": expected a flat buffer of x,y,z triples or an N by 3 buffer");
}

py::buffer_info request(const py::handle& object, const char* what) {
  if (!PyObject_CheckBuffer(object.ptr()))
    wrong(what, "a buffer (array.array, memoryview, numpy array)", object);
  try {
    return py::reinterpret_borrow<py::buffer>(object).request();
  } catch (py::error_already_set& e) {
    throw UsageError(std::string(what) + ": the buffer cannot be read (" + e.what() + ")");
  }
}

}  // namespace

std::filesystem::path to_path(const py::handle& value, const char* what) {
  if (py::isinstance<py::str>(value)) return std::filesystem::path(value.cast<std::string>());
  if (py::hasattr(value, "__fspath__")) {
    const py::object s = value.attr("__fspath__")();
    if (py::isinstance<py::str>(s)) return std::filesystem::path(s.cast<std::string>());
  }
  wrong(what, "a path (str or os.PathLike)", value);
}

long long to_integer(const py::handle& value, const char* what, long long min, long long max) {
  if (!py::isinstance<py::int_>(value) || py::isinstance<py::bool_>(value)) wrong(what, "an integer", value);
  int overflow = 0;
  const long long x = PyLong_AsLongLongAndOverflow(value.ptr(), &overflow);
  if (overflow != 0 || x < min || x > max)
    throw UsageError(std::string(what) + ": " + std::string(py::str(value)) + " is outside " + std::to_string(min) +
                     ".." + std::to_string(max));
  return x;
}

double to_number(const py::handle& value, const char* what) {
  if (py::isinstance<py::bool_>(value) || !(py::isinstance<py::int_>(value) || py::isinstance<py::float_>(value)))
    wrong(what, "a number", value);
  const double x = PyFloat_AsDouble(value.ptr());
  if (PyErr_Occurred()) {
    PyErr_Clear();
    throw UsageError(std::string(what) + ": " + std::string(py::str(value)) + " is not representable as a number");
  }
  return x;
}

bool to_bool(const py::handle& value, const char* what) {
  if (!py::isinstance<py::bool_>(value)) wrong(what, "True or False", value);
  return value.cast<bool>();
}

std::string to_string(const py::handle& value, const char* what) {
  if (!py::isinstance<py::str>(value)) wrong(what, "a str", value);
  return value.cast<std::string>();
}

std::vector<std::string> to_string_list(const py::handle& value, const char* what) {
  if (!py::isinstance<py::sequence>(value) || py::isinstance<py::str>(value)) wrong(what, "a list of str", value);
  std::vector<std::string> out;
  const py::sequence seq = py::reinterpret_borrow<py::sequence>(value);
  for (std::size_t i = 0; i < seq.size(); ++i) {
    const std::string item = std::string(what) + "[" + std::to_string(i) + "]";
    out.push_back(to_string(seq[i], item.c_str()));
  }
  return out;
}

const ShapeSet& to_shape_set(const py::handle& value, const char* what) {
  if (!py::isinstance<ShapeSet>(value)) wrong(what, "an autodt.ShapeSet", value);
  return value.cast<const ShapeSet&>();
}

CancelToken* to_cancel_token(const py::handle& value, const char* what) {
  if (value.is_none()) return nullptr;
  if (!py::isinstance<CancelToken>(value)) wrong(what, "an autodt.CancelToken or None", value);
  return value.cast<CancelToken*>();
}

py::dict to_dict_argument(const py::handle& value, const char* what) {
  if (value.is_none()) return py::dict();
  if (!py::isinstance<py::dict>(value)) wrong(what, "a dict or None", value);
  return py::reinterpret_borrow<py::dict>(value);
}

MatrixX3d to_vertices(const py::handle& buffer, const char* what) {
  const py::buffer_info info = request(buffer, what);
  const py::ssize_t rows = rows_of_triples(info, what);
  MatrixX3d V(rows, 3);
  const std::string fmt = info.format.empty() ? std::string() : info.format.substr(info.format.size() - 1);
  const bool native_order = info.format.size() == 1 || info.format[0] == '@' || info.format[0] == '=' ||
                            info.format[0] == '<';
  if (native_order && fmt == "f" && info.itemsize == 4) {
    const float* p = static_cast<const float*>(info.ptr);
    for (py::ssize_t i = 0; i < rows * 3; ++i) V.data()[i] = p[i];
  } else if (native_order && fmt == "d" && info.itemsize == 8) {
    std::memcpy(V.data(), info.ptr, sizeof(double) * rows * 3);
  } else {
    throw UsageError(std::string(what) + ": expected float32 or float64 values, got buffer format '" +
                         info.format + "'");
  }
  return V;
}

std::vector<MatrixX3d> to_vertex_list(const py::handle& sequence, const char* what) {
  if (!py::isinstance<py::sequence>(sequence) || py::isinstance<py::str>(sequence))
    wrong(what, "a list of vertex buffers", sequence);
  std::vector<MatrixX3d> shapes;
  const py::sequence seq = py::reinterpret_borrow<py::sequence>(sequence);
  shapes.reserve(seq.size());
  for (std::size_t i = 0; i < seq.size(); ++i) {
    const std::string item = std::string(what) + "[" + std::to_string(i) + "]";
    shapes.push_back(to_vertices(seq[i], item.c_str()));
  }
  return shapes;
}

MatrixX3i to_faces(const py::handle& buffer, const char* what) {
  const py::buffer_info info = request(buffer, what);
  const py::ssize_t rows = rows_of_triples(info, what);
  MatrixX3i F(rows, 3);
  auto copy = [&](auto tag) {
    using T = decltype(tag);
    const T* p = static_cast<const T*>(info.ptr);
    for (py::ssize_t i = 0; i < rows * 3; ++i) {
      const long long value = static_cast<long long>(p[i]);
      if (value < 0 || value > INT32_MAX)
        throw UsageError(std::string(what) + ": vertex index " + std::to_string(value) + " is out of range");
      F.data()[i] = static_cast<int>(value);
    }
  };
  // Buffer formats may carry a byte-order prefix ('<', '=', '@'); the letter says signedness.
  const std::string fmt = info.format.empty() ? std::string() : info.format.substr(info.format.size() - 1);
  const bool is_signed = fmt == "b" || fmt == "h" || fmt == "i" || fmt == "l" || fmt == "q";
  const bool is_unsigned = fmt == "B" || fmt == "H" || fmt == "I" || fmt == "L" || fmt == "Q";
  if (is_signed && info.itemsize == 4)
    copy(std::int32_t{});
  else if (is_signed && info.itemsize == 8)
    copy(std::int64_t{});
  else if (is_unsigned && info.itemsize == 4)
    copy(std::uint32_t{});
  else if (is_unsigned && info.itemsize == 8)
    copy(std::uint64_t{});
  else
    throw UsageError(std::string(what) + ": expected 32- or 64-bit integer indices, got buffer format '" +
                         info.format + "'");
  return F;
}

py::object from_vertices(const MatrixX3d& V) {
  std::string bytes(sizeof(float) * V.size(), '\0');
  float* out = reinterpret_cast<float*>(bytes.data());
  for (Eigen::Index i = 0; i < V.size(); ++i) out[i] = static_cast<float>(V.data()[i]);
  return py::module_::import("array").attr("array")("f", py::bytes(bytes));
}

py::object from_faces(const MatrixX3i& F) {
  static_assert(sizeof(int) == 4, "array('i') holds 32-bit ints here");
  const std::string bytes(reinterpret_cast<const char*>(F.data()), sizeof(int) * F.size());
  return py::module_::import("array").attr("array")("i", py::bytes(bytes));
}

py::dict to_dict(const ProgressEvent& e) {
  py::dict losses;
  for (const auto& [name, value] : e.losses) losses[py::str(name)] = value;
  py::dict d;
  d["stage"] = e.stage;
  d["iteration"] = e.iteration;
  d["total"] = e.total;
  d["losses"] = losses;
  d["elapsed_s"] = e.elapsed_s;
  d["eta_s"] = e.eta_s;
  d["message"] = e.message;
  return d;
}

struct NativeCall::State {
  py::object callback;
  std::unique_ptr<py::error_already_set> error;  // touched only with the GIL held
};

NativeCall::NativeCall(py::object callback, CancelToken* token)
    : state_(std::make_shared<State>()), token_(token ? token : &own_token_) {
  if (!callback.is_none() && !PyCallable_Check(callback.ptr()))
    throw UsageError("progress: expected a callable taking one dict, or None, got " + type_name(callback));
  state_->callback = std::move(callback);
  std::shared_ptr<State> state = state_;
  CancelToken* cancel = token_;
  progress_ = [state, cancel](const ProgressEvent& event) {
    py::gil_scoped_acquire gil;
    if (state->error) return;
    try {
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();
      if (!state->callback.is_none()) state->callback(to_dict(event));
    } catch (py::error_already_set& e) {
      state->error = std::make_unique<py::error_already_set>(std::move(e));
      cancel->cancel();
    }
  };
}

// The state (holding Python objects) dies here, with the GIL held by the calling binding.
NativeCall::~NativeCall() = default;

void NativeCall::rethrow_callback_error() {
  if (!state_->error) return;
  std::unique_ptr<py::error_already_set> error = std::move(state_->error);
  throw py::error_already_set(std::move(*error));
}

}  // namespace autodt::python
