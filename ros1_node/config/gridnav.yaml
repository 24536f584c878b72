# gridnav_ros parameter template: every parameter of the node, with its meaning, unit and
# default. The values below ARE the defaults (tests/test_ros_node.py checks that this file
# parses to exactly the node's defaults), so a copy of this file changes nothing until edited.
# Load it into the node's private namespace (the launch file does), e.g.
#   rosparam load gridnav.yaml /gridnav
# Parameters are read once at start-up; an unknown name or a bad value stops the node with a
# message naming the parameter (exit status 2).
# Frames follow REP-103 / REP-105: world ENU (x east, y north, z up, yaw counter-clockwise
# from east), body FLU (x forward, y left, z up).

# ---------------------------------------------------------------------------- inputs
# DVL topic. Types: geometry_msgs/TwistWithCovarianceStamped, geometry_msgs/TwistStamped
# (no covariance: estimator/default_dvl_std is used), nav_msgs/Odometry (twist part) or
# waterlinked_a50_ros_driver/DVL (covariance fom^2 I, velocity_valid honoured).
dvl_topic: /dvl/twist
# DVL message type: "auto" (subscribe with rospy.AnyMsg, take the type from the publisher;
# also reads A50 driver forks with their own definition) or one of the type names above
# (a typed subscription; rostopic/rqt_graph then show the type).
dvl_type: auto
# IMU topic, sensor_msgs/Imu. Orientation is required (REP-145: messages with
# orientation_covariance[0] == -1 are ignored and counted); angular_velocity z feeds the EKF
# when estimator/use_yaw_rate is true and angular_velocity_covariance[0] != -1.
imu_topic: /imu/data
# Position-fix topics (USBL, GPS, markers), a list; [] = none. Types (taken from the publisher):
# sensor_msgs/NavSatFix (to local ENU about ~datum; status NO_FIX skipped and counted),
# geometry_msgs/PoseWithCovarianceStamped, nav_msgs/Odometry (position part), PoseStamped and
# PointStamped (these with ~fix_std). Poses are in the world frame of ~frames/world; each fix
# is applied at its header stamp (a late acoustic fix re-runs the recent history), gated
# (~estimator/fix_rejection_threshold) by every estimator but dead reckoning. Example:
# [/usbl/pose, /gps/fix]
fix_topics: []
# m, std of a fix without a usable covariance (PoseStamped, PointStamped, an unknown or
# all-zero covariance).
fix_std: 2.0
# ENU origin of NavSatFix fixes: [lat deg, lon deg] or [lat deg, lon deg, alt m];
# [] = the first NavSatFix received with a fix (logged; set it to get the same frame after a
# restart, and to put NavSatFix fixes and pose fixes in one frame).
datum: []
# Depth topic; "" = none. Types: sensor_msgs/FluidPressure (absolute Pa, as a Bar30 on a
# BlueROV2 publishes), std_msgs/Float64 (depth in m, positive down; stamped on receipt), or
# the z of a PoseWithCovarianceStamped / PoseStamped / PointStamped / Odometry. Depth gives z
# in every odometry (z = -depth).
depth_topic: ""
# kg/m^3, density of the water for FluidPressure (sea water 1025, fresh water 997-1000).
water_density: 1025.0
# Pa, atmospheric pressure subtracted from FluidPressure (0 when the sensor reports gauge
# pressure).
atmospheric_pressure: 101325.0
# Initial pose topic, geometry_msgs/PoseWithCovarianceStamped in odom_frame (rviz's
# "2D Pose Estimate" publishes /initialpose); "" = none. A message restarts the estimator at
# its position (x, y, z; std from the x/y covariance); the heading stays the IMU's. The same
# at start-up: estimator/initial_position, initial_position_std, initial_z.
initial_pose_topic: /initialpose
# Time source of every sample: false = header stamps (deterministic; what `gridnav replay`
# uses), true = ROS time at reception. A zero header stamp always falls back to reception.
use_receive_time: false

# ---------------------------------------------------------------------------- frames
frames:
  # World frame of the IMU orientation: enu | ned. NED: yaw_enu = pi/2 - yaw_ned.
  world: enu
  # Axis convention of the sensors' own frames: flu | frd (a Water Linked A50 and ArduSub
  # publish FRD; FRD vectors are flipped to FLU as (x, -y, -z)).
  body: flu
  # Static rotation R_body_sensor of the DVL (after the FRD flip), as robot_localization
  # would get it from the static TF base_link -> dvl_link. Forms: identity |
  # "roll,pitch,yaw" (rad, or with a deg suffix: "0,0,180deg" = mounted facing backwards) |
  # "quat:x,y,z,w" | a list [roll, pitch, yaw] (rad). Lever arms are not compensated.
  # R = Rz(yaw) Ry(pitch) Rx(roll) as in tf, but note the order: static_transform_publisher
  # takes "x y z yaw pitch roll", so "... 0 0 0 Y P R base_link dvl_link" is "R,P,Y" here
  # (worked example: ../README.md, "Mountings from a static transform").
  dvl_mounting: identity
  # Same for the IMU (R_body_imu).
  imu_mounting: identity
  # Per-sensor conventions, over world/body ("": the shared ones): the DVL's own axes
  # (frd | flu; a Water Linked A50: frd) and the IMU's WORLD/BODY (ned/frd: ArduSub's raw IMU;
  # enu/flu: REP-103, as the autopilot's ROS bridge publishes). BlueROV2: dvl_frames: frd,
  # imu_frames: enu/flu (docs/bluerov2.md).
  dvl_frames: ""
  imu_frames: ""

# ---------------------------------------------------------------------------- outputs
# Frame ids of ~grid/odom, ~ekf/odom and ~fusion/odom (nav_msgs/Odometry): pose in odom_frame,
# twist in base_link_frame (REP-105); pose z from depth in each. tf2 frame ids, no leading '/'.
odom_frame: odom
base_link_frame: base_link
# Broadcast odom_frame -> base_link_frame on /tf from one estimator. Off by default: enable
# only when no other node (robot_localization, the autopilot bridge) publishes that transform.
publish_tf: false
# Which estimate drives the TF: grid | ekf | fusion (ekf needs estimator/ekf: true, fusion
# estimator/fusion: true).
tf_source: grid
# Odometry is published once per processed DVL sample (the DVL rate, like `gridnav replay`);
# there is no rate to set for it. Outputs a late fix revised are not published again.
# Network activity image ~activity (sensor_msgs/Image, height ny, width nx, row iy, column
# ix; with M grid modules width M * nx + M - 1, the modules side by side in the order of
# estimator/modules (the finest first for an integer), module m in columns m * (nx + 1) to
# m * (nx + 1) + nx - 1, with a one-pixel separator column between modules (255 in mono8,
# -1.0 in 32FC1);
# header.frame_id "gridnav_sheet", a fixed name, not a tf frame): rate in Hz (wall clock;
# 0 = off; published only while someone subscribes).
activity_image_rate: 2.0
# Image encoding: mono8 (each module scaled so its peak is 255) | 32FC1 (raw activity, each
# module sums to 1).
activity_image_encoding: mono8
# /diagnostics (diagnostic_msgs/DiagnosticArray, via diagnostic_updater) rate in Hz (wall
# clock): DVL input, IMU input and estimator status (the estimator's counters, drops since the
# last report; WARN while DVL samples wait longer than sensor_timeout for heading; with several
# grid modules the phase residual, re-anchorings and failed decodes), and when configured fix
# input (counts, each estimator's last decision, WARN on rejections since the last report) and
# depth input (judged like the DVL).
diagnostics_rate: 1.0
# Seconds of ROS time without a message before a sensor is reported: ERROR "absent" (none
# since start) or WARN "stalled" (none lately), with a log warning every 10 s. The node keeps
# running. Under use_sim_time a paused or finished `rosbag play --clock` stops ROS time; while
# it stands still, ages are counted on the wall clock (a finished bag's inputs are stalled).
# The rate shown for an input is over the last 5 s of ROS time.
sensor_timeout: 1.0
# Outgoing queue of each odometry / TF publisher (messages); a slow subscriber loses the
# oldest beyond this.
publisher_queue_size: 100

# ---------------------------------------------------------------------------- estimator
# gridnav.pipeline.EstimatorConfig, the same parameters as `gridnav replay` (absent ones take
# the same defaults there and here).
estimator:
  # -- grid-cell network (twisted torus)
  nx: 30                 # cells along x (even integer >= 4; nx * ny <= 262144, 4096 with method dense)
  ny: 30                 # cells along y (>= 4)
  # Recurrent weights w(d) = I exp(-d^2 / sigma^2) - T, d = distance on the sheet.
  I: 0.3                 # weight intensity (dimensionless)
  T: 0.05                # weight shift, the inhibition (dimensionless)
  sigma: 0.24            # weight width (sheet units; the sheet is 1 x sqrt(3)/2)
  tau: 0.95              # Guanella's stabilisation constant (changes the activity scale only)
  metric: exact          # distance on the twisted torus: exact | guanella7
  method: fft            # recurrent product: fft | dense (same result, dense is O(N^2))
  seed: 0                # seed of the initial activity noise (integer)
  # -- path integrator
  alpha: 1.0             # velocity gain: sheet units per metre travelled, in [1e-6, 1000]
  beta: 0.0              # rotation of the velocity input on the sheet (rad)
  # gamma: 1.0           # metres per sheet unit when decoding; absent = 1 / alpha
  settle_steps: 300      # zero-velocity network steps at start-up to form the single bump (at least; <= 1e6)
  settle_tolerance: 1.0e-12  # sheet units per step, 0 or in [1e-15, 1]: settling goes on until the bump stops creeping (0: exactly settle_steps)
  max_settle_steps: 50000    # give up (the node does not start) if not settled after this many steps (<= 1e6)
  max_shift: 0.1         # largest sheet shift per network step (sheet units); a longer
                         # input is split into equal sub-steps
  # -- EKF baseline (robot_localization's planar omnidirectional model)
  ekf: true              # run the EKF and publish ~ekf/odom
  # State order x, y, yaw, vx, vy, vyaw; 6 values = the diagonal, 36 = 6x6 row-major.
  # process_noise_covariance: a rate (state units^2 per s); absent = robot_localization's
  #   template diagonal [0.05, 0.05, 0.06, 0.025, 0.025, 0.02].
  # process_noise_covariance: [0.05, 0.05, 0.06, 0.025, 0.025, 0.02]
  # initial_estimate_covariance: absent = 1e-9 on the diagonal (robot_localization's template).
  # initial_estimate_covariance: [1.0e-9, 1.0e-9, 1.0e-9, 1.0e-9, 1.0e-9, 1.0e-9]
  # -- sensor noise used where a message carries none
  default_dvl_std: 0.02  # m/s, in (0, 100]; also replaces an unknown DVL covariance (TwistStamped,
                         # all-zero or -1 covariance, A50 fom <= 0)
  default_yaw_std: 0.017453292519943295     # rad (1 deg), in (0, pi], IMU yaw; also ~grid/odom yaw variance
  default_yaw_rate_std: 0.008726646259971648  # rad/s (0.5 deg/s), in (0, 100], IMU yaw rate
  use_yaw_rate: true     # feed the gyro z rate to the EKF
  max_speed_mps: 5.0     # m/s, in (0, 100]; a DVL sample faster than this is implausible and treated as invalid
  # -- uncertainty published with the grid-cell estimate (on top of the sensors' white noise)
  heading_bias_std: 0.03490658503988659  # rad (2 deg), in [0, pi], constant heading error (AHRS bias, DVL yaw mount)
  dvl_scale_std: 0.01    # relative DVL scale-factor error (1 %), in [0, 1]
  # -- timing (s, of header stamps)
  max_gap_s: 5.0         # the last valid DVL velocity is held (over invalid pings and missing
                         # samples) for at most this long (s, in (0, 3600]); beyond it the motion is unknown:
                         # a gap, over which grid cells, dead reckoning and the EKF hold their
                         # positions and grow their covariances (counted, reported)
  gap_speed_std: 0.5     # speed uncertainty over a gap (m/s, in (0, 100]): covariances grow by (this * tau)^2
  max_imu_gap_s: 0.5     # no heading is interpolated across a longer IMU gap (s, in (0, 60])
  max_latency_s: 0.5     # a DVL sample still waiting for heading when a sample this much newer
                         # arrives is dropped (counted); raise it if the IMU arrives late;
                         # must be >= max_imu_gap_s and <= 60 s
  initial_position: [0.0, 0.0]   # m, ENU, the start of every estimate (|x|, |y| <= 2e7)
  initial_position_std: 0.0      # m per axis: how well the start is known (0: exactly), in [0, 2e7]
  initial_z: 0.0                 # m, up: z before the first depth sample, in [-12000, 12000]
  # -- attitude
  attitude: auto         # auto: rotate the DVL velocity with roll and pitch where the IMU gives
                         # them (robot_localization, COLA2); yaw: by yaw alone (the paper)
  heading_offset: 0.0    # rad, in [-2 pi, 2 pi], a known offset added to every IMU yaw (declination, mounting)
  # -- absolute fixes (USBL, GPS) and depth: every estimator but dead reckoning takes fixes
  fix_rejection_threshold: 3.717  # Mahalanobis gate, standard deviations, in (0, 1e12] (robot_localization's
                         # pose0_rejection_threshold); 3.717 = chi-square 2 dof 99.9 %
  fix_recovery_count: 5  # successive rejections that agree with each other re-localize a drifted
                         # estimate to the fix (0: never), in [0, 1000]
  grid_process_noise: 0.05  # m^2/s, in [0, 1e6]: the grid estimate's covariance growth between fixes beyond its
                         # dead-reckoning model once a fix anchored it (as the EKF's x, y)
  fix_delay_window_s: 3.0  # s of history kept, in [0, 60] (memory): a fix that arrives late (acoustic: up to ~2 s) is
                         # applied at its measurement time by re-running it
  default_depth_std: 0.02  # m, depth std where the message has none (Bar30 class), in (0, 1000]
  depth_rejection_threshold: 5.0  # depth innovation gate, standard deviations, in (0, 1e12] (a sample outside
                         # is not used and counted, "depth input" diagnostics)
  depth_recovery_count: 5  # successive gated depth samples that agree with each other reset z
                         # to the sensor (0: never), in [0, 1000]
  # -- grid-Kalman fusion: an error-state filter around a grid network, estimating the heading
  #    offset and the DVL scale error from the fixes (publishes ~fusion/odom)
  fusion: true
  heading_offset_std: 0.5235987755982988  # rad (30 deg), in (0, pi], prior std of the heading offset (align: false)
  heading_offset_random_walk: 0.0017453292519943296  # rad/sqrt(s) (0.1 deg), in [0, 1], AHRS bias drift: the floor
  heading_offset_random_walk_max: 0.05235987755982989  # rad/sqrt(s) (3 deg), <= 1: the most the random walk is
                         # raised to by covariance matching on the innovations (a wandering compass);
                         # equal to heading_offset_random_walk: not adapted
  align: true            # start without a heading prior: fixes correct the position only until the
                         # dead-reckoned track, fitted to them (rotation over the whole circle), gives
                         # the heading offset within align_heading_std
  align_heading_std: 0.08726646259971647  # rad (5 deg), in (0, pi]
  align_scale: false     # the alignment also fits the DVL scale
  dvl_scale_random_walk: 0.0  # 1/sqrt(s), in [0, 1]; the scale's prior std is dvl_scale_std
  record_cells: []       # flat cell indices (iy * nx + ix) whose activity every output carries;
                         # several modules: module m's cell j is m * nx * ny + j; at most all cells
  # -- several grid modules (Fiete et al. 2008; Stensola et al. 2012): position from phases alone
  modules: 1             # 1: the paper's single module (integrated position); M > 1 (<= 12): M modules,
                         # spacings 1/alpha * module_ratio^m; or a list of spacings in metres
  module_ratio: 1.4142135623730951  # spacing ratio of successive modules (Stensola et al.: ~1.42)
  module_orientation_step: 0.12217304763960307  # rad (7 deg), orientation step between modules
  phase_tolerance: 0.05  # sheet units: largest phase residual a decoded position may leave
  decode_range_m: 500.0  # m, side of the square the global phase decoder searches (<= 1000 coarsest spacings)
  module_feedback: true  # re-anchor every module to the decoded position (error correction)
  noise_std: 0.0         # neural noise per step, as a fraction of the mean activity (0: none), in [0, 1]
