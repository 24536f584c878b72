// See gridnav/estimator/attitude.hpp.
#include "gridnav/estimator/attitude.hpp"

#include <cmath>

#include <Eigen/Eigenvalues>

namespace gridnav {

Eigen::Matrix3d level_from_body(double roll, double pitch) {
  const double cr = std::cos(roll), sr = std::sin(roll), cp = std::cos(pitch), sp = std::sin(pitch);
  Eigen::Matrix3d Rx, Ry;
  Rx << 1, 0, 0, 0, cr, -sr, 0, sr, cr;
  Ry << cp, 0, sp, 0, 1, 0, -sp, 0, cp;
  return Ry * Rx;
}

LevelVelocity to_level_frame(const Eigen::Vector3d& v_body, const Eigen::Matrix3d& cov_body,
                             const Eigen::Matrix2d& horizontal_cov, double roll, double pitch, bool use_attitude) {
  LevelVelocity out;
  // The vertical variance: as reported, else that of the horizontal axes.
  const double vz_var =
      std::isfinite(cov_body(2, 2)) && cov_body(2, 2) > 0.0 ? cov_body(2, 2) : 0.5 * horizontal_cov.trace();
  const double vz = std::isfinite(v_body.z()) ? v_body.z() : 0.0;
  if (!use_attitude || !std::isfinite(roll) || !std::isfinite(pitch)) {
    out.horizontal = v_body.head<2>();
    out.vertical = vz;
    out.horizontal_cov = horizontal_cov;
    out.vertical_var = vz_var;
    return out;
  }
  // The full body covariance where it is usable; else the validated horizontal block with the
  // vertical variance beside it, uncorrelated.
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  bool full = cov_body.allFinite() && cov_body(2, 2) > 0.0 &&
              cov_body.topLeftCorner<2, 2>().isApprox(horizontal_cov, 1e-12) &&
              (cov_body - cov_body.transpose()).cwiseAbs().maxCoeff() <= 1e-9 * cov_body.cwiseAbs().maxCoeff();
  if (full) {  // positive semidefinite, up to rounding
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(0.5 * (cov_body + cov_body.transpose()), Eigen::EigenvaluesOnly);
    full = eig.eigenvalues().minCoeff() >= -1e-12 * eig.eigenvalues().maxCoeff();
  }
  if (full) {
    C = 0.5 * (cov_body + cov_body.transpose());
  } else {
    C.topLeftCorner<2, 2>() = horizontal_cov;
    C(2, 2) = vz_var;
  }
  const Eigen::Matrix3d M = level_from_body(roll, pitch);
  const Eigen::Vector3d v = M * Eigen::Vector3d(v_body.x(), v_body.y(), vz);
  const Eigen::Matrix3d C_level = (M * C).eval() * M.transpose();
  out.horizontal = v.head<2>();
  out.vertical = v.z();
  out.horizontal_cov = 0.5 * (C_level.topLeftCorner<2, 2>() + C_level.topLeftCorner<2, 2>().transpose());
  out.vertical_var = C_level(2, 2);
  out.used_attitude = true;
  return out;
}

}  // namespace gridnav
