"""Per-sensor frames on a simulated BlueROV2 bag (docs/bluerov2.md): a Water Linked A50 DVL in
FRD, the autopilot's IMU in ENU/FLU, USBL, GPS at the surface and a Bar30 (FluidPressure).

Replayed with --dvl-frames frd --imu-frames enu/flu the bag gives the same metrics as the same
run written and replayed in one convention (ENU/FLU); the single-setting choices (--body frd,
the default flu, --world ned --body frd) do not. A source whose fixes are rejected
systematically is a warning (stderr, report), and --strict turns it into exit status 3.
"""
import json

import numpy as np
import pytest

from gridnav import cli
from gridnav import fixes as gf
from gridnav.experiment import evaluate
from gridnav.io import FrameConfig, read_bag, write_bag
from gridnav.io import frames as fr
from gridnav.sim import load_scenario, simulate

DATUM = "47.6062,-122.349"  # survey_usbl's datum
READ = ["--dvl-topic", "/dvl/data", "--imu-topic", "/imu/data", "--fix-topic", "/usbl/pose",
        "--fix-topic", "/gps/fix", "--depth-topic", "/pressure", "--datum", DATUM, "-q"]


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    folder = tmp_path_factory.mktemp("bluerov2")
    log = simulate(load_scenario("survey_usbl", {"duration_s": 150.0}), seed=5).shifted(1000.0)
    rov = write_bag(log, folder / "rov.bag", FrameConfig(dvl_body="frd", imu_world="enu", imu_body="flu"))
    plain = write_bag(log, folder / "plain.bag")
    return folder, rov, plain


def _replay(folder, bag, name, *options):
    out = folder / name
    rc = cli.main(["replay", str(bag), "-o", str(out), *READ, *options])
    metrics = json.loads((out / "metrics.json").read_text())
    return rc, next(iter(metrics.values())), out


def _rmse(entry, estimator):
    return entry[estimator]["rmse_m"]


def test_per_sensor_frames_match_the_single_frame_run(bags):
    folder, rov, plain = bags
    rc, matched, _ = _replay(folder, plain, "plain")
    assert rc == 0
    rc, per_sensor, out = _replay(folder, rov, "rov", "--dvl-frames", "frd", "--imu-frames", "enu/flu")
    assert rc == 0
    for estimator in ("grid", "ekf", "dead_reckoning"):
        assert _rmse(per_sensor, estimator) == pytest.approx(_rmse(matched, estimator), rel=1e-6, abs=1e-6)
    report = (out / "report.md").read_text()
    assert "dvl_frames=frd imu_frames=enu/flu" in report
    assert "systematically" not in report
    # One setting for both sensors cannot describe this vehicle: dead reckoning goes wrong
    # (read as replay reads it, without the figures).
    for wrong in (FrameConfig(body="frd"), FrameConfig(), FrameConfig(world="ned", body="frd")):
        log = read_bag(rov, dvl_topic="/dvl/data", imu_topic="/imu/data", frames=wrong)
        entry = evaluate(log).entry
        assert _rmse(entry, "dead_reckoning") > 3.0 * _rmse(matched, "dead_reckoning"), wrong


def test_systematic_rejection_is_a_warning_and_strict_exit_3(bags, capsys):
    folder, rov, _ = bags
    # A datum 0.001 deg (111 m) north of the world frame's origin: every GPS fix is off.
    bad_datum = ["--datum", "47.6072,-122.349"]
    capsys.readouterr()
    rc, _, out = _replay(folder, rov, "datum", "--dvl-frames", "frd", "--imu-frames", "enu/flu", *bad_datum,
                         "--strict")
    err = capsys.readouterr().err
    assert rc == cli.EXIT_WARNINGS
    assert "fixes from /gps/fix rejected systematically" in err
    assert "likely cause" in err and "--datum" in err
    assert "/usbl/pose rejected systematically" not in err
    assert "rejected systematically" in (out / "report.md").read_text()


def test_systematic_rejections_rule():
    # every estimator that decided on >= 5 fixes rejected at least half of them
    assert gf.systematic_rejections({"/gps/fix": {"grid": (4, 6), "ekf": (5, 5), "fusion": (0, 0)}})
    assert not gf.systematic_rejections({"/gps/fix": {"grid": (4, 6), "ekf": (6, 4), "fusion": (0, 0)}})
    assert not gf.systematic_rejections({"/gps/fix": {"grid": (0, 4), "ekf": (0, 4), "fusion": (0, 4)}})
    warning = gf.systematic_rejections({"a": {"grid": (1, 9)}, "b": {"grid": (9, 1)}})
    assert len(warning) == 1 and warning[0].startswith("fixes from a rejected systematically (grid 9 of 10")
    with pytest.raises(ValueError, match="share"):
        gf.systematic_rejections({}, share=0.0)


def test_frame_options_are_checked_and_per_sensor():
    cfg = FrameConfig(dvl_body="frd", imu_world="ned", imu_body="frd")
    assert cfg.dvl_frames == "frd" and cfg.imu_frames == ("ned", "frd")
    # the DVL flip only reaches the DVL; the IMU's NED/FRD only the IMU
    np.testing.assert_allclose(fr.dvl_velocity_to_body([1.0, 2.0, 3.0], None, cfg)[0], [1.0, -2.0, -3.0])
    assert fr.imu_orientation_to_yaw([0, 0, 0, 1], cfg) == pytest.approx(np.pi / 2)
    assert fr.imu_orientation_to_yaw([0, 0, 0, 1], FrameConfig(dvl_body="frd")) == pytest.approx(0.0)
    assert fr.world_to_enu_position([1.0, 2.0, 3.0], cfg).tolist() == [1.0, 2.0, 3.0]  # fixes: world=enu
    assert fr.parse_imu_frames("NED/FRD") == ("ned", "frd")
    with pytest.raises(ValueError, match="--imu-frames must be WORLD/BODY"):
        fr.parse_imu_frames("frd")
    with pytest.raises(ValueError, match="--dvl-frames must be one of flu, frd"):
        fr.parse_dvl_frames("ned/frd")
    with pytest.raises(ValueError, match="imu_world must be one of"):
        FrameConfig(imu_world="nwu")


def test_csv_mapping_per_sensor_frames(tmp_path):
    from gridnav.io import load_mapping
    path = tmp_path / "rov.toml"
    path.write_text('name = "rov"\n[frames]\nworld = "enu"\ndvl_frames = "frd"\nimu_frames = "ned/frd"\n')
    frames = load_mapping(str(path)).frames()
    assert (frames.dvl_frames, frames.imu_frames, frames.world) == ("frd", ("ned", "frd"), "enu")
    path.write_text('[frames]\nimu_frames = "ned"\n')
    with pytest.raises(ValueError, match=r"\[frames\] imu_frames must be WORLD/BODY"):
        load_mapping(str(path))
    # On the command line --imu-frames overrides the mapping; --world/--body set both sensors.
    path.write_text('[frames]\ndvl_frames = "frd"\nimu_frames = "ned/frd"\n')
    args = cli.build_parser().parse_args(["replay", "x", "-o", "y", "--csv-mapping", str(path),
                                          "--imu-frames", "enu/flu"])
    assert cli._csv_mapping(args).frames().imu_frames == ("enu", "flu")
    args = cli.build_parser().parse_args(["replay", "x", "-o", "y", "--csv-mapping", str(path), "--body", "flu"])
    assert cli._csv_mapping(args).frames().dvl_frames == "flu"


def test_a_folder_named_like_a_preset_does_not_hide_the_preset(tmp_path, monkeypatch):
    # replay loads the "default" mapping for every log; a run folder called "default" in the
    # working directory made every replay there fail ("Is a directory: 'default'").
    from gridnav.io import load_mapping
    (tmp_path / "default").mkdir()
    monkeypatch.chdir(tmp_path)
    assert load_mapping("default").name == "default"


def test_simulate_writes_the_bag_in_the_given_frames(tmp_path, capsys):
    bag = tmp_path / "c.bag"
    assert cli.main(["simulate", "circle", "-o", str(tmp_path / "sim"), "--duration", "5", "--bag", str(bag),
                     "--bag-dvl-frames", "frd", "--bag-imu-frames", "ned/frd", "-q"]) == 0
    matched = read_bag(bag, dvl_topic="/dvl/data", frames=FrameConfig(dvl_body="frd", imu_world="ned", imu_body="frd"))
    raw = read_bag(bag, dvl_topic="/dvl/data")  # read as ENU/FLU: the messages as written
    v, v_raw = matched.dvl.v_body, raw.dvl.v_body
    assert np.abs(v[:, 1]).max() > 1e-3
    np.testing.assert_allclose(v_raw[:, :2], v[:, :2] * [1.0, -1.0], atol=1e-12)  # FRD on the wire
    np.testing.assert_allclose(np.cos(raw.imu.yaw), np.cos(np.pi / 2 - matched.imu.yaw), atol=1e-9)  # NED yaw
    assert cli.main(["simulate", "circle", "-o", str(tmp_path / "s2"), "--bag-dvl-frames", "frd", "-q"]) == 2
    assert "--bag-dvl-frames and --bag-imu-frames apply with --bag" in capsys.readouterr().err
