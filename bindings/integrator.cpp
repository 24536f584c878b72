// Bindings: PathIntegrator.
#include <memory>
#include <sstream>

#include "common.hpp"
#include "gridnav/path_integrator.hpp"

namespace py = pybind11;
using namespace gridnav;
using gridnav_py::ArrayLike;
using gridnav_py::as_matrix_n2;
using gridnav_py::as_vector2;
using gridnav_py::float_array;
using gridnav_py::FloatArray;
using gridnav_py::RowMatrixX2d;
using gridnav_py::to_numpy;

namespace {

const char* const kIntegratorDoc = R"doc(
Grid-cell path integrator.  A world-frame (ENU: x east, y north) velocity nu (m/s) held over dt
(s) becomes the network input u = alpha R_beta nu dt (sheet units; alpha in sheet units per
metre, so the grid spacing is 1/alpha m).  The decoded bump displacement Delta A (shortest
lattice-wrapped difference of population-vector phases) integrates as
x += gamma R_beta^-1 Delta A, so the position x is in metres, world frame.  Inputs with
|u| > max_shift (sheet units) are split into equal sub-steps so the unwrap never aliases.  On
construction the network runs at least settle_steps zero-velocity steps, then more until 10
successive steps each move the bump by less than settle_tolerance sheet units (0: exactly
settle_steps; RuntimeError beyond max_settle_steps), and must hold a single bump (RuntimeError
otherwise).  The network is shared: the integrator steps the object you pass.

Parameters
----------
network : GridCellNetwork or None
    The network to drive; None: a new default GridCellNetwork().
alpha : float
    Gain, sheet units per metre, finite and > 0.
beta : float
    Bias angle of the velocity input, rad, finite.
gamma : float or None
    Output scale, metres per sheet unit, finite and >= 0; None or 0 select 1/alpha.
settle_steps : int
    Zero-velocity iterations before integrating (at least), >= 0.
settle_tolerance : float
    Sheet units per step, finite and >= 0: settling goes on until the bump stops creeping, so
    that zero input gives zero motion (below 1e-9 sheet units); 0 stops after settle_steps.
max_settle_steps : int
    Cap on the settling iterations, >= settle_steps.
max_shift : float
    Largest bump shift per network iteration, sheet units, in (0, 0.25].

Invalid parameters raise ValueError naming the parameter and its accepted range, before the
network is stepped.  Not thread-safe: use one integrator (and network) per thread.
)doc";

}  // namespace

void bind_integrator(py::module_& m) {
  py::class_<PathIntegrator>(m, "PathIntegrator", kIntegratorDoc)
      .def(py::init([](py::typing::Optional<GridCellNetwork> network, double alpha, double beta,
                       py::typing::Optional<py::float_> gamma, int settle_steps, double max_shift,
                       double settle_tolerance, int max_settle_steps) {
             std::shared_ptr<GridCellNetwork> net;
             if (network.is_none()) {
               net = std::make_shared<GridCellNetwork>(NetworkParams());
             } else if (py::isinstance<GridCellNetwork>(network)) {
               net = network.cast<std::shared_ptr<GridCellNetwork>>();
             } else {
               throw py::type_error("network must be a GridCellNetwork or None, got an object of type " +
                                    gridnav_py::type_name(network));
             }
             IntegratorParams p;
             p.alpha = alpha;
             p.beta = beta;
             if (!gamma.is_none()) p.gamma = gamma.cast<double>();  // checked by PathIntegrator (0 = 1/alpha)
             p.settle_steps = settle_steps;
             p.max_shift = max_shift;
             p.settle_tolerance = settle_tolerance;
             p.max_settle_steps = max_settle_steps;
             return std::make_unique<PathIntegrator>(std::move(net), p);
           }),
           py::arg("network") = py::none(), py::arg("alpha") = 1.0, py::arg("beta") = 0.0,
           py::arg("gamma") = py::none(), py::arg("settle_steps") = IntegratorParams().settle_steps,
           py::arg("max_shift") = IntegratorParams().max_shift,
           py::arg("settle_tolerance") = IntegratorParams().settle_tolerance,
           py::arg("max_settle_steps") = IntegratorParams().max_settle_steps)
      .def(
          "update", [](PathIntegrator& p, double vx, double vy, double dt) { return to_numpy(p.update(vx, vy, dt)); },
          py::arg("vx"), py::arg("vy"), py::arg("dt"),
          "World-frame velocity (vx, vy), m/s, ENU, held over dt >= 0 s (dt = 0: no step); returns the\n"
          "position, shape (2,), metres, world frame.")
      .def(
          "update_body",
          [](PathIntegrator& p, double u, double v, double heading, double dt) {
            return to_numpy(p.update_body(u, v, heading, dt));
          },
          py::arg("u"), py::arg("v"), py::arg("heading"), py::arg("dt"),
          "Body-frame velocity (u forward, v left; m/s, FLU) rotated by heading (rad, ENU,\n"
          "counter-clockwise from x = east), held over dt >= 0 s; returns the position, shape (2,), metres.")
      .def(
          "run",
          [](PathIntegrator& p, ArrayLike velocities, ArrayLike dt) {
            const RowMatrixX2d v = as_matrix_n2(velocities, "velocities");
            const py::ssize_t n = v.rows();
            const FloatArray dt_arr = float_array(dt, "dt", {{}, {n}}, "a scalar or one entry per velocity row");
            const Eigen::VectorXd steps = dt_arr.ndim() == 0
                                              ? Eigen::VectorXd::Constant(n, *dt_arr.data())
                                              : Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(dt_arr.data(), n));
            RowMatrixX2d out;
            {
              py::gil_scoped_release release;
              out = p.run(v, steps);
            }
            return to_numpy(out);
          },
          py::arg("velocities"), py::arg("dt"),
          "Integrate world-frame velocities, shape (n, 2), m/s, ENU, with dt, shape (n,) or a scalar, s,\n"
          "in C++ without the GIL; returns the positions after each row, shape (n, 2), metres.  Every row\n"
          "is checked before the first step, so a bad row leaves the state unchanged.")
      .def(
          "reset", [](PathIntegrator& p, ArrayLike position) { p.reset(as_vector2(position, "position")); },
          py::arg("position") = py::make_tuple(0.0, 0.0),
          "Set the position estimate, shape (2,), metres, world frame, and re-anchor to the bump's\n"
          "current phase.")
      .def_property_readonly(
          "position", [](const PathIntegrator& p) { return to_numpy(p.position()); },
          "Position estimate, shape (2,), metres, world frame (ENU).")
      .def_property_readonly(
          "phase", [](const PathIntegrator& p) { return to_numpy(p.phase()); },
          "Last decoded bump phase, shape (2,), sheet units.")
      .def_property_readonly("network", &PathIntegrator::network, "The GridCellNetwork being driven (shared).")
      .def_property_readonly(
          "alpha", [](const PathIntegrator& p) { return p.params().alpha; }, "Gain, sheet units per metre.")
      .def_property_readonly(
          "beta", [](const PathIntegrator& p) { return p.params().beta; }, "Bias angle of the velocity input, rad.")
      .def_property_readonly(
          "gamma", [](const PathIntegrator& p) { return p.params().effective_gamma(); },
          "Output scale in effect, metres per sheet unit (1/alpha unless given).")
      .def_property_readonly(
          "settle_steps", [](const PathIntegrator& p) { return p.params().settle_steps; },
          "Zero-velocity iterations run on construction, at least.")
      .def_property_readonly(
          "max_shift", [](const PathIntegrator& p) { return p.params().max_shift; },
          "Largest bump shift per network iteration, sheet units.")
      .def_property_readonly(
          "settle_tolerance", [](const PathIntegrator& p) { return p.params().settle_tolerance; },
          "Settling ends when the bump moves less than this per step, sheet units (0: fixed settle_steps).")
      .def_property_readonly(
          "max_settle_steps", [](const PathIntegrator& p) { return p.params().max_settle_steps; },
          "Cap on the settling iterations.")
      .def_property_readonly("settled_steps", &PathIntegrator::settled_steps,
                             "Zero-velocity steps the constructor ran (settle_steps, then until converged).")
      .def("__repr__", [](const PathIntegrator& p) {
        std::ostringstream os;
        os << "PathIntegrator(alpha=" << p.params().alpha << ", beta=" << p.params().beta
           << ", gamma=" << p.params().effective_gamma() << ", settle_steps=" << p.params().settle_steps
           << ", max_shift=" << p.params().max_shift << "; position=(" << p.position().x() << ", " << p.position().y()
           << ") m, network_steps=" << p.network_steps() << ")";
        return os.str();
      });
}
