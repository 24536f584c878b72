// Bindings: the streaming estimator, its typed samples, parameters, counters and outputs.
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "common.hpp"
#include "gridnav/estimator/streaming_estimator.hpp"

namespace py = pybind11;
using namespace gridnav;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using gridnav_py::RowMatrixX2d;
using RowMatrixX3d = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using RowMatrixX4d = Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor>;
using RowMatrixX6d = Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>;
using RowMatrixX9d = Eigen::Matrix<double, Eigen::Dynamic, 9, Eigen::RowMajor>;
using RowMatrixX36d = Eigen::Matrix<double, Eigen::Dynamic, 36, Eigen::RowMajor>;
using RowMatrix3d = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
using RowMatrix6d = Eigen::Matrix<double, 6, 6, Eigen::RowMajor>;

using gridnav_py::ArrayLike;
using gridnav_py::as_covariance6;
using gridnav_py::as_matrix;
using gridnav_py::as_vector;
using gridnav_py::float_array;
using gridnav_py::FloatArray;
using gridnav_py::kAnySize;
using gridnav_py::NDArray;

DvlSample make_dvl(double t, py::handle v_body, bool valid, py::handle cov) {
  DvlSample s;
  s.t = t;
  s.v_body = as_vector<3>(v_body, "v_body", "m/s, body FLU");
  s.valid = valid;
  if (!cov.is_none()) s.cov = as_matrix<3, 3>(cov, "cov", "(m/s)^2, body FLU");
  return s;
}

ImuSample make_imu(double t, double yaw, double yaw_rate, double yaw_var, double yaw_rate_var, double roll,
                   double pitch) {
  return ImuSample{t, yaw, yaw_rate, yaw_var, yaw_rate_var, roll, pitch};
}

PositionFix make_fix(double t, py::handle position, py::handle cov, const std::string& source) {
  PositionFix f;
  f.t = t;
  const FloatArray p = float_array(position, "position", {{2}, {3}}, "[x, y] or [x, y, z], m, world ENU");
  f.position = Eigen::Vector3d(p.data()[0], p.data()[1], p.shape(0) == 3 ? p.data()[2] : kNaN);
  const FloatArray c = float_array(cov, "cov", {{2, 2}, {3, 3}}, "m^2, world ENU");
  if (c.shape(0) == 2) {
    f.cov.topLeftCorner<2, 2>() = Eigen::Map<const Eigen::Matrix<double, 2, 2, Eigen::RowMajor>>(c.data());
  } else {
    f.cov = Eigen::Map<const RowMatrix3d>(c.data());
  }
  f.source = source;
  return f;
}

std::string num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

py::typing::Dict<py::str, py::int_> counters_dict(const EstimatorCounters& c) {
  py::typing::Dict<py::str, py::int_> d;
  d["imu_received"] = c.imu_received;
  d["dvl_received"] = c.dvl_received;
  d["dvl_processed"] = c.dvl_processed;
  d["dvl_integrated"] = c.dvl_integrated;
  d["dvl_invalid"] = c.dvl_invalid;
  d["dvl_before_heading"] = c.dvl_before_heading;
  d["dvl_no_heading"] = c.dvl_no_heading;
  d["dvl_gaps"] = c.dvl_gaps;
  d["imu_out_of_order"] = c.imu_out_of_order;
  d["dvl_out_of_order"] = c.dvl_out_of_order;
  d["imu_reordered"] = c.imu_reordered;
  d["dvl_reordered"] = c.dvl_reordered;
  d["dvl_implausible"] = c.dvl_implausible;
  d["nonfinite_rejected"] = c.nonfinite_rejected;
  d["ekf_rejected"] = c.ekf_rejected;
  d["fixes_received"] = c.fixes_received;
  d["fixes_invalid"] = c.fixes_invalid;
  d["fixes_late"] = c.fixes_late;
  d["fixes_too_old"] = c.fixes_too_old;
  d["grid_fixes_accepted"] = c.grid_fixes_accepted;
  d["grid_fixes_rejected"] = c.grid_fixes_rejected;
  d["grid_recoveries"] = c.grid_recoveries;
  d["ekf_fixes_accepted"] = c.ekf_fixes_accepted;
  d["ekf_fixes_rejected"] = c.ekf_fixes_rejected;
  d["ekf_recoveries"] = c.ekf_recoveries;
  d["fusion_fixes_accepted"] = c.fusion_fixes_accepted;
  d["fusion_fixes_rejected"] = c.fusion_fixes_rejected;
  d["fusion_recoveries"] = c.fusion_recoveries;
  d["fusion_alignments"] = c.fusion_alignments;
  d["depth_received"] = c.depth_received;
  d["depth_rejected"] = c.depth_rejected;
  d["depth_gated"] = c.depth_gated;
  d["depth_recoveries"] = c.depth_recoveries;
  d["reruns"] = c.reruns;
  d["module_reanchors"] = c.module_reanchors;
  d["phase_decode_failures"] = c.phase_decode_failures;
  return d;
}

// Outputs as column arrays (built without the GIL).
struct OutputColumns {
  Eigen::VectorXd t, heading, heading_var;
  Eigen::Matrix<bool, Eigen::Dynamic, 1> valid, in_gap;
  RowMatrixX3d v_body;
  RowMatrixX9d dvl_cov;
  RowMatrixX2d grid_xy, dr_xy;
  RowMatrixX4d grid_cov;
  RowMatrixX6d ekf_state;
  RowMatrixX36d ekf_cov;
  RowMatrixX4d dr_cov;
  RowMatrixX2d fusion_xy;
  RowMatrixX4d fusion_cov;
  Eigen::VectorXd heading_offset, heading_offset_var, dvl_scale, dvl_scale_var, z, z_var;
  Eigen::VectorXi revision;
  Eigen::VectorXd interval_dt, phase_residual;
  RowMatrixX2d interval_velocity;
  Eigen::MatrixXd cell_activity;
  bool has_ekf = false, has_fusion = false;

  explicit OutputColumns(const std::vector<EstimateOutput>& outs, bool ekf, bool fusion)
      : has_ekf(ekf), has_fusion(fusion) {
    const Eigen::Index n = static_cast<Eigen::Index>(outs.size());
    t.resize(n);
    heading.resize(n);
    heading_var.resize(n);
    valid.resize(n);
    in_gap.resize(n);
    v_body.resize(n, 3);
    dvl_cov.resize(n, 9);
    grid_xy.resize(n, 2);
    dr_xy.resize(n, 2);
    grid_cov.resize(n, 4);
    dr_cov.resize(n, 4);
    z.resize(n);
    z_var.resize(n);
    revision.resize(n);
    interval_dt.resize(n);
    phase_residual.resize(n);
    interval_velocity.resize(n, 2);
    const Eigen::Index cells = n ? outs.front().cell_activity.size() : 0;
    cell_activity.resize(n, cells);
    if (has_ekf) {
      ekf_state.resize(n, 6);
      ekf_cov.resize(n, 36);
    }
    if (has_fusion) {
      fusion_xy.resize(n, 2);
      fusion_cov.resize(n, 4);
      heading_offset.resize(n);
      heading_offset_var.resize(n);
      dvl_scale.resize(n);
      dvl_scale_var.resize(n);
    }
    for (Eigen::Index i = 0; i < n; ++i) {
      const EstimateOutput& o = outs[static_cast<std::size_t>(i)];
      t[i] = o.t;
      heading[i] = o.heading;
      heading_var[i] = o.heading_var;
      valid[i] = o.valid;
      in_gap[i] = o.in_gap;
      v_body.row(i) = o.v_body.transpose();
      Eigen::Map<RowMatrix3d>(dvl_cov.row(i).data()) = o.dvl_cov;
      grid_xy.row(i) = o.grid_xy.transpose();
      dr_xy.row(i) = o.dr_xy.transpose();
      Eigen::Map<Eigen::Matrix<double, 2, 2, Eigen::RowMajor>>(grid_cov.row(i).data()) = o.grid_cov;
      Eigen::Map<Eigen::Matrix<double, 2, 2, Eigen::RowMajor>>(dr_cov.row(i).data()) = o.dr_cov;
      z[i] = o.z;
      z_var[i] = o.z_var;
      revision[i] = o.revision;
      interval_dt[i] = o.interval_dt;
      phase_residual[i] = o.phase_residual;
      interval_velocity.row(i) = o.interval_velocity.transpose();
      if (cells) cell_activity.row(i) = o.cell_activity.transpose();
      if (has_ekf) {
        ekf_state.row(i) = o.ekf_state.transpose();
        Eigen::Map<RowMatrix6d>(ekf_cov.row(i).data()) = o.ekf_cov;
      }
      if (has_fusion) {
        fusion_xy.row(i) = o.fusion_xy.transpose();
        Eigen::Map<Eigen::Matrix<double, 2, 2, Eigen::RowMajor>>(fusion_cov.row(i).data()) = o.fusion_cov;
        heading_offset[i] = o.heading_offset;
        heading_offset_var[i] = o.heading_offset_var;
        dvl_scale[i] = o.dvl_scale;
        dvl_scale_var[i] = o.dvl_scale_var;
      }
    }
  }

  py::dict to_python() const {
    const py::ssize_t n = t.size();
    py::dict d;
    d["t"] = t;
    d["valid"] = valid;
    d["in_gap"] = in_gap;
    d["heading"] = heading;
    d["heading_var"] = heading_var;
    d["v_body"] = v_body;
    d["dvl_cov"] = py::cast(dvl_cov).attr("reshape")(n, 3, 3);
    d["grid_xy"] = grid_xy;
    d["dr_xy"] = dr_xy;
    d["grid_cov"] = py::cast(grid_cov).attr("reshape")(n, 2, 2);
    d["ekf_state"] = has_ekf ? py::object(py::cast(ekf_state)) : py::object(py::none());
    d["ekf_cov"] = has_ekf ? py::object(py::cast(ekf_cov).attr("reshape")(n, 6, 6)) : py::object(py::none());
    d["dr_cov"] = py::cast(dr_cov).attr("reshape")(n, 2, 2);
    d["z"] = z;
    d["z_var"] = z_var;
    d["revision"] = revision;
    d["interval_dt"] = interval_dt;
    d["phase_residual"] = phase_residual;
    d["interval_velocity"] = interval_velocity;
    d["cell_activity"] = cell_activity;
    auto opt = [&](const auto& v) { return has_fusion ? py::object(py::cast(v)) : py::object(py::none()); };
    d["fusion_xy"] = opt(fusion_xy);
    d["fusion_cov"] = has_fusion ? py::object(py::cast(fusion_cov).attr("reshape")(n, 2, 2)) : py::object(py::none());
    d["heading_offset"] = opt(heading_offset);
    d["heading_offset_var"] = opt(heading_offset_var);
    d["dvl_scale"] = opt(dvl_scale);
    d["dvl_scale_var"] = opt(dvl_scale_var);
    return d;
  }
};

EstimateOutput make_output(double t, bool valid, double heading, py::handle v_body, py::handle grid_xy,
                           py::handle dr_xy, py::handle grid_cov, py::handle ekf_state, py::handle ekf_cov,
                           double heading_var, py::handle dvl_cov, bool in_gap, double z, double z_var,
                           py::handle fusion_xy, py::handle fusion_cov, double heading_offset,
                           double heading_offset_var, double dvl_scale, double dvl_scale_var, double phase_residual) {
  EstimateOutput o;
  o.in_gap = in_gap;
  o.z = z;
  o.z_var = z_var;
  o.heading_offset = heading_offset;
  o.heading_offset_var = heading_offset_var;
  o.dvl_scale = dvl_scale;
  o.dvl_scale_var = dvl_scale_var;
  o.phase_residual = phase_residual;
  if (fusion_xy.is_none() != fusion_cov.is_none())
    throw py::value_error("fusion_xy and fusion_cov must both be given or both be None");
  if (!fusion_xy.is_none()) {
    o.has_fusion = true;
    o.fusion_xy = gridnav_py::as_vector2(fusion_xy, "fusion_xy");
    o.fusion_cov = as_matrix<2, 2>(fusion_cov, "fusion_cov");
  }
  o.t = t;
  o.valid = valid;
  o.heading = heading;
  o.heading_var = heading_var;
  o.v_body = as_vector<3>(v_body, "v_body");
  o.dvl_cov = dvl_cov.is_none() ? Eigen::Matrix3d::Constant(kNaN) : as_matrix<3, 3>(dvl_cov, "dvl_cov");
  o.grid_xy = gridnav_py::as_vector2(grid_xy, "grid_xy");
  o.dr_xy = gridnav_py::as_vector2(dr_xy, "dr_xy");
  o.grid_cov = as_matrix<2, 2>(grid_cov, "grid_cov");
  if (ekf_state.is_none() != ekf_cov.is_none())
    throw py::value_error("ekf_state and ekf_cov must both be given or both be None");
  if (!ekf_state.is_none()) {
    o.has_ekf = true;
    o.ekf_state = as_vector<6>(ekf_state, "ekf_state");
    o.ekf_cov = as_matrix<6, 6>(ekf_cov, "ekf_cov");
  }
  return o;
}

using ResultDict = py::typing::Dict<py::str, py::object>;

ResultDict fix_records_to_python(const std::vector<FixRecord>& records) {
  const Eigen::Index k = static_cast<Eigen::Index>(records.size());
  Eigen::VectorXd t(k), x(k), y(k), z(k), grid_d(k), ekf_d(k), fusion_d(k);
  Eigen::VectorXi grid(k), ekf(k), fusion(k), revision(k);
  Eigen::Matrix<bool, Eigen::Dynamic, 1> late(k);
  py::list source;
  for (Eigen::Index i = 0; i < k; ++i) {
    const FixRecord& r = records[static_cast<std::size_t>(i)];
    t[i] = r.fix.t;
    x[i] = r.fix.position.x();
    y[i] = r.fix.position.y();
    z[i] = r.fix.position.z();
    grid[i] = static_cast<int>(r.grid);
    ekf[i] = static_cast<int>(r.ekf);
    fusion[i] = static_cast<int>(r.fusion);
    grid_d[i] = r.grid_mahalanobis;
    ekf_d[i] = r.ekf_mahalanobis;
    fusion_d[i] = r.fusion_mahalanobis;
    late[i] = r.late;
    revision[i] = r.revision;
    source.append(r.fix.source);
  }
  py::dict d;
  d["t"] = t;
  d["x"] = x;
  d["y"] = y;
  d["z"] = z;
  d["source"] = source;
  d["grid"] = grid;
  d["ekf"] = ekf;
  d["fusion"] = fusion;
  d["grid_mahalanobis"] = grid_d;
  d["ekf_mahalanobis"] = ekf_d;
  d["fusion_mahalanobis"] = fusion_d;
  d["late"] = late;
  d["revision"] = revision;
  return ResultDict(std::move(d));
}

const char* const kEstimatorDoc = R"doc(
Streaming estimator: grid cells, the EKF baseline and dead reckoning on identical DVL + heading
inputs, for offline replay (run) and live use (add_imu / add_dvl, then poll).  Frames: world
ENU, body FLU; headings in rad counter-clockwise from east; stamps in s.

A DVL sample stamped t is processed once a heading stamped at or after t has arrived, with the
heading interpolated on the circle between the samples around t (not across an IMU gap longer
than max_imu_gap_s).  Late samples are put back in stamp order while the samples around them
still wait, and counted and dropped once a newer one was processed.  A DVL sample still waiting
when one max_latency_s newer arrives is dropped (counted).  Grid cells and dead reckoning
integrate the trapezoidal world velocity between processed DVL samples, holding the last valid
velocity over invalid pings for at most max_gap_s.  Every processed DVL sample gives exactly one
EstimateOutput.  Not thread-safe; the C++ loops of run() release the GIL.
)doc";

}  // namespace

void bind_estimator(py::module_& m) {
  py::class_<DvlSample>(m, "DvlSample", R"doc(
One DVL bottom-track velocity: t (s); v_body (3,) m/s in the body frame (FLU: forward, left, up);
valid (False: flagged by the DVL, never integrated); cov (3, 3) (m/s)^2 body FLU, or None
(unknown: the estimator uses default_dvl_std).)doc")
      .def(py::init(&make_dvl), py::arg("t"), py::arg("v_body"), py::arg("valid") = true, py::arg("cov") = py::none())
      .def_readwrite("t", &DvlSample::t, "Stamp, s.")
      .def_property(
          "v_body", [](const DvlSample& s) { return Eigen::Vector3d(s.v_body); },
          [](DvlSample& s, py::handle v) { s.v_body = as_vector<3>(v, "v_body"); }, "(3,) m/s, body FLU.")
      .def_readwrite("valid", &DvlSample::valid, "False for a sample the DVL flagged.")
      .def_property(
          "cov",
          [](const DvlSample& s) -> py::object {
            if (!s.cov.allFinite() && s.cov.array().isNaN().all()) return py::none();
            return py::cast(RowMatrix3d(s.cov));
          },
          [](DvlSample& s, py::handle c) {
            s.cov = c.is_none() ? Eigen::Matrix3d::Constant(kNaN) : Eigen::Matrix3d(as_matrix<3, 3>(c, "cov"));
          },
          "(3, 3) (m/s)^2 body FLU, or None if unknown.")
      .def("__repr__", [](const DvlSample& s) {
        return "DvlSample(t=" + num(s.t) + ", v_body=(" + num(s.v_body.x()) + ", " + num(s.v_body.y()) + ", " +
               num(s.v_body.z()) + "), valid=" + (s.valid ? "True" : "False") + ")";
      });

  py::class_<ImuSample>(m, "ImuSample", R"doc(
One attitude sample: t (s); yaw (rad, world ENU, counter-clockwise from east; any value, wrapped
when used); yaw_rate (rad/s about body z up, NaN if not provided); yaw_var (rad^2) and
yaw_rate_var ((rad/s)^2), NaN where unknown (the estimator then uses its defaults); roll and
pitch (rad, NaN if not provided): with yaw the ZYX Euler angles of body FLU in world ENU.)doc")
      .def(py::init(&make_imu), py::arg("t"), py::arg("yaw"), py::arg("yaw_rate") = kNaN, py::arg("yaw_var") = kNaN,
           py::arg("yaw_rate_var") = kNaN, py::arg("roll") = kNaN, py::arg("pitch") = kNaN)
      .def_readwrite("t", &ImuSample::t, "Stamp, s.")
      .def_readwrite("yaw", &ImuSample::yaw, "rad, world ENU.")
      .def_readwrite("yaw_rate", &ImuSample::yaw_rate, "rad/s about body z (up); NaN if not provided.")
      .def_readwrite("yaw_var", &ImuSample::yaw_var, "rad^2; NaN if unknown.")
      .def_readwrite("yaw_rate_var", &ImuSample::yaw_rate_var, "(rad/s)^2; NaN if unknown.")
      .def_readwrite("roll", &ImuSample::roll, "rad about body x; NaN if not provided.")
      .def_readwrite("pitch", &ImuSample::pitch, "rad about body y (FLU: positive nose down); NaN if not provided.")
      .def("__repr__", [](const ImuSample& s) {
        return "ImuSample(t=" + num(s.t) + ", yaw=" + num(s.yaw) + ", yaw_rate=" + num(s.yaw_rate) + ")";
      });

  py::class_<PositionFix>(m, "PositionFix", R"doc(
An absolute position fix, stamped at the time it was measured: t (s); position (3,) m world ENU
[x, y, z] (z NaN where the fix has none; give (2,) for none); cov (3, 3) m^2 (or (2, 2)); source
(a topic or file name, for reports).)doc")
      .def(py::init(&make_fix), py::arg("t"), py::arg("position"), py::arg("cov"), py::arg("source") = "")
      .def_readwrite("t", &PositionFix::t, "Measurement time, s.")
      .def_property_readonly(
          "position", [](const PositionFix& f) { return Eigen::Vector3d(f.position); },
          "(3,) m, world ENU; z NaN if none.")
      .def_property_readonly(
          "cov", [](const PositionFix& f) { return RowMatrix3d(f.cov); }, "(3, 3) m^2.")
      .def_readwrite("source", &PositionFix::source)
      .def("__repr__", [](const PositionFix& f) {
        return "PositionFix(t=" + num(f.t) + ", x=" + num(f.position.x()) + ", y=" + num(f.position.y()) +
               ", source='" + f.source + "')";
      });

  py::class_<DepthSample>(m, "DepthSample", R"doc(
A depth measurement, positive down (z = -depth, world ENU): t (s); depth (m); var (m^2, NaN if
unknown: the estimator's default).)doc")
      .def(py::init([](double t, double depth, double var) {
             return DepthSample{t, depth, var};
           }),
           py::arg("t"), py::arg("depth"), py::arg("var") = kNaN)
      .def_readwrite("t", &DepthSample::t, "Stamp, s.")
      .def_readwrite("depth", &DepthSample::depth, "m below the surface.")
      .def_readwrite("var", &DepthSample::var, "m^2; NaN if unknown.")
      .def("__repr__",
           [](const DepthSample& d) { return "DepthSample(t=" + num(d.t) + ", depth=" + num(d.depth) + ")"; });

  py::class_<EstimatorParams>(m, "EstimatorParams", R"doc(
Parameters of a StreamingEstimator with the flat names of gridnav.pipeline.EstimatorConfig (which
builds one and documents every field).  Validated when the estimator is built.)doc")
      .def(py::init<>())
      // network
      .def_property(
          "nx", [](const EstimatorParams& p) { return p.network.nx; },
          [](EstimatorParams& p, int v) { p.network.nx = v; })
      .def_property(
          "ny", [](const EstimatorParams& p) { return p.network.ny; },
          [](EstimatorParams& p, int v) { p.network.ny = v; })
      .def_property(
          "I", [](const EstimatorParams& p) { return p.network.I; },
          [](EstimatorParams& p, double v) { p.network.I = v; })
      .def_property(
          "T", [](const EstimatorParams& p) { return p.network.T; },
          [](EstimatorParams& p, double v) { p.network.T = v; })
      .def_property(
          "sigma", [](const EstimatorParams& p) { return p.network.sigma; },
          [](EstimatorParams& p, double v) { p.network.sigma = v; })
      .def_property(
          "tau", [](const EstimatorParams& p) { return p.network.tau; },
          [](EstimatorParams& p, double v) { p.network.tau = v; })
      .def_property(
          "metric", [](const EstimatorParams& p) { return to_string(p.network.metric); },
          [](EstimatorParams& p, const std::string& v) { p.network.metric = parse_metric(v); })
      .def_property(
          "method", [](const EstimatorParams& p) { return to_string(p.network.method); },
          [](EstimatorParams& p, const std::string& v) { p.network.method = parse_method(v); })
      .def_property(
          "seed", [](const EstimatorParams& p) { return p.network.seed; },
          [](EstimatorParams& p, long long v) {
            if (v < 0) throw py::value_error("seed must be a non-negative integer, got " + std::to_string(v));
            p.network.seed = static_cast<std::uint64_t>(v);
          })
      // integrator
      .def_property(
          "alpha", [](const EstimatorParams& p) { return p.integrator.alpha; },
          [](EstimatorParams& p, double v) { p.integrator.alpha = v; })
      .def_property(
          "beta", [](const EstimatorParams& p) { return p.integrator.beta; },
          [](EstimatorParams& p, double v) { p.integrator.beta = v; })
      .def_property(
          "gamma", [](const EstimatorParams& p) { return p.integrator.gamma; },
          [](EstimatorParams& p, py::object v) { p.integrator.gamma = v.is_none() ? 0.0 : v.cast<double>(); },
          "m per sheet unit; None or 0: 1/alpha.")
      .def_property(
          "settle_steps", [](const EstimatorParams& p) { return p.integrator.settle_steps; },
          [](EstimatorParams& p, int v) { p.integrator.settle_steps = v; })
      .def_property(
          "max_shift", [](const EstimatorParams& p) { return p.integrator.max_shift; },
          [](EstimatorParams& p, double v) { p.integrator.max_shift = v; })
      .def_property(
          "settle_tolerance", [](const EstimatorParams& p) { return p.integrator.settle_tolerance; },
          [](EstimatorParams& p, double v) { p.integrator.settle_tolerance = v; })
      .def_property(
          "max_settle_steps", [](const EstimatorParams& p) { return p.integrator.max_settle_steps; },
          [](EstimatorParams& p, int v) { p.integrator.max_settle_steps = v; })
      // EKF
      .def_readwrite("ekf", &EstimatorParams::ekf)
      .def_property(
          "process_noise_covariance",
          [](const EstimatorParams& p) { return Matrix6d(p.ekf_params.process_noise_covariance); },
          [](EstimatorParams& p, py::object v) {
            p.ekf_params.process_noise_covariance = v.is_none() ? EkfParams::default_process_noise_covariance()
                                                                : as_covariance6(v, "process_noise_covariance");
          })
      .def_property(
          "initial_estimate_covariance",
          [](const EstimatorParams& p) { return Matrix6d(p.ekf_params.initial_estimate_covariance); },
          [](EstimatorParams& p, py::object v) {
            p.ekf_params.initial_estimate_covariance = v.is_none() ? EkfParams::default_initial_estimate_covariance()
                                                                   : as_covariance6(v, "initial_estimate_covariance");
          })
      // sensors, covariance model, timing
      .def_readwrite("default_dvl_std", &EstimatorParams::default_dvl_std)
      .def_readwrite("default_yaw_std", &EstimatorParams::default_yaw_std)
      .def_readwrite("default_yaw_rate_std", &EstimatorParams::default_yaw_rate_std)
      .def_readwrite("use_yaw_rate", &EstimatorParams::use_yaw_rate)
      .def_readwrite("heading_bias_std", &EstimatorParams::heading_bias_std)
      .def_readwrite("dvl_scale_std", &EstimatorParams::dvl_scale_std)
      .def_readwrite("max_speed_mps", &EstimatorParams::max_speed_mps)
      .def_readwrite("max_gap_s", &EstimatorParams::max_gap_s)
      .def_readwrite("gap_speed_std", &EstimatorParams::gap_speed_std)
      .def_readwrite("initial_position_std", &EstimatorParams::initial_position_std)
      .def_readwrite("initial_z", &EstimatorParams::initial_z)
      .def_property(
          "attitude",
          [](const EstimatorParams& p) { return p.attitude == EstimatorParams::Attitude::kAuto ? "auto" : "yaw"; },
          [](EstimatorParams& p, const std::string& v) {
            if (v == "auto")
              p.attitude = EstimatorParams::Attitude::kAuto;
            else if (v == "yaw")
              p.attitude = EstimatorParams::Attitude::kYawOnly;
            else
              throw py::value_error("attitude must be 'auto' (roll and pitch where given) or 'yaw', got '" + v + "'");
          })
      .def_readwrite("heading_offset", &EstimatorParams::heading_offset)
      .def_readwrite("fix_rejection_threshold", &EstimatorParams::fix_rejection_threshold)
      .def_readwrite("fix_recovery_count", &EstimatorParams::fix_recovery_count)
      .def_readwrite("grid_process_noise", &EstimatorParams::grid_process_noise)
      .def_readwrite("fix_delay_window_s", &EstimatorParams::fix_delay_window_s)
      .def_readwrite("default_depth_std", &EstimatorParams::default_depth_std)
      .def_readwrite("depth_rejection_threshold", &EstimatorParams::depth_rejection_threshold)
      .def_readwrite("depth_recovery_count", &EstimatorParams::depth_recovery_count)
      .def_readwrite("fusion", &EstimatorParams::fusion)
      .def_readwrite("record_cells", &EstimatorParams::record_cells)
      .def_property(
          "modules",
          [](const EstimatorParams& p) {
            py::list out;
            for (const auto& s : p.modules) out.append(py::make_tuple(s.alpha, s.beta, s.nx, s.ny));
            return py::typing::List<py::typing::Tuple<py::float_, py::float_, py::int_, py::int_>>(std::move(out));
          },
          [](EstimatorParams& p, const std::vector<std::tuple<double, double, int, int>>& specs) {
            p.modules.clear();
            for (const auto& [alpha, beta, nx, ny] : specs) p.modules.push_back(ModuleSpec{alpha, beta, nx, ny});
          },
          "[(alpha, beta, nx, ny), ...] per module; empty: one module from alpha, beta, nx, ny.")
      .def_property(
          "noise_std", [](const EstimatorParams& p) { return p.network.noise_std; },
          [](EstimatorParams& p, double v) { p.network.noise_std = v; })
      .def_readwrite("phase_tolerance", &EstimatorParams::phase_tolerance)
      .def_readwrite("decode_range_m", &EstimatorParams::decode_range_m)
      .def_readwrite("module_feedback", &EstimatorParams::module_feedback)
      .def_property(
          "heading_offset_std", [](const EstimatorParams& p) { return p.fusion_params.heading_offset_std; },
          [](EstimatorParams& p, double v) { p.fusion_params.heading_offset_std = v; })
      .def_property(
          "heading_offset_random_walk",
          [](const EstimatorParams& p) { return p.fusion_params.heading_offset_random_walk; },
          [](EstimatorParams& p, double v) { p.fusion_params.heading_offset_random_walk = v; })
      .def_property(
          "heading_offset_random_walk_max",
          [](const EstimatorParams& p) { return p.fusion_params.heading_offset_random_walk_max; },
          [](EstimatorParams& p, double v) { p.fusion_params.heading_offset_random_walk_max = v; })
      .def_property(
          "align", [](const EstimatorParams& p) { return p.fusion_params.align; },
          [](EstimatorParams& p, bool v) { p.fusion_params.align = v; })
      .def_property(
          "align_heading_std", [](const EstimatorParams& p) { return p.fusion_params.align_heading_std; },
          [](EstimatorParams& p, double v) { p.fusion_params.align_heading_std = v; })
      .def_property(
          "align_scale", [](const EstimatorParams& p) { return p.fusion_params.align_scale; },
          [](EstimatorParams& p, bool v) { p.fusion_params.align_scale = v; })
      .def_property(
          "dvl_scale_random_walk", [](const EstimatorParams& p) { return p.fusion_params.dvl_scale_random_walk; },
          [](EstimatorParams& p, double v) { p.fusion_params.dvl_scale_random_walk = v; })
      .def_readwrite("max_imu_gap_s", &EstimatorParams::max_imu_gap_s)
      .def_readwrite("max_latency_s", &EstimatorParams::max_latency_s)
      .def_property(
          "initial_position", [](const EstimatorParams& p) { return Eigen::Vector2d(p.initial_position); },
          [](EstimatorParams& p, py::handle v) { p.initial_position = gridnav_py::as_vector2(v, "initial_position"); })
      .def("validate", &EstimatorParams::validate, "Raise ValueError naming the first invalid parameter.");

  py::class_<EstimateOutput>(m, "EstimateOutput", R"doc(
The estimates after one processed DVL sample.  Positions in m, world ENU.
t (s); valid (the DVL velocity was valid and used); heading (rad, ENU, interpolated at t);
heading_var (rad^2, the variance used); in_gap (inside a DVL gap: every position held, every
covariance growing by (gap_speed_std tau)^2); v_body (3,) m/s FLU and dvl_cov (3, 3) (m/s)^2 as
received (NaN: unknown); grid_xy, dr_xy (2,); grid_cov (2, 2) m^2: the dead-reckoning covariance
of these inputs, published with the grid estimate (the network has no uncertainty of its own);
ekf_state (6,) [x, y, yaw, vx, vy, vyaw] and ekf_cov (6, 6), or None when the EKF is off.)doc")
      .def(py::init(&make_output), py::kw_only(), py::arg("t"), py::arg("valid"), py::arg("heading"), py::arg("v_body"),
           py::arg("grid_xy"), py::arg("dr_xy"), py::arg("grid_cov"), py::arg("ekf_state") = py::none(),
           py::arg("ekf_cov") = py::none(), py::arg("heading_var") = kNaN, py::arg("dvl_cov") = py::none(),
           py::arg("in_gap") = false, py::arg("z") = 0.0, py::arg("z_var") = 0.0, py::arg("fusion_xy") = py::none(),
           py::arg("fusion_cov") = py::none(), py::arg("heading_offset") = 0.0, py::arg("heading_offset_var") = 0.0,
           py::arg("dvl_scale") = 0.0, py::arg("dvl_scale_var") = 0.0, py::arg("phase_residual") = 0.0)
      .def_readonly("t", &EstimateOutput::t)
      .def_readonly("valid", &EstimateOutput::valid)
      .def_readonly("heading", &EstimateOutput::heading)
      .def_readonly("heading_var", &EstimateOutput::heading_var)
      .def_readonly("in_gap", &EstimateOutput::in_gap,
                    "Inside a DVL gap (beyond max_gap_s of hold): positions held, covariances growing.")
      .def_property_readonly("v_body", [](const EstimateOutput& o) { return Eigen::Vector3d(o.v_body); })
      .def_property_readonly("dvl_cov", [](const EstimateOutput& o) { return RowMatrix3d(o.dvl_cov); })
      .def_property_readonly("grid_xy", [](const EstimateOutput& o) { return Eigen::Vector2d(o.grid_xy); })
      .def_property_readonly("dr_xy", [](const EstimateOutput& o) { return Eigen::Vector2d(o.dr_xy); })
      .def_property_readonly("grid_cov", [](const EstimateOutput& o) { return Eigen::Matrix2d(o.grid_cov); })
      .def_property_readonly("ekf_state",
                             [](const EstimateOutput& o) -> py::object {
                               return o.has_ekf ? py::cast(Vector6d(o.ekf_state)) : py::none();
                             })
      .def_property_readonly("ekf_cov",
                             [](const EstimateOutput& o) -> py::object {
                               return o.has_ekf ? py::cast(RowMatrix6d(o.ekf_cov)) : py::none();
                             })
      .def_property_readonly("dr_cov", [](const EstimateOutput& o) { return Eigen::Matrix2d(o.dr_cov); })
      .def_readonly("z", &EstimateOutput::z, "m, up: from depth and the vertical velocity (every estimator).")
      .def_readonly("z_var", &EstimateOutput::z_var)
      .def_readonly("revision", &EstimateOutput::revision,
                    "0; n > 0: produced again by the n-th re-run for a late fix or depth sample.")
      .def_property_readonly("fusion_xy",
                             [](const EstimateOutput& o) -> py::object {
                               return o.has_fusion ? py::cast(Eigen::Vector2d(o.fusion_xy)) : py::none();
                             })
      .def_property_readonly("fusion_cov",
                             [](const EstimateOutput& o) -> py::object {
                               return o.has_fusion ? py::cast(Eigen::Matrix2d(o.fusion_cov)) : py::none();
                             })
      .def_readonly("heading_offset", &EstimateOutput::heading_offset, "rad: the fusion's true heading - IMU yaw.")
      .def_readonly("heading_offset_var", &EstimateOutput::heading_offset_var)
      .def_readonly("dvl_scale", &EstimateOutput::dvl_scale, "The fusion's relative DVL scale error.")
      .def_readonly("dvl_scale_var", &EstimateOutput::dvl_scale_var)
      .def_readonly("phase_residual", &EstimateOutput::phase_residual,
                    "With several grid modules: the decode's largest phase residual, sheet units (0 otherwise).")
      .def_readonly("interval_dt", &EstimateOutput::interval_dt,
                    "s: the interval this sample closed, as integrated (0: none, e.g. in a gap).")
      .def_property_readonly(
          "interval_velocity", [](const EstimateOutput& o) { return Eigen::Vector2d(o.interval_velocity); },
          "(2,) m/s, world ENU: the interval's integrated velocity.")
      .def_property_readonly(
          "cell_activity", [](const EstimateOutput& o) { return Eigen::VectorXd(o.cell_activity); },
          "(K,) activity of EstimatorConfig.record_cells after this sample.")
      .def("__repr__", [](const EstimateOutput& o) {
        return "EstimateOutput(t=" + num(o.t) + ", valid=" + (o.valid ? "True" : "False") + ", grid=(" +
               num(o.grid_xy.x()) + ", " + num(o.grid_xy.y()) + ") m)";
      });

  py::enum_<FixDecision>(m, "FixDecision", "What an estimator did with a position fix (codes in fixes.csv).")
      .value("NOT_SEEN", FixDecision::kNotSeen, "0: the estimator does not take fixes, or had not started")
      .value("ACCEPTED", FixDecision::kAccepted, "1: passed the Mahalanobis gate and was applied")
      .value("REJECTED", FixDecision::kRejected, "2: failed the gate")
      .value("RECOVERED", FixDecision::kRecovered,
             "3: ended a run that a rigid motion of the track explains: re-aligned to it");

  py::class_<EstimatorCounters>(m, "EstimatorCounters", "Counters of a StreamingEstimator (see as_dict for the names).")
      .def_readonly("imu_received", &EstimatorCounters::imu_received)
      .def_readonly("dvl_received", &EstimatorCounters::dvl_received)
      .def_readonly("dvl_processed", &EstimatorCounters::dvl_processed)
      .def_readonly("dvl_integrated", &EstimatorCounters::dvl_integrated)
      .def_readonly("dvl_invalid", &EstimatorCounters::dvl_invalid)
      .def_readonly("dvl_before_heading", &EstimatorCounters::dvl_before_heading)
      .def_readonly("dvl_no_heading", &EstimatorCounters::dvl_no_heading)
      .def_readonly("dvl_gaps", &EstimatorCounters::dvl_gaps)
      .def_readonly("imu_out_of_order", &EstimatorCounters::imu_out_of_order)
      .def_readonly("dvl_out_of_order", &EstimatorCounters::dvl_out_of_order)
      .def_readonly("imu_reordered", &EstimatorCounters::imu_reordered)
      .def_readonly("dvl_reordered", &EstimatorCounters::dvl_reordered)
      .def_readonly("dvl_implausible", &EstimatorCounters::dvl_implausible)
      .def_readonly("nonfinite_rejected", &EstimatorCounters::nonfinite_rejected)
      .def_readonly("ekf_rejected", &EstimatorCounters::ekf_rejected)
      .def_readonly("fixes_received", &EstimatorCounters::fixes_received)
      .def_readonly("reruns", &EstimatorCounters::reruns)
      .def_readonly("module_reanchors", &EstimatorCounters::module_reanchors)
      .def_readonly("phase_decode_failures", &EstimatorCounters::phase_decode_failures)
      .def("as_dict", &counters_dict, "{name: count} of every counter.");

  py::class_<StreamingEstimator>(m, "StreamingEstimator", kEstimatorDoc)
      .def(py::init<const EstimatorParams&>(), py::arg("params"))
      .def("add_imu", py::overload_cast<const ImuSample&>(&StreamingEstimator::add_imu), py::arg("sample"),
           "A heading sample (ImuSample).  Non-finite t or yaw: counted and ignored.")
      .def(
          "add_imu",
          [](StreamingEstimator& e, double t, double yaw, double yaw_rate, double yaw_var, double yaw_rate_var,
             double roll, double pitch) { e.add_imu(make_imu(t, yaw, yaw_rate, yaw_var, yaw_rate_var, roll, pitch)); },
          py::arg("t"), py::arg("yaw"), py::arg("yaw_rate") = kNaN, py::arg("yaw_var") = kNaN,
          py::arg("yaw_rate_var") = kNaN, py::arg("roll") = kNaN, py::arg("pitch") = kNaN,
          "Heading sample: t (s), yaw (rad, ENU), yaw_rate (rad/s, body z up), variances (NaN: unknown).")
      .def("add_dvl", py::overload_cast<const DvlSample&>(&StreamingEstimator::add_dvl), py::arg("sample"),
           "A DVL sample (DvlSample).")
      .def(
          "add_dvl",
          [](StreamingEstimator& e, double t, ArrayLike v_body, bool valid, py::typing::Optional<ArrayLike> cov) {
            e.add_dvl(make_dvl(t, v_body, valid, cov));  // shapes checked before anything is counted
          },
          py::arg("t"), py::arg("v_body"), py::arg("valid") = true, py::arg("cov") = py::none(),
          "Bottom velocity: t (s), v_body (3,) m/s FLU, valid flag, cov (3, 3) (m/s)^2 or None.\n"
          "Wrong shapes raise ValueError before anything is counted.")
      .def("poll", &StreamingEstimator::poll, "Outputs produced since the last poll, oldest first.")
      .def("flush", &StreamingEstimator::flush,
           "End of input: drop samples that can never get a heading (counted), return the outputs.")
      .def(
          "run",
          [](StreamingEstimator& e, ArrayLike imu_t, ArrayLike imu_yaw, ArrayLike imu_yaw_rate, ArrayLike imu_yaw_var,
             ArrayLike imu_yaw_rate_var, ArrayLike dvl_t, ArrayLike dvl_v_body, ArrayLike dvl_valid, ArrayLike dvl_cov,
             std::vector<double> snapshot_times, bool flush, py::typing::Optional<ArrayLike> imu_roll,
             py::typing::Optional<ArrayLike> imu_pitch, py::typing::Optional<ArrayLike> fix_t,
             py::typing::Optional<ArrayLike> fix_xyz, py::typing::Optional<ArrayLike> fix_cov,
             py::typing::Optional<py::typing::List<py::str>> fix_source, py::typing::Optional<ArrayLike> depth_t,
             py::typing::Optional<ArrayLike> depth, py::typing::Optional<ArrayLike> depth_var) -> ResultDict {
            const Eigen::VectorXd it = as_vector(imu_t, "imu_t");
            const py::ssize_t m_imu = it.size();
            const Eigen::VectorXd iy = as_vector(imu_yaw, "imu_yaw", m_imu);
            const Eigen::VectorXd ir = as_vector(imu_yaw_rate, "imu_yaw_rate", m_imu);
            const Eigen::VectorXd iv = as_vector(imu_yaw_var, "imu_yaw_var", m_imu);
            const Eigen::VectorXd irv = as_vector(imu_yaw_rate_var, "imu_yaw_rate_var", m_imu);
            const Eigen::VectorXd iroll =
                imu_roll.is_none() ? Eigen::VectorXd() : as_vector(imu_roll, "imu_roll", m_imu);
            const Eigen::VectorXd ipitch =
                imu_pitch.is_none() ? Eigen::VectorXd() : as_vector(imu_pitch, "imu_pitch", m_imu);
            const Eigen::VectorXd dt = as_vector(dvl_t, "dvl_t");
            const py::ssize_t n = dt.size();
            const std::string n_s = std::to_string(n);
            const FloatArray v = float_array(dvl_v_body, "dvl_v_body", {{n, 3}}, "one row per dvl_t entry");
            const FloatArray c = float_array(dvl_cov, "dvl_cov", {{n, 3, 3}}, "one matrix per dvl_t entry");
            auto valid_arr = py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>::ensure(
                py::module_::import("numpy").attr("asarray")(dvl_valid, "bool").attr("astype")("uint8"));
            if (!valid_arr || valid_arr.ndim() != 1 || valid_arr.shape(0) != n)
              throw py::value_error("dvl_valid must have shape (" + n_s + ",)");
            const Eigen::Map<const RowMatrixX3d> v_map(v.data(), n, 3);
            const Eigen::Map<const RowMatrixX9d> c_map(c.data(), n, 9);
            const Eigen::Map<const Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 1>> valid_map(valid_arr.data(), n);
            // Fixes and depth (optional): typed samples.
            std::vector<PositionFix> fixes;
            if (!fix_t.is_none()) {
              const Eigen::VectorXd ft = as_vector(fix_t, "fix_t");
              const py::ssize_t k = ft.size();
              const std::string k_s = std::to_string(k);
              const FloatArray fx = float_array(fix_xyz, "fix_xyz", {{k, 3}}, "one row per fix_t entry");
              const FloatArray fc = float_array(fix_cov, "fix_cov", {{k, 3, 3}}, "one matrix per fix_t entry");
              std::vector<std::string> sources;
              if (!fix_source.is_none()) sources = fix_source.cast<std::vector<std::string>>();
              if (!sources.empty() && static_cast<py::ssize_t>(sources.size()) != k)
                throw py::value_error("fix_source must have " + k_s + " entries, got " +
                                      std::to_string(sources.size()));
              fixes.resize(static_cast<std::size_t>(k));
              for (py::ssize_t i = 0; i < k; ++i) {
                PositionFix& f = fixes[static_cast<std::size_t>(i)];
                f.t = ft[i];
                f.position = Eigen::Map<const Eigen::Vector3d>(fx.data() + 3 * i);
                f.cov = Eigen::Map<const RowMatrix3d>(fc.data() + 9 * i);
                if (!sources.empty()) f.source = sources[static_cast<std::size_t>(i)];
              }
            }
            std::vector<DepthSample> depth_samples;
            if (!depth_t.is_none()) {
              const Eigen::VectorXd tt = as_vector(depth_t, "depth_t");
              const Eigen::VectorXd dd = as_vector(depth, "depth", tt.size());
              const Eigen::VectorXd vv = depth_var.is_none() ? Eigen::VectorXd::Constant(tt.size(), kNaN)
                                                             : as_vector(depth_var, "depth_var", tt.size());
              for (Eigen::Index i = 0; i < tt.size(); ++i) depth_samples.push_back(DepthSample{tt[i], dd[i], vv[i]});
            }
            std::vector<ActivitySnapshot> snaps;
            std::vector<EstimateOutput> outs;
            std::vector<FixRecord> records;
            std::unique_ptr<OutputColumns> columns;
            {
              py::gil_scoped_release release;
              outs = e.run(ImuSeries{it, iy, ir, iv, irv, iroll, ipitch}, DvlSeries{dt, v_map, valid_map, c_map}, fixes,
                           depth_samples, snapshot_times, &snaps, flush, &records);
              columns = std::make_unique<OutputColumns>(outs, e.ekf() != nullptr, e.fusion() != nullptr);
            }
            py::dict d = columns->to_python();
            py::list snapshot_list;
            for (const auto& s : snaps) snapshot_list.append(py::make_tuple(s.t, s.activity));
            d["snapshots"] = snapshot_list;
            d["fixes"] = fix_records_to_python(records);
            return ResultDict(std::move(d));
          },
          py::arg("imu_t"), py::arg("imu_yaw"), py::arg("imu_yaw_rate"), py::arg("imu_yaw_var"),
          py::arg("imu_yaw_rate_var"), py::arg("dvl_t"), py::arg("dvl_v_body"), py::arg("dvl_valid"),
          py::arg("dvl_cov"), py::arg("snapshot_times") = std::vector<double>(), py::arg("flush") = true, py::kw_only(),
          py::arg("imu_roll") = py::none(), py::arg("imu_pitch") = py::none(), py::arg("fix_t") = py::none(),
          py::arg("fix_xyz") = py::none(), py::arg("fix_cov") = py::none(), py::arg("fix_source") = py::none(),
          py::arg("depth_t") = py::none(), py::arg("depth") = py::none(), py::arg("depth_var") = py::none(),
          R"doc(
Batch replay in C++ without the GIL: the attitude series (m,), DVL series (n,) and optional fix
(k,) and depth series merged by stamp (attitude, depth, fixes, DVL on equal stamps), fed exactly
as the add_* calls one by one would be.  dvl_v_body (n, 3) m/s FLU; dvl_valid (n,) bool; dvl_cov
(n, 3, 3) (m/s)^2 (NaN: unknown); imu_roll, imu_pitch (m,) rad or None; fix_t (k,) s
(measurement time), fix_xyz (k, 3) m ENU (z NaN: none), fix_cov (k, 3, 3) m^2, fix_source [str];
depth_t, depth (m, positive down), depth_var (m^2, or None).
snapshot_times (s, ascending): after the first output at or after each, the activity is recorded.
flush: end of input after these samples (call with False for all but the last chunk).
Returns a dict of arrays over the outputs produced: t, valid, in_gap, revision, heading,
heading_var, v_body, dvl_cov (n, 3, 3), grid_xy, dr_xy (n, 2), grid_cov, dr_cov (n, 2, 2), z,
z_var, ekf_state (n, 6) and ekf_cov (n, 6, 6) (None when the EKF is off), fusion_xy (n, 2),
fusion_cov (n, 2, 2), heading_offset, heading_offset_var, dvl_scale, dvl_scale_var (None when the
fusion is off); snapshots: [(t, (ny, nx) activity), ...]; fixes: the fix records (see poll_fixes).)doc")
      .def("add_fix", py::overload_cast<const PositionFix&>(&StreamingEstimator::add_fix), py::arg("fix"),
           "A position fix (PositionFix), stamped at its measurement time; late ones re-run the history.")
      .def(
          "add_fix",
          [](StreamingEstimator& e, double t, ArrayLike position, ArrayLike cov, const std::string& source) {
            e.add_fix(make_fix(t, position, cov, source));
          },
          py::arg("t"), py::arg("position"), py::arg("cov"), py::arg("source") = "",
          "Position fix: t (s, measurement time), position (2,) or (3,) m ENU, cov (2, 2) or (3, 3) m^2.")
      .def("add_depth", py::overload_cast<const DepthSample&>(&StreamingEstimator::add_depth), py::arg("sample"),
           "A depth sample (DepthSample).")
      .def(
          "add_depth",
          [](StreamingEstimator& e, double t, double depth, double var) {
            e.add_depth(DepthSample{t, depth, var});
          },
          py::arg("t"), py::arg("depth"), py::arg("var") = kNaN, "Depth: t (s), depth (m, positive down), var (m^2).")
      .def(
          "poll_fixes", [](StreamingEstimator& e) { return fix_records_to_python(e.poll_fixes()); },
          "Fix records produced since the last call, as a dict of arrays: t, x, y, z, source, grid, ekf,\n"
          "fusion (FixDecision codes), grid_mahalanobis, ekf_mahalanobis, fusion_mahalanobis, late, revision.")
      .def_property_readonly("pending_count", &StreamingEstimator::pending_count,
                             "DVL samples waiting for a heading at or after their stamp.")
      .def_property_readonly(
          "counters", [](const StreamingEstimator& e) { return e.counters(); }, "EstimatorCounters (a copy).")
      .def_property_readonly(
          "gaps",
          [](const StreamingEstimator& e) {
            py::typing::List<py::typing::Tuple<py::float_, py::float_>> out;
            for (const DvlGap& g : e.gaps()) out.append(py::make_tuple(g.last_valid_t, g.t));
            return out;
          },
          "[(t_last_valid, t), ...] s: DVL gaps longer than max_gap_s that were not bridged.")
      .def("position_covariance", &StreamingEstimator::position_covariance,
           "(2, 2) m^2 covariance of the grid / dead-reckoning position now (world ENU).")
      .def_property_readonly(
          "grid_position", [](const StreamingEstimator& e) { return Eigen::Vector2d(e.grid_position()); },
          "(2,) m, world ENU: the grid-cell estimate now.")
      .def_property_readonly(
          "dead_reckoning_position",
          [](const StreamingEstimator& e) { return Eigen::Vector2d(e.dead_reckoning_position()); },
          "(2,) m, world ENU: dead reckoning of the same velocities now.")
      .def_property_readonly(
          "integrator", [](StreamingEstimator& e) -> PathIntegrator& { return e.grid().integrator(); },
          py::return_value_policy::reference_internal, "The PathIntegrator driving the grid cells (shared).")
      .def_property_readonly(
          "ekf",
          [](const StreamingEstimator& e) -> py::object {
            return e.ekf() ? py::cast(Ekf(*e.ekf())) : py::object(py::none());
          },
          "A copy of the EKF baseline now, or None when it is off.")
      .def("activity_grid", &StreamingEstimator::activity_grid, py::arg("module") = 0,
           "Current normalized activity of one grid module (in the order of the modules: 0 is the finest for\n"
           "modules = M, the only one by default) as "
           "an (ny, nx) array (row iy, column ix).")
      .def_property_readonly("module_count", &StreamingEstimator::module_count, "Grid modules of the grid estimate.")
      .def("record_fusion_history", &StreamingEstimator::record_fusion_history, py::arg("on"),
           "Turns the fusion's history recorder on or off (off by default; for the offline smoother:\n"
           "switch it on before the first input).  No effect when the fusion is off.")
      .def(
          "fusion_history",
          [](const StreamingEstimator& e) -> py::object {
            const GridKalmanFusion* f = e.fusion();
            if (!f) return py::none();
            const auto& h = f->history();
            const auto m = static_cast<py::ssize_t>(h.size());
            NDArray t({m}), x({m, py::ssize_t{4}}), F({m, py::ssize_t{4}, py::ssize_t{4}}),
                Q({m, py::ssize_t{4}, py::ssize_t{4}}), P({m, py::ssize_t{4}, py::ssize_t{4}});
            py::array_t<int> kind({m});
            using RowMatrix4d = Eigen::Matrix<double, 4, 4, Eigen::RowMajor>;
            for (py::ssize_t i = 0; i < m; ++i) {
              const FusionHistoryStep& s = h[static_cast<std::size_t>(i)];
              t.mutable_data()[i] = s.t;
              kind.mutable_data()[i] = static_cast<int>(s.kind);
              Eigen::Map<Eigen::Vector4d>(x.mutable_data() + 4 * i) = s.x;
              Eigen::Map<RowMatrix4d>(F.mutable_data() + 16 * i) = s.F;
              Eigen::Map<RowMatrix4d>(Q.mutable_data() + 16 * i) = s.Q;
              Eigen::Map<RowMatrix4d>(P.mutable_data() + 16 * i) = s.P;
            }
            py::dict d;
            d["t"] = t, d["kind"] = kind, d["x"] = x, d["F"] = F, d["Q"] = Q, d["P"] = P;
            return std::move(d);
          },
          R"doc(
The fusion's recorded history (record_fusion_history) as a dict of arrays over its m steps, or
None when the fusion is off: t (m,) s (the fix or DVL sample that made the step), kind (m,) 0 a
prediction (an interval, or a gap's unknown motion), 1 an update (a fix taken), 2 a reset (a
re-alignment or recovery, the alignment, a position-only update before it); x (m, 4) the
total state after the step [x (m), y (m), heading offset (rad), DVL scale]; P (m, 4, 4) its
covariance; F, Q (m, 4, 4): the error state's transition and process noise (an update: I, 0).)doc");
}
