// SPDX-License-Identifier: MIT
#pragma once

/// What the two translation units of the extension share: the Python-side model (the library's
/// Model with a cached workspace and its fixed-size twins), numpy argument checks that name the
/// argument, and new result arrays.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstring>
#include <ipend/control/plan.hpp>
#include <ipend/ipend.hpp>
#include <ipend/integration/step.hpp>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace ipend::python {

namespace py = pybind11;

/// The model a Python `ipend.Model` holds: immutable, with a workspace for the one-state calls
/// (which run with the GIL held, so one workspace serves every Python thread) and, for one and two
/// links, the fixed-size models the batched kernels use.
struct PyModel {
  explicit PyModel(const Description& d) : model(d), data(model), step(model) {
    if (model.links() == 1) fixed1.emplace(d);
    if (model.links() == 2) fixed2.emplace(d);
  }
  Model<double> model;
  Data<double> data;
  StepData<double> step;
  std::optional<Model<double, 1>> fixed1;
  std::optional<Model<double, 2>> fixed2;
};

[[noreturn]] inline void fail(const std::string& name, const std::string& what) {
  throw InvalidArgument(name + ": " + what);
}

inline std::string shape_text(const std::vector<py::ssize_t>& s) {
  std::string t = "(";
  for (std::size_t i = 0; i < s.size(); ++i) t += (i ? ", " : "") + std::to_string(s[i]);
  return t + (s.size() == 1 ? ",)" : ")");
}

/// The name of obj's type ("str", "NoneType").
inline std::string type_name(py::handle obj) {
  return std::string(py::str(py::type::of(obj).attr("__name__")));
}

/// A value as one line of at most 60 characters, for a message: its repr with every run of
/// white space made one space (a numpy array's repr spans lines), cut with "...".
inline std::string shown(py::handle obj) {
  std::string r;
  try {
    r = std::string(py::repr(obj));
  } catch (const py::error_already_set&) {
    return "a " + type_name(obj);
  }
  std::string t;
  for (const char c : r) {
    const bool space = c == ' ' || c == '\n' || c == '\t' || c == '\r';
    if (space && (t.empty() || t.back() == ' ')) continue;
    t += space ? ' ' : c;
  }
  if (!t.empty() && t.back() == ' ') t.pop_back();
  return t.size() > 60 ? t.substr(0, 57) + "..." : t;
}

/// The byte order numpy writes for the other one than the machine's ('=' or '|' is native).
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
constexpr char kSwappedByteOrder = '<';
#else
constexpr char kSwappedByteOrder = '>';
#endif

/// Raises the Python error set if it is a MemoryError (numpy's), else clears it.
inline void keep_memory_error() {
  if (PyErr_ExceptionMatches(PyExc_MemoryError)) throw py::error_already_set();
  PyErr_Clear();
}

/// An aligned C-contiguous copy of a numpy array as dtype dt (numpy's casts, as
/// np.asarray(a, dt) does); a conversion that runs out of memory raises MemoryError.
inline py::object converted(py::handle array, py::dtype dt) {
  namespace npd = py::detail;
  py::object out = py::reinterpret_steal<py::object>(npd::npy_api::get().PyArray_FromAny_(
      array.ptr(), dt.release().ptr(), 0, 0,
      npd::npy_api::NPY_ARRAY_ENSUREARRAY_ | npd::npy_api::NPY_ARRAY_C_CONTIGUOUS_ |
          npd::npy_api::NPY_ARRAY_ALIGNED_ | npd::npy_api::NPY_ARRAY_FORCECAST_,
      nullptr));
  if (!out) throw py::error_already_set();
  return out;
}

/// A float64 C-contiguous view of a numpy argument: the array itself when it already is one in
/// the machine's byte order (no copy), else a converted copy of an array or sequence of real
/// numbers (integers, float16/32, float64 in the other byte order or another layout). Complex,
/// boolean, object and text data, `long double`, and any other shape than `shape` (−1: any size
/// on that axis) raise InvalidArgument naming the argument, before anything is converted; a
/// conversion that runs out of memory raises MemoryError.
class ArrayArg {
 public:
  ArrayArg(const char* name, py::handle obj, std::initializer_list<py::ssize_t> shape) {
    namespace npd = py::detail;
    const npd::npy_api& api = npd::npy_api::get();
    py::object any;  // obj as an array (a new one only for a sequence)
    if (api.PyArray_Check_(obj.ptr())) {
      const npd::PyArray_Proxy* a = npd::array_proxy(obj.ptr());
      const npd::PyArrayDescr_Proxy* d = npd::array_descriptor_proxy(a->descr);
      if (d->type_num == npd::npy_api::NPY_DOUBLE_ && d->byteorder != kSwappedByteOrder &&
          (a->flags & npd::npy_api::NPY_ARRAY_C_CONTIGUOUS_) &&
          (a->flags & npd::npy_api::NPY_ARRAY_ALIGNED_)) {
        data_ = reinterpret_cast<const double*>(a->data);
        check_shape(name, a->nd, a->dimensions, shape);
        return;
      }
      any = py::reinterpret_borrow<py::object>(obj);
    } else {
      any = py::reinterpret_steal<py::object>(api.PyArray_FromAny_(
          obj.ptr(), nullptr, 0, 0, npd::npy_api::NPY_ARRAY_ENSUREARRAY_, nullptr));
      if (!any) {
        keep_memory_error();
        fail(name, "expected an array of real numbers, got " + type_name(obj));
      }
    }
    const npd::PyArray_Proxy* a = npd::array_proxy(any.ptr());
    py::dtype dt = py::reinterpret_borrow<py::dtype>(reinterpret_cast<PyObject*>(a->descr));
    const char kind = dt.kind();
    if (kind != 'f' && kind != 'i' && kind != 'u')
      fail(name, "expected real numbers (float64), got dtype " + std::string(py::str(dt)));
    if (dt.itemsize() > 8 && kind == 'f')
      fail(name,
           "expected float64, got dtype " + std::string(py::str(dt)) + " (converting would round)");
    check_shape(name, a->nd, a->dimensions, shape);
    keep_ = converted(any, py::dtype::of<double>());
    data_ = reinterpret_cast<const double*>(npd::array_proxy(keep_.ptr())->data);
  }

  const double* data() const { return data_; }
  py::ssize_t rows() const { return dims_[0]; }
  py::ssize_t size(int axis) const { return dims_[axis]; }

 private:
  template <typename Dim>
  void check_shape(const char* name, int nd, const Dim* dims,
                   std::initializer_list<py::ssize_t> shape) {
    bool ok = nd == static_cast<int>(shape.size());
    const py::ssize_t* want_p = shape.begin();
    for (int i = 0; ok && i < nd; ++i) ok = want_p[i] < 0 || want_p[i] == dims[i];
    if (!ok) {
      const std::vector<py::ssize_t> got(dims, dims + nd), want(shape);
      bool any = true;
      std::string w = "(";
      for (std::size_t i = 0; i < want.size(); ++i) {
        w += (i ? ", " : "") + (want[i] < 0 ? std::string("B") : std::to_string(want[i]));
        any = any && want[i] < 0;
      }
      w += want.size() == 1 ? ",)" : ")";
      if (any)
        fail(name, "expected a " + std::to_string(want.size()) + "-D array, got shape " +
                       shape_text(got));
      fail(name, "expected shape " + w + ", got " + shape_text(got));
    }
    for (int i = 0; i < nd && i < 2; ++i) dims_[i] = static_cast<py::ssize_t>(dims[i]);
  }

  const double* data_ = nullptr;
  py::object keep_;  ///< the converted copy, if one was made
  py::ssize_t dims_[2] = {0, 0};
};

/// A real scalar argument: a Python float or int (not bool), or a numpy real scalar / 0-d array.
inline double scalar_arg(const char* name, py::handle obj) {
  if (PyFloat_Check(obj.ptr())) return PyFloat_AS_DOUBLE(obj.ptr());
  if (PyLong_Check(obj.ptr()) && !PyBool_Check(obj.ptr())) {
    const double x = PyLong_AsDouble(obj.ptr());
    if (x == -1.0 && PyErr_Occurred()) {
      PyErr_Clear();
      fail(name, "integer too large for a float64");
    }
    return x;
  }
  py::array a = py::array::ensure(obj);
  if (!a) PyErr_Clear();
  if (a && a.ndim() == 0 &&
      (a.dtype().kind() == 'f' || a.dtype().kind() == 'i' || a.dtype().kind() == 'u'))
    return py::cast<double>(a.attr("item")());
  fail(name, "expected a real number, got " + type_name(obj));
}

/// An integer argument >= lo: a Python int (not bool) or a numpy integer, else InvalidArgument
/// "name: must be an integer >= lo<note>, got <value>". Integers beyond long long's range are
/// taken as its limits (every such argument is a count that something smaller caps).
inline long long integer_arg(const char* name, py::handle obj, long long lo,
                             const std::string& note = "") {
  py::object value;
  if (PyLong_Check(obj.ptr()) && !PyBool_Check(obj.ptr())) {
    value = py::reinterpret_borrow<py::object>(obj);
  } else {
    py::array a = py::array::ensure(obj);
    if (!a) PyErr_Clear();
    if (a && a.ndim() == 0 && (a.dtype().kind() == 'i' || a.dtype().kind() == 'u'))
      value = a.attr("item")();
  }
  long long x = lo - 1;
  if (value) {
    int overflow = 0;
    x = PyLong_AsLongLongAndOverflow(value.ptr(), &overflow);
    if (overflow) x = overflow > 0 ? std::numeric_limits<long long>::max() : lo - 1;
  }
  if (x < lo)
    fail(name, "must be an integer >= " + std::to_string(lo) + note + ", got " + shown(obj));
  return x;
}

/// A text argument: a Python str, else InvalidArgument "name: expected a string, got <type>".
inline std::string string_arg(const char* name, py::handle obj) {
  if (!PyUnicode_Check(obj.ptr())) fail(name, "expected a string, got " + type_name(obj));
  return py::cast<std::string>(obj);
}

/// A flag: True or False (a Python or numpy bool, or an integer), else InvalidArgument
/// "name: expected True or False, got <value>".
inline bool bool_arg(const char* name, py::handle obj) {
  if (PyBool_Check(obj.ptr())) return obj.ptr() == Py_True;
  if (PyLong_Check(obj.ptr())) return PyObject_IsTrue(obj.ptr()) == 1;
  py::array a = py::array::ensure(obj);
  if (!a) PyErr_Clear();
  if (a && a.ndim() == 0 &&
      (a.dtype().kind() == 'b' || a.dtype().kind() == 'i' || a.dtype().kind() == 'u'))
    return py::cast<bool>(a.attr("item")());
  fail(name, "expected True or False, got " + shown(obj));
}

/// What made a result of finite arguments overflow, for result_error.
constexpr const char* kStateOrForce = "the state or force";     ///< the CLI's (ipend eval)
constexpr const char* kOperatingPoint = "the operating point";  ///< the CLI's (linearize, lqr)
constexpr const char* kStateOrQdd = "the state or qdd";
constexpr const char* kStateForceOrDt = "the state, force or dt";

/// The error of a result that is not finite although every argument is (an overflow): the
/// CLI's message, "the result qdd is not finite: the state or force is too large for double
/// precision" (src/cmd_eval.cpp, src/cmd_control.cpp).
inline std::string result_message(const char* name, const char* cause) {
  return std::string("the result ") + name + " is not finite: " + cause +
         " is too large for double precision";
}

[[noreturn]] inline void result_error(const char* name, const char* cause) {
  throw InvalidArgument(result_message(name, cause));
}

/// Throws result_error unless every entry of m is finite.
template <typename Derived>
IPEND_ALWAYS_INLINE void require_finite_result(const char* name, const Eigen::DenseBase<Derived>& m,
                                               const char* cause = kStateOrForce) {
  if (!m.allFinite()) result_error(name, cause);
}

/// A new 1-D float64 array holding n values from p (numpy's C API directly: a third of the
/// cost of py::array_t's constructor, which matters for the one-state calls).
inline py::array_t<double> vector_out(const double* p, py::ssize_t n) {
  namespace npd = py::detail;
  const npd::npy_api& api = npd::npy_api::get();
  Py_intptr_t dims[1] = {n};
  PyObject* arr = api.PyArray_NewFromDescr_(api.PyArray_Type_,
                                            api.PyArray_DescrFromType_(npd::npy_api::NPY_DOUBLE_),
                                            1, dims, nullptr, nullptr, 0, nullptr);
  if (!arr) throw py::error_already_set();
  std::memcpy(npd::array_proxy(arr)->data, p, static_cast<std::size_t>(n) * sizeof(double));
  return py::reinterpret_steal<py::array_t<double>>(arr);
}

/// A new (rows, cols) C-order float64 array from an Eigen matrix of any storage order.
template <typename Derived>
py::array_t<double> matrix_out(const Eigen::MatrixBase<Derived>& m) {
  py::array_t<double> out({static_cast<py::ssize_t>(m.rows()), static_cast<py::ssize_t>(m.cols())});
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> o(
      out.mutable_data(), m.rows(), m.cols());
  o = m;
  return out;
}

/// The number of worker threads for B rows: `threads` (an integer >= 0; 0: every core), at most
/// one per 64 rows.
int worker_count(py::handle threads, py::ssize_t rows);

/// The step method: true for "rk4", false for "euler" (semi-implicit).
inline bool method_is_rk4(py::handle method) {
  const std::string s = string_arg("method", method);
  if (s != "rk4" && s != "euler")
    fail("method", "unknown value '" + s + "' (expected one of rk4, euler)");
  return s == "rk4";
}

/// A plan's rows as arrays: t0, dt, u_max, maneuver_rows, z (rows, 2n+2), u (rows,),
/// K (rows, 2n+2): what ipend.read_plan gives and Model.plan_trajectory's dict starts with.
inline py::dict plan_arrays(const Plan& plan) {
  py::dict d;
  d["t0"] = plan.t0;
  d["dt"] = plan.dt;
  d["u_max"] = plan.u_max;
  d["maneuver_rows"] = plan.maneuver_rows;
  d["z"] = matrix_out(plan.z.transpose());
  d["u"] = vector_out(plan.u.data(), plan.u.size());
  d["K"] = matrix_out(plan.K);
  return d;
}

void bind_batch(py::module_& m, py::class_<PyModel>& model);
/// The sweep kernel (closed loops of many initial states and models) and the plan reader: sweep.cpp.
void bind_sweep(py::module_& m);

}  // namespace ipend::python
