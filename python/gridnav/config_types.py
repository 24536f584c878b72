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


#: What every EstimatorConfig field means and its unit ("" for none): the one description that
#: ``gridnav params`` prints next to the default (EstimatorConfig) and the accepted values
#: (FIELD_TYPES, whose ranges are the C++ core's).  tests/test_user_cli.py checks that every field
#: has one and that the node's YAML template carries the same names and defaults.
FIELD_DOCS = {
    "nx": ("cells along x of each grid-cell sheet (twisted torus)", "cells"),
    "ny": ("cells along y of each sheet", "cells"),
    "I": ("recurrent weight intensity: w(d) = I exp(-d^2 / sigma^2) - T", ""),
    "T": ("recurrent weight shift (the inhibition) in w(d)", ""),
    "sigma": ("recurrent weight width in w(d) (the sheet is 1 x sqrt(3)/2)", "sheet units"),
    "tau": ("Guanella's stabilisation constant (changes the activity scale only)", ""),
    "metric": ("distance on the twisted torus", ""),
    "method": ("recurrent product: fft or dense (same result; dense is O(N^2))", ""),
    "seed": ("seed of the initial activity noise and of the neural noise", ""),
    "alpha": ("velocity gain: sheet units per metre travelled", "1/m"),
    "beta": ("rotation of the velocity input on the sheet", "rad"),
    "gamma": ("metres per sheet unit when decoding the position (None: 1/alpha)", "m"),
    "settle_steps": ("zero-velocity network steps at start-up to form the single bump (at least)", "steps"),
    "settle_tolerance": ("settling goes on until the bump creeps less than this per step "
                         "(0: exactly settle_steps)", "sheet units/step"),
    "max_settle_steps": ("give up if the bump has not settled after this many steps", "steps"),
    "max_shift": ("largest sheet shift per network step; a longer input is split into sub-steps",
                  "sheet units"),
    "ekf": ("run the EKF baseline (robot_localization's planar omnidirectional model)", ""),
    "process_noise_covariance": ("EKF process noise, diagonal or 6x6 (x, y, yaw, vx, vy, vyaw); "
                                 "None: robot_localization's template", "state units^2/s"),
    "initial_estimate_covariance": ("EKF initial covariance, diagonal or 6x6; None: 1e-9 on the diagonal",
                                    "state units^2"),
    "default_dvl_std": ("DVL velocity std where a sample has no usable covariance", "m/s"),
    "default_yaw_std": ("IMU yaw std where the IMU reports no variance (1 deg)", "rad"),
    "default_yaw_rate_std": ("IMU yaw-rate std where none is reported (0.5 deg/s)", "rad/s"),
    "use_yaw_rate": ("feed the gyro z rate to the EKF", ""),
    "heading_bias_std": ("constant heading error (AHRS bias, DVL mounting yaw) in the grid and "
                         "dead-reckoning uncertainty (2 deg)", "rad"),
    "dvl_scale_std": ("relative DVL scale-factor error in that uncertainty; the fusion's prior", ""),
    "max_speed_mps": ("a DVL sample faster than this is implausible and treated as invalid", "m/s"),
    "max_gap_s": ("the last valid DVL velocity is held for at most this long; beyond it: a gap", "s"),
    "gap_speed_std": ("speed uncertainty over a gap: covariances grow by (this * duration)^2", "m/s"),
    "max_imu_gap_s": ("no heading is interpolated across a longer IMU gap", "s"),
    "max_latency_s": ("a DVL sample still waiting for heading when one this much newer arrives is dropped",
                      "s"),
    "initial_position": ("start of every estimate, x, y (ENU)", "m"),
    "initial_position_std": ("how well the start is known, per axis (0: exactly)", "m"),
    "initial_z": ("z before the first depth sample (up)", "m"),
    "attitude": ("auto: rotate the DVL velocity with roll and pitch where the IMU gives them; "
                 "yaw: by yaw alone (the paper)", ""),
    "heading_offset": ("known offset added to every IMU yaw (declination, mounting)", "rad"),
    "fix_rejection_threshold": ("Mahalanobis gate of the position fixes (robot_localization's "
                                "pose0_rejection_threshold); 3.717 = chi-square, 2 dof, 99.9 %", "std devs"),
    "fix_recovery_count": ("successive, mutually agreeing rejected fixes that re-localize a drifted "
                           "estimate (0: never)", "fixes"),
    "grid_process_noise": ("the grid estimate's covariance growth between fixes once a fix anchored it",
                           "m^2/s"),
    "fix_delay_window_s": ("history kept so that a late fix is applied at its measurement time", "s"),
    "default_depth_std": ("depth std where the message has none", "m"),
    "depth_rejection_threshold": ("depth innovation gate; a sample outside is not used and counted", "std devs"),
    "depth_recovery_count": ("successive gated depth samples that agree with each other and reset z to the "
                             "sensor (0: never)", "samples"),
    "fusion": ("run the grid-Kalman fusion (heading offset and DVL scale from the fixes)", ""),
    "heading_offset_std": ("fusion: prior std of the heading offset with align false (30 deg)", "rad"),
    "heading_offset_random_walk": ("fusion: heading offset drift, the floor of its adaptation (0.1 deg per "
                                   "sqrt(s))", "rad/sqrt(s)"),
    "heading_offset_random_walk_max": ("fusion: the most the heading offset's random walk is raised to by "
                                       "covariance matching on the innovations (a wandering compass; equal to "
                                       "heading_offset_random_walk: not adapted) (3 deg)", "rad/sqrt(s)"),
    "align": ("fusion: start without a heading prior; fixes correct the position only until the dead-reckoned "
              "track fitted to them gives the heading offset within align_heading_std", ""),
    "align_heading_std": ("fusion: heading std the alignment must reach before it is used (5 deg)", "rad"),
    "align_scale": ("fusion: the alignment also fits the DVL scale", ""),
    "dvl_scale_random_walk": ("fusion: DVL scale drift; its prior std is dvl_scale_std", "1/sqrt(s)"),
    "record_cells": ("flat cell indices (iy * nx + ix; module m: m nx ny + j) whose activity every "
                     "output carries", ""),
    "modules": ("1: the paper's single module; M > 1: M modules of spacings (1/alpha) module_ratio^m; "
                "or a list of spacings", "- or m"),
    "module_ratio": ("spacing ratio of successive modules (Stensola et al. 2012: about 1.42)", ""),
    "module_orientation_step": ("orientation step between successive modules (7 deg)", "rad"),
    "phase_tolerance": ("largest phase residual a decoded position may leave", "sheet units"),
    "decode_range_m": ("side of the square the global phase decoder searches when the track is lost", "m"),
    "module_feedback": ("re-anchor every module to the decoded position when they disagree", ""),
    "noise_std": ("neural noise per step, as a fraction of the mean activity (0: none)", ""),
}


def suggest_names(word: str, names, docs=None, n: int = 5):
    """Names a mistyped ``word`` may have meant, best first: difflib's close matches, and names that
    share a word of 3+ letters with it, in the name ("fix_gate" -> fix_...) or in its ``docs`` text
    ({name: text}; "gate" -> fix_rejection_threshold); the more shared words, the earlier."""
    import difflib
    import re
    names = list(names)
    close = difflib.get_close_matches(word, names, n=n, cutoff=0.6)
    tokens = {t for t in re.split(r"[^a-z0-9]+", str(word).lower()) if len(t) >= 3}
    scores = {}
    for name in names:
        parts = set(re.split(r"[^a-z0-9]+", name.lower()))
        text = str((docs or {}).get(name, "")).lower()
        shared = sum(1 for t in tokens if t in parts or re.search(rf"\b{re.escape(t)}\b", text))
        score = shared + (len(tokens) + 1 if name in close else 0)
        if score:
            scores[name] = score
    def ratio(name):
        return difflib.SequenceMatcher(None, word, name).ratio()
    return sorted(scores, key=lambda k: (-scores[k], -ratio(k), names.index(k)))[:n]


def unknown_names_message(unknown, names, what: str, docs=None) -> str:
    """'unknown WHAT 'x' (did you mean a, b?)' for each unknown name; the full list only where
    nothing is close."""
    parts, lost = [], False
    for word in unknown:
        close = suggest_names(word, names, docs)
        parts.append(f"{word!r} (did you mean {', '.join(close)}?)" if close else repr(word))
        lost = lost or not close
    text = f"unknown {what} {'; '.join(parts)}"
    if lost:
        text += f"; accepted: {', '.join(sorted(names))}"
    return text
