// EKF baseline: the planar (2-D) subset of ROS robot_localization's omnidirectional model.
//
// State, in this order (the robot_localization order with the 3-D entries dropped):
//   [x, y, yaw, vx, vy, vyaw]
//   x, y  m       position of the body origin in the world frame (ENU: x east, y north)
//   yaw   rad     heading of body x, counter-clockwise from world x, kept in (-pi, pi]
//   vx,vy m/s     body-frame velocity (FLU: vx forward "surge", vy left "sway")
//   vyaw  rad/s   yaw rate about body z (up)
//
// Prediction is constant velocity over dt = t_new - t_old (forward Euler, as robot_localization):
//   x'   = x + (vx cos yaw - vy sin yaw) dt
//   y'   = y + (vx sin yaw + vy cos yaw) dt
//   yaw' = wrap(yaw + vyaw dt),   velocities unchanged
//   P'   = F P F^T + Q dt         (F = transition_jacobian; Q is a rate, see EkfParams)
// (see docs/model.md, eqs. 59-62)
// Updates (measurement models are state selections, so H has one 1 per row):
//   update_body_velocity: z = [vx, vy] (DVL bottom track, body FLU), 2x2 covariance
//   update_yaw:           z = yaw (IMU heading, world ENU); innovation wrapped to (-pi, pi]
//   update_yaw_rate:      z = vyaw (IMU gyro z, body FLU)
// Covariance update in Joseph form, (I - KH) P (I - KH)^T + K R K^T, then symmetrised (see docs/model.md,
// eqs. 63-66).
// Every update first predicts to its own time stamp t; t earlier than the filter time is an
// error, t equal to it is allowed (no prediction).
//
// Initialisation (two ways):
//   * explicit: reset(t, x0) (or reset(t), which uses EkfParams::initial_state, else zeros) sets
//     the time, the state and P = initial_estimate_covariance;
//   * lazy: the first update on an uninitialised filter sets the filter time to its t. If
//     EkfParams::initial_state is set, that is reset(t) followed by an ordinary update. If not,
//     it mirrors robot_localization's FilterBase::processMeasurement: the measured state entries
//     are set to the measurement and their covariance block to the measurement covariance
//     (the other entries keep initial_state = 0 and initial_estimate_covariance; unlike
//     robot_localization, the cross terms between measured and unmeasured entries are zeroed
//     so P stays positive semidefinite for any initial_estimate_covariance). No gating applies
//     to this first measurement.  See docs/model.md, eq. 67.
//
// Invalid input (non-finite values or times, negative variances, covariances that are not
// symmetric positive semidefinite, times earlier than the filter time) throws
// std::invalid_argument naming the argument; the filter is left unchanged (strong guarantee).
// An update or prediction whose arithmetic would overflow to Inf/NaN throws std::runtime_error
// and also leaves the filter unchanged, so no non-finite number ever reaches the state.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>

namespace gridnav {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

/// Indices into the EKF state vector [x, y, yaw, vx, vy, vyaw].
enum EkfStateIndex : int {
  kEkfX = 0,
  kEkfY = 1,
  kEkfYaw = 2,
  kEkfVx = 3,
  kEkfVy = 4,
  kEkfVyaw = 5,
};

/// Measurement kinds; the integer values are the `kinds` encoding of Ekf::run.
enum class EkfMeasurementKind : std::int8_t {
  kBodyVelocity = 0,  ///< DVL body velocity [vx, vy]
  kYaw = 1,           ///< IMU heading
  kYawRate = 2,       ///< IMU yaw rate
  kPosition = 3,      ///< absolute position fix [x, y] (USBL, GPS)
};

/// Filter parameters, named as robot_localization's (the 2-D subset of its 15x15 matrices).
struct EkfParams {
  /// Q, 6x6 in state order [x, y, yaw, vx, vy, vyaw]. A rate: each prediction adds Q * dt to P,
  /// exactly as robot_localization's Ekf::predict (estimate_error_covariance += delta * Q), so
  /// units are m^2/s (x, y), rad^2/s (yaw), (m/s)^2/s (vx, vy), (rad/s)^2/s (vyaw).
  /// Default: diag(0.05, 0.05, 0.06, 0.025, 0.025, 0.02), robot_localization's ekf_template.yaml
  /// values for those entries. Must be symmetric positive semidefinite and finite.
  Matrix6d process_noise_covariance;
  /// P0, 6x6 in state order, units of the state squared. Default: diag(1e-9) for all six entries
  /// (robot_localization's template). Must be symmetric positive semidefinite and finite.
  Matrix6d initial_estimate_covariance;
  /// Initial state used by reset(t) and by the first update of an uninitialised filter
  /// (see the file comment). Unset: reset(t) uses zeros and the first update initialises the
  /// measured entries from the measurement, as robot_localization.
  std::optional<Vector6d> initial_state;
  /// Mahalanobis gates, in standard deviations, as robot_localization's *_rejection_threshold:
  /// an update is applied only if y^T S^-1 y < threshold^2 (y innovation, S = H P H^T + R).
  /// Must be > 0; +inf (the default) disables the gate.  See docs/model.md, eq. 65.
  double dvl_rejection_threshold = std::numeric_limits<double>::infinity();
  double yaw_rejection_threshold = std::numeric_limits<double>::infinity();
  double yaw_rate_rejection_threshold = std::numeric_limits<double>::infinity();
  double position_rejection_threshold = std::numeric_limits<double>::infinity();

  /// Defaults as documented above.
  EkfParams();

  static Matrix6d default_process_noise_covariance();
  static Matrix6d default_initial_estimate_covariance();

  /// Bounds of validate() on the diagonals: process noise (per s) and initial covariance (the
  /// latter above (2e7 m)^2, the largest initial_position_std^2 the estimator puts there).
  static constexpr double kMaxProcessNoise = 1.0e6, kMaxInitialCovariance = 1.0e15;

  /// Throws std::invalid_argument naming the first invalid parameter and the accepted range.
  void validate() const;
};

/// Rows of Ekf::run: one row per measurement.
using EkfBatchValues = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;
using EkfBatchVariances = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using EkfBatchKinds = Eigen::Matrix<std::int8_t, Eigen::Dynamic, 1>;
/// Row i = state after measurement i.
using EkfBatchStates = Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>;
/// Row i = covariance after measurement i, its 36 entries in row-major order.
using EkfBatchCovariances = Eigen::Matrix<double, Eigen::Dynamic, 36, Eigen::RowMajor>;

class Ekf {
 public:
  /// Measurement variances below this are raised to it before the update, as robot_localization
  /// does ("no measurement can be completely without error"), which keeps S invertible. A
  /// correlated DVL covariance is floored in its principal axes (eigenvalues), so that a singular
  /// one cannot make the updated covariance singular either.  See docs/model.md, eq. 63.
  static constexpr double kMinMeasurementVariance = 1e-9;

  /// Validates params (std::invalid_argument on failure). The filter starts uninitialised.
  explicit Ekf(const EkfParams& params = EkfParams());

  /// Initialise at time t (s) with state params().initial_state, or zeros if unset;
  /// P = initial_estimate_covariance. Counters are kept.
  void reset(double t);
  /// Initialise at time t (s) with state x0 (yaw is wrapped); P = initial_estimate_covariance.
  void reset(double t, const Vector6d& x0);
  /// Back to uninitialised (state = initial_state or zeros, P = P0); counters are zeroed.
  void clear();

  /// Propagate to time t (s), t >= time(). Throws std::logic_error if not initialised. See docs/model.md, eqs. 60-62.
  void predict(double t);

  /// After a gap in the velocity measurements: moves the filter to time t (>= time()) without
  /// predicting across the gap, so the position is not extrapolated.  x, y are kept and their
  /// covariance grows by added_position_cov (2 x 2, m^2: the unknown motion); yaw restarts from
  /// the AHRS heading `yaw` with variance yaw_var (rad^2); vx, vy restart at 0 with variance
  /// velocity_var ((m/s)^2), vyaw at 0 with its variance grown by Q over the gap.  Cross terms
  /// are dropped (nothing connects the restarted entries to the old ones).  Same guarantees as
  /// the updates: std::invalid_argument for bad input, the filter unchanged then.  See docs/model.md, eq. 50.
  void restart_motion(double t, double yaw, double yaw_var, const Eigen::Matrix2d& added_position_cov,
                      double velocity_var);

  /// DVL body velocity [vx, vy] (m/s, body FLU) with its 2x2 covariance ((m/s)^2) at time t (s).
  /// Returns false if the Mahalanobis gate rejected it (the filter is still predicted to t).
  /// See docs/model.md, eqs. 63-66 (also for the three updates below).
  bool update_body_velocity(double t, const Eigen::Vector2d& v_body, const Eigen::Matrix2d& cov);
  /// IMU heading yaw (rad, world ENU, any value: it is wrapped) with variance var (rad^2).
  bool update_yaw(double t, double yaw, double var);
  /// IMU yaw rate (rad/s about body z up) with variance var ((rad/s)^2).
  bool update_yaw_rate(double t, double rate, double var);
  /// Absolute position [x, y] (m, world ENU) with its 2x2 covariance (m^2), as
  /// robot_localization's pose input fusing x and y (z comes from depth, beside this planar filter).
  /// See docs/model.md, eqs. 63-66 and 75.
  bool update_position(double t, const Eigen::Vector2d& xy, const Eigen::Matrix2d& cov);
  /// Re-localization: x, y become xy with covariance cov, their cross terms with the other
  /// entries are dropped; time and the other entries are kept.  See docs/model.md, eq. 76.
  void reset_position(const Eigen::Vector2d& xy, const Eigen::Matrix2d& cov);
  /// Holding still: vx, vy, vyaw become 0, vx and vy with variance velocity_var ((m/s)^2) and
  /// no cross terms, so that predictions no longer move the position (their covariance grows
  /// by velocity_var dt^2).  See docs/model.md, eq. 50.
  void zero_velocity(double velocity_var);

  /// Batch replay, equal to calling the update methods row by row. Row i:
  ///   kinds[i] == 0 (dvl):      update_body_velocity(times[i], values.row(i),
  ///                             [[variances(i,0), variances(i,1)], [variances(i,1), variances(i,2)]])
  ///   kinds[i] == 1 (yaw):      update_yaw(times[i], values(i,0), variances(i,0))
  ///   kinds[i] == 2 (yaw_rate): update_yaw_rate(times[i], values(i,0), variances(i,0))
  ///   kinds[i] == 3 (position): update_position(times[i], values.row(i), [[v0, v1], [v1, v2]])
  /// Entries a kind does not use are not read (may be NaN). Returns the state after each row;
  /// fills *covariances_out (if given) with the covariance after each row. On any error
  /// (std::invalid_argument with the row, or std::runtime_error) the filter is unchanged.
  EkfBatchStates run(const Eigen::Ref<const Eigen::VectorXd>& times, const Eigen::Ref<const EkfBatchKinds>& kinds,
                     const Eigen::Ref<const EkfBatchValues>& values,
                     const Eigen::Ref<const EkfBatchVariances>& variances,
                     EkfBatchCovariances* covariances_out = nullptr);

  /// [x, y, yaw, vx, vy, vyaw]; before initialisation, initial_state or zeros.
  const Vector6d& state() const { return x_; }
  /// 6x6, symmetric positive semidefinite.
  const Matrix6d& covariance() const { return P_; }
  /// Filter time (s); NaN before initialisation.
  double time() const { return t_; }
  bool initialized() const { return initialized_; }
  const EkfParams& params() const { return params_; }

  /// Updates applied / rejected by the gate, per kind, since construction or clear().
  std::size_t accepted_count(EkfMeasurementKind kind) const;
  std::size_t rejected_count(EkfMeasurementKind kind) const;

  /// Constant-velocity transition over dt (s), yaw wrapped to (-pi, pi] (see docs/model.md, eq. 60).
  static Vector6d transition(const Vector6d& x, double dt);
  /// Jacobian of transition with respect to the state, at x (see docs/model.md, eq. 61).
  static Matrix6d transition_jacobian(const Vector6d& x, double dt);
  /// Angle wrapped to (-pi, pi] (see docs/model.md, eq. 1).
  static double wrap_angle(double angle);

 private:
  // Bring the filter to time t for an update; returns false if this update initialised it
  // (and has already been applied). Inputs are validated by the caller.
  template <int M>
  bool apply_update(const char* where, double t, const std::array<int, M>& indices,
                    const Eigen::Matrix<double, M, 1>& z, const Eigen::Matrix<double, M, M>& R, double threshold,
                    EkfMeasurementKind kind);
  void check_time(const char* where, double t) const;
  static void predict_into(double dt, const Matrix6d& Q, Vector6d& x, Matrix6d& P);

  EkfParams params_;
  Vector6d x_;
  Matrix6d P_;
  double t_;
  bool initialized_ = false;
  std::array<std::size_t, 4> accepted_{};
  std::array<std::size_t, 4> rejected_{};
};

}  // namespace gridnav
