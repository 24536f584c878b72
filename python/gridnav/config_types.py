"""The accepted type of every :class:`gridnav.pipeline.EstimatorConfig` field, checked before the
ranges (which are the C++ core's, ``EstimatorParams::validate``).

Strict on purpose, so that a value from a command line or a YAML file is never taken for
something else: an int field takes an integer (not 1.5, 30.0, "30" or True), a bool field
True or False (not 1, "true" or "maybe"), a float field a number (not "0.2" or True).
NumPy scalars count as the Python types they stand for.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["FIELD_TYPES", "check_field_type"]


#: The accepted type of every EstimatorConfig field, as (kind, what is accepted); the ranges are
#: the C++ core's (EstimatorParams::validate).
FIELD_TYPES = {
    "nx": ("int", "an even integer >= 4 (cells; nx * ny <= 262144)"),
    "ny": ("int", "an integer >= 4 (cells; nx * ny <= 262144)"),
    "I": ("float", "a number > 0"), "T": ("float", "a number in [0, I)"),
    "sigma": ("float", "a number in (0, 2] (sheet units)"), "tau": ("float", "a number in [0, 1]"),
    "metric": ("choice", ("exact", "guanella7")), "method": ("choice", ("fft", "dense")),
    "seed": ("int", "an integer >= 0"),
    "alpha": ("float", "a number in [1e-6, 1000] (sheet units per metre)"), "beta": ("float", "a finite number (rad)"),
    "gamma": ("float?", "a number > 0 (m per sheet unit) or None (= 1/alpha)"),
    "settle_steps": ("int", "an integer in [0, 1000000] (network steps)"),
    "max_shift": ("float", "a number in (0, 0.25] (sheet units)"),
    "ekf": ("bool", "true or false"), "use_yaw_rate": ("bool", "true or false"),
    "process_noise_covariance": ("cov", "None, 6 diagonal entries or a 6x6 matrix (per second)"),
    "initial_estimate_covariance": ("cov", "None, 6 diagonal entries or a 6x6 matrix"),
    "default_dvl_std": ("float", "a number in (0, 100] (m/s)"),
    "default_yaw_std": ("float", "a number in (0, pi] (rad)"),
    "default_yaw_rate_std": ("float", "a number in (0, 100] (rad/s)"),
    "heading_bias_std": ("float", "a number in [0, pi] (rad)"), "dvl_scale_std": ("float", "a number in [0, 1]"),
    "max_speed_mps": ("float", "a number in (0, 100] (m/s)"), "max_gap_s": ("float", "a number in (0, 3600] (s)"),
    "max_imu_gap_s": ("float", "a number in (0, 60] (s)"),
    "max_latency_s": ("float", "a number in [max_imu_gap_s, 60] (s)"),
    "initial_position": ("xy", "2 finite numbers x, y (m, ENU; each in [-2e7, 2e7])"),
    "settle_tolerance": ("float", "0 or a number in [1e-15, 1] (sheet units per step; 0 = exactly settle_steps)"),
    "max_settle_steps": ("int", "an integer in [settle_steps, 1000000]"),
    "gap_speed_std": ("float", "a number in (0, 100] (m/s)"),
    "initial_position_std": ("float", "a number in [0, 2e7] (m)"),
    "initial_z": ("float", "a number in [-12000, 12000] (m, up)"),
    "attitude": ("choice", ("auto", "yaw")), "heading_offset": ("float", "a number in [-2 pi, 2 pi] (rad)"),
    "fix_rejection_threshold": ("float", "a number in (0, 1e12] (standard deviations)"),
    "fix_recovery_count": ("int", "an integer in [0, 1000] (0 = never)"),
    "grid_process_noise": ("float", "a number in [0, 1e6] (m^2/s)"),
    "fix_delay_window_s": ("float", "a number in [0, 60] (s)"),
    "default_depth_std": ("float", "a number in (0, 1000] (m)"),
    "depth_rejection_threshold": ("float", "a number in (0, 1e12] (standard deviations)"),
    "depth_recovery_count": ("int", "an integer in [0, 1000] (0 = never)"),
    "fusion": ("bool", "true or false"),
    "heading_offset_std": ("float", "a number in (0, pi] (rad)"),
    "heading_offset_random_walk": ("float", "a number in [0, 1] (rad/sqrt(s))"),
    "heading_offset_random_walk_max": ("float", "a number in [heading_offset_random_walk, 1] (rad/sqrt(s))"),
    "align": ("bool", "true or false"),
    "align_heading_std": ("float", "a number in (0, pi] (rad)"),
    "align_scale": ("bool", "true or false"),
    "dvl_scale_random_walk": ("float", "a number in [0, 1] (1/sqrt(s))"),
    "record_cells": ("cells", "a list of cell indices (integers in [0, nx * ny * modules))"),
    "modules": ("modules", "an integer in [1, 12] (how many modules; 5 already decode beyond 5 km) or a "
                           "non-empty list of grid spacings in metres, each finite and > 0"),
    "module_ratio": ("float", "a number > 1 (spacing ratio of successive modules)"),
    "module_orientation_step": ("float", "a finite number (rad)"),
    "phase_tolerance": ("float", "a number in (0, 0.5) (sheet units)"),
    "decode_range_m": ("float", "a number > 0 (m; with several modules at most 1000 coarsest spacings)"),
    "module_feedback": ("bool", "true or false"),
    "noise_std": ("float", "a number in [0, 1] (of the mean activity, per step)"),
}


def _is_int(value) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def _is_number(value) -> bool:
    return (_is_int(value) or isinstance(value, (float, np.floating))) and not isinstance(value, (bool, np.bool_))


def check_field_type(name: str, value) -> None:
    """ValueError naming the field, the value and what is accepted, for a value of the wrong type."""
    kind, accepted = FIELD_TYPES[name]

    def bad():
        shown = ", ".join(repr(a) for a in accepted) if kind == "choice" else accepted
        return ValueError(f"{name} must be {'one of ' if kind == 'choice' else ''}{shown}, got {value!r} "
                          f"({type(value).__name__})")

    if kind == "int" and not _is_int(value):
        raise bad()
    if kind == "float" and not _is_number(value):
        raise bad()
    if kind == "float?" and value is not None and not _is_number(value):
        raise bad()
    if kind == "bool" and not isinstance(value, (bool, np.bool_)):
        raise bad()
    if kind == "choice" and not (isinstance(value, str) and value in accepted):
        raise bad()
    if kind in ("cov", "xy") and value is not None:
        if isinstance(value, (str, bytes)) or not hasattr(value, "__len__"):
            raise bad()
        flat = np.asarray(value, dtype=object).reshape(-1)
        if not all(_is_number(v) for v in flat):
            raise bad()
        shape = np.shape(value)
        if kind == "xy" and shape != (2,):
            raise bad()
        if kind == "cov" and shape not in ((6,), (6, 6)):
            raise bad()
    if kind == "xy" and value is None:
        raise bad()
    if kind == "modules":
        if _is_int(value):
            if not 1 <= value <= 12:
                raise bad()
        elif isinstance(value, (str, bytes)) or not hasattr(value, "__iter__") or not list(value) \
                or not all(_is_number(v) and math.isfinite(v) and v > 0 for v in value):
            raise bad()
    if kind == "cells" and (isinstance(value, (str, bytes)) or not hasattr(value, "__iter__")
                            or not all(_is_int(v) for v in value)):
        raise bad()
