// Argument and result conversion shared by every binding file: NumPy-friendly input that raises
// ValueError (not TypeError) naming the argument, the expected and the actual shape; results as
// NumPy arrays; and the Python type names the signatures (and so the generated _core.pyi) show.
#pragma once

#include <initializer_list>
#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/typing.h>
#include <Eigen/Core>

namespace gridnav_py {

namespace py = pybind11;

using RowMatrixX2d = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;
// What the converters return: C-contiguous float64 (other dtypes and sequences are converted).
using FloatArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
// A result array; shows as numpy.typing.NDArray[numpy.float64].
using NDArray = py::array_t<double>;

namespace detail {
inline bool accepts_any(PyObject*) { return true; }
inline bool is_true(PyObject* o) { return o == Py_True; }
inline bool is_false(PyObject* o) { return o == Py_False; }
}  // namespace detail

// An argument taken as any Python object and converted with the functions below; shows as
// numpy.typing.ArrayLike in signatures.
class ArrayLike : public py::object {
 public:
  PYBIND11_OBJECT_DEFAULT(ArrayLike, object, detail::accepts_any)
};

// Arguments that accept only True / only False (typing.Literal in signatures): overloads that
// differ in their result type by a flag's value.
class TrueLiteral : public py::bool_ {
 public:
  PYBIND11_OBJECT_DEFAULT(TrueLiteral, bool_, detail::is_true)
};
class FalseLiteral : public py::bool_ {
 public:
  PYBIND11_OBJECT_DEFAULT(FalseLiteral, bool_, detail::is_false)
};

// A dimension of any size in an expected shape; printed as "n".
constexpr py::ssize_t kAnySize = -1;
using Shape = std::vector<py::ssize_t>;

// "(n, 2)", "(5,)", "()": Python's spelling of a shape, kAnySize as n.
inline std::string shape_string(const Shape& shape) {
  std::string s = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i) s += ", ";
    s += shape[i] == kAnySize ? std::string("n") : std::to_string(shape[i]);
  }
  return s + (shape.size() == 1 ? ",)" : ")");
}

inline Shape shape_of(const py::array& a) { return Shape(a.shape(), a.shape() + a.ndim()); }

// The Python type name of obj, for messages.
inline std::string type_name(py::handle obj) {
  return py::str(py::type::handle_of(obj).attr("__name__")).cast<std::string>();
}

// "A[ or B][ (NOTE)]": the expected shapes as a message spells them.
inline std::string expected_shapes(std::initializer_list<Shape> shapes, const char* note) {
  std::string expected;
  for (const Shape& s : shapes) expected += (expected.empty() ? "" : " or ") + shape_string(s);
  if (note) expected += std::string(" (") + note + ")";
  return expected;
}

// The one shape check of the bindings: ValueError "NAME must have shape A[ or B][ (NOTE)], got
// shape C" unless the array has one of the given shapes.
inline void require_shape(const py::array& a, const char* name, std::initializer_list<Shape> shapes,
                          const char* note = nullptr) {
  for (const Shape& s : shapes) {
    bool ok = a.ndim() == static_cast<py::ssize_t>(s.size());
    for (std::size_t i = 0; ok && i < s.size(); ++i) ok = s[i] == kAnySize || a.shape(i) == s[i];
    if (ok) return;
  }
  throw py::value_error(std::string(name) + " must have shape " + expected_shapes(shapes, note) + ", got shape " +
                        shape_string(shape_of(a)));
}

// obj as a float64 array of one of the given shapes (require_shape), or ValueError "NAME must be a
// float array of shape ..., got an object of type T" when NumPy cannot convert it.
inline FloatArray float_array(py::handle obj, const char* name, std::initializer_list<Shape> shapes,
                              const char* note = nullptr) {
  FloatArray a = FloatArray::ensure(obj);
  if (!a) {
    throw py::value_error(std::string(name) + " must be a float array of shape " + expected_shapes(shapes, note) +
                          ", got an object of type " + type_name(obj));
  }
  require_shape(a, name, shapes, note);
  return a;
}

// Fixed-size vectors and matrices (row-major input, as NumPy writes them).
template <int N>
Eigen::Matrix<double, N, 1> as_vector(py::handle obj, const char* name, const char* note = nullptr) {
  const FloatArray a = float_array(obj, name, {{N}}, note);
  return Eigen::Map<const Eigen::Matrix<double, N, 1>>(a.data());
}

template <int R, int C>
Eigen::Matrix<double, R, C> as_matrix(py::handle obj, const char* name, const char* note = nullptr) {
  const FloatArray a = float_array(obj, name, {{R, C}}, note);
  return Eigen::Map<const Eigen::Matrix<double, R, C, Eigen::RowMajor>>(a.data());
}

inline Eigen::Vector2d as_vector2(py::handle obj, const char* name) { return as_vector<2>(obj, name); }

// A 6 x 6 covariance given whole, (6, 6), or as its diagonal, (6,) (the EKF's Q and P0).
inline Eigen::Matrix<double, 6, 6> as_covariance6(py::handle obj, const char* name) {
  const FloatArray a = float_array(obj, name, {{6}, {6, 6}}, "the diagonal or the whole matrix");
  if (a.ndim() == 1) return Eigen::Map<const Eigen::Matrix<double, 6, 1>>(a.data()).asDiagonal();
  return Eigen::Map<const Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(a.data());
}

// (n,) with n = expected, or any n when expected is kAnySize.
inline Eigen::VectorXd as_vector(py::handle obj, const char* name, py::ssize_t expected = kAnySize) {
  const FloatArray a = float_array(obj, name, {{expected}});
  return Eigen::Map<const Eigen::VectorXd>(a.data(), a.shape(0));
}

// (n, 2), n = rows or any n when rows is kAnySize.
inline RowMatrixX2d as_matrix_n2(py::handle obj, const char* name, py::ssize_t rows = kAnySize) {
  const FloatArray a = float_array(obj, name, {{rows, 2}});
  return Eigen::Map<const RowMatrixX2d>(a.data(), a.shape(0), 2);
}

// A new C-contiguous NumPy array with a copy of m: shape (n,) for a vector (a column), else
// (rows, cols).
template <typename Derived>
NDArray to_numpy(const Eigen::DenseBase<Derived>& m) {
  constexpr bool vector = Derived::ColsAtCompileTime == 1;
  NDArray out = vector ? NDArray({static_cast<py::ssize_t>(m.rows())})
                       : NDArray({static_cast<py::ssize_t>(m.rows()), static_cast<py::ssize_t>(m.cols())});
  Eigen::Map<Eigen::Matrix<double, Derived::RowsAtCompileTime, Derived::ColsAtCompileTime,
                           Derived::ColsAtCompileTime == 1 ? Eigen::ColMajor : Eigen::RowMajor>>(
      out.mutable_data(), m.rows(), m.cols()) = m;
  return out;
}

}  // namespace gridnav_py

namespace pybind11::detail {
template <>
struct handle_type_name<gridnav_py::ArrayLike> {
  static constexpr auto name = const_name("numpy.typing.ArrayLike");
};
template <>
struct handle_type_name<gridnav_py::TrueLiteral> {
  static constexpr auto name = const_name("typing.Literal[True]");
};
template <>
struct handle_type_name<gridnav_py::FalseLiteral> {
  static constexpr auto name = const_name("typing.Literal[False]");
};
}  // namespace pybind11::detail
