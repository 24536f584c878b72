#include "gridnav/sheet.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace gridnav {

SheetGeometry::SheetGeometry(int nx, int ny) : nx_(nx), ny_(ny) {
  if (nx < 4 || nx % 2 != 0) {
    throw std::invalid_argument(
        "nx must be an even integer >= 4 (the twisted torus maps cells onto "
        "cells only for even nx), got " +
        std::to_string(nx));
  }
  if (ny < 4) {
    throw std::invalid_argument("ny must be an integer >= 4, got " + std::to_string(ny));
  }
  cells_.resize(static_cast<Eigen::Index>(nx) * ny, 2);
  for (int iy = 0; iy < ny; ++iy) {
    for (int ix = 0; ix < nx; ++ix) {
      const Eigen::Index l = static_cast<Eigen::Index>(iy) * nx + ix;
      cells_(l, 0) = (ix + 0.5) / nx;
      cells_(l, 1) = kHalfSqrt3 * (iy + 0.5) / ny;
    }
  }
}

Eigen::Vector2d SheetGeometry::to_lattice(const Eigen::Vector2d& p) {
  // Reciprocal basis b1 = (1, -1/sqrt 3), b2 = (0, 2/sqrt 3): a_k . b_m = delta_km.
  const double s2 = p.y() / kHalfSqrt3;
  return {p.x() - 0.5 * s2, s2};
}

Eigen::Vector2d SheetGeometry::from_lattice(const Eigen::Vector2d& s) {
  return {s.x() + 0.5 * s.y(), kHalfSqrt3 * s.y()};
}

Eigen::Vector2d SheetGeometry::nearest_image(const Eigen::Vector2d& d) {
  // The nearest point of the triangular lattice is a corner of the lattice parallelogram
  // that contains d (the parallelogram splits into two equilateral Delaunay triangles).
  const Eigen::Vector2d s = to_lattice(d);
  const double f1 = std::floor(s.x());
  const double f2 = std::floor(s.y());
  Eigen::Vector2d best = d;
  double best_sq = std::numeric_limits<double>::infinity();
  for (int e2 = 0; e2 <= 1; ++e2) {
    for (int e1 = 0; e1 <= 1; ++e1) {
      const Eigen::Vector2d r = d - from_lattice({f1 + e1, f2 + e2});
      const double sq = r.squaredNorm();
      if (sq < best_sq) {
        best_sq = sq;
        best = r;
      }
    }
  }
  return best;
}

double SheetGeometry::distance_exact(const Eigen::Vector2d& d) { return nearest_image(d).norm(); }

double SheetGeometry::distance_guanella7(const Eigen::Vector2d& d) {
  static const double shifts[7][2] = {{0.0, 0.0},         {-0.5, kHalfSqrt3}, {-0.5, -kHalfSqrt3}, {0.5, kHalfSqrt3},
                                      {0.5, -kHalfSqrt3}, {-1.0, 0.0},        {1.0, 0.0}};
  double best_sq = std::numeric_limits<double>::infinity();
  for (const auto& s : shifts) {
    const double dx = d.x() + s[0];
    const double dy = d.y() + s[1];
    best_sq = std::min(best_sq, dx * dx + dy * dy);
  }
  return std::sqrt(best_sq);
}

}  // namespace gridnav
