// See gridnav/estimator/rts_smoother.hpp.
#include "gridnav/estimator/rts_smoother.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/QR>

#include "gridnav/constants.hpp"

namespace gridnav {

RtsSmoother::RtsSmoother(int dim, std::vector<int> angles) : dim_(dim), angles_(std::move(angles)) {
  if (dim < 1) throw std::invalid_argument("dim must be >= 1 (the state dimension), got " + std::to_string(dim));
  for (int a : angles_)
    if (a < 0 || a >= dim)
      throw std::invalid_argument("angles must be indices in [0, " + std::to_string(dim - 1) + "], got " +
                                  std::to_string(a));
}

void RtsSmoother::check(const Eigen::MatrixXd& m, int rows, int cols, const char* name) const {
  if (m.rows() != rows || m.cols() != cols)
    throw std::invalid_argument(std::string(name) + " must be " + std::to_string(rows) + " x " + std::to_string(cols) +
                                ", got " + std::to_string(m.rows()) + " x " + std::to_string(m.cols()));
  if (!m.allFinite())
    throw std::invalid_argument(std::string(name) + " of time point " + std::to_string(x_filt_.size()) +
                                " is not finite");
}

void RtsSmoother::start(const Eigen::VectorXd& x_filt, const Eigen::MatrixXd& P_filt) {
  F_.clear(), P_pred_.clear(), P_filt_.clear(), x_pred_.clear(), x_filt_.clear();
  x_smooth_.clear(), P_smooth_.clear();
  check(x_filt, dim_, 1, "x_filt");
  check(P_filt, dim_, dim_, "P_filt");
  F_.emplace_back(Eigen::MatrixXd::Identity(dim_, dim_));
  x_pred_.push_back(x_filt), P_pred_.push_back(P_filt);
  x_filt_.push_back(x_filt), P_filt_.push_back(P_filt);
}

void RtsSmoother::push(const Eigen::MatrixXd& F, const Eigen::VectorXd& x_pred, const Eigen::MatrixXd& P_pred,
                       const Eigen::VectorXd& x_filt, const Eigen::MatrixXd& P_filt) {
  if (x_filt_.empty()) throw std::invalid_argument("RtsSmoother::push before start()");
  check(F, dim_, dim_, "F");
  check(x_pred, dim_, 1, "x_pred");
  check(P_pred, dim_, dim_, "P_pred");
  check(x_filt, dim_, 1, "x_filt");
  check(P_filt, dim_, dim_, "P_filt");
  F_.push_back(F), x_pred_.push_back(x_pred), P_pred_.push_back(P_pred);
  x_filt_.push_back(x_filt), P_filt_.push_back(P_filt);
}

void RtsSmoother::smooth() {
  const std::size_t n = x_filt_.size();
  x_smooth_.assign(x_filt_.begin(), x_filt_.end());
  P_smooth_.assign(P_filt_.begin(), P_filt_.end());
  for (std::size_t i = n; i-- > 1;) {
    const std::size_t k = i - 1;  // smooth k from k + 1 = i
    // C_k = P_k|k F^T P_k+1|k^-1 (eq. 110), by a solve with the symmetric P_k+1|k.
    const Eigen::MatrixXd PFt = P_filt_[k] * F_[i].transpose();
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(P_pred_[i]);
    // Rounding may leave a pivot of a semi-definite P_k+1|k slightly below zero: tolerated (the
    // pseudo-inverse below), a clearly negative one is an error.
    const Eigen::VectorXd D = ldlt.vectorD();
    const double scale = D.cwiseAbs().maxCoeff();
    if (ldlt.info() != Eigen::Success || !(D.minCoeff() >= -1e-12 * scale))
      throw std::runtime_error("RtsSmoother: the predicted covariance of time point " + std::to_string(i) +
                               " is not positive semi-definite");
    Eigen::MatrixXd C = ldlt.isPositive()
                            ? Eigen::MatrixXd(ldlt.solve(PFt.transpose()).transpose())
                            : Eigen::MatrixXd::Constant(dim_, dim_, std::numeric_limits<double>::quiet_NaN());
    if (!C.allFinite()) {
      // A singular P_k+1|k (a state with neither noise nor uncertainty): pseudo-inverse.
      const Eigen::MatrixXd pinv = P_pred_[i].completeOrthogonalDecomposition().pseudoInverse();
      C = PFt * pinv;
    }
    Eigen::VectorXd innovation = x_smooth_[i] - x_pred_[i];
    for (int a : angles_) innovation[a] = std::remainder(innovation[a], 2.0 * kPi);
    x_smooth_[k] = x_filt_[k] + C * innovation;                                               // eq. 111
    const Eigen::MatrixXd Pk = P_filt_[k] + C * (P_smooth_[i] - P_pred_[i]) * C.transpose();  // eq. 112
    P_smooth_[k] = 0.5 * (Pk + Pk.transpose());
  }
}

}  // namespace gridnav
