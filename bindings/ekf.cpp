// Python binding of the EKF baseline: gridnav._core.Ekf (wraps gridnav::Ekf) and
// gridnav._core.EkfMeasurementKind (gridnav::EkfMeasurementKind).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "common.hpp"
#include "format.hpp"
#include "gridnav/ekf.hpp"

namespace py = pybind11;

namespace gridnav_py {
// Ekf.run's kinds: EkfMeasurementKind members or their integer codes.
class MeasurementKinds : public py::object {
 public:
  PYBIND11_OBJECT_DEFAULT(MeasurementKinds, object, detail::accepts_any)
};
}  // namespace gridnav_py

namespace pybind11::detail {
template <>
struct handle_type_name<gridnav_py::MeasurementKinds> {
  static constexpr auto name = const_name("typing.Sequence[") + make_caster<gridnav::EkfMeasurementKind>::name +
                               const_name(" | int] | numpy.typing.ArrayLike");
};
}  // namespace pybind11::detail

namespace {

using gridnav::Ekf;
using gridnav::EkfMeasurementKind;
using gridnav::EkfParams;
using gridnav::Matrix6d;
using gridnav::Vector6d;
using gridnav::detail::fmt;
using gridnav_py::ArrayLike;
using gridnav_py::float_array;
using gridnav_py::FloatArray;
using gridnav_py::kAnySize;
using gridnav_py::NDArray;
using gridnav_py::to_numpy;

using gridnav_py::as_covariance6;

Vector6d vector6(py::handle obj, const char* name) {
  return gridnav_py::as_vector<6>(obj, name, "[x, y, yaw, vx, vy, vyaw]");
}

// kinds of Ekf.run, shape (n,): an integer array, or a sequence of EkfMeasurementKind members
// (NumPy keeps those as objects: each is read through __index__, as integers in it are).
gridnav::EkfBatchKinds batch_kinds(py::handle kinds, py::ssize_t n) {
  const char* const expected =
      "kinds must be EkfMeasurementKind members or integers 0 (BODY_VELOCITY), 1 (YAW), 2 (YAW_RATE), "
      "shape (n,); got ";
  py::array k_any = py::array::ensure(kinds);
  if (!k_any) throw py::value_error(expected + ("an object of type " + gridnav_py::type_name(kinds)));
  const char dtype = k_any.dtype().kind();
  if (dtype != 'i' && dtype != 'u' && dtype != 'O') {
    throw py::value_error(expected + ("dtype " + py::str(k_any.dtype()).cast<std::string>()));
  }
  gridnav_py::require_shape(k_any, "kinds", {{n}}, "like times");
  std::vector<std::int64_t> codes(static_cast<std::size_t>(n));
  if (dtype == 'O') {
    for (py::ssize_t i = 0; i < n; ++i) {
      const py::object item = k_any[py::int_(i)];
      PyObject* index = py::isinstance<py::float_>(item) ? nullptr : PyNumber_Index(item.ptr());
      if (!index) {
        PyErr_Clear();
        throw py::value_error("kinds[" + std::to_string(i) + "] is " + py::repr(item).cast<std::string>() +
                              ": kinds must be EkfMeasurementKind members or integers");
      }
      codes[i] = py::reinterpret_steal<py::int_>(index).cast<std::int64_t>();
    }
  } else {
    const auto k64 = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(k_any);
    std::copy(k64.data(), k64.data() + n, codes.begin());
  }
  gridnav::EkfBatchKinds k(n);
  for (py::ssize_t i = 0; i < n; ++i) {
    const std::int64_t v = codes[i];
    if (v < 0 || v > 3) {
      throw py::value_error("kinds[" + std::to_string(i) + "] = " + std::to_string(v) +
                            " is not one of the EkfMeasurementKind values 0 (BODY_VELOCITY), 1 (YAW), "
                            "2 (YAW_RATE), 3 (POSITION)");
    }
    k(i) = static_cast<std::int8_t>(v);
  }
  return k;
}

// Ekf.run: states (n, 6), or the tuple (states, covariances (n, 6, 6)).
py::object run_batch(Ekf& self, py::handle times, py::handle kinds, py::handle values, py::handle variances,
                     bool return_covariance) {
  const FloatArray t = float_array(times, "times", {{kAnySize}});
  const py::ssize_t n = t.shape(0);
  const gridnav::EkfBatchKinds k = batch_kinds(kinds, n);
  const FloatArray v = float_array(values, "values", {{n, 2}});
  const FloatArray var = float_array(variances, "variances", {{n, 3}});

  const Eigen::Map<const Eigen::VectorXd> t_map(t.data(), n);
  const Eigen::Map<const gridnav::EkfBatchValues> v_map(v.data(), n, 2);
  const Eigen::Map<const gridnav::EkfBatchVariances> var_map(var.data(), n, 3);
  gridnav::EkfBatchStates states;
  gridnav::EkfBatchCovariances covs;
  {
    py::gil_scoped_release release;
    states = self.run(t_map, k, v_map, var_map, return_covariance ? &covs : nullptr);
  }
  NDArray states_arr = to_numpy(states);
  if (!return_covariance) return std::move(states_arr);
  return py::make_tuple(states_arr, to_numpy(covs).attr("reshape")(n, 6, 6));
}

py::typing::Dict<py::str, py::int_> counts(const Ekf& e, bool accepted) {
  py::typing::Dict<py::str, py::int_> d;
  const std::pair<const char*, EkfMeasurementKind> kinds[] = {{"dvl", EkfMeasurementKind::kBodyVelocity},
                                                              {"yaw", EkfMeasurementKind::kYaw},
                                                              {"yaw_rate", EkfMeasurementKind::kYawRate},
                                                              {"position", EkfMeasurementKind::kPosition}};
  for (const auto& [name, kind] : kinds) {
    d[name] = accepted ? e.accepted_count(kind) : e.rejected_count(kind);
  }
  return d;
}

std::string repr(const Ekf& e) {
  std::size_t accepted = 0, rejected = 0;
  for (auto k : {EkfMeasurementKind::kBodyVelocity, EkfMeasurementKind::kYaw, EkfMeasurementKind::kYawRate,
                 EkfMeasurementKind::kPosition}) {
    accepted += e.accepted_count(k);
    rejected += e.rejected_count(k);
  }
  const EkfParams& p = e.params();
  std::ostringstream s;
  if (!e.initialized()) {
    s << "Ekf(uninitialized, rejection thresholds dvl=" << fmt(p.dvl_rejection_threshold)
      << " yaw=" << fmt(p.yaw_rejection_threshold) << " yaw_rate=" << fmt(p.yaw_rate_rejection_threshold) << ")";
    return s.str();
  }
  const Vector6d& x = e.state();
  // Root of the position covariance trace: one number for the horizontal uncertainty.
  const double sigma_xy = std::sqrt(std::max(0.0, e.covariance()(0, 0) + e.covariance()(1, 1)));
  s << "Ekf(t=" << fmt(e.time(), 12) << " s, x=" << fmt(x(0)) << " m, y=" << fmt(x(1)) << " m, yaw=" << fmt(x(2))
    << " rad, vx=" << fmt(x(3)) << " m/s, vy=" << fmt(x(4)) << " m/s, vyaw=" << fmt(x(5))
    << " rad/s, sigma_xy=" << fmt(sigma_xy) << " m, updates accepted=" << accepted << " rejected=" << rejected << ")";
  return s.str();
}

const char* const kClassDoc = R"doc(
Extended Kalman filter baseline: the planar subset of ROS robot_localization's
omnidirectional model, fusing DVL body velocity and IMU yaw / yaw rate.

State, shape (6,), in this order: [x, y, yaw, vx, vy, vyaw]
    x, y   m      position in the world frame (ENU: x east, y north)
    yaw    rad    heading of body x, counter-clockwise from world x, in (-pi, pi]
    vx, vy m/s    body-frame velocity (FLU: forward, left)
    vyaw   rad/s  yaw rate about body z (up)

Prediction is constant velocity (forward Euler over the time since the last
call): x += (vx cos yaw - vy sin yaw) dt, y += (vx sin yaw + vy cos yaw) dt,
yaw += vyaw dt (wrapped); P = F P F^T + Q dt. Every update first predicts to its
own time t. A t earlier than the filter time raises ValueError; an equal t is
allowed. Covariance updates use the Joseph form and keep P symmetric.

Parameters (keyword-only)
-------------------------
process_noise_covariance : (6, 6) or (6,) diagonal, optional
    Q in state order, as robot_localization's parameter of that name. A rate:
    each prediction adds Q * dt (units of the state squared per second), as
    robot_localization does. Default diag(0.05, 0.05, 0.06, 0.025, 0.025, 0.02),
    robot_localization's ekf_template.yaml values for these entries.
initial_estimate_covariance : (6, 6) or (6,) diagonal, optional
    P0 in state order. Default diag(1e-9) (robot_localization's template).
initial_state : (6,), optional
    State used by reset(t) and by the first update of a filter never reset.
    Without it, the first update initialises robot_localization's way: the
    filter time becomes its t, the measured entries take the measured values
    and their covariance block the measurement covariance, the rest stay 0
    with P0 (cross terms zeroed), and no gate applies. With it, the first
    update is reset(t) followed by an ordinary update.
dvl_rejection_threshold, yaw_rejection_threshold, yaw_rate_rejection_threshold, position_rejection_threshold : float
    Mahalanobis gates in standard deviations, as robot_localization's
    *_rejection_threshold: an update is applied only if y^T S^-1 y < threshold^2.
    Must be > 0; inf (the default) disables the gate.

Covariances must be finite, symmetric and positive semidefinite; variances
must be finite and >= 0 (ValueError naming the argument otherwise).
Measurement variances below 1e-9 are raised to 1e-9, as robot_localization
does. On any error the filter is left unchanged. Not thread-safe: use one
filter per thread.
)doc";

const char* const kKindDoc = R"doc(
The measurement kinds of Ekf.run's kinds argument; int(kind) is its code 0, 1, 2 or 3,
which run also accepts.  Ekf.accepted_counts and rejected_counts name them 'dvl',
'yaw', 'yaw_rate' and 'position'.
)doc";

const char* const kRunDoc = R"doc(
Replay n measurements in time order, in C++ with the GIL released; equal to
calling the update methods row by row, continuing from the current filter.

Parameters
----------
times : (n,) float, s
    Measurement times, non-decreasing and not earlier than the filter time.
kinds : (n,) EkfMeasurementKind or integer
    EkfMeasurementKind.BODY_VELOCITY (0, DVL), .YAW (1, IMU heading),
    .YAW_RATE (2, IMU gyro z) or .POSITION (3, a position fix): a sequence of
    members, or of their integer codes (an int8 array avoids a conversion).
values : (n, 2) float
    BODY_VELOCITY: [vx, vy] m/s, body FLU.   YAW: [yaw rad (world ENU), unused].
    YAW_RATE: [yaw rate rad/s, unused].   POSITION: [x, y] m, world ENU.
variances : (n, 3) float
    BODY_VELOCITY: [var_vx, cov_vx_vy, var_vy] (m/s)^2, the 2x2 covariance
    [[v0, v1], [v1, v2]].   YAW: [var_yaw rad^2, unused, unused].
    YAW_RATE: [var_yaw_rate (rad/s)^2, unused, unused].
    POSITION: [var_x, cov_x_y, var_y] m^2.
    Unused entries are never read and may be NaN.
return_covariance : bool
    Also return the covariance after each row.

Returns
-------
states : (n, 6) float, the state [x, y, yaw, vx, vy, vyaw] after each row; or,
if return_covariance, the tuple (states, covariances) with covariances
(n, 6, 6) float, the covariance after each row.

Raises ValueError naming the argument for wrong shapes, unknown kinds, or a
bad row (the row index is in the message); the filter is then unchanged.
)doc";

}  // namespace

void bind_ekf(py::module_& m) {
  // py::enum_ rather than py::native_enum (an enum.IntEnum): pybind11-stubgen writes the members of
  // a native enum in a form type checkers reject (mypy: "enum with zero members").
  py::enum_<EkfMeasurementKind>(m, "EkfMeasurementKind", kKindDoc)
      .value("BODY_VELOCITY", EkfMeasurementKind::kBodyVelocity,
             "DVL body velocity [vx, vy], m/s, body FLU (Ekf.update_body_velocity)")
      .value("YAW", EkfMeasurementKind::kYaw, "IMU heading, rad, world ENU (Ekf.update_yaw)")
      .value("YAW_RATE", EkfMeasurementKind::kYawRate, "IMU yaw rate, rad/s about body z up (Ekf.update_yaw_rate)")
      .value("POSITION", EkfMeasurementKind::kPosition, "position fix [x, y], m, world ENU (Ekf.update_position)");

  py::class_<Ekf>(m, "Ekf", kClassDoc)
      .def(py::init([](py::typing::Optional<ArrayLike> process_noise_covariance,
                       py::typing::Optional<ArrayLike> initial_estimate_covariance,
                       py::typing::Optional<ArrayLike> initial_state, double dvl_rejection_threshold,
                       double yaw_rejection_threshold, double yaw_rate_rejection_threshold,
                       double position_rejection_threshold) {
             EkfParams p;
             if (!process_noise_covariance.is_none()) {
               p.process_noise_covariance = as_covariance6(process_noise_covariance, "process_noise_covariance");
             }
             if (!initial_estimate_covariance.is_none()) {
               p.initial_estimate_covariance =
                   as_covariance6(initial_estimate_covariance, "initial_estimate_covariance");
             }
             if (!initial_state.is_none()) p.initial_state = vector6(initial_state, "initial_state");
             p.dvl_rejection_threshold = dvl_rejection_threshold;
             p.yaw_rejection_threshold = yaw_rejection_threshold;
             p.yaw_rate_rejection_threshold = yaw_rate_rejection_threshold;
             p.position_rejection_threshold = position_rejection_threshold;
             return Ekf(p);
           }),
           py::kw_only(), py::arg("process_noise_covariance") = py::none(),
           py::arg("initial_estimate_covariance") = py::none(), py::arg("initial_state") = py::none(),
           py::arg("dvl_rejection_threshold") = std::numeric_limits<double>::infinity(),
           py::arg("yaw_rejection_threshold") = std::numeric_limits<double>::infinity(),
           py::arg("yaw_rate_rejection_threshold") = std::numeric_limits<double>::infinity(),
           py::arg("position_rejection_threshold") = std::numeric_limits<double>::infinity())
      .def(
          "reset",
          [](Ekf& self, double t, py::typing::Optional<ArrayLike> state) {
            if (state.is_none()) {
              self.reset(t);
            } else {
              self.reset(t, vector6(state, "state"));
            }
          },
          py::arg("t"), py::arg("state") = py::none(),
          "Initialise at time t (s) with state, shape (6,), [x, y, yaw, vx, vy, vyaw] (default: the\n"
          "constructor's initial_state, else zeros); P = initial_estimate_covariance.  Counters are kept.")
      .def("clear", &Ekf::clear, "Back to uninitialised (state = initial_state or zeros, P = P0); counters zeroed.")
      .def("predict", &Ekf::predict, py::arg("t"),
           "Propagate to time t (s) >= time. RuntimeError if the filter is not initialised.")
      .def(
          "update_body_velocity",
          [](Ekf& self, double t, ArrayLike v_body, ArrayLike cov) {
            return self.update_body_velocity(t, gridnav_py::as_vector<2>(v_body, "v_body"),
                                             gridnav_py::as_matrix<2, 2>(cov, "cov"));
          },
          py::arg("t"), py::arg("v_body"), py::arg("cov"),
          "DVL update at time t (s): v_body, shape (2,), [vx, vy] m/s in the body frame (FLU), with\n"
          "its covariance cov, shape (2, 2), (m/s)^2. Returns False if the Mahalanobis gate rejected it\n"
          "(the filter is still predicted to t).")
      .def("update_yaw", &Ekf::update_yaw, py::arg("t"), py::arg("yaw"), py::arg("var"),
           "IMU heading update at time t (s): yaw rad (world ENU, counter-clockwise from east;\n"
           "any value, it is wrapped), var rad^2. Returns False if gated out.")
      .def("update_yaw_rate", &Ekf::update_yaw_rate, py::arg("t"), py::arg("rate"), py::arg("var"),
           "IMU yaw-rate update at time t (s): rate rad/s about body z (up), var (rad/s)^2.\n"
           "Returns False if gated out.")
      .def(
          "update_position",
          [](Ekf& self, double t, ArrayLike xy, ArrayLike cov) {
            return self.update_position(t, gridnav_py::as_vector<2>(xy, "xy"), gridnav_py::as_matrix<2, 2>(cov, "cov"));
          },
          py::arg("t"), py::arg("xy"), py::arg("cov"),
          "Absolute position fix at time t (s): xy, shape (2,), m, world ENU, with its covariance cov,\n"
          "shape (2, 2), m^2 (robot_localization's pose input on x, y). Returns False if the\n"
          "position_rejection_threshold gate rejected it.")
      // Three overloads, so that the stub tells type checkers what comes back: states alone for
      // return_covariance=False (the default), (states, covariances) for True, either for any other
      // truth value (numpy.bool_, 0, 1).
      .def(
          "run",
          [](Ekf& self, ArrayLike times, gridnav_py::MeasurementKinds kinds, ArrayLike values, ArrayLike variances,
             gridnav_py::FalseLiteral) { return NDArray(run_batch(self, times, kinds, values, variances, false)); },
          py::arg("times"), py::arg("kinds"), py::arg("values"), py::arg("variances"),
          py::arg("return_covariance") = false, kRunDoc)
      .def(
          "run",
          [](Ekf& self, ArrayLike times, gridnav_py::MeasurementKinds kinds, ArrayLike values, ArrayLike variances,
             gridnav_py::TrueLiteral) -> py::typing::Tuple<NDArray, NDArray> {
            return run_batch(self, times, kinds, values, variances, true);
          },
          py::arg("times"), py::arg("kinds"), py::arg("values"), py::arg("variances"), py::arg("return_covariance"),
          "The same, returning the tuple (states (n, 6), covariances (n, 6, 6)).")
      .def(
          "run",
          [](Ekf& self, ArrayLike times, gridnav_py::MeasurementKinds kinds, ArrayLike values, ArrayLike variances,
             bool return_covariance) -> py::typing::Union<NDArray, py::typing::Tuple<NDArray, NDArray>> {
            return run_batch(self, times, kinds, values, variances, return_covariance);
          },
          py::arg("times"), py::arg("kinds"), py::arg("values"), py::arg("variances"), py::arg("return_covariance"),
          "The same: states alone if return_covariance is false, else (states, covariances).")
      .def_property_readonly(
          "state", [](const Ekf& e) { return to_numpy(e.state()); },
          "[x m, y m, yaw rad, vx m/s, vy m/s, vyaw rad/s], shape (6,): position world ENU, velocity\n"
          "body FLU (a copy).")
      .def_property_readonly(
          "covariance", [](const Ekf& e) { return to_numpy(e.covariance()); },
          "State covariance, shape (6, 6), state order (a copy).")
      .def_property_readonly(
          "time",
          [](const Ekf& e) -> py::typing::Optional<py::float_> {
            return e.initialized() ? py::object(py::float_(e.time())) : py::object(py::none());
          },
          "Filter time in s, or None before initialisation.")
      .def_property_readonly("initialized", &Ekf::initialized,
                             "Whether reset() or a first measurement has set the filter time.")
      .def_property_readonly(
          "position", [](const Ekf& e) { return to_numpy(e.state().head<2>()); }, "[x, y], shape (2,), m, world ENU.")
      .def_property_readonly(
          "yaw", [](const Ekf& e) { return e.state()(gridnav::kEkfYaw); },
          "Heading in rad, counter-clockwise from world x (east), in (-pi, pi].")
      .def_property_readonly(
          "accepted_counts", [](const Ekf& e) { return counts(e, true); },
          "{'dvl': n, 'yaw': n, 'yaw_rate': n, 'position': n}: updates applied since construction or clear().")
      .def_property_readonly(
          "rejected_counts", [](const Ekf& e) { return counts(e, false); },
          "{'dvl': n, 'yaw': n, 'yaw_rate': n, 'position': n}: updates rejected by the gates.")
      .def_property_readonly(
          "process_noise_covariance", [](const Ekf& e) { return to_numpy(e.params().process_noise_covariance); },
          "Q, shape (6, 6), state order, per second (a copy).")
      .def_property_readonly(
          "initial_estimate_covariance", [](const Ekf& e) { return to_numpy(e.params().initial_estimate_covariance); },
          "P0, shape (6, 6), state order (a copy).")
      .def_property_readonly(
          "initial_state",
          [](const Ekf& e) -> py::typing::Optional<NDArray> {
            if (!e.params().initial_state) return py::none();
            return to_numpy(*e.params().initial_state);
          },
          "Initial state, shape (6,), or None.")
      .def_property_readonly(
          "dvl_rejection_threshold", [](const Ekf& e) { return e.params().dvl_rejection_threshold; },
          "Mahalanobis gate of update_body_velocity, standard deviations (inf: no gate).")
      .def_property_readonly(
          "yaw_rejection_threshold", [](const Ekf& e) { return e.params().yaw_rejection_threshold; },
          "Mahalanobis gate of update_yaw, standard deviations (inf: no gate).")
      .def_property_readonly(
          "yaw_rate_rejection_threshold", [](const Ekf& e) { return e.params().yaw_rate_rejection_threshold; },
          "Mahalanobis gate of update_yaw_rate, standard deviations (inf: no gate).")
      .def_property_readonly(
          "position_rejection_threshold", [](const Ekf& e) { return e.params().position_rejection_threshold; },
          "Mahalanobis gate of update_position, standard deviations (inf: no gate).")
      .def(
          "__copy__", [](const Ekf& e) { return Ekf(e); },
          "An independent filter with the same parameters, state, covariance, time and counters.")
      .def(
          "__deepcopy__", [](const Ekf& e, py::typing::Dict<py::object, py::object>) { return Ekf(e); },
          py::arg("memo"), "The same as __copy__ (the filter holds no Python objects).")
      .def("__repr__", &repr);
}
