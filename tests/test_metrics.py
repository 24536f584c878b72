"""Metrics, metrics JSON document and Markdown report: hand-worked numbers."""
import json
import math
import os

import numpy as np
import pytest

from gridnav.metrics import (
    RunSummary, difference_norms, divergence_pct, error_series, final_difference_m,
    metrics_document, path_length, position_errors, position_metrics, read_metrics_json,
    summarize_run, write_metrics_json,
)
from gridnav.report import format_metres, format_percent, metrics_markdown_table, write_report

M_KEYS = {"rmse_m", "max_error_m", "final_error_m", "drift_pct", "distance_m",
          "median_error_m", "p95_error_m", "within_1m_pct", "within_2m_pct", "within_5m_pct"}


def straight_line():
    """Reference along x at 1 m/s for 10 s; estimate drifting north at 0.1 m/s."""
    t = np.arange(11.0)
    ref = np.column_stack([t, np.zeros_like(t)])
    est = np.column_stack([t, 0.1 * t])
    return t, est, ref


# --------------------------------------------------------------------------- geometry
def test_path_length_of_polyline():
    assert path_length([[0, 0], [3, 4], [3, 0]]) == pytest.approx(9.0)
    assert path_length([[1, 2]]) == 0.0
    assert path_length(np.zeros((0, 2))) == 0.0
    with pytest.raises(ValueError, match="xy"):
        path_length([[0, 0], [np.nan, 1]])


def test_divergence_is_max_over_time_and_final_is_offered():
    a = np.zeros((3, 2))
    b = np.array([[0, 0], [3, 4], [0, 1]], float)
    np.testing.assert_allclose(difference_norms(a, b), [0, 5, 1])
    assert divergence_pct(a, b, 50.0) == pytest.approx(10.0)
    assert divergence_pct(a, b, 50.0, statistic="final") == pytest.approx(2.0)
    assert final_difference_m(a, b) == pytest.approx(1.0)
    assert divergence_pct(a, b, 0.0) is None
    with pytest.raises(ValueError, match="distance_m"):
        divergence_pct(a, b, -1.0)
    with pytest.raises(ValueError, match="statistic"):
        divergence_pct(a, b, 1.0, statistic="mean")


# --------------------------------------------------------------------------- errors
def test_straight_line_vs_drifting_line():
    t, est, ref = straight_line()
    m = position_metrics(t, est, t, ref)
    assert set(m) == M_KEYS
    # errors 0, 0.1, ..., 1.0 -> rmse = 0.1 * sqrt(mean(k^2, k=0..10)) = 0.1 * sqrt(35)
    assert m["rmse_m"] == pytest.approx(0.1 * math.sqrt(35.0))
    assert m["max_error_m"] == pytest.approx(1.0)
    assert m["final_error_m"] == pytest.approx(1.0)
    assert m["distance_m"] == pytest.approx(10.0)
    assert m["drift_pct"] == pytest.approx(10.0)
    assert all(type(v) is float for v in m.values())


def test_constant_offset_line():
    t, _, ref = straight_line()
    est = ref + [0.0, 0.3]
    m = position_metrics(t, est, t, ref)
    assert m["rmse_m"] == pytest.approx(0.3)
    assert m["max_error_m"] == pytest.approx(0.3)
    assert m["final_error_m"] == pytest.approx(0.3)
    assert m["drift_pct"] == pytest.approx(3.0)


def test_reference_interpolated_to_estimate_times_and_outside_samples_excluded():
    # Reference x = t^2 sampled every 2 s: linear interpolation gives x(1) = 2, x(3) = 10.
    t_ref = np.array([0.0, 2.0, 4.0])
    ref = np.column_stack([t_ref ** 2, np.zeros(3)])
    t_est = np.array([-1.0, 1.0, 3.0, 5.0])
    est = np.array([[-50.0, 0.0], [1.0, 0.0], [10.0, 0.0], [99.0, 0.0]])
    t_kept, err = position_errors(t_est, est, t_ref, ref)
    np.testing.assert_allclose(t_kept, [1.0, 3.0])
    np.testing.assert_allclose(err, [1.0, 0.0])
    m = position_metrics(t_est, est, t_ref, ref)
    assert m["final_error_m"] == pytest.approx(0.0)          # t = 3, not the excluded t = 5
    assert m["max_error_m"] == pytest.approx(1.0)
    assert m["rmse_m"] == pytest.approx(math.sqrt(0.5))
    # Reference path between t = 1 and t = 3: x from 2 through 4 to 10.
    assert m["distance_m"] == pytest.approx(8.0)
    assert m["drift_pct"] == pytest.approx(0.0)


def test_given_distance_overrides_and_zero_distance_gives_none():
    t, est, ref = straight_line()
    assert position_metrics(t, est, t, ref, distance_m=20.0)["drift_pct"] == pytest.approx(5.0)
    still = np.zeros((11, 2))
    m = position_metrics(t, still + [0.0, 0.5], t, still)
    assert m["distance_m"] == 0.0
    assert m["drift_pct"] is None
    assert m["final_error_m"] == pytest.approx(0.5)


def test_nan_estimate_raises_naming_it():
    t, est, ref = straight_line()
    est[4, 1] = np.nan
    with pytest.raises(ValueError, match=r"grid estimate.*NaN.*row 4"):
        position_metrics(t, est, t, ref, label="grid estimate")
    with pytest.raises(ValueError, match="xy_ref"):
        position_metrics(t, ref, t, est)


def test_bad_inputs_raise():
    t, est, ref = straight_line()
    with pytest.raises(ValueError, match="no sample"):
        position_metrics(t + 100.0, est, t, ref)
    with pytest.raises(ValueError, match="t_ref must be strictly increasing"):
        position_metrics(t, est, t[::-1], ref)
    with pytest.raises(ValueError, match=r"shape \(n, 2\)"):
        position_metrics(t, est[:, :1], t, ref)
    with pytest.raises(ValueError, match="11 rows but its times have 10"):
        position_metrics(t[:10], est, t, ref)
    with pytest.raises(ValueError, match="distance_m"):
        position_metrics(t, est, t, ref, distance_m=float("nan"))


# --------------------------------------------------------------------------- document
def two_runs():
    t, est, ref = straight_line()
    dr = ref + np.column_stack([np.zeros(11), 0.2 * t])     # DR final error 2 m
    ekf = ref + [0.0, 0.3]
    with_ref = RunSummary("line", t, grid_xy=est, ekf_xy=ekf, dr_xy=dr, ref_t=t, ref_xy=ref)
    # No reference: DR path of 3-4-5 legs = 9 m; grid 0.9 m away at most (10 % of 9 m).
    dr_xy = np.array([[0, 0], [3, 4], [3, 0]], float)
    grid_xy = dr_xy + [[0, 0], [0.9, 0], [0.45, 0]]
    no_ref = RunSummary("bag", np.array([0.0, 1.0, 2.0]), grid_xy=grid_xy, ekf_xy=dr_xy,
                        dr_xy=dr_xy)
    return with_ref, no_ref


def test_document_shape_and_values():
    with_ref, no_ref = two_runs()
    doc = metrics_document([with_ref, no_ref])
    assert set(doc) == {"line", "bag"}
    line = doc["line"]
    assert set(line) == {"grid", "ekf", "dead_reckoning", "grid_vs_dead_reckoning_pct"}
    for key in ("grid", "ekf", "dead_reckoning"):
        assert set(line[key]) == M_KEYS
        assert line[key]["distance_m"] == pytest.approx(10.0)
    assert line["grid"]["drift_pct"] == pytest.approx(10.0)
    assert line["ekf"]["rmse_m"] == pytest.approx(0.3)
    assert line["dead_reckoning"]["final_error_m"] == pytest.approx(2.0)
    # grid vs DR differs by 0.1 t, max 1 m over 10 m
    assert line["grid_vs_dead_reckoning_pct"] == pytest.approx(10.0)

    bag = doc["bag"]
    assert set(bag) == {"grid", "ekf", "dead_reckoning", "grid_vs_dead_reckoning_pct"}
    for key in ("grid", "ekf", "dead_reckoning"):
        assert bag[key] == {"distance_m": pytest.approx(9.0)}
    assert bag["grid_vs_dead_reckoning_pct"] == pytest.approx(10.0)
    assert summarize_run(no_ref) == bag


def test_document_from_mapping_uses_keys_and_rejects_duplicates():
    with_ref, no_ref = two_runs()
    doc = metrics_document({"renamed": no_ref})
    assert list(doc) == ["renamed"]
    with pytest.raises(ValueError, match="duplicate scenario name 'bag'"):
        metrics_document([no_ref, no_ref])


def test_run_summary_validates_and_names_the_bad_estimate():
    t, est, ref = straight_line()
    bad = est.copy()
    bad[2] = [np.inf, 0.0]
    with pytest.raises(ValueError, match=r"ekf_xy of scenario 'x'.*row 2"):
        RunSummary("x", t, est, bad, est)
    with pytest.raises(ValueError, match="given together"):
        RunSummary("x", t, est, est, est, ref_t=t)
    run = RunSummary("x", t, est, est, est, ref_t=t, ref_xy=ref)
    assert "RunSummary(name='x', 11 samples" in repr(run)
    t_kept, errors = error_series(run)
    np.testing.assert_allclose(errors["grid"], 0.1 * t)
    with pytest.raises(ValueError, match="no reference"):
        error_series(RunSummary("y", t, est, est, est))


def test_json_is_strict_sorted_and_rereads_equal(tmp_path):
    with_ref, no_ref = two_runs()
    still = RunSummary("still", np.arange(3.0), np.ones((3, 2)), np.zeros((3, 2)),
                       np.zeros((3, 2)))   # distance 0 -> undefined percentages
    doc = metrics_document([with_ref, no_ref, still])
    assert doc["still"]["grid_vs_dead_reckoning_pct"] is None
    path = write_metrics_json(doc, tmp_path / "out" / "metrics.json")
    text = open(path, encoding="utf-8").read()
    assert "NaN" not in text and "Infinity" not in text
    assert '"grid_vs_dead_reckoning_pct": null' in text
    assert text.index('"bag"') < text.index('"line"') < text.index('"still"')
    assert json.loads(text) == doc
    assert read_metrics_json(path) == doc

    broken = {"s": {"grid": {"rmse_m": np.float64("nan")}}}
    with pytest.raises(ValueError, match=r"doc\.s\.grid\.rmse_m"):
        write_metrics_json(broken, tmp_path / "broken.json")


# --------------------------------------------------------------------------- report
def test_number_formatting():
    assert format_metres(0.5916079783) == "0.592"
    assert format_metres(None) == "—"
    assert format_metres(float("nan")) == "—"
    assert format_percent(10.0) == "10.0"
    assert format_percent(0.012345) == "0.0123"
    assert format_percent(1.754945) == "1.75"
    assert format_percent(9.996) == "10.0"
    assert format_percent(1234.4) == "1234"
    assert format_percent(0.0) == "0.00"
    assert format_percent(None) == "—"


def test_markdown_table_rows_and_formatted_numbers():
    doc = metrics_document(list(two_runs()))
    table = metrics_markdown_table(doc)
    lines = table.strip().splitlines()
    assert lines[0] == ("| scenario | estimator | RMSE [m] | max [m] | final [m] | "
                        "drift [% of distance] | distance [m] | grid vs DR [% of distance] |")
    assert len(lines) == 2 + 6
    assert "| line | grid cells | 0.592 | 1.000 | 1.000 | 10.0 | 10.000 | 10.0 |" in lines
    assert "| line | EKF | 0.300 | 0.300 | 0.300 | 3.00 | 10.000 | — |" in lines
    assert "| line | dead reckoning | 1.183 | 2.000 | 2.000 | 20.0 | 10.000 | — |" in lines
    assert "| bag | grid cells | — | — | — | — | 9.000 | 10.0 |" in lines
    assert "| bag | EKF | — | — | — | — | 9.000 | — |" in lines
    # scenarios sorted, estimators in report order
    assert [ln.split("|")[1].strip() for ln in lines[2:]] == ["bag"] * 3 + ["line"] * 3
    assert [ln.split("|")[2].strip() for ln in lines[2:5]] == ["grid cells", "EKF",
                                                               "dead reckoning"]


def test_write_report_embeds_figures_relative_and_lists_notes(tmp_path):
    doc = metrics_document(list(two_runs()))
    out = tmp_path / "results"
    fig_abs = out / "figures" / "trajectories_line.png"
    fig_abs.parent.mkdir(parents=True)
    fig_abs.write_bytes(b"\x89PNG\r\n\x1a\n")
    path = write_report(out, doc, [str(fig_abs), "errors_line.png", str(out / "metrics.json")],
                        ["simulated scenario, seed 3", "bag without reference"])
    assert path == os.path.join(str(out), "report.md")
    text = open(path, encoding="utf-8").read()
    assert text.startswith("# gridnav estimator comparison\n")
    assert "| line | grid cells | 0.592 | 1.000 | 1.000 | 10.0 | 10.000 | 10.0 |" in text
    assert "![trajectories line](figures/trajectories_line.png)" in text
    assert "![errors line](errors_line.png)" in text
    assert "- [metrics](metrics.json)" in text
    assert "## Notes\n\n- simulated scenario, seed 3\n- bag without reference\n" in text
