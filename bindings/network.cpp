// Bindings: SheetGeometry helpers and GridCellNetwork.
#include <memory>
#include <sstream>

#include "common.hpp"
#include "format.hpp"
#include "gridnav/decoder.hpp"
#include "gridnav/network.hpp"

namespace py = pybind11;
using namespace gridnav;
using gridnav_py::ArrayLike;
using gridnav_py::as_matrix_n2;
using gridnav_py::as_vector;
using gridnav_py::as_vector2;
using gridnav_py::RowMatrixX2d;
using gridnav_py::to_numpy;

namespace gridnav_py {
// String arguments that name one of a few choices (shown as typing.Literal in signatures).
class MetricName : public py::str {
 public:
  PYBIND11_OBJECT_DEFAULT(MetricName, str, PyUnicode_Check)
};
class MethodName : public py::str {
 public:
  PYBIND11_OBJECT_DEFAULT(MethodName, str, PyUnicode_Check)
};
}  // namespace gridnav_py

namespace pybind11::detail {
template <>
struct handle_type_name<gridnav_py::MetricName> {
  static constexpr auto name = const_name("typing.Literal['exact', 'guanella7']");
};
template <>
struct handle_type_name<gridnav_py::MethodName> {
  static constexpr auto name = const_name("typing.Literal['fft', 'dense']");
};
}  // namespace pybind11::detail

namespace {

std::shared_ptr<GridCellNetwork> make_network(int nx, int ny, double I, double T, double sigma, double tau,
                                              const gridnav_py::MetricName& metric,
                                              const gridnav_py::MethodName& method, long long seed) {
  if (seed < 0) throw py::value_error("seed must be a non-negative integer, got " + std::to_string(seed));
  NetworkParams p;
  p.nx = nx;
  p.ny = ny;
  p.I = I;
  p.T = T;
  p.sigma = sigma;
  p.tau = tau;
  p.metric = parse_metric(metric);
  p.method = parse_method(method);
  p.seed = static_cast<std::uint64_t>(seed);
  return std::make_shared<GridCellNetwork>(p);
}

std::string network_repr(const GridCellNetwork& n) {
  const auto& p = n.params();
  const Eigen::Vector2d phase = BumpDecoder(n.sheet()).phase(n.activity());
  std::ostringstream os;
  os << "GridCellNetwork(nx=" << p.nx << ", ny=" << p.ny << ", I=" << p.I << ", T=" << p.T << ", sigma=" << p.sigma
     << ", tau=" << p.tau << ", metric='" << to_string(p.metric) << "', method='" << to_string(p.method)
     << "', seed=" << p.seed << "; steps=" << n.steps() << ", log_scale=" << n.log_scale() << ", bump_phase=("
     << phase.x() << ", " << phase.y() << "))";
  return os.str();
}

const char* const kNetworkDoc = R"doc(
Twisted-torus continuous attractor network (Guanella et al. 2007), N = nx * ny rate cells.

The sheet is the plane modulo the hexagonal lattice a1 = (1, 0), a2 = (1/2, sqrt(3)/2), in
sheet units.  Cell (ix, iy) sits at c = ((ix + 0.5)/nx, sqrt(3)/2 (iy + 0.5)/ny) and has flat
index iy * nx + ix.  Weights w_ij(u) = I exp(-||c_i - c_j + u||_tri^2 / sigma^2) - T; the bump
moves by +u (sheet units) per step.  The state is kept as (a, log s), A = s a, sum(a) = 1, which
is exactly the paper's recursion but never overflows; tau only changes the scale s, never the
bump's motion.

Parameters
----------
nx : int
    Cells along x, even and >= 4.
ny : int
    Cells along y, >= 4.
I : float
    Excitation intensity, > 0.
T : float
    Inhibition shift, 0 <= T < I.
sigma : float
    Gaussian width, sheet units, 0 < sigma <= 2.
tau : float
    Stabilization strength, 0 <= tau <= 1 (changes only the scale of A).
metric : "exact" or "guanella7"
    "exact": nearest-image distance on the torus (translation invariant); "guanella7": the
    paper's 7-shift formula taken literally (method "dense" only).
method : "fft" or "dense"
    "fft": O(N log N) convolution over the offset group; "dense": explicit N x N weights
    rebuilt each step, the oracle.
seed : int
    Seed (>= 0) of the initial activity, uniform in [0, 1/sqrt(N)).

Invalid parameters raise ValueError naming the parameter and its accepted range.  Not
thread-safe: use one network per thread.
)doc";

}  // namespace

void bind_network(py::module_& m) {
  m.def(
      "nearest_image", [](ArrayLike d) { return to_numpy(SheetGeometry::nearest_image(as_vector2(d, "d"))); },
      py::arg("d"),
      "Shortest representative of the sheet vector d, shape (2,), on the twisted torus: d minus its\n"
      "nearest lattice point.  Sheet units; returns shape (2,).");
  m.def(
      "distance_exact", [](ArrayLike d) { return SheetGeometry::distance_exact(as_vector2(d, "d")); }, py::arg("d"),
      "||d||_tri: distance from the sheet vector d, shape (2,), to the nearest lattice point (sheet units).");
  m.def(
      "distance_guanella7", [](ArrayLike d) { return SheetGeometry::distance_guanella7(as_vector2(d, "d")); },
      py::arg("d"),
      "Guanella 2007's 7-shift distance min_k ||d + s_k|| of the sheet vector d, shape (2,), with s_k in\n"
      "{(0, 0), (+-1/2, +-sqrt(3)/2), (+-1, 0)} (sheet units); equals distance_exact for small d.");

  py::class_<GridCellNetwork, std::shared_ptr<GridCellNetwork>>(m, "GridCellNetwork", kNetworkDoc)
      .def(py::init(&make_network), py::arg("nx") = 30, py::arg("ny") = 30, py::arg("I") = 0.3, py::arg("T") = 0.05,
           py::arg("sigma") = 0.24, py::arg("tau") = 0.95, py::arg("metric") = "exact", py::arg("method") = "fft",
           py::arg("seed") = 0)
      .def(
          "step", [](GridCellNetwork& n, ArrayLike u) { n.step(as_vector2(u, "u")); }, py::arg("u"),
          "One iteration with bump shift u, shape (2,), sheet units, finite with |u| <= 1 (one lattice\n"
          "period).  RuntimeError if the activity dies out (every B_j <= 0); the state is then unchanged.")
      .def(
          "step_many",
          [](GridCellNetwork& n, ArrayLike U) {
            const RowMatrixX2d inputs = as_matrix_n2(U, "U");
            py::gil_scoped_release release;
            n.step_many(inputs);
          },
          py::arg("U"),
          "Successive iterations with the rows of U, shape (n, 2), sheet units, as shifts; in C++ with\n"
          "the GIL released.  U is checked (finite) before the first step.")
      .def_property_readonly(
          "activity", [](const GridCellNetwork& n) { return to_numpy(n.activity()); },
          "Normalized activity a, shape (N,), flat index iy * nx + ix, sums to 1 (a copy).")
      .def_property_readonly("log_scale", &GridCellNetwork::log_scale, "log s, where the literal activity A = s * a.")
      .def(
          "literal_activity", [](const GridCellNetwork& n) { return to_numpy(n.literal_activity()); },
          "The paper's activity A = exp(log_scale) * a, shape (N,); OverflowError where it is not\n"
          "representable in double precision.")
      .def(
          "set_activity", [](GridCellNetwork& n, ArrayLike A) { n.set_activity(as_vector(A, "A", n.size())); },
          py::arg("A"),
          "Set the literal activity A, shape (N,), flat index iy * nx + ix: non-negative, finite, not all zero.")
      .def(
          "bump_phase", [](const GridCellNetwork& n) { return to_numpy(BumpDecoder(n.sheet()).phase(n.activity())); },
          "Bump position on the sheet from the population vectors along b1 and b2, shape (2,), sheet units.")
      .def(
          "bump_count",
          [](const GridCellNetwork& n, double threshold) {
            if (!(threshold > 0.0 && threshold < 1.0))
              throw py::value_error("threshold must be in (0, 1), got " + gridnav::detail::fmt(threshold));
            return BumpDecoder(n.sheet()).bump_count(n.activity(), threshold);
          },
          py::arg("threshold") = 0.5,
          "Connected groups (8-neighbourhood, across the twisted edges) of cells above threshold * max(a),\n"
          "threshold in (0, 1).")
      .def(
          "coherence",
          [](const GridCellNetwork& n) { return to_numpy(BumpDecoder(n.sheet()).coherence(n.activity())); },
          "|population vector| / sum(a) along b1 and b2, shape (2,), in [0, 1]: ~0.59 for the default\n"
          "single bump.")
      .def(
          "weights", [](const GridCellNetwork& n, ArrayLike u) { return to_numpy(n.weights(as_vector2(u, "u"))); },
          py::arg("u") = py::make_tuple(0.0, 0.0),
          "Weight matrix w_ij(u) for the shift u, shape (2,), sheet units, under the configured metric;\n"
          "shape (N, N), row i presynaptic, column j postsynaptic.")
      .def_property_readonly(
          "cell_positions", [](const GridCellNetwork& n) { return to_numpy(n.sheet().cell_positions()); },
          "Cell positions c_l on the sheet, shape (N, 2), row = flat index, sheet units.")
      .def_property_readonly(
          "nx", [](const GridCellNetwork& n) { return n.params().nx; }, "Cells along x.")
      .def_property_readonly(
          "ny", [](const GridCellNetwork& n) { return n.params().ny; }, "Cells along y.")
      .def_property_readonly("size", &GridCellNetwork::size, "N = nx * ny.")
      .def_property_readonly("steps", &GridCellNetwork::steps, "Iterations run so far.")
      .def_property_readonly(
          "I", [](const GridCellNetwork& n) { return n.params().I; }, "Excitation intensity.")
      .def_property_readonly(
          "T", [](const GridCellNetwork& n) { return n.params().T; }, "Inhibition shift.")
      .def_property_readonly(
          "sigma", [](const GridCellNetwork& n) { return n.params().sigma; }, "Gaussian width, sheet units.")
      .def_property_readonly(
          "tau", [](const GridCellNetwork& n) { return n.params().tau; }, "Stabilization strength.")
      .def_property_readonly(
          "metric", [](const GridCellNetwork& n) { return to_string(n.params().metric); }, "'exact' or 'guanella7'.")
      .def_property_readonly(
          "method", [](const GridCellNetwork& n) { return to_string(n.params().method); }, "'fft' or 'dense'.")
      .def_property_readonly(
          "seed", [](const GridCellNetwork& n) { return n.params().seed; }, "Seed of the initial activity.")
      .def(
          "copy", [](const GridCellNetwork& n) { return std::make_shared<GridCellNetwork>(n); },
          "An independent copy of the network and its state.")
      .def("__repr__", &network_repr);
}
