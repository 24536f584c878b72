// z (up, m) from the vertical velocity and depth: one estimate shared by every horizontal estimator.
//
// A scalar Kalman filter.  Between valid DVL samples z follows the trapezoid of their vertical
// velocities w (level frame, see attitude.hpp); past the last one it is held, as the horizontal
// velocity is, for at most max_gap_s, and beyond that the vertical motion is unknown: the variance
// grows by (gap_speed_std tau)^2.  A velocity's error counts once over every interval it serves
// (the j-th such interval adds (2 j + 1) sigma_w^2 dt^2, as the horizontal covariance does).  A
// depth sample d (positive down) is the measurement z = -d.  Before the first depth sample z is
// integrated from initial_z.  A depth sample passes an innovation gate first (the scalar
// form of FixGate's): y = -d - z, S = var_z + var_d, accepted if y^2 / S < threshold^2; a run of
// recovery_count successive rejections that agree with each other (each within the gate of their
// mean, against its own variance: a sensor or filter that has moved sees one offset, a glitch
// scatters) resets z to the latest sample.  Position fixes' z is not used: a pressure sensor is
// far more precise than an acoustic depth (see docs/model.md).  See docs/model.md, eqs. 83-84b.
#pragma once

#include <limits>
#include <optional>
#include <vector>

namespace gridnav {

/// What the vertical channel did with a depth sample.
enum class DepthDecision : int {
  kAccepted = 1,   ///< passed the gate (or was the first sample) and was applied
  kRejected = 2,   ///< failed the gate: not used
  kRecovered = 3,  ///< failed the gate, but ended a run of consistent rejections: z reset to it
};

class VerticalChannel {
 public:
  /// rejection_threshold: the depth gate in standard deviations (> 0); recovery_count: the run
  /// of consistent rejections that resets z (0: never).
  VerticalChannel(double initial_z, double max_gap_s, double gap_speed_std, double rejection_threshold = 5.0,
                  int recovery_count = 5)
      : z_(initial_z),
        max_gap_s_(max_gap_s),
        gap_speed_std_(gap_speed_std),
        threshold_(rejection_threshold),
        recovery_count_(recovery_count) {}

  /// Moves the estimate to time t (>= the last time; earlier calls are ignored); docs/model.md, eq. 83.
  void predict(double t);
  /// A valid vertical velocity w (m/s, up) with variance var at t: predicts to t, then holds w.
  void set_velocity(double t, double w, double var);
  /// A depth measurement (m, positive down) with variance var (m^2) at t, through the gate
  /// (see docs/model.md, eqs. 84-84b).
  DepthDecision add_depth(double t, double depth, double var);

  double z() const { return z_; }
  double variance() const { return var_; }
  bool has_depth() const { return has_depth_; }
  double time() const { return t_; }

 private:
  double z_, var_ = 0.0;
  double t_ = -std::numeric_limits<double>::infinity();
  double w_ = 0.0, w_var_ = 0.0;
  std::optional<double> w_since_;  // stamp of the last valid velocity
  int held_ = 0;                   // predictions the current velocity has served
  double max_gap_s_, gap_speed_std_;
  bool has_depth_ = false;
  double threshold_;
  int recovery_count_;
  struct Rejected {
    double y, var;
  };
  std::vector<Rejected> rejected_;  // the current run's last recovery_count rejections
};

}  // namespace gridnav
