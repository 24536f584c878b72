// Python binding of the fixed-interval RTS smoother: gridnav._core.RtsSmoother (wraps
// gridnav::RtsSmoother, cpp/include/gridnav/estimator/rts_smoother.hpp).
#include <string>
#include <vector>

#include <pybind11/stl.h>

#include "common.hpp"
#include "gridnav/estimator/rts_smoother.hpp"

namespace py = pybind11;

namespace {

using gridnav::RtsSmoother;
using gridnav_py::ArrayLike;
using gridnav_py::float_array;
using gridnav_py::FloatArray;
using gridnav_py::kAnySize;
using gridnav_py::NDArray;
using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

}  // namespace

void bind_smoother(py::module_& m) {
  py::class_<RtsSmoother>(m, "RtsSmoother", R"doc(
Fixed-interval Rauch-Tung-Striebel smoother (Rauch, Tung, Striebel 1965; Saerkkae 2013): the
backward pass over a Kalman filter's recorded history, for a state of any dimension n
(docs/model.md, eqs. 110-112).  The states may be an error-state filter's total states.)doc")
      .def(py::init<int, std::vector<int>>(), py::arg("dim"), py::arg("angles") = std::vector<int>(),
           "dim: the state dimension n (>= 1); angles: indices of the components that are angles (rad),\n"
           "whose smoothing differences are wrapped to [-pi, pi].")
      .def_property_readonly("dim", &RtsSmoother::dim)
      .def_property_readonly("angles", &RtsSmoother::angles)
      .def(
          "smooth",
          [](RtsSmoother& s, ArrayLike F, ArrayLike x_pred, ArrayLike P_pred, ArrayLike x_filt, ArrayLike P_filt) {
            const py::ssize_t n = s.dim();
            const FloatArray xf = float_array(x_filt, "x_filt", {{kAnySize, n}}, "one state per time point");
            const py::ssize_t N = xf.shape(0);
            if (N < 1) throw py::value_error("x_filt must hold at least one time point, got 0");
            const FloatArray Pf = float_array(P_filt, "P_filt", {{N, n, n}}, "one covariance per time point");
            const FloatArray ff = float_array(F, "F", {{N, n, n}}, "row k: the transition from k - 1 to k");
            const FloatArray xp = float_array(x_pred, "x_pred", {{N, n}}, "row k: the prediction of k from k - 1");
            const FloatArray Pp = float_array(P_pred, "P_pred", {{N, n, n}}, "row k: its covariance");
            NDArray xs({N, n});
            NDArray Ps({N, n, n});
            {
              py::gil_scoped_release release;
              auto mat = [n](const FloatArray& a, py::ssize_t k) {
                return Eigen::MatrixXd(Eigen::Map<const RowMatrixXd>(a.data() + k * n * n, n, n));
              };
              auto vec = [n](const FloatArray& a, py::ssize_t k) {
                return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(a.data() + k * n, n));
              };
              s.start(vec(xf, 0), mat(Pf, 0));
              for (py::ssize_t k = 1; k < N; ++k) s.push(mat(ff, k), vec(xp, k), mat(Pp, k), vec(xf, k), mat(Pf, k));
              s.smooth();
              for (py::ssize_t k = 0; k < N; ++k) {
                const auto kk = static_cast<std::size_t>(k);
                Eigen::Map<Eigen::VectorXd>(xs.mutable_data() + k * n, n) = s.smoothed_states()[kk];
                Eigen::Map<RowMatrixXd>(Ps.mutable_data() + k * n * n, n, n) = s.smoothed_covariances()[kk];
              }
            }
            return py::make_tuple(xs, Ps);
          },
          py::arg("F"), py::arg("x_pred"), py::arg("P_pred"), py::arg("x_filt"), py::arg("P_filt"), R"doc(
The backward pass over N time points (in C++ without the GIL).  x_filt (N, n), P_filt (N, n, n):
the filter's state and covariance at each point (after its measurement, if any); F (N, n, n),
x_pred (N, n), P_pred (N, n, n): row k >= 1 the transition from point k - 1 and the prediction of
point k from it (row 0 is not used).  Returns (x_smoothed (N, n), P_smoothed (N, n, n)).
ValueError on a wrong shape or a non-finite value; RuntimeError when a predicted covariance
is not positive semi-definite.)doc");
}
