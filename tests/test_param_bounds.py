"""Every estimator parameter is checked up front with its name and range, and every size-like one
has an upper bound (issue 15, items 8 and 10): no parameter error surfaces later as a log error."""
import subprocess
import sys
from dataclasses import fields

import numpy as np
import pytest

from gridnav.data import DvlSamples, ImuSamples, PositionFixes, SensorLog
from gridnav.experiment import evaluate
from gridnav.pipeline import EstimatorConfig

BASE = dict(nx=16, ny=16)


@pytest.mark.parametrize("values, message", [
    (dict(fix_delay_window_s=1e9), r"fix_delay_window_s must be in \[0, 60\]"),
    (dict(modules=5, decode_range_m=1e12), "decode_range_m must be at most 1000 coarsest grid spacings"),
    (dict(modules=5, decode_range_m=8000.0), r"decode_range_m must be at most 1000 coarsest grid spacings \(4000 m"),
    (dict(initial_position_std=1e300), r"initial_position_std must be in \[0, 2e\+07\]"),
    (dict(alpha=1e-300), r"alpha must be in \[1e-06, 1000\]"),
    (dict(modules=[1.0, 1e300]), r"module 1: alpha must be in \[1e-06, 1000\]"),
    (dict(nx=1000, ny=1000), "nx \\* ny must be at most 262144 cells"),
    (dict(nx=80, ny=80, method="dense"), "nx \\* ny must be at most 4096 cells with method 'dense'"),
    (dict(max_latency_s=1e9), r"max_latency_s must be in \(0, 60\]"),
    (dict(max_gap_s=1e6), r"max_gap_s must be in \(0, 3600\]"),
    (dict(fix_recovery_count=10 ** 9), r"fix_recovery_count must be in \[0, 1000\]"),
    (dict(settle_steps=10 ** 8, max_settle_steps=10 ** 8), r"settle_steps must be in \[0, 1000000\]"),
    (dict(record_cells=list(range(256)) * 2), "record_cells: at most 256 cells"),
    (dict(initial_position=(1e300, 0.0)), r"initial_position must be 2 numbers in \[-2e\+07, 2e\+07\]"),
    (dict(initial_z=1e308), r"initial_z must be in \[-12000, 12000\]"),
    (dict(default_dvl_std=1e200), r"default_dvl_std must be in \(0, 100\]"),
    (dict(heading_offset=1e300), r"heading_offset must be in \[-2 pi, 2 pi\]"),
    # before: accepted, and the EKF ignored every fix and velocity (ended at 0 m of a 50 m run)
    (dict(process_noise_covariance=[1e300] * 6), r"process_noise_covariance\[0, 0\] = \S+e\+300 must be <= 1e\+06"),
    (dict(initial_estimate_covariance=[1e16] * 6), r"initial_estimate_covariance\[0, 0\] = \S+ must be <= 1e\+15"),
])
def test_out_of_range_parameters_are_refused_with_name_and_range(values, message):
    with pytest.raises(ValueError, match=message):
        EstimatorConfig(**{**BASE, **values})


def _short_log(seconds=3.0):
    t = np.arange(0.0, seconds, 0.1)
    n = len(t)
    ti = np.arange(0.0, seconds + 0.5, 0.05)
    m = len(ti)
    cov = np.zeros((2, 3, 3))
    cov[:, 0, 0] = cov[:, 1, 1] = 0.01
    cov[:, 2, 2] = np.nan
    return SensorLog(dvl=DvlSamples(t=t, v_body=np.tile([0.3, 0.0, 0.0], (n, 1)), valid=np.ones(n, bool),
                                    cov=np.tile(np.eye(3) * 4e-4, (n, 1, 1))),
                     imu=ImuSamples(t=ti, yaw=np.zeros(m), yaw_rate=np.zeros(m), yaw_var=np.full(m, 1e-4),
                                    yaw_rate_var=np.full(m, 1e-4), roll=np.full(m, np.nan), pitch=np.full(m, np.nan)),
                     fixes=PositionFixes(t=[0.5, 2.0], xyz=[[0.15, 0.0, np.nan], [0.6, 0.0, np.nan]], cov=cov),
                     name="short")


_EXTREMES = {"float": (1e300, 1e-300, -1e300), "int": (10 ** 9, -1)}
_SKIP = {"seed"}  # any non-negative integer seeds the generator: no size, no range beyond >= 0


def _numeric_fields():
    from gridnav.config_types import FIELD_TYPES
    for f in fields(EstimatorConfig):
        kind = FIELD_TYPES[f.name][0]
        if kind in _EXTREMES and f.name not in _SKIP:
            for value in _EXTREMES[kind]:
                yield f.name, value


@pytest.mark.parametrize("name, value", list(_numeric_fields()))
def test_an_extreme_value_is_refused_up_front_or_runs(name, value):
    """1e300, 1e-300, -1e300 (10^9, -1 for integers) for every numeric parameter: refused by
    EstimatorConfig naming the parameter, or by building the estimator (a network that forms no
    bump, which the CLI says up front: test_the_cli_refuses_parameters_up_front), or a run of a
    short log with fixes that completes with finite estimates; never an error from the run (a
    parameter blamed on the log)."""
    try:
        config = EstimatorConfig(**{**BASE, name: value})
    except ValueError as err:
        assert name in str(err) or (name == "T" and "T must" in str(err))
        return
    from gridnav.pipeline import StreamingEstimator
    try:
        StreamingEstimator(config)
    except RuntimeError as err:  # the network forms no bump: said when it is built, before any log
        assert "network" in str(err) or "activity" in str(err), name
        return
    try:
        run = evaluate(_short_log(), config)
    except ValueError as err:  # a parameter that does not fit this log, named (max_speed_mps below every speed)
        assert name in str(err), (name, str(err))
        return
    for xy in (run.result.grid_xy, run.result.dr_xy, run.result.fusion_xy):
        assert np.all(np.isfinite(xy)), name


@pytest.mark.parametrize("param, message", [
    ("fix_delay_window_s=1e9", "fix_delay_window_s must be in [0, 60]"),
    ("T=1e-300", "--param: the estimator cannot be built with these parameters"),
])
def test_the_cli_refuses_parameters_up_front(tmp_path, param, message):
    """Exit 2 naming the parameter before any log is read (a replay would blame each log)."""
    log = tmp_path / "missing.bag"
    proc = subprocess.run([sys.executable, "-m", "gridnav.cli", "replay", str(log), "-o", str(tmp_path / "o"),
                           "--param", param, "--quiet"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert message in proc.stderr
    assert "missing.bag" not in proc.stderr
