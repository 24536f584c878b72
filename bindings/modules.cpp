// Bindings: several grid modules (ModuleSet) and the phase decoder.
#include <cmath>
#include <string>
#include <vector>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "common.hpp"
#include "gridnav/module_set.hpp"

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

using ResultDict = py::typing::Dict<py::str, py::object>;

ResultDict decode_dict(const PhaseDecode& d) {
  py::dict out;
  out["position"] = to_numpy(d.position);
  out["max_residual"] = d.max_residual;
  out["sum_squares"] = d.sum_squares;
  out["runner_up"] = d.runner_up;
  out["candidates"] = d.candidates;
  out["ambiguous"] = d.ambiguous;
  out["confident"] = d.confident;
  return ResultDict(std::move(out));
}

std::vector<ModuleSpec> specs_from(const std::vector<double>& spacings, double beta, double orientation_step, int nx,
                                   int ny) {
  std::vector<ModuleSpec> out;
  for (std::size_t m = 0; m < spacings.size(); ++m) {
    if (!(std::isfinite(spacings[m]) && spacings[m] > 0.0))
      throw py::value_error("spacings must be finite and > 0 (m), got " + std::to_string(spacings[m]));
    out.push_back(ModuleSpec{1.0 / spacings[m], beta + static_cast<double>(m) * orientation_step, nx, ny});
  }
  return out;
}

const char* const kDoc = R"doc(
Several grid modules (networks of different spacings and orientations) driven by one velocity,
and the position their phases encode together (Fiete et al. 2008; Mathis et al. 2012).

spacings (m, one per module; the grid spacing of module m is 1 / alpha_m) with orientations
beta + m * orientation_step (rad), each on an nx x ny sheet; network parameters (I, T, sigma,
tau, noise_std, seed: module m gets seed + m) and settling as GridCellNetwork / PathIntegrator;
phase_tolerance (sheet units) and decode_range_m (m, the side of the square searched around the
anchor, or around the hint by decode_near) for the decoder.  The modules are anchored at
`position` (m, ENU).  Not thread-safe; update_many releases the GIL and runs module by module
(each through all rows while its network is in cache; the same result as row by row).
)doc";

}  // namespace

void bind_modules(py::module_& m) {
  py::class_<ModuleSet>(m, "GridModules", kDoc)
      .def(py::init([](std::vector<double> spacings, double beta, double orientation_step, int nx, int ny, double I,
                       double T, double sigma, double tau, double noise_std, long long seed, int settle_steps,
                       double settle_tolerance, double max_shift, double phase_tolerance, double decode_range_m,
                       ArrayLike position) {
             if (seed < 0) throw py::value_error("seed must be a non-negative integer, got " + std::to_string(seed));
             ModuleSetParams p;
             p.modules = specs_from(spacings, beta, orientation_step, nx, ny);
             p.network.I = I;
             p.network.T = T;
             p.network.sigma = sigma;
             p.network.tau = tau;
             p.network.noise_std = noise_std;
             p.network.seed = static_cast<std::uint64_t>(seed);
             p.integrator.settle_steps = settle_steps;
             p.integrator.settle_tolerance = settle_tolerance;
             p.integrator.max_shift = max_shift;
             p.phase_tolerance = phase_tolerance;
             p.decode_range_m = decode_range_m;
             return ModuleSet(p, as_vector2(position, "position"));
           }),
           py::arg("spacings") = std::vector<double>{1.0, std::sqrt(2.0), 2.0, 2.0 * std::sqrt(2.0), 4.0},
           py::arg("beta") = 0.0, py::arg("orientation_step") = 7.0 * 3.14159265358979323846 / 180.0,
           py::arg("nx") = 30, py::arg("ny") = 30, py::arg("I") = 0.3, py::arg("T") = 0.05, py::arg("sigma") = 0.24,
           py::arg("tau") = 0.95, py::arg("noise_std") = 0.0, py::arg("seed") = 0,
           py::arg("settle_steps") = IntegratorParams().settle_steps,
           py::arg("settle_tolerance") = IntegratorParams().settle_tolerance,
           py::arg("max_shift") = IntegratorParams().max_shift, py::arg("phase_tolerance") = 0.05,
           py::arg("decode_range_m") = 500.0, py::arg("position") = py::make_tuple(0.0, 0.0))
      .def(
          "update", [](ModuleSet& s, double vx, double vy, double dt) { s.update(vx, vy, dt); }, py::arg("vx"),
          py::arg("vy"), py::arg("dt"), "World velocity (m/s, ENU) over dt (s) into every module.")
      .def(
          "update_many",
          [](ModuleSet& s, ArrayLike velocities, ArrayLike dt) {
            const RowMatrixX2d v = as_matrix_n2(velocities, "velocities");
            const py::ssize_t n = v.rows();
            const FloatArray d = float_array(dt, "dt", {{}, {n}}, "a scalar or one entry per velocity row");
            const Eigen::VectorXd steps = d.ndim() == 0
                                              ? Eigen::VectorXd::Constant(n, *d.data())
                                              : Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(d.data(), n));
            for (py::ssize_t k = 0; k < n; ++k)
              if (!v.row(k).allFinite() || !(std::isfinite(steps[k]) && steps[k] >= 0.0))
                throw py::value_error("row " + std::to_string(k) + ": velocities and dt must be finite, dt >= 0");
            py::gil_scoped_release release;
            s.update_many(v, steps);
          },
          py::arg("velocities"), py::arg("dt"),
          "Rows of world velocities (n, 2) m/s with dt (n,) or scalar s into every module, in C++ without the GIL.")
      .def(
          "shift", [](ModuleSet& s, ArrayLike dx) { s.shift(as_vector2(dx, "dx")); }, py::arg("dx"),
          "Every module's bump moved by dx (2,) m: a place-cell correction.")
      .def(
          "reanchor", [](ModuleSet& s, ArrayLike position) { s.reanchor(as_vector2(position, "position")); },
          py::arg("position"), "Place-cell feedback: every module's bump moved so its phase encodes position (2,) m.")
      .def(
          "decode", [](const ModuleSet& s) { return decode_dict(s.decode()); },
          "The position (2,) m the phases encode, by a global search: a dict with position, max_residual\n"
          "(sheet units), sum_squares, runner_up (the best elsewhere), candidates, ambiguous (another position\n"
          "in the square is consistent too: the square is larger than the unambiguous range), confident\n"
          "(consistent within the tolerance and not ambiguous).")
      .def(
          "decode_near",
          [](const ModuleSet& s, ArrayLike hint) { return decode_dict(s.decode_near(as_vector2(hint, "hint"))); },
          py::arg("hint"), "As decode, from a hint (2,) m (the search only when the hint does not check out).")
      .def(
          "phase_deltas",
          [](const ModuleSet& s) {
            py::list out;
            for (const auto& d : s.phase_deltas()) out.append(to_numpy(d));
            return py::typing::List<gridnav_py::NDArray>(std::move(out));
          },
          "Each module's phase change (2,) since the anchor, sheet units.")
      .def(
          "module",
          [](ModuleSet& s, int k) -> PathIntegrator& {
            if (k < 0 || k >= s.size())
              throw py::value_error("module must be in [0, " + std::to_string(s.size()) + "), got " +
                                    std::to_string(k));
            return s.module(k);
          },
          py::arg("k"), py::return_value_policy::reference_internal, "Module k's PathIntegrator (and its network).")
      .def_property_readonly("size", &ModuleSet::size, "Number of modules.")
      .def_property_readonly(
          "spacings",
          [](const ModuleSet& s) {
            std::vector<double> out;
            for (const auto& spec : s.params().modules) out.push_back(1.0 / spec.alpha);
            return out;
          },
          "Grid spacings (m), one per module.")
      .def_property_readonly(
          "orientations",
          [](const ModuleSet& s) {
            std::vector<double> out;
            for (const auto& spec : s.params().modules) out.push_back(spec.beta);
            return out;
          },
          "Orientations beta (rad), one per module.")
      .def_property_readonly(
          "anchor", [](const ModuleSet& s) { return to_numpy(s.anchor()); }, "Where the modules were anchored (2,) m.")
      .def_static(
          "unambiguous_range",
          [](std::vector<double> spacings, double beta, double orientation_step, double tolerance,
             double search_limit) {
            const auto geo = ModuleSet::geometry(specs_from(spacings, beta, orientation_step, 4, 4));
            py::gil_scoped_release release;
            return PhaseDecoder::unambiguous_range(geo, tolerance, search_limit);
          },
          py::arg("spacings"), py::arg("beta") = 0.0,
          py::arg("orientation_step") = 7.0 * 3.14159265358979323846 / 180.0, py::arg("tolerance") = 0.05,
          py::arg("search_limit") = 5000.0,
          "Side (m) of the largest square decoded unambiguously: the Chebyshev distance of the nearest\n"
          "displacement at which every module's phase repeats within tolerance (inf beyond search_limit).")
      .def_static(
          "theoretical_range",
          [](std::vector<double> spacings, double beta, double orientation_step, double tolerance) {
            return PhaseDecoder::theoretical_range(
                ModuleSet::geometry(specs_from(spacings, beta, orientation_step, 4, 4)), tolerance);
          },
          py::arg("spacings"), py::arg("beta") = 0.0,
          py::arg("orientation_step") = 7.0 * 3.14159265358979323846 / 180.0, py::arg("tolerance") = 0.05,
          "The expected unambiguous range (m) for incommensurate lattices, comparable with unambiguous_range:\n"
          "half the side of the square expected to hold one accidental match.")
      .def_static(
          "default_spacings",
          [](int M, double finest) {
            if (M < 1) throw py::value_error("M must be >= 1 (modules), got " + std::to_string(M));
            if (!(std::isfinite(finest) && finest > 0.0))
              throw py::value_error("finest must be a finite spacing > 0 (m), got " + std::to_string(finest));
            std::vector<double> out;
            for (const auto& s : ModuleSetParams::default_modules(M, 1.0 / finest)) out.push_back(1.0 / s.alpha);
            return out;
          },
          py::arg("M"), py::arg("finest") = 1.0, "M spacings (m) from `finest`, each sqrt(2) larger.")
      .def("__repr__", [](const ModuleSet& s) {
        std::string text = "GridModules(spacings=[";
        for (std::size_t k = 0; k < s.params().modules.size(); ++k)
          text += (k ? ", " : "") + std::to_string(1.0 / s.params().modules[k].alpha);
        return text + "] m)";
      });
}
