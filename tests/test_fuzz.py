"""Property-based fuzzing (hypothesis) of the log readers and the streaming estimator's API.

Properties:

- Readers (random bytes, truncated, bit-flipped and spliced bags; random and mutated CSV
  pairs): the only exception is LogReadError (a ValueError); what they return has finite,
  strictly increasing stamps; the salvage scan never raises at all.  A log that is read is
  also replayed: no NaN/Inf in any output position or covariance.
- ROS 2 bags (sqlite3 and MCAP storage) with fixes and depth, their storage file damaged:
  likewise LogReadError or a clean log, whose fixes and depth are finite.
- ``StreamingEstimator.add_imu`` / ``add_dvl`` (and ``add_fix`` / ``add_depth``) with random
  values (NaN, +-inf, huge, tiny, negative, out-of-order stamps, wrong shapes): nothing but
  ValueError, which leaves the state exactly as it was; no NaN/Inf in any output position,
  covariance or z, ever; the fix and depth counters add up to the calls made.
- NavSatFix and depth conversion (``convert_fix_fields`` one message at a time, as the node
  converts, and in a batch; ``convert_depth_fields``) of random values: never an exception;
  every kept fix is finite, every skipped one has a reason, the datum is always a valid one;
  every kept depth is finite and within the physical bounds.

The default run is short and deterministic (a fixed set of examples, about ten seconds
together).  A longer, random run: ``GRIDNAV_FUZZ_EXAMPLES=5000 pytest tests/test_fuzz.py``
(the number of examples per test); hypothesis prints a reproduction blob for any failure.
"""
from __future__ import annotations

import math
import os

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from gridnav import DvlSample, ImuSample  # noqa: E402
from gridnav.io import LogReadError, load_log, write_bag  # noqa: E402
from gridnav.io.bag import (DEPTH_MAX_ABOVE_SURFACE_M, DEPTH_MAX_M, check_datum, convert_depth_fields,  # noqa: E402
                            convert_fix_fields)
from gridnav.io.bag_salvage import scan_bag  # noqa: E402
from gridnav.io.bag_writer import write_rosbag2  # noqa: E402
from gridnav.io.frames import FrameConfig  # noqa: E402
from gridnav.pipeline import EstimatorConfig, StreamingEstimator, run_log  # noqa: E402
from gridnav.sim import load_scenario, simulate  # noqa: E402

EXAMPLES = int(os.environ.get("GRIDNAV_FUZZ_EXAMPLES", "0") or 0)
SMALL = EstimatorConfig(nx=16, ny=16, settle_steps=20)


def fuzz(default_examples: int):
    """Short and derandomized by default; GRIDNAV_FUZZ_EXAMPLES=N: N random examples."""
    return settings(max_examples=EXAMPLES or default_examples, deadline=None, database=None,
                    derandomize=not EXAMPLES, print_blob=True,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                           HealthCheck.filter_too_much])


HOSTILE = st.sampled_from([math.nan, math.inf, -math.inf, 1e300, -1e300, 1e-300, 5e-324, -0.0,
                           1.7e308, -1.0, 1e15, 2.0 ** 53])
ANY_FLOAT = st.one_of(st.floats(allow_nan=True, allow_infinity=True), HOSTILE)


def _finite_outputs(outputs) -> None:
    for o in outputs:
        for name in ("grid_xy", "dr_xy", "grid_cov"):
            value = np.asarray(getattr(o, name))
            assert np.all(np.isfinite(value)), f"{name} = {value} at t = {o.t}"
        if o.ekf_state is not None:
            assert np.all(np.isfinite(o.ekf_state[:2])), f"ekf position {o.ekf_state} at t = {o.t}"
            assert np.all(np.isfinite(o.ekf_cov)), f"ekf_cov at t = {o.t}"


def _finite_result(result) -> None:
    for name in ("grid_xy", "dr_xy", "grid_cov"):
        assert np.all(np.isfinite(getattr(result, name))), name
    if result.ekf_state is not None:
        assert np.all(np.isfinite(result.ekf_state[:, :2])) and np.all(np.isfinite(result.ekf_cov))


def _replay_if_read(path, **options) -> None:
    """Read a log: LogReadError or a clean SensorLog, whose replay has finite outputs."""
    try:
        log = load_log(path, **options)
    except LogReadError:
        hypothesis.event("refused: LogReadError")
        return
    hypothesis.event("read")
    for series in (log.dvl, log.imu):
        assert np.all(np.isfinite(series.t)) and np.all(np.diff(series.t) > 0)
    assert np.all(np.isfinite(log.imu.yaw))
    try:
        result = run_log(log, SMALL, n_snapshots=0)
    except ValueError:  # e.g. no DVL sample could be processed
        hypothesis.event("replay: ValueError")
        return
    hypothesis.event("replayed")
    _finite_result(result)


# --- bags ------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def seed_bag(tmp_path_factory):
    log = simulate(load_scenario("circle", {"duration_s": 3}), seed=1)
    path = write_bag(log, tmp_path_factory.mktemp("fuzz") / "seed.bag")
    return path, path.read_bytes()


@st.composite
def mutated_bytes(draw, original: bytes):
    data = bytearray(original)
    kind = draw(st.sampled_from(["truncate", "flip", "random", "splice", "header"]))
    if kind == "truncate":
        data = data[:draw(st.integers(0, len(data)))]
    elif kind == "flip":
        for _ in range(draw(st.integers(1, 40))):
            i = draw(st.integers(0, len(data) - 1))
            data[i] = draw(st.integers(0, 255))
    elif kind == "random":
        data = bytearray(draw(st.binary(max_size=3000)))
        if draw(st.booleans()):
            data = bytearray(b"#ROSBAG V2.0\n") + data
    elif kind == "splice":
        i, j = sorted(draw(st.tuples(st.integers(0, len(data)), st.integers(0, len(data)))))
        data = data[:i] + draw(st.binary(max_size=64)) + data[j:]
    else:  # damage the first records, where the header and connections are
        for _ in range(draw(st.integers(1, 8))):
            i = draw(st.integers(0, min(len(data) - 1, 6000)))
            data[i] = draw(st.integers(0, 255))
    return bytes(data)


@fuzz(40)
@given(data=st.data())
def test_salvage_scan_never_raises(seed_bag, data):
    path, original = seed_bag
    target = path.with_name("scan.bag")
    target.write_bytes(data.draw(mutated_bytes(original)))
    report = scan_bag(target)
    assert set(report) >= {"messages", "bytes_scanned", "file_size", "complete", "problem"}
    assert 0 <= report["bytes_scanned"] <= report["file_size"]


@fuzz(40)
@given(data=st.data())
def test_damaged_bags_give_a_log_read_error_or_a_clean_log(seed_bag, data):
    path, original = seed_bag
    target = path.with_name("damaged.bag")
    target.write_bytes(data.draw(mutated_bytes(original)))
    _replay_if_read(target)


# --- ROS 2 bags with fixes and depth ----------------------------------------------------------

ROS2_TOPICS = {"fix_topics": ["/usbl/pose", "/gps/fix"], "depth_topic": "/pressure"}


def _rosbag2_storages():
    from rosbags.rosbag2 import enums
    mcap = hasattr(getattr(enums, "StoragePlugin", None), "MCAP")
    return ["sqlite3"] + (["mcap"] if mcap else [])


@pytest.fixture(scope="module")
def seed_rosbag2(tmp_path_factory):
    """{storage: (folder, storage file, its bytes)} of a short survey with USBL, GPS and pressure."""
    log = simulate(load_scenario("survey_usbl", {"duration_s": 4.0}), seed=2)
    out = {}
    for storage in _rosbag2_storages():
        folder = write_rosbag2(log, tmp_path_factory.mktemp("fuzz2") / f"seed_{storage}", storage=storage)
        (data,) = [p for p in folder.iterdir() if p.suffix in (".db3", ".mcap")]
        out[storage] = (folder, data, data.read_bytes())
    return out


@fuzz(30)
@given(data=st.data())
def test_damaged_ros2_bags_give_a_log_read_error_or_a_clean_log(seed_rosbag2, tmp_path_factory, data):
    storage = data.draw(st.sampled_from(sorted(seed_rosbag2)), label="storage")
    folder, file, original = seed_rosbag2[storage]
    target = tmp_path_factory.mktemp("ros2", numbered=True) / folder.name
    target.mkdir()
    (target / "metadata.yaml").write_bytes((folder / "metadata.yaml").read_bytes())
    (target / file.name).write_bytes(data.draw(mutated_bytes(original)))
    try:
        log = load_log(target, **ROS2_TOPICS)
    except LogReadError:
        hypothesis.event("refused: LogReadError")
        return
    hypothesis.event("read")
    if log.fixes is not None:
        assert np.all(np.isfinite(log.fixes.t)) and np.all(np.isfinite(log.fixes.xyz[:, :2]))
    if log.depth is not None:
        assert np.all(np.isfinite(log.depth.depth)) and np.all(np.isfinite(log.depth.t))
    try:
        result = run_log(log, SMALL, n_snapshots=0)
    except ValueError:
        hypothesis.event("replay: ValueError")
        return
    _finite_result(result)
    assert np.all(np.isfinite(result.z))


# --- NavSatFix and depth conversion -------------------------------------------------------------

COORD = st.one_of(st.floats(-200.0, 200.0), st.floats(-90.0, 90.0), ANY_FLOAT)


@st.composite
def navsat_fields(draw):
    lla = [draw(st.one_of(st.floats(47.0, 47.001), COORD)), draw(st.one_of(st.floats(-122.3, -122.299), COORD)),
           draw(st.one_of(st.floats(-10.0, 10.0), st.just(math.nan), ANY_FLOAT))]
    cov = None
    if draw(st.booleans()):
        cov = np.array([draw(st.one_of(st.floats(0.0, 10.0), ANY_FLOAT)) for _ in range(9)]).reshape(3, 3)
    return {"position": None, "latlonalt": np.array(lla, float), "cov": cov, "cov_frame": "world",
            "status": draw(st.sampled_from([None, -1, 0, 1, 2, -2, 7])), "cov_type": draw(st.integers(0, 3))}


def _check_fix_conversion(out, k: int) -> None:
    keep, reason = out["keep"], out["reason"]
    assert keep.shape == (k,) and reason.shape == (k,)
    assert all(bool(r) != bool(kept) for r, kept in zip(reason, keep)), list(zip(reason, keep))
    assert np.all(np.isfinite(out["xyz"][keep, :2]))
    assert np.all(np.isfinite(out["cov"][keep][:, :2, :2]))
    assert np.all(out["no_fix"] <= ~keep)
    if out["datum"] is not None:
        assert check_datum(out["datum"]) == out["datum"]
        assert -180.0 <= out["datum"][1] <= 180.0


@fuzz(60)
@given(messages=st.lists(navsat_fields(), min_size=1, max_size=12))
def test_navsatfix_conversion_takes_any_message_and_the_datum_stays_valid(messages):
    frames, datum, kept = FrameConfig(), None, 0
    for i, fields in enumerate(messages):  # the node: one at a time, the datum passed back
        out = convert_fix_fields([(float(i), fields)], frames, 2.0, datum)
        _check_fix_conversion(out, 1)
        assert datum is None or out["datum"] == datum  # once set, never changed
        datum = out["datum"]
        kept += int(out["keep"][0])
    batch = convert_fix_fields([(float(i), f) for i, f in enumerate(messages)], frames, 2.0, None)
    _check_fix_conversion(batch, len(messages))
    assert int(np.count_nonzero(batch["keep"])) == kept  # the same decisions in a batch
    assert batch["datum"] == datum


DEPTH_RAW = st.one_of(
    st.builds(lambda p, v: {"pressure": p, "pressure_var": v, "depth": None, "position": None},
              st.one_of(st.floats(9e4, 2e5), ANY_FLOAT), st.one_of(st.floats(0.0, 1e4), ANY_FLOAT)),
    st.builds(lambda d: {"pressure": None, "depth": d, "position": None},
              st.one_of(st.floats(-60.0, 12000.0), ANY_FLOAT)))


@fuzz(40)
@given(raw=st.lists(DEPTH_RAW, max_size=10))
def test_depth_conversion_keeps_only_finite_plausible_depth(raw):
    out = convert_depth_fields([(float(i), f) for i, f in enumerate(raw)], FrameConfig())
    d = out["depth"][out["keep"]]
    assert np.all(np.isfinite(d)) and np.all(d <= DEPTH_MAX_M) and np.all(d >= -DEPTH_MAX_ABOVE_SURFACE_M)
    assert not np.any(out["keep"] & out["implausible"])
    v = out["var"][out["keep"]]
    assert np.all(np.isnan(v) | (np.isfinite(v) & (v > 0)))


# --- CSV logs --------------------------------------------------------------------------------

CELL = st.one_of(ANY_FLOAT.map(repr), st.integers(-10 ** 20, 10 ** 20).map(str),
                 st.sampled_from(["", "nan", "inf", "-inf", "1e400", "abc", '"', "true", " 3 ", "1e-400",
                                  "\x00", "\u00b0"]),
                 st.text(st.characters(blacklist_categories=("Cs",)), max_size=6))


@st.composite
def csv_text(draw, header, base: float = 0.0, step: float = 0.1):
    if draw(st.integers(0, 3)) == 0:  # free-form rows of random cells, ragged now and then
        rows = draw(st.lists(st.lists(CELL, min_size=len(header) - 1, max_size=len(header) + 1),
                             max_size=25))
    else:  # plausible rows: increasing times, with hostile values mixed in
        n = draw(st.integers(0, int(8 / step)))
        t = base + np.cumsum(draw(st.lists(st.floats(0.0, 2 * step), min_size=n, max_size=n)) or [0.0])[:n]
        hostile = st.one_of(ANY_FLOAT.map(repr), st.sampled_from(["nan", "inf", "-inf", "1e400", "-0"]))

        def cell():  # one cell in ten hostile
            return draw(hostile) if draw(st.integers(0, 9)) == 0 else repr(draw(st.floats(-4, 4)))
        rows = [[repr(float(ti))] + [cell() for _ in header[1:]] for ti in t]
    text = ",".join(header) + "\n" + "".join(",".join(r) + "\n" for r in rows)
    raw = text.encode("utf-8", "surrogatepass")
    for _ in range(draw(st.sampled_from([0, 0, 0, 0, 1, 2]))):  # now and then a damaged byte
        if raw:
            i = draw(st.integers(0, len(raw) - 1))
            raw = raw[:i] + draw(st.binary(min_size=1, max_size=4)) + raw[i + 1:]
    return raw


@fuzz(60)
@given(data=st.data(), base=st.sampled_from([0.0, 1745022366.0, -5.0, 1e12]))
def test_random_csv_logs_give_a_log_read_error_or_a_clean_log(tmp_path_factory, data, base):
    dvl = data.draw(csv_text(["time", "vx", "vy", "vz"], base, 0.1), label="dvl")
    ahrs = data.draw(csv_text(["time", "yaw"], base, 0.05), label="ahrs")
    folder = tmp_path_factory.mktemp("csv", numbered=True)
    (folder / "r_dvl.csv").write_bytes(dvl)
    (folder / "r_ahrs.csv").write_bytes(ahrs)
    _replay_if_read(folder / "r_dvl.csv")


# --- the streaming estimator -----------------------------------------------------------------

def _state(est: StreamingEstimator):
    ekf = est.ekf
    return (est.stats, est.pending_count, est.grid_position.tolist(),
            est.dead_reckoning_position.tolist(), est.position_covariance().tolist(),
            None if ekf is None or not ekf.initialized else (ekf.state.tolist(), ekf.covariance.tolist()))


def _same(a, b) -> bool:
    return repr(a) == repr(b)  # NaN-safe, exact


@st.composite
def operations(draw, extra=()):
    """A sequence of estimator calls: mostly plausible, hostile values mixed in; extra kinds
    ("fix", "depth") too where given."""
    extra = list(extra)
    clock = draw(st.floats(-100.0, 1e9))
    ops = []
    for _ in range(draw(st.integers(1, 60))):
        clock += draw(st.floats(0.0, 0.3))
        t = draw(st.one_of(st.just(clock), st.just(clock), st.floats(clock - 2.0, clock + 2.0), ANY_FLOAT))
        kind = draw(st.sampled_from(["imu", "imu", "dvl", "dvl", "poll", "flush"] + extra))
        if kind == "imu":
            values = [draw(st.one_of(st.floats(-4.0, 4.0), ANY_FLOAT)) for _ in range(2)]
            variances = [draw(st.one_of(st.floats(0.0, 0.1), ANY_FLOAT)) for _ in range(2)]
            ops.append(("imu", t, values[0], values[1], variances[0], variances[1], draw(st.booleans())))
        elif kind == "dvl":
            size = draw(st.sampled_from([3, 3, 3, 3, 2, 4, 0]))
            v = [draw(st.one_of(st.floats(-2.0, 2.0), ANY_FLOAT)) for _ in range(size)]
            cov_shape = draw(st.sampled_from([None, None, (3, 3), (3, 3), (2, 2), (9,)]))
            cov = None
            if cov_shape is not None:
                count = int(np.prod(cov_shape))
                cov = np.array([draw(st.one_of(st.floats(0.0, 0.01), ANY_FLOAT)) for _ in range(count)])
                cov = cov.reshape(cov_shape)
            ops.append(("dvl", t, np.array(v), draw(st.booleans()), cov, draw(st.booleans())))
        elif kind == "fix":
            size = draw(st.sampled_from([2, 2, 3, 1]))
            p = [draw(st.one_of(st.floats(-5.0, 5.0), ANY_FLOAT)) for _ in range(size)]
            n = draw(st.sampled_from([2, 2, 3, 4]))
            c = np.diag([draw(st.one_of(st.floats(0.01, 4.0), ANY_FLOAT)) for _ in range(n)])
            if draw(st.booleans()):
                c[0, 1] = draw(st.one_of(st.floats(-1.0, 1.0), ANY_FLOAT))
            ops.append(("fix", t, np.array(p), c))
        elif kind == "depth":
            ops.append(("depth", t, draw(st.one_of(st.floats(0.0, 20.0), ANY_FLOAT)),
                        draw(st.one_of(st.floats(0.0, 0.01), ANY_FLOAT))))
        else:
            ops.append((kind,))
    return ops


@fuzz(80)
@given(ops=operations(), ekf=st.booleans())
def test_streaming_estimator_takes_any_input(ops, ekf):
    est = StreamingEstimator(EstimatorConfig(nx=16, ny=16, settle_steps=20, ekf=ekf))
    for op in ops:
        before = _state(est)
        try:
            if op[0] == "imu":
                _, t, yaw, rate, var, rate_var, typed = op
                if typed:
                    est.add_imu(ImuSample(t, yaw, rate, var, rate_var))
                else:
                    est.add_imu(t, yaw, rate, var, rate_var)
            elif op[0] == "dvl":
                _, t, v, valid, cov, typed = op
                if typed:
                    est.add_dvl(DvlSample(t, v, valid, cov))
                else:
                    est.add_dvl(t, v, valid, cov)
            elif op[0] == "poll":
                _finite_outputs(est.poll())
            else:
                _finite_outputs(est.flush())
        except ValueError as err:
            hypothesis.event(f"ValueError from {op[0]}")
            assert _same(_state(est), before), f"{op[0]} raised {err!r} and changed the state"
        assert np.all(np.isfinite(est.grid_position)) and np.all(np.isfinite(est.dead_reckoning_position))
        assert np.all(np.isfinite(est.position_covariance()))
    _finite_outputs(est.poll() + est.flush())


@fuzz(60)
@given(ops=operations(extra=("fix", "fix", "depth", "depth")), ekf=st.booleans(), fusion=st.booleans())
def test_streaming_estimator_takes_any_fix_and_depth(ops, ekf, fusion):
    est = StreamingEstimator(EstimatorConfig(nx=16, ny=16, settle_steps=20, ekf=ekf, fusion=fusion))
    calls = {"fix": 0, "depth": 0}
    outputs = []
    for op in ops:
        before = _state(est)
        try:
            if op[0] == "imu":
                est.add_imu(*op[1:6])
            elif op[0] == "dvl":
                est.add_dvl(*op[1:5])
            elif op[0] == "fix":
                est.add_fix(*op[1:4])
                calls["fix"] += 1
            elif op[0] == "depth":
                est.add_depth(*op[1:4])
                calls["depth"] += 1
            elif op[0] == "poll":
                outputs += est.poll()
            else:
                outputs += est.flush()
        except ValueError as err:
            hypothesis.event(f"ValueError from {op[0]}")
            assert _same(_state(est), before), f"{op[0]} raised {err!r} and changed the state"
        assert np.all(np.isfinite(est.grid_position)) and np.all(np.isfinite(est.position_covariance()))
    outputs += est.poll() + est.flush()
    _finite_outputs(outputs)
    for o in outputs:
        assert math.isfinite(o.z) and math.isfinite(o.z_var) and o.z_var >= 0, (o.t, o.z, o.z_var)
        if o.fusion_xy is not None:
            assert np.all(np.isfinite(o.fusion_xy)), (o.t, o.fusion_xy)
    s = est.stats
    assert s["fixes_received"] == calls["fix"] and s["depth_received"] == calls["depth"]
    assert s["fixes_invalid"] <= s["fixes_received"]
    assert s["depth_rejected"] + s["depth_gated"] + s["depth_recoveries"] <= s["depth_received"]
    for e in ("grid", "ekf", "fusion"):
        assert s[f"{e}_fixes_accepted"] + s[f"{e}_fixes_rejected"] <= s["fixes_received"] - s["fixes_invalid"]


def test_a_dvl_sample_older_than_the_consumed_headings_is_dropped_not_extrapolated():
    """Found by this suite: such a sample was processed with a heading extrapolated backwards
    (with extreme stamps, NaN); now it is counted as out of order and dropped."""
    est = StreamingEstimator(SMALL)
    est.add_imu(10.0, 0.0)
    est.add_imu(12.0, 0.0)
    est.add_dvl(11.0, [0.1, 0.0, 0.0])   # dropped: the IMU gap (2 s) exceeds max_imu_gap_s
    est.add_imu(10.1, 0.5)               # late, put back in order
    est.add_dvl(9.0, [0.1, 0.0, 0.0])    # before every heading sample: must be dropped
    outputs = est.poll() + est.flush()
    assert outputs == [], f"processed with heading {outputs[0].heading:.3f} rad (extrapolated)"
    assert est.stats["dvl_out_of_order"] == 1
