// Fixed-interval Rauch-Tung-Striebel smoother (Rauch, Tung and Striebel 1965; Saerkkae 2013,
// "Bayesian Filtering and Smoothing", Theorem 8.2 and section 9.2 for the extended form):
// a backward pass over a forward Kalman filter's recorded history.  Generic in the state
// dimension n: the filter gives, per time point k = 0 ... N-1, its filtered state x_k|k and
// covariance P_k|k, and for k >= 1 the prediction x_k|k-1, P_k|k-1 and the transition F_k
// (Jacobian) that took x_k-1|k-1 there.  The pass (docs/model.md, eqs. 110-112):
//     C_k     = P_k|k F_k+1^T P_k+1|k^-1
//     x_k|N   = x_k|k + C_k (x_k+1|N - x_k+1|k)
//     P_k|N   = P_k|k + C_k (P_k+1|N - P_k+1|k) C_k^T
// with x_N-1|N = x_N-1|N-1.  The states may be total states of an error-state filter (the
// difference x_k+1|N - x_k+1|k is then the error state's smoothed value at k+1); nothing here
// assumes linear dynamics beyond the Jacobians given.  Components named as angles (rad) have
// that difference wrapped to [-pi, pi], so a filter may keep them wrapped.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace gridnav {

class RtsSmoother {
 public:
  /// dim: the state dimension n (>= 1); angles: indices of components that are angles (rad),
  /// each in [0, n).  std::invalid_argument otherwise.
  explicit RtsSmoother(int dim, std::vector<int> angles = {});

  int dim() const { return dim_; }
  const std::vector<int>& angles() const { return angles_; }
  std::size_t size() const { return x_filt_.size(); }

  /// The first time point: its filtered state and covariance.  Clears what was there.
  void start(const Eigen::VectorXd& x_filt, const Eigen::MatrixXd& P_filt);
  /// The next time point: the transition F from the previous one, the prediction and the
  /// filtered state (equal to the prediction where no measurement came).  std::invalid_argument
  /// on a wrong size, on non-finite values, or before start().
  void push(const Eigen::MatrixXd& F, const Eigen::VectorXd& x_pred, const Eigen::MatrixXd& P_pred,
            const Eigen::VectorXd& x_filt, const Eigen::MatrixXd& P_filt);

  /// The backward pass over every point pushed; fills smoothed_states / smoothed_covariances.
  /// std::runtime_error if a predicted covariance cannot be inverted (not positive definite).
  void smooth();
  const std::vector<Eigen::VectorXd>& smoothed_states() const { return x_smooth_; }
  const std::vector<Eigen::MatrixXd>& smoothed_covariances() const { return P_smooth_; }

 private:
  void check(const Eigen::MatrixXd& m, int rows, int cols, const char* name) const;
  int dim_;
  std::vector<int> angles_;
  std::vector<Eigen::MatrixXd> F_, P_pred_, P_filt_;
  std::vector<Eigen::VectorXd> x_pred_, x_filt_;
  std::vector<Eigen::VectorXd> x_smooth_;
  std::vector<Eigen::MatrixXd> P_smooth_;
};

}  // namespace gridnav
