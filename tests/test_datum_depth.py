"""Issue 15, items 3 and 7: a NavSatFix is validated on its own and only a valid one becomes the
datum; depth is refused where it cannot be real and passes an innovation gate in the estimator."""
import json
import math

import numpy as np
import pytest

from gridnav.io import read_bag
from gridnav.io.bag import (DEPTH_MAX_ABOVE_SURFACE_M, DEPTH_MAX_M, convert_depth_fields, convert_fix_fields,
                            navsat_problem)
from gridnav.io.frames import FrameConfig
from gridnav.io.geodesy import geodetic_to_local_enu
from gridnav.pipeline import EstimatorConfig, StreamingEstimator
from gridnav.io import load_log
from test_fixes_io import T0, base_entries, csv_run, float64, fluid_pressure, navsat, write_raw_bag

LAT0, LON0 = 47.6062, -122.349


def _fields(lat, lon, alt=0.0, status=0):
    return {"position": None, "latlonalt": np.array([lat, lon, alt], float), "cov": None, "cov_frame": "world",
            "status": status, "cov_type": 0}


def test_navsat_problem_names_each_impossible_field():
    assert navsat_problem(_fields(LAT0, LON0)) == ""
    assert navsat_problem(_fields(LAT0, LON0, float("nan"))) == ""          # a 2-D fix: allowed
    assert navsat_problem(_fields(LAT0, LON0, status=-1)) == "status NO_FIX"
    assert navsat_problem(_fields(95.0, LON0)).startswith("latitude 95 outside [-90, 90]")
    assert navsat_problem(_fields(float("nan"), LON0)).startswith("latitude nan")
    assert navsat_problem(_fields(LAT0, 1e6)).startswith("longitude 1e+06 outside [-180, 180]")
    assert navsat_problem(_fields(LAT0, 181.0)).startswith("longitude")
    assert navsat_problem(_fields(LAT0, LON0, 1e300)).startswith("altitude 1e+300")
    assert navsat_problem(_fields(LAT0, LON0, float("inf"))).startswith("altitude inf")


def test_bad_first_navsatfix_neither_aborts_nor_becomes_the_datum(tmp_path):
    bad = [navsat(T0 + 0.2, LAT0, 1e6), navsat(T0 + 0.3, 95.0, LON0), navsat(T0 + 0.4, LAT0, LON0, 1e300),
           navsat(T0 + 0.45, LAT0, float("inf"))]
    good = [navsat(T0 + 0.5, LAT0, LON0, float("nan")),          # 2-D: the datum, altitude 0
            navsat(T0 + 1.0, LAT0 + 1e-4, LON0, 3.0), navsat(T0 + 1.5, LAT0, LON0 + 1e-4, float("nan"))]
    bag = write_raw_bag(tmp_path / "gps.bag", base_entries() + [("/gps/fix", m, None) for m in bad + good])
    log = read_bag(bag, fix_topics=["/gps/fix"])
    r = log.report
    assert r["datum"] == {"lat_deg": LAT0, "lon_deg": LON0, "alt_m": 0.0, "from": "first fix"}
    assert r["fixes_per_topic"] == {"/gps/fix": 3}
    assert r["fixes_invalid_skipped"] == {"/gps/fix": {"altitude": 1, "latitude": 1, "longitude": 2}}
    note = next(n for n in r["notes"] if "invalid NavSatFix" in n)
    assert "4 invalid NavSatFix messages were skipped" in note and "longitude 1e+06" in note
    f = log.fixes
    np.testing.assert_allclose(f.t - T0, [0.5, 1.0, 1.5], atol=1e-6)
    np.testing.assert_allclose(f.xyz[0], [0.0, 0.0, np.nan], atol=1e-9)
    np.testing.assert_allclose(f.xyz[1], geodetic_to_local_enu(LAT0 + 1e-4, LON0, 3.0, (LAT0, LON0, 0.0)), atol=1e-9)
    assert f.xyz[1, 1] == pytest.approx(11.12, abs=0.01)                     # not at (0, 0)
    east = geodetic_to_local_enu(LAT0, LON0 + 1e-4, 0.0, (LAT0, LON0, 0.0))
    np.testing.assert_allclose(f.xyz[2, :2], east[:2], atol=1e-9)          # on the datum's tangent plane
    assert f.xyz[2, 0] == pytest.approx(7.52, abs=0.01) and math.isnan(f.xyz[2, 2])


def test_live_conversion_keeps_the_datum_free_until_a_valid_fix():
    """The node's path: one message at a time, the datum passed back each time."""
    frames, datum = FrameConfig(), None
    for lat, lon, alt in ((LAT0, 1e6, 0.0), (95.0, LON0, 0.0), (LAT0, LON0, 1e300)):
        out = convert_fix_fields([(T0, _fields(lat, lon, alt))], frames, 2.0, datum)
        assert not out["keep"][0] and out["reason"][0] and out["datum"] is None
    out = convert_fix_fields([(T0, _fields(LAT0, LON0, 5.0))], frames, 2.0, datum)
    assert out["keep"][0] and out["datum"] == (LAT0, LON0, 5.0)
    datum = out["datum"]
    out = convert_fix_fields([(T0, _fields(LAT0 + 1e-4, LON0, 5.0))], frames, 2.0, datum)
    assert out["keep"][0] and out["xyz"][0, 1] == pytest.approx(11.12, abs=0.01)


def test_impossible_depth_is_refused_at_conversion_and_reported(tmp_path):
    raw = [(0.0, {"pressure": 1e12, "pressure_var": 0.0, "depth": None, "position": None}),
           (1.0, {"pressure": 101325.0 + 1025 * 9.80665 * 5.0, "pressure_var": 0.0, "depth": None, "position": None}),
           (2.0, {"pressure": None, "depth": -1000.0, "position": None}),
           (3.0, {"pressure": None, "depth": DEPTH_MAX_M + 1.0, "position": None}),
           (4.0, {"pressure": None, "depth": -DEPTH_MAX_ABOVE_SURFACE_M + 1.0, "position": None}),
           (5.0, {"pressure": None, "depth": float("nan"), "position": None}),
           (6.0, {"pressure": 0.0, "pressure_var": 0.0, "depth": None, "position": None}),      # vacuum
           (7.0, {"pressure": 0.3 * 101325.0, "pressure_var": 0.0, "depth": None, "position": None})]
    conv = convert_depth_fields(raw, FrameConfig())
    np.testing.assert_array_equal(conv["implausible"], [True, False, True, True, False, False, True, False])
    np.testing.assert_array_equal(conv["keep"], [False, True, False, False, True, False, False, True])
    gauge = convert_depth_fields([(0.0, {"pressure": p, "pressure_var": 0.0, "depth": None, "position": None})
                                  for p in (-2e5, -5e4, 0.0, 5e4)], FrameConfig(), atmospheric_pressure=0.0)
    np.testing.assert_array_equal(gauge["keep"], [False, True, True, True])
    entries = base_entries() + [("/depth", float64(v), T0 + 0.5 + 0.1 * i)
                                for i, v in enumerate([2.0, 2.0, -1000.0, 2.0, 2.0])]
    entries += [("/bar30", fluid_pressure(T0 + 0.5 + 0.1 * i, p), None)
                for i, p in enumerate([101325.0 + 1025 * 9.80665 * 2.0] * 3 + [1e12])]
    bag = write_raw_bag(tmp_path / "depth.bag", entries)
    log = read_bag(bag, depth_topic="/depth")
    assert len(log.depth) == 4 and log.report["depth_implausible_skipped"] == 1
    assert any("-1000 m" in w and "1 messages with an impossible depth" in w for w in log.report["warnings"])
    log = read_bag(bag, depth_topic="/bar30")
    assert len(log.depth) == 3 and any("fluid_pressure 1e+12 Pa" in w for w in log.report["warnings"])


def _feed_depth(depths, config=None, dt=0.1):
    est = StreamingEstimator(config or EstimatorConfig(nx=16, ny=16, ekf=False, fusion=False))
    z = []
    for k, d in enumerate(depths):
        t = dt * k
        est.add_imu(t, 0.0)
        est.add_depth(t, d, 4e-4)
        est.add_dvl(t + 0.01, [0.0, 0.0, 0.0])
        z += [o.z for o in est.poll()]
    z += [o.z for o in est.flush()]
    return np.array(z), est.stats


def test_depth_gate_refuses_a_glitch_and_recovers_from_a_step():
    # A glitch the conversion lets through (500 m under a vehicle at 5 m): refused, z stays.
    depths = [5.0] * 20 + [500.0] + [5.0] * 20
    z, stats = _feed_depth(depths)
    assert stats["depth_gated"] == 1 and stats["depth_recoveries"] == 0
    assert np.max(np.abs(z + 5.0)) < 0.01
    # A step the sensor keeps (re-zeroed by 3 m): after depth_recovery_count agreeing
    # rejections z follows it, counted.
    z, stats = _feed_depth([5.0] * 20 + [8.0] * 20)
    assert stats["depth_gated"] == 4 and stats["depth_recoveries"] == 1
    assert abs(z[-1] + 8.0) < 0.01
    # With the gate at a very high threshold the glitch goes in (the old behaviour): the gate decides.
    z, stats = _feed_depth(depths, EstimatorConfig(nx=16, ny=16, ekf=False, fusion=False,
                                                   depth_rejection_threshold=1e9))
    assert stats["depth_gated"] == 0 and np.max(np.abs(z + 5.0)) > 40.0 and abs(z[-1] + 5.0) > 5.0


@pytest.mark.parametrize("name, value", [("depth_rejection_threshold", 0.0), ("depth_rejection_threshold", math.nan),
                                         ("depth_recovery_count", -1)])
def test_depth_gate_parameters_are_checked(name, value):
    with pytest.raises(ValueError, match=name):
        EstimatorConfig(**{name: value})


def test_an_impossible_navsatfix_reference_is_dropped_not_fatal(tmp_path):
    entries = base_entries() + [("/gps/fix", navsat(T0 + 0.2, 95.0, LON0), None),      # first: impossible
                                ("/gps/fix", navsat(T0 + 0.3, LAT0, 1e6), None),
                                ("/gps/fix", navsat(T0 + 0.5, LAT0, LON0), None),
                                ("/gps/fix", navsat(T0 + 1.0, LAT0 + 1e-4, LON0), None)]
    log = read_bag(write_raw_bag(tmp_path / "ref.bag", entries), truth_topic="/gps/fix")
    assert log.report["truth_dropped_invalid"] == 2 and len(log.truth) == 2
    assert log.report["truth_origin_lat_lon_alt"] == [LAT0, LON0, 0.0]
    assert log.truth.xy[1, 1] == pytest.approx(11.12, abs=0.01)


def test_csv_rows_of_impossible_depth_are_skipped_with_a_warning(tmp_path):
    dvl = csv_run(tmp_path, depth="time,depth\n10.0,1.0\n10.5,-1000\n11.0,1.2\n11.5,50000\n12.0,1.4\n")
    log = load_log(dvl)
    np.testing.assert_allclose(log.depth.depth, [1.0, 1.2, 1.4])
    assert log.report["depth_implausible_skipped"] == 2
    assert any("2 rows with an impossible depth" in w and "-1000 m at 10.500 s" in w for w in log.report["warnings"])


def test_replay_strict_exits_3_on_an_impossible_depth_and_reports_invalid_fixes(tmp_path):
    from gridnav import cli
    entries = base_entries() + [("/depth", float64(v), T0 + 0.5 + 0.1 * i) for i, v in enumerate([2.0, -1000.0, 2.0])]
    entries += [("/gps/fix", navsat(T0 + 0.2, LAT0, 1e6), None), ("/gps/fix", navsat(T0 + 1.0, LAT0, LON0), None)]
    bag = write_raw_bag(tmp_path / "in.bag", entries)
    common = ["--depth-topic", "/depth", "--fix-topic", "/gps/fix", "-q", "--param", "settle_steps=50"]
    assert cli.main(["replay", str(bag), "-o", str(tmp_path / "a")] + common) == 0
    assert cli.main(["replay", str(bag), "-o", str(tmp_path / "b"), "--strict"] + common) == 3
    text = json.dumps(json.loads((tmp_path / "a" / "summary.json").read_text()))
    assert "1 messages with an impossible depth" in text and "1 invalid NavSatFix messages were skipped" in text
