// See gridnav/estimator/procrustes.hpp.
#include "gridnav/estimator/procrustes.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "gridnav/constants.hpp"

namespace gridnav {

namespace {
Eigen::Matrix2d rot(double a) {
  const double c = std::cos(a), s = std::sin(a);
  return (Eigen::Matrix2d() << c, -s, s, c).finished();
}
const Eigen::Matrix2d kJ = (Eigen::Matrix2d() << 0.0, -1.0, 1.0, 0.0).finished();
}  // namespace

Eigen::Vector2d RigidFit::map(const Eigen::Vector2d& q) const { return scale * (rot(angle) * q) + translation; }

Eigen::Matrix4d RigidFit::mapped_covariance(const Eigen::Vector2d& q) const {
  // d map = d t + c J R q d theta + R q d c;  theta and c pass through.
  Eigen::Matrix4d T = Eigen::Matrix4d::Zero();
  T.topLeftCorner<2, 2>().setIdentity();
  T.block<2, 1>(0, 2) = scale * (kJ * (rot(angle) * q));
  T.block<2, 1>(0, 3) = rot(angle) * q;
  T(2, 2) = 1.0;
  T(3, 3) = 1.0;
  const Eigen::Matrix4d C = (T * covariance).eval() * T.transpose();
  return 0.5 * (C + C.transpose());
}

RigidFit fit_rigid_2d(const std::vector<Eigen::Vector2d>& from, const std::vector<Eigen::Vector2d>& to,
                      const std::vector<Eigen::Matrix2d>& cov, bool with_scale) {
  if (from.size() != to.size() || cov.size() != to.size())
    throw std::invalid_argument("fit_rigid_2d: from, to and cov must have the same length, got " +
                                std::to_string(from.size()) + ", " + std::to_string(to.size()) + " and " +
                                std::to_string(cov.size()));
  RigidFit fit;
  const std::size_t n = from.size();
  const int k = with_scale ? 4 : 3;
  if (n < 2) return fit;
  // Umeyama's closed form with scalar weights (eq. 105).
  double W = 0.0;
  Eigen::Vector2d mq = Eigen::Vector2d::Zero(), mz = Eigen::Vector2d::Zero();
  std::vector<double> w(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double tr = cov[i].trace();
    if (!(tr > 0.0) || !std::isfinite(tr) || !from[i].allFinite() || !to[i].allFinite()) return fit;
    w[i] = 2.0 / tr;
    W += w[i];
    mq += w[i] * from[i];
    mz += w[i] * to[i];
  }
  mq /= W;
  mz /= W;
  double a = 0.0, b = 0.0, sq = 0.0, sz = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d p = from[i] - mq, r = to[i] - mz;
    a += w[i] * p.dot(r);
    b += w[i] * (p.x() * r.y() - p.y() * r.x());
    sq += w[i] * p.squaredNorm();
    sz += w[i] * r.squaredNorm();
  }
  // No spread of the track (relative to the fixes' or to 1 mm): the rotation is not observable.
  if (!(sq / W > 1e-6 * std::max(1.0, sz / W))) return fit;
  fit.angle = std::atan2(b, a);
  fit.scale = with_scale ? std::hypot(a, b) / sq : 1.0;
  fit.translation = mz - fit.scale * (rot(fit.angle) * mq);
  // Gauss-Newton with the full weights (eq. 106): parameters (t_x, t_y, theta, c).
  Eigen::MatrixXd info(k, k);
  for (int iter = 0; iter < 3; ++iter) {
    info.setZero();
    Eigen::VectorXd grad = Eigen::VectorXd::Zero(k);
    const Eigen::Matrix2d Rt = rot(fit.angle);
    for (std::size_t i = 0; i < n; ++i) {
      Eigen::Matrix<double, 2, Eigen::Dynamic> H(2, k);
      H.leftCols<2>().setIdentity();
      H.col(2) = fit.scale * (kJ * (Rt * from[i]));
      if (with_scale) H.col(3) = Rt * from[i];
      const Eigen::Matrix2d Wi = cov[i].inverse();
      const Eigen::Vector2d r = to[i] - (fit.scale * (Rt * from[i]) + fit.translation);
      info += H.transpose() * Wi * H;
      grad += H.transpose() * (Wi * r);
    }
    if (iter == 2) break;  // the last pass only evaluates the information at the solution
    const Eigen::VectorXd step = info.ldlt().solve(grad);
    if (!step.allFinite()) return RigidFit{};
    fit.translation += step.head<2>();
    fit.angle = std::remainder(fit.angle + step(2), 2.0 * kPi);
    if (with_scale) fit.scale += step(3);
  }
  fit.residual_d2.resize(n);
  fit.chi2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d r = to[i] - fit.map(from[i]);
    fit.residual_d2[i] = r.dot(cov[i].inverse() * r);
    fit.chi2 += fit.residual_d2[i];
  }
  fit.dof = 2 * static_cast<int>(n) - k;
  fit.variance_factor = fit.dof > 0 ? std::max(1.0, fit.chi2 / fit.dof) : 1.0;
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(info);
  if (!lu.isInvertible()) return RigidFit{};
  const Eigen::MatrixXd C = fit.variance_factor * lu.inverse();
  fit.covariance.topLeftCorner(k, k) = 0.5 * (C + C.transpose());
  fit.ok = fit.covariance.allFinite();
  return fit;
}

}  // namespace gridnav
