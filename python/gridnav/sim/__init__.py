"""Simulator of a BlueROV2 Heavy with a Water Linked A50 class DVL and an AHRS, in pure Python.

Public API::

    Scenario                                  dataclass, nested sections (params.py)
    builtin_scenarios() -> list[str]          names of gridnav/scenarios/*.toml
    load_scenario(name_or_path, overrides=None) -> Scenario
    simulate(scenario, seed=None, progress=None) -> gridnav.data.SensorLog
    describe_parameters() -> str              Markdown table of all parameters
    apply_overrides(scenario, overrides) -> Scenario   dotted-key overrides on a copy
    true_heading_offset(log, t) -> ndarray    the heading offset an estimator should find

Model summary (details and sources in the module docstrings):

* vehicle.py: planar 3-DOF Fossen model M nu_r' + C(nu_r) nu_r + D(nu_r) nu_r = tau,
  BlueROV2 Heavy figures of von Benzon et al. (2022), RK4 at a fixed step;
* water.py: uniform current plus a linear (Airy) regular wave whose orbital velocity
  carries the vehicle, plus a wave yaw moment;
* control.py: line-of-sight guidance on a circle or waypoints, PI surge/sway velocity
  and PID heading control with thrust saturation;
* sensors.py: DVL (noise, scale factor, mounting yaw error, lever arm, bursts of
  invalid pings, repeated telemetry, reported covariance) and AHRS heading (noise, offset of
  any size, drifting bias, Gauss-Markov wander) plus gyro;
* depth_profile.py: kinematic depth (constant, or surface - dive - hold - ascend - surface,
  plus short excursions), truth z and the DVL's vertical velocity;
* fix_sensors.py: USBL fixes (range/bearing noise, wandering topside GPS, jumps, dropouts,
  outages, latency, reported std), GPS at the surface (white and Gauss-Markov error,
  dropouts, outages) and a pressure depth sensor (all off by default; SensorLog.fixes,
  SensorLog.depth).

Frames: world ENU, body FLU (REP-103).
"""
from .params import (ControllerParams, DepthSensorParams, DisturbanceParams, DiveParams,
                     DvlParams, GpsParams, ImuParams, InitialState, PathConfig, UsblParams,
                     VehicleParams)
from .scenario import (Scenario, apply_overrides, builtin_scenarios, describe_parameters,
                       load_scenario)
from .simulate import simulate, true_heading_offset

__all__ = [
    "Scenario", "InitialState", "PathConfig", "VehicleParams", "ControllerParams",
    "DisturbanceParams", "DvlParams", "ImuParams", "DiveParams", "UsblParams", "GpsParams",
    "DepthSensorParams", "builtin_scenarios", "load_scenario",
    "apply_overrides", "simulate", "describe_parameters", "true_heading_offset",
]
