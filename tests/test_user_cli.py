"""What a user sees on the command line (issue 19, items 3-5): every run's hints and notes on
stderr and at the top of report.md, the reader report as a table; ``gridnav info`` as a table
with a suggested command that runs as printed; ``gridnav compare``; ``gridnav params``; help text
for every option; "did you mean" for unknown parameters."""
import argparse
import json
import math
import shlex
import subprocess
import sys
from dataclasses import fields
from pathlib import Path

import pytest

from gridnav import cli
from gridnav.io import write_bag
from gridnav.pipeline import EstimatorConfig
from gridnav.sim import load_scenario, simulate

REPO = Path(__file__).resolve().parents[1]
POOL = Path("/work/shared/data/robosub_pool")
FAST = ["-q", "--param", "fusion=false"]


@pytest.fixture(scope="module")
def survey(tmp_path_factory):
    """A 60 s survey_usbl run as a bag: GPS (NavSatFix), USBL (pose) and pressure topics."""
    log = simulate(load_scenario("survey_usbl", {"duration_s": 60.0}), seed=3)
    bag = tmp_path_factory.mktemp("survey") / "survey.bag"
    write_bag(log, bag)
    return log, bag


def _subparsers():
    parser = cli.build_parser()
    sub = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)][0]
    return sub.choices


def _suggested(out: str) -> list:
    line = [ln for ln in out.splitlines() if ln.startswith("suggested:")][0]
    return shlex.split(line.split("suggested: ", 1)[1])


def _run_as_printed(words: list, cwd: Path) -> subprocess.CompletedProcess:
    assert words[:2] == ["gridnav", "replay"]
    return subprocess.run([sys.executable, "-m", "gridnav.cli"] + words[1:] + ["-q"], cwd=cwd,
                          capture_output=True, text=True, timeout=300)


# --- help, params, did you mean ----------------------------------------------------------------

def test_every_option_of_every_command_has_help():
    missing = [f"{name} {a.option_strings or a.dest}" for name, p in _subparsers().items()
               for a in p._actions if not isinstance(a, argparse._HelpAction)
               and (not a.help or a.help == argparse.SUPPRESS)]
    assert missing == []
    assert {"compare", "params", "info", "replay"} <= set(_subparsers())


def test_replay_help_says_what_the_gate_is():
    replay = _subparsers()["replay"]
    text = [a.help % {} for a in replay._actions if "--param" in a.option_strings][0]
    assert "fix_rejection_threshold (default 3.717)" in text and "chi-square, 2 dof, 99.9 %" in text
    assert "Mahalanobis gate" in replay.format_help()


def test_params_lists_every_parameter_with_default_unit_meaning_and_range(capsys):
    assert cli.main(["params", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["name"] for r in rows] == [f.name for f in fields(EstimatorConfig)]
    defaults = EstimatorConfig().to_dict()
    for r in rows:
        assert r["meaning"] and r["accepted"], r["name"]
        assert r["default"] == (list(defaults[r["name"]]) if isinstance(defaults[r["name"]], tuple)
                                else defaults[r["name"]]), r["name"]
    gate = {r["name"]: r for r in rows}["fix_rejection_threshold"]
    assert gate["default"] == 3.717 and "chi-square, 2 dof, 99.9 %" in gate["meaning"]
    assert gate["accepted"] == "a number in (0, 1e12] (standard deviations)" and gate["unit"] == "std devs"
    assert cli.main(["params", "sigma", "metric"]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[0] == "sigma = 0.24 [sheet units]"
    assert "accepted: a number in (0, 2] (sheet units)" in out and "accepted: one of exact, guanella7" in out


def test_the_node_yaml_template_and_gridnav_params_agree(capsys):
    yaml = pytest.importorskip("yaml")
    text = (REPO / "ros1_node" / "config" / "gridnav.yaml").read_text()
    section = yaml.safe_load(text)["estimator"]
    assert cli.main(["params", "--json"]) == 0
    rows = {r["name"]: r for r in json.loads(capsys.readouterr().out)}
    assert set(section) <= set(rows)
    for name, row in rows.items():
        if name in section:
            value, default = section[name], row["default"]
            if isinstance(default, float):
                assert math.isclose(value, default, rel_tol=1e-12), name
            else:
                assert value == default, name
        else:  # absent from the template = None there and here, and mentioned in a comment
            assert row["default"] is None and f"# {name}:" in text, name


def test_unknown_parameter_says_did_you_mean(capsys, tmp_path):
    with pytest.raises(ValueError, match=r"'fix_gate' \(did you mean fix_rejection_threshold,"):
        EstimatorConfig.from_dict({"fix_gate": 2})
    with pytest.raises(ValueError, match=r"'sigm' \(did you mean sigma\?\)"):
        EstimatorConfig.from_dict({"sigm": 0.2})
    # nothing close: the accepted names are listed
    with pytest.raises(ValueError, match=r"'zzz'; accepted: .*fix_rejection_threshold"):
        EstimatorConfig.from_dict({"zzz": 1})
    assert cli.main(["replay", str(tmp_path / "x.bag"), "-o", str(tmp_path / "o"), "--param", "fix_gate=2"]) == 2
    err = capsys.readouterr().err
    assert "did you mean fix_rejection_threshold" in err and "gridnav params" in err
    assert "max_latency_s" not in err  # no longer every name
    with pytest.raises(ValueError, match=r"did you mean dvl\.noise_std"):
        load_scenario("lawnmower", {"dvl.noise_sd": 0.1})


def test_node_parameters_say_did_you_mean():
    sys.path.insert(0, str(REPO / "ros1_node" / "src"))
    try:
        params = pytest.importorskip("gridnav_ros.params")
    finally:
        sys.path.remove(str(REPO / "ros1_node" / "src"))
    with pytest.raises(ValueError, match=r"~fix_topic: did you mean ~fix_topics"):
        params.NodeSettings.from_params({"fix_topic": ["/usbl"]})
    with pytest.raises(ValueError, match=r"did you mean fix_rejection_threshold"):
        params.NodeSettings.from_params({"estimator": {"fix_gate": 3.0}})


# --- gridnav info ------------------------------------------------------------------------------

def test_info_bag_table_and_a_suggested_command_that_runs_as_printed(survey, tmp_path, capsys):
    log, bag = survey
    assert cli.main(["info", str(bag)]) == 0
    out = capsys.readouterr().out
    assert not out.lstrip().startswith("{")  # a table, not JSON
    header = [ln for ln in out.splitlines() if ln.startswith("topic ")][0]
    assert header.split() == ["topic", "type", "count", "rate", "(Hz)", "role"]
    assert any(ln.startswith("/gps/fix ") and "sensor_msgs/NavSatFix" in ln and "fix (suggested)" in ln
               for ln in out.splitlines())
    words = _suggested(out)
    datum = words[words.index("--datum") + 1]
    assert "LAT" not in datum
    gps = [i for i, s in enumerate(log.fixes.source) if s == "gps"]
    assert gps, "the survey has GPS fixes"
    first = [float(v) for v in datum.split(",")]
    assert len(first) == 3 and all(math.isfinite(v) for v in first)
    assert abs(first[0] - log.report["datum"]["lat_deg"]) < 0.01  # near the scenario's origin
    done = _run_as_printed(words, tmp_path)
    assert done.returncode == 0, done.stderr
    summary = json.loads((tmp_path / "out" / "survey" / "summary.json").read_text())
    assert summary["reader"]["datum"]["from"] == "--datum"
    assert set(summary["reader"]["fix_topics"]) == {"/gps/fix", "/usbl/pose"}
    assert cli.main(["info", str(bag), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out.split("\nsuggested:")[0])
    assert doc["datum"] == pytest.approx(first, abs=1e-9) and doc["format"] == "rosbag1"


@pytest.mark.skipif(not (POOL / "night1_dvl.csv").is_file(), reason="shared pool data not present")
def test_info_reads_a_csv_log_with_the_matching_preset_and_its_command_runs(tmp_path, capsys):
    csv = POOL / "night1_dvl.csv"
    assert cli.main(["info", str(csv)]) == 0
    out = capsys.readouterr().out
    assert "read with mapping robosub_pool (its columns match this file" in out
    assert any(ln.split()[:3] == ["DVL", "night1_dvl.csv", "722"] for ln in out.splitlines())
    words = _suggested(out)
    assert words[words.index("--csv-mapping") + 1] == "robosub_pool"
    done = _run_as_printed(words, tmp_path)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "out" / "night1" / "metrics.json").is_file()


# --- hints and notes of every run; the reader report as a table --------------------------------

@pytest.fixture(scope="module")
def two_runs(survey, tmp_path_factory):
    _, bag = survey
    root = tmp_path_factory.mktemp("two")
    a, b = root / "a.bag", root / "b.bag"
    a.write_bytes(bag.read_bytes())
    b.write_bytes(bag.read_bytes())
    out = root / "replay"
    done = subprocess.run([sys.executable, "-m", "gridnav.cli", "replay", str(a), str(b), "-o", str(out)] + FAST,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return out, done


def test_every_runs_hints_and_notes_on_stderr_and_at_the_top_of_the_report(two_runs):
    out, done = two_runs
    for name in ("a", "b"):  # both runs, each with the fix candidates it was not given
        block = done.stderr.split(f"\n{name}:\n", 1)[1].split("\n\n", 1)[0]
        assert "hint: no position fixes read; candidate fix topics" in block and "/usbl/pose" in block
        assert "DVL samples" in block and "estimator parameters other than the defaults: fusion=False" in block
    text = (out / "report.md").read_text()
    top = text.split("## Metrics", 1)[0]
    assert "## Hints and notes" in top
    for name in ("a", "b"):
        section = top.split(f"### {name}\n", 1)[1].split("###", 1)[0]
        assert "- hint: no position fixes read; candidate fix topics" in section
    assert "reader report: {" not in text  # no JSON line
    table = text.split("## Reader report", 1)[1]
    assert "| reader report | value |" in table and "| dvl_topic | /dvl/twist |" in table
    assert "| messages: /imu/data |" in table


# --- gridnav compare ---------------------------------------------------------------------------

def test_compare_two_runs(survey, tmp_path, capsys):
    _, bag = survey
    one, two = tmp_path / "one", tmp_path / "two"
    assert cli.main(["replay", str(bag), "-o", str(one)] + FAST) == 0
    assert cli.main(["replay", str(bag), "-o", str(two), "--param", "alpha=0.8"] + FAST) == 0
    capsys.readouterr()
    out = tmp_path / "cmp"
    assert cli.main(["compare", str(one), str(two), "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    md = (out / "compare.md").read_text()
    assert md.strip() in printed
    assert "| parameter | one | two |" in md and "| alpha | 1 | 0.8 |" in md
    assert "| sigma |" not in md  # the same in both: not a difference
    m1 = json.loads((one / "metrics.json").read_text())["survey"]["grid"]["rmse_m"]
    m2 = json.loads((two / "metrics.json").read_text())["survey"]["grid"]["rmse_m"]
    assert m1 != m2
    assert f"| grid cells | rmse_m | {m1:.4g} | {m2:.4g} |" in md
    # replay --cache inside its own output folder is refused before anything is read or written
    assert cli.main(["replay", str(bag), "-o", str(tmp_path / "three"), "--cache",
                     str(tmp_path / "three" / "cache")] + FAST) == 2
    assert "lies inside the output folder" in capsys.readouterr().err and not (tmp_path / "three").exists()
    doc = json.loads((out / "compare.json").read_text())
    assert doc["parameter_differences"] == {"alpha": [1.0, 0.8]}
    assert (out / "trajectories.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # without -o: the tables only; one run is not a comparison
    assert cli.main(["compare", str(one), str(two)]) == 0
    assert "| alpha | 1 | 0.8 |" in capsys.readouterr().out
    # simulate records its parameters too
    s1, s2 = tmp_path / "s1", tmp_path / "s2"
    assert cli.main(["simulate", "circle", "--duration", "20", "-o", str(s1)] + FAST) == 0
    assert cli.main(["simulate", "circle", "--duration", "20", "-o", str(s2), "--param", "sigma=0.22"] + FAST) == 0
    capsys.readouterr()
    assert cli.main(["compare", str(s1), str(s2)]) == 0
    printed = capsys.readouterr().out
    assert "| sigma | 0.24 | 0.22 |" in printed and "not recorded" not in printed
    # with a truth the consistency block is there: rows of each estimator, never JSON in a cell
    assert "| grid cells | nees |" in printed and '{"' not in printed
    assert cli.main(["compare", str(one)]) == 2
    assert "at least two runs" in capsys.readouterr().err
    assert cli.main(["compare", str(one), str(two), "-o", str(one / "cmp")]) == 2  # never inside a run
    assert "-o/--output" in capsys.readouterr().err and not (one / "cmp").exists()
