// gridnav._core: one binding file per concept, gathered here.
#include <pybind11/pybind11.h>

namespace py = pybind11;

void bind_network(py::module_& m);
void bind_integrator(py::module_& m);
void bind_ekf(py::module_& m);
void bind_simd(py::module_& m);
void bind_estimator(py::module_& m);
void bind_modules(py::module_& m);
void bind_smoother(py::module_& m);

PYBIND11_MODULE(_core, m) {
  m.doc() =
      "gridnav C++ core: twisted-torus grid-cell network, bump decoder, path integrator, EKF baseline, streaming "
      "estimator";
  bind_network(m);
  bind_integrator(m);
  bind_ekf(m);
  bind_simd(m);
  bind_estimator(m);
  bind_modules(m);
  bind_smoother(m);
#ifdef GRIDNAV_VERSION
  m.attr("__version__") = GRIDNAV_VERSION;
#endif
}
