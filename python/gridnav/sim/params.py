"""Parameter sections of a simulator scenario, with units, defaults, sources and ranges.

Every field is declared with :func:`param`, which stores in the dataclass field metadata
the unit, the accepted range (or choices), the value kind used to check TOML input, and a
one-line documentation string that names where the default comes from. Ranges are checked
by :func:`validate_section`; the message always names the dotted key, e.g.
``dvl.rate_hz must be in [2, 15], got 40``.

Frames: world ENU (x east, y north, yaw counter-clockwise from east), body FLU (x forward,
y left, z up), ROS REP-103. Angles in configuration files are degrees (``*_deg``), the
simulator converts them to radians internally.

Sources quoted in the field documentation:

* [vB22] M. von Benzon, F. F. Sorensen, E. Uth, J. Jouffroy, J. Liniger, S. Pedersen,
  "An Open-Source Benchmark Simulator: Control of a BlueROV2 Underwater Robot",
  J. Mar. Sci. Eng. 10 (2022) 1898. BlueROV2 Heavy: m, Iz, added mass, damping.
* [F11] T. I. Fossen, Handbook of Marine Craft Hydrodynamics and Motion Control, Wiley 2011.
* [BR-T200] Blue Robotics T200 thruster performance data at 16 V: 5.25 kgf (51.5 N)
  forward, 4.1 kgf (40.2 N) reverse.
* [WL-A50] Water Linked DVL-A50 documentation: 4 beams at 22.5 deg from vertical, 2 m/s
  maximum velocity, 0.05-50 m range, update rate by range mode (15 Hz below 0.6 m,
  10 Hz for 0.3-3 m altitude, 2-8 Hz higher), fixed sound speed 1500 m/s.
* [Airy] linear (Airy) wave theory, finite depth: dispersion w^2 = g k tanh(k h).
* [CS-110] Cerulean Sonar, ROV Locator documentation, "Accuracy Test: 110 Meter Slant Range"
  (docs.ceruleansonar.com): about +-2 deg of relative-bearing error and about 0.5 m of slant
  range error at 110 m.
* [CS-GPS] Cerulean Sonar, ROV Locator documentation, "Accuracy Test: Topside GPS": the topside
  GPS position wandered about 6 m during a 26-minute test; the ROV position inherits it.
* [CS-ACC] Cerulean Sonar, ROV Locator documentation, "Accuracy Expectations": topside GNSS
  without RTK 3-5 m CEP; the system error is the error-propagation sum of the GNSS error,
  (sin(angle error) x slant range) and the slant-range error.
* [SA23] Seattle Aquarium, "New research using customized BlueROV2 to conduct kelp forest
  surveys", Blue Robotics forum (discuss.bluerobotics.com, topic 13166): BlueROV2 surveys with
  a Water Linked Underwater GPS (U1 locator); fine position noise up to about 2 m and
  occasional jumps of 20 m or more (figures as given with the task, not checked against the
  post).
* [RL-T1] robot_localization's test1.bag (cra-ros-pkg/robot_localization, BSD), in
  shared/data/robot_localization_test1: a Husky with real GPS whose IMU heading sits about
  110 deg from ENU and wanders by tens of degrees over 395 s; measured here by aligning its
  dead-reckoned track to its GPS in windows (docs/simulator_parameters.md).
* [H17] issue 17: five harbour runs of a small ROV (Water Linked A50 at about 5 Hz with
  repeated telemetry, GNSS with reported std 0.3-0.6 m), figures as given with the issue.
* [BR-Bar30] Blue Robotics Bar30 pressure/depth sensor (MS5837-30BA): 0.2 mbar (2 mm of
  water) resolution.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any, Optional, Sequence, Tuple

# Value kinds understood by the TOML reader (see scenario.coerce_value).
FLOAT, INT, BOOL, STR, XY, XY_LIST, BOX, OPT_FLOAT = (
    "float", "int", "bool", "str", "xy", "xy_list", "box", "opt_float")


def param(default: Any, unit: str, doc: str, *, kind: str = FLOAT,
          lo: Optional[float] = None, hi: Optional[float] = None,
          choices: Optional[Sequence[str]] = None):
    """A dataclass field carrying unit, documentation, value kind and accepted range."""
    meta = {"unit": unit, "doc": doc, "kind": kind, "lo": lo, "hi": hi,
            "choices": tuple(choices) if choices else None}
    if isinstance(default, list):
        return field(default_factory=lambda d=default: [tuple(p) for p in d], metadata=meta)
    return field(default=default, metadata=meta)


def _fmt(x: float) -> str:
    if float(x).is_integer() and abs(x) < 1e15:
        return str(int(x))
    return f"{x:g}"


def check_range(key: str, value: Any, lo: Optional[float], hi: Optional[float]) -> None:
    """Raise ValueError('<key> must be in [lo, hi], got value') when value is outside."""
    if value is None:
        return
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        lo_s = "-inf" if lo is None else _fmt(lo)
        hi_s = "inf" if hi is None else _fmt(hi)
        raise ValueError(f"{key} must be in [{lo_s}, {hi_s}], got {_fmt(value)}")


def validate_section(prefix: str, section: Any) -> None:
    """Check every param() field of a dataclass against its declared range or choices.

    Fields without param() metadata (nested sections) are skipped.
    """
    for f in fields(section):
        if "kind" not in f.metadata:
            continue
        value = getattr(section, f.name)
        key = f"{prefix}.{f.name}" if prefix else f.name
        meta = f.metadata
        if meta.get("choices") and value not in meta["choices"]:
            raise ValueError(f"{key} must be one of {list(meta['choices'])}, got {value!r}")
        if meta.get("kind") in (FLOAT, INT, OPT_FLOAT):
            if value is not None and not math.isfinite(value):
                raise ValueError(f"{key} must be finite, got {value}")
            check_range(key, value, meta.get("lo"), meta.get("hi"))


@dataclass
class InitialState:
    """Initial pose (world ENU) and velocity (body FLU, relative to the water) of the vehicle."""

    x_m: float = param(0.0, "m", "initial east position", lo=-1e5, hi=1e5)
    y_m: float = param(0.0, "m", "initial north position", lo=-1e5, hi=1e5)
    yaw_deg: float = param(0.0, "deg", "initial heading, CCW from east", lo=-360.0, hi=360.0)
    u_mps: float = param(0.0, "m/s", "initial surge velocity", lo=-2.0, hi=2.0)
    v_mps: float = param(0.0, "m/s", "initial sway velocity", lo=-2.0, hi=2.0)
    r_deg_s: float = param(0.0, "deg/s", "initial yaw rate", lo=-180.0, hi=180.0)


@dataclass
class PathConfig:
    """What the guidance follows.

    kind: ``circle`` (centre_xy, radius_m, direction, laps), ``waypoints`` (the list is
    flown from the initial position, ``laps`` times; repeating it flies from the last
    point back to the first), ``lawnmower`` (lanes generated from the initial position),
    or ``idle`` (no guidance, zero thrust; needs duration_s).
    """

    kind: str = param("circle", "", "path type", kind=STR,
                      choices=("circle", "waypoints", "lawnmower", "idle"))
    speed_mps: float = param(0.2, "m/s", "commanded speed over ground; tank runs use "
                             "0.1-0.4 m/s", lo=0.01, hi=1.0)
    center_xy: Tuple[float, float] = param((0.0, 0.0), "m", "circle centre (ENU)", kind=XY)
    radius_m: float = param(1.5, "m", "circle radius (the paper's tank test: 1.5 m)",
                            lo=0.2, hi=1e4)
    direction: str = param("ccw", "", "circle direction seen from above", kind=STR,
                           choices=("ccw", "cw"))
    laps: float = param(3.0, "", "circle laps, or passes through the waypoint list (whole "
                        "number)", lo=0.05, hi=1000.0)
    waypoints: list = param([], "m", "waypoints [[x, y], ...] (ENU)", kind=XY_LIST)
    lane_length_m: float = param(50.0, "m", "lawnmower lane length", lo=1.0, hi=1e4)
    lane_spacing_m: float = param(5.0, "m", "lawnmower lane spacing", lo=0.2, hi=1e3)
    lanes: int = param(6, "", "number of lawnmower lanes", kind=INT, lo=1, hi=1000)
    lane_heading_deg: float = param(0.0, "deg", "direction of the first lane, CCW from east",
                                    lo=-360.0, hi=360.0)
    turn: str = param("left", "", "side to which the lawnmower steps over", kind=STR,
                      choices=("left", "right"))


@dataclass
class VehicleParams:
    """Planar 3-DOF BlueROV2 Heavy, Fossen form (see gridnav.sim.vehicle for the equations).

    Hydrodynamic derivatives use SNAME notation and are negative (they oppose motion).
    """

    mass_kg: float = param(13.5, "kg", "rigid-body mass [vB22]", lo=0.5, hi=1e4)
    iz_kgm2: float = param(0.37, "kg m^2", "yaw moment of inertia [vB22]", lo=1e-3, hi=1e4)
    x_udot_kg: float = param(-6.36, "kg", "surge added mass X_udot [vB22]", lo=-1e4, hi=0.0)
    y_vdot_kg: float = param(-7.12, "kg", "sway added mass Y_vdot [vB22]", lo=-1e4, hi=0.0)
    n_rdot_kgm2: float = param(-0.222, "kg m^2", "yaw added inertia N_rdot [vB22]",
                               lo=-1e4, hi=0.0)
    x_u: float = param(-13.7, "N s/m", "linear surge damping X_u [vB22]", lo=-1e4, hi=0.0)
    y_v: float = param(-21.1, "N s/m", "linear sway damping Y_v; [vB22] sets 0, we use "
                       "the surge ratio X_u/X_|u|u times Y_|v|v (-13.7/-141 * -217)",
                       lo=-1e4, hi=0.0)
    n_r: float = param(-0.146, "N m s/rad", "linear yaw damping N_r; [vB22] sets 0, we use "
                       "the surge ratio X_u/X_|u|u times N_|r|r (-13.7/-141 * -1.5)",
                       lo=-1e4, hi=0.0)
    x_uu: float = param(-141.0, "N s^2/m^2", "quadratic surge damping X_|u|u [vB22]",
                        lo=-1e5, hi=0.0)
    y_vv: float = param(-217.0, "N s^2/m^2", "quadratic sway damping Y_|v|v [vB22]",
                        lo=-1e5, hi=0.0)
    n_rr: float = param(-1.5, "N m s^2/rad^2", "quadratic yaw damping N_|r|r [vB22]",
                        lo=-1e5, hi=0.0)
    max_surge_n: float = param(40.0, "N", "surge force limit: 35 % of the 114 N that the four "
                               "45-deg vectored T200s give (4 x 40.2 N reverse x cos 45) "
                               "[BR-T200], like an ArduSub pilot gain of 0.35; caps surge "
                               "speed at 0.49 m/s", lo=0.1, hi=1e4)
    max_sway_n: float = param(40.0, "N", "sway force limit, same reasoning as max_surge_n; "
                              "caps sway speed at 0.38 m/s", lo=0.1, hi=1e4)
    max_yaw_nm: float = param(10.0, "N m", "yaw moment limit: 35 % of ~30 N m (4 x 40.2 N at "
                              "a 0.19 m moment arm) [BR-T200]", lo=0.01, hi=1e4)


@dataclass
class ControllerParams:
    """Line-of-sight guidance and PID control (see gridnav.sim.control).

    The controller feeds back the true state (in the tank experiments the vehicle was
    steered with an external position reference; this simulator is about the navigation
    sensors, not about closing the loop on the estimate). Velocity loops act on the
    velocity over ground. Defaults place the velocity loops at ~2 rad/s and the heading
    loop at ~1.5 rad/s, below the 1 Hz (6.3 rad/s) wave band so waves stay visible.
    """

    heading_mode: str = param("course", "", "course: bow along the path course (turns on the "
                              "spot at corners); fixed: hold fixed_heading_deg and use sway "
                              "(the BlueROV2 Heavy is fully actuated in the plane)", kind=STR,
                              choices=("course", "fixed"))
    fixed_heading_deg: float = param(0.0, "deg", "heading held in fixed mode, CCW from east",
                                     lo=-360.0, hi=360.0)
    lookahead_m: float = param(0.5, "m", "LOS lookahead distance Delta [F11 ch. 10]",
                               lo=0.05, hi=1e3)
    acceptance_radius_m: float = param(0.1, "m", "waypoint switch radius (also switches "
                                       "when the along-track distance passes the segment)",
                                       lo=0.01, hi=1e3)
    max_yaw_rate_ref_deg_s: float = param(20.0, "deg/s", "rate limit of the heading reference",
                                          lo=0.5, hi=180.0)
    surge_kp: float = param(40.0, "N s/m", "surge velocity P gain", lo=0.0, hi=1e4)
    surge_ki: float = param(10.0, "N/m", "surge velocity I gain", lo=0.0, hi=1e4)
    sway_kp: float = param(40.0, "N s/m", "sway velocity P gain", lo=0.0, hi=1e4)
    sway_ki: float = param(10.0, "N/m", "sway velocity I gain", lo=0.0, hi=1e4)
    heading_kp: float = param(1.33, "N m/rad", "heading P gain (m33 w^2, w = 1.5 rad/s)",
                              lo=0.0, hi=1e4)
    heading_ki: float = param(0.2, "N m/(rad s)", "heading I gain", lo=0.0, hi=1e4)
    heading_kd: float = param(1.63, "N m s/rad", "heading D gain on yaw-rate error "
                              "(2 zeta w m33 - |N_r|, zeta = 1)", lo=0.0, hi=1e4)
    feedforward: bool = param(True, "", "add model damping and Coriolis feedforward at the "
                              "desired velocity", kind=BOOL)
    hold_gain: float = param(0.5, "1/s", "station keeping after the last waypoint (when "
                             "duration_s outlasts the mission): speed = gain x distance",
                             lo=0.01, hi=10.0)


@dataclass
class DisturbanceParams:
    """Water around the vehicle: depths, a slow current and regular waves (see gridnav.sim.water).

    Waves are on when wave_height_m > 0. They are linear (Airy) waves; the vehicle, small
    against the wavelength and neutrally buoyant, is carried by the orbital velocity, so
    the DVL (velocity over ground) sees it. The wave also drives a yaw moment.
    """

    water_depth_m: float = param(1.5, "m", "water depth (tank: assumed 1.5 m)", lo=0.1, hi=1e4)
    vehicle_depth_m: float = param(0.5, "m", "vehicle depth below the still surface",
                                   lo=0.0, hi=1e4)
    current_speed_mps: float = param(0.0, "m/s", "uniform current speed", lo=0.0, hi=1.0)
    current_direction_deg: float = param(0.0, "deg", "direction the current flows to, CCW "
                                         "from east", lo=-360.0, hi=360.0)
    wave_height_m: float = param(0.0, "m", "wave height H (crest to trough); 0 = calm",
                                 lo=0.0, hi=10.0)
    wave_frequency_hz: float = param(1.0, "Hz", "wave frequency (the paper's wave tank: 1 Hz)",
                                     lo=0.05, hi=5.0)
    wave_direction_deg: float = param(0.0, "deg", "direction the waves travel to, CCW from "
                                      "east", lo=-360.0, hi=360.0)
    wave_yaw_moment_nm: float = param(0.4, "N m", "amplitude of the wave-induced yaw moment "
                                      "(asymmetric frame and tether); 0.4 N m gives ~1 deg of "
                                      "heading oscillation at 1 Hz with the default heading "
                                      "loop (our choice)", lo=0.0, hi=100.0)


@dataclass
class DvlParams:
    """Water Linked A50 class bottom-tracking DVL (see gridnav.sim.sensors)."""

    rate_hz: float = param(10.0, "Hz", "ping rate; 10 Hz is the A50's rate for 0.3-3 m "
                           "altitude [WL-A50]", lo=2.0, hi=15.0)
    time_offset_s: float = param(0.0, "s", "time of the first ping", lo=0.0, hi=10.0)
    noise_std: float = param(0.005, "m/s", "white noise std per horizontal axis (single "
                             "ping, ~1 m altitude; our assumption, the A50 figure of merit "
                             "is typically a few mm/s)", lo=0.0, hi=1.0)
    noise_std_z: float = param(0.0015, "m/s", "white noise std on z: 0.29 x noise_std for a "
                               "Janus array with 22.5-deg beams, tan(22.5)/sqrt(2) [WL-A50]",
                               lo=0.0, hi=1.0)
    scale_factor_error: float = param(0.005, "", "measured = (1 + e) x true; 0.5 % is the "
                                      "error from the A50's fixed 1500 m/s sound speed in "
                                      "water at 1492.5 m/s [WL-A50]", lo=-0.2, hi=0.2)
    mount_yaw_error_deg: float = param(0.5, "deg", "residual yaw of the DVL against its "
                                       "nominal mounting (positive: DVL turned CCW, the "
                                       "reported velocity turns CW); typical install "
                                       "tolerance", lo=-45.0, hi=45.0)
    lever_arm_xy: Tuple[float, float] = param((0.0, 0.0), "m", "DVL position in the body frame "
                                              "(FLU) when its lever-arm velocity r x l is not "
                                              "compensated; 0 = compensated", kind=XY)
    invalid_prob: float = param(0.01, "", "fraction of pings without bottom lock in calm water",
                                lo=0.0, hi=0.5)
    invalid_burst_mean: float = param(2.0, "pings", "mean length of a run of invalid pings "
                                      "(two-state Markov chain; 1 = independent)",
                                      lo=1.0, hi=100.0)
    wave_noise_factor: float = param(2.0, "", "noise std multiplier while waves are on "
                                     "(bubbles, surface echoes, heave; our choice)",
                                     lo=1.0, hi=20.0)
    wave_invalid_prob: float = param(0.04, "", "extra invalid fraction while waves are on "
                                     "(our choice)", lo=0.0, hi=0.5)
    cov_report_factor: float = param(1.0, "", "reported std / true noise std (test estimators "
                                     "against a DVL that misreports its covariance)",
                                     lo=0.01, hi=100.0)
    max_velocity_mps: float = param(2.0, "m/s", "A50 velocity limit [WL-A50]; invalid pings "
                                    "carry uniform garbage in +-this range", lo=0.1, hi=20.0)
    repeat_prob: float = param(0.0, "", "probability per ping that the message repeats the "
                               "previous message's sample (velocity, covariance, validity) "
                               "under the new ping's time stamp: the new measurement is lost, "
                               "the driver re-sends the last report (seen at about 5 Hz in "
                               "A50 harbour logs [H17]); 0 = off", lo=0.0, hi=0.5)


@dataclass
class ImuParams:
    """AHRS heading and gyro yaw rate (see gridnav.sim.sensors)."""

    rate_hz: float = param(50.0, "Hz", "output rate (ArduSub streams attitude at 10-50 Hz; "
                           "AHRS units 50-100 Hz)", lo=10.0, hi=400.0)
    yaw_noise_std_deg: float = param(0.1, "deg", "heading white noise std (our assumption for "
                                     "a filtered AHRS heading)", lo=0.0, hi=30.0)
    yaw_bias_deg: float = param(0.0, "deg", "heading offset at t = 0 (set a few degrees for a "
                                "magnetically disturbed tank)", lo=-180.0, hi=180.0)
    yaw_drift_deg_per_min: float = param(0.2, "deg/min", "deterministic heading-bias drift "
                                         "rate (MEMS AHRS with weak magnetic aiding: "
                                         "0.1-0.3 deg/min)", lo=-60.0, hi=60.0)
    yaw_bias_rw_deg_per_sqrt_min: float = param(0.02, "deg/sqrt(min)", "random-walk part of "
                                                "the heading bias", lo=0.0, hi=10.0)
    gyro_noise_std_deg_s: float = param(0.05, "deg/s", "yaw-rate white noise std at rate_hz "
                                        "(MEMS gyro, 0.005 deg/s/sqrt(Hz) density plus "
                                        "thruster vibration)", lo=0.0, hi=10.0)
    gyro_bias_deg_s: float = param(0.02, "deg/s", "yaw-rate bias at t = 0 (residual after "
                                   "calibration)", lo=-10.0, hi=10.0)
    gyro_bias_rw_deg_s_per_sqrt_s: float = param(0.0005, "deg/s/sqrt(s)", "gyro bias random "
                                                 "walk (in-run instability)", lo=0.0, hi=1.0)
    yaw_wander_std_deg: float = param(0.0, "deg", "stationary std of a slow heading-offset "
                                      "wander (first-order Gauss-Markov, magnetic disturbance "
                                      "of a compass beside thrusters and batteries); 25 deg "
                                      "with 120 s reproduces the wandering offset of the "
                                      "wheeled robot's bag [RL-T1]; 0 = off",
                                      lo=0.0, hi=90.0)
    yaw_wander_tau_s: float = param(120.0, "s", "correlation time of the heading wander "
                                    "(120 s, the issue's figure: the bag's offset changes by "
                                    "tens of degrees within minutes [RL-T1]; one 395 s record "
                                    "does not pin it down)", lo=1.0, hi=1e6)
    report_variance: bool = param(True, "", "fill yaw_var / yaw_rate_var with the white-noise "
                                  "variances (bias and drift are not reported, as on a real "
                                  "AHRS); False leaves them NaN", kind=BOOL)


@dataclass
class DiveParams:
    """Kinematic depth profile (see gridnav.sim.depth_profile): the planar model has no vertical
    channel, so depth is prescribed. Off by default: the vehicle stays at
    disturbance.vehicle_depth_m for the whole run, as before.

    On: the vehicle floats at surface_depth_m, holding its initial position, for
    surface_start_s, dives at descent_rate_mps to disturbance.vehicle_depth_m (still holding
    position), then flies the path; when the mission is complete it holds the last waypoint,
    ascends at ascent_rate_mps and floats for surface_end_s. With duration_s set the ascent
    starts when the mission is complete or in time to reach the surface surface_end_s before
    the end, whichever comes first. Roll and pitch stay zero, so the DVL's body z velocity is
    the vertical velocity.
    """

    enabled: bool = param(False, "", "use the dive profile (false: constant depth "
                          "disturbance.vehicle_depth_m)", kind=BOOL)
    surface_depth_m: float = param(0.1, "m", "depth of the vehicle origin (pressure sensor) "
                                   "while floating at the surface (our assumption: a surfaced "
                                   "BlueROV2 floats with its top just out of the water)",
                                   lo=0.0, hi=10.0)
    descent_rate_mps: float = param(0.3, "m/s", "descent rate (our choice: a moderate piloted "
                                    "descent)", lo=0.01, hi=2.0)
    ascent_rate_mps: float = param(0.3, "m/s", "ascent rate (our choice)", lo=0.01, hi=2.0)
    surface_start_s: float = param(60.0, "s", "time at the surface before the dive (GPS fixes "
                                   "when gps.enabled)", lo=0.0, hi=1e5)
    surface_end_s: float = param(60.0, "s", "time at the surface after the ascent", lo=0.0,
                                 hi=1e5)
    excursions: list = param([], "s", "short dives [[start_s, length_s], ...] from the "
                             "current depth, e.g. a vehicle working near the surface ducking "
                             "under (no GPS while deeper than gps.max_depth_m); each goes "
                             "excursion_depth_m further down at descent_rate_mps and back up "
                             "at ascent_rate_mps within its length; independent of enabled",
                             kind=XY_LIST)
    excursion_depth_m: float = param(2.0, "m", "extra depth of each excursion (reached when "
                                     "the excursion is long enough)", lo=0.01, hi=1e3)


@dataclass
class UsblParams:
    """USBL / acoustic positioning (Water Linked Underwater GPS, Cerulean ROV Locator class),
    see gridnav.sim.fix_sensors. A topside transceiver at a known position measures slant range
    and direction (azimuth, elevation) to a beacon on the vehicle; the system adds the vector to
    the transceiver's GPS position, whose error wanders. Off by default.
    """

    enabled: bool = param(False, "", "produce USBL position fixes (source 'usbl')", kind=BOOL)
    rate_hz: float = param(1.0, "Hz", "ping rate (Cerulean ROV Locator and Water Linked UGPS: "
                           "about 1 Hz [CS-110])", lo=1e-3, hi=10.0)
    time_offset_s: float = param(0.0, "s", "time of the first ping", lo=0.0, hi=1e4)
    transceiver_xy: Tuple[float, float] = param((0.0, 0.0), "m", "true transceiver position "
                                                "(ENU, east/north)", kind=XY)
    transceiver_z_m: float = param(-1.0, "m", "true transceiver height, up (negative: below "
                                   "the surface; our choice: 1 m down on a pole)",
                                   lo=-1e3, hi=10.0)
    range_std_m: float = param(0.5, "m", "slant-range white noise std (about 0.5 m at 110 m "
                               "[CS-110])", lo=0.0, hi=100.0)
    bearing_std_deg: float = param(2.0, "deg", "white noise std of azimuth and of elevation, "
                                   "each (about +-2 deg [CS-110]); at the survey's 20-75 m "
                                   "ranges this gives the fine noise of up to about 2 m "
                                   "[SA23]", lo=0.0, hi=45.0)
    wander_std_m: float = param(2.5, "m", "stationary std, per horizontal axis, of the topside "
                                "GPS error (first-order Gauss-Markov offset added to every "
                                "fix); 2.5 m = 2.9 m CEP, the low end of 3-5 m CEP [CS-ACC]; "
                                "0 = off", lo=0.0, hi=100.0)
    wander_tau_s: float = param(1800.0, "s", "correlation time of the topside GPS error; with "
                                "wander_std_m 2.5 m the wander spans 5.9 m in 26 min on "
                                "average ('about 6 m in 26 min' [CS-GPS])", lo=1.0, hi=1e6)
    jump_prob: float = param(0.005, "", "probability per fix of a jump (multipath outlier) "
                             "[SA23]; our rate: about 18 per hour at 1 Hz", lo=0.0, hi=0.5)
    jump_min_m: float = param(20.0, "m", "smallest jump, horizontal, in a uniformly random "
                              "direction ('20 m or more' [SA23])", lo=0.0, hi=1e4)
    jump_max_m: float = param(50.0, "m", "largest jump (uniform between min and max; our "
                              "choice)", lo=0.0, hi=1e4)
    dropout_prob: float = param(0.05, "", "probability per fix of no fix (our choice)",
                                lo=0.0, hi=0.9)
    outage_rate_per_h: float = param(3.0, "1/h", "rate of multi-second outages (Poisson "
                                     "starts; our choice)", lo=0.0, hi=1000.0)
    outage_mean_s: float = param(10.0, "s", "mean outage length (exponential; our choice)",
                                 lo=0.1, hi=1e4)
    latency_min_s: float = param(0.3, "s", "smallest delay from measurement to arrival "
                                 "(acoustic travel plus processing; 0.3-2 s is our "
                                 "assumption)",
                                 lo=0.0, hi=60.0)
    latency_max_s: float = param(2.0, "s", "largest delay (uniform between min and max; "
                                 "arrivals kept in measurement order)", lo=0.0, hi=60.0)
    reported_gnss_std_m: float = param(0.0, "m", "GNSS term of the reported std (Cerulean's "
                                       "error sum includes it [CS-ACC]); 0 = the acoustic "
                                       "part only, as the per-fix std of the Water Linked API",
                                       lo=0.0, hi=100.0)


@dataclass
class GpsParams:
    """GPS receiver on the vehicle: fixes only while the antenna is out of the water (see
    gridnav.sim.fix_sensors). Horizontal only (PositionFixes z NaN), source 'gps', in ENU about
    the scenario datum (datum_lat_deg, datum_lon_deg). Off by default.
    """

    enabled: bool = param(False, "", "produce GPS fixes at the surface (source 'gps')",
                          kind=BOOL)
    rate_hz: float = param(1.0, "Hz", "fix rate (1 Hz: a typical small GPS receiver)",
                           lo=0.01, hi=20.0)
    noise_std_m: float = param(1.5, "m", "white noise std per horizontal axis (a small "
                               "uncorrected receiver; our choice)", lo=0.0, hi=100.0)
    max_depth_m: float = param(0.3, "m", "fixes only while the depth is below this (antenna "
                               "above the water)", lo=0.0, hi=10.0)
    latency_s: float = param(0.1, "s", "delay from measurement to arrival (our assumption)",
                             lo=0.0, hi=10.0)
    error_std_m: float = param(0.0, "m", "stationary std per horizontal axis of a "
                               "time-correlated error (first-order Gauss-Markov: multipath, "
                               "atmosphere, satellite geometry) added to the white noise; "
                               "0.5 m for a small receiver near a harbour wall [H17]; 0 = off",
                               lo=0.0, hi=100.0)
    error_tau_s: float = param(60.0, "s", "correlation time of the correlated error (60 s "
                               "[H17])", lo=1.0, hi=1e6)
    dropout_prob: float = param(0.0, "", "probability per epoch of no fix at the surface "
                                "(spray, wave wash over the antenna); 0 = off", lo=0.0, hi=0.9)
    outage_rate_per_h: float = param(0.0, "1/h", "rate of multi-second outages at the surface "
                                     "(Poisson starts); 0 = off", lo=0.0, hi=1000.0)
    outage_mean_s: float = param(10.0, "s", "mean outage length (exponential)", lo=0.1,
                                 hi=1e4)


@dataclass
class DepthSensorParams:
    """Pressure depth sensor (Blue Robotics Bar30 class), see gridnav.sim.fix_sensors. Off by
    default."""

    enabled: bool = param(False, "", "produce depth samples", kind=BOOL)
    rate_hz: float = param(10.0, "Hz", "sample rate (our choice)", lo=0.1, hi=100.0)
    noise_std_m: float = param(0.01, "m", "white noise std (about 1 cm; the Bar30 resolves "
                               "2 mm [BR-Bar30], the rest is pressure fluctuation)", lo=0.0,
                               hi=10.0)
    offset_m: float = param(0.0, "m", "constant error (surface zeroing, water density); not "
                            "in the reported variance", lo=-10.0, hi=10.0)


SECTIONS = {
    "initial": InitialState,
    "path": PathConfig,
    "vehicle": VehicleParams,
    "controller": ControllerParams,
    "disturbance": DisturbanceParams,
    "dvl": DvlParams,
    "imu": ImuParams,
    "dive": DiveParams,
    "usbl": UsblParams,
    "gps": GpsParams,
    "depth_sensor": DepthSensorParams,
}
