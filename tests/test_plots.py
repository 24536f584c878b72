"""Every plot function writes a valid, non-trivial image; colours and inputs are checked."""
import importlib.util
import warnings

import numpy as np
import pytest
from matplotlib.colors import to_rgb
from matplotlib.image import imread

from gridnav import plots

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def read_png(path):
    with open(path, "rb") as fh:
        assert fh.read(8) == PNG_SIGNATURE
    image = imread(path)[..., :3]
    assert image.ndim == 3 and image.shape[0] > 100 and image.shape[1] > 100
    assert image.std() > 0.05, "image is (nearly) uniform"
    return image


def pixels_of(image, colour, tol=0.02):
    """Number of pixels within `tol` of a colour in every channel."""
    return int(np.all(np.abs(image - np.array(to_rgb(colour))) < tol, axis=-1).sum())


def sheet_cells(ny=12, nx=14):
    ix, iy = np.meshgrid(np.arange(nx), np.arange(ny))
    return np.column_stack([((ix + 0.5) / nx).ravel(),
                            ((iy + 0.5) / ny * plots.SHEET_HEIGHT).ravel()])


def bump_frames(cells, centres, ny=12, nx=14):
    return np.array([np.exp(-(np.hypot(*(cells - c).T) / 0.1) ** 2).reshape(ny, nx)
                     for c in centres])


def test_estimator_names_map_to_fixed_colours():
    assert plots.estimator_key("grid cells") == "grid"
    assert plots.estimator_key("DR") == "dead_reckoning"
    assert plots.estimator_key("grid vs dead reckoning") == "grid"
    assert plots.estimator_key("particle filter") is None
    styles = plots._styles(["EKF", "other", "dead-reckoning"])
    assert styles["EKF"] == plots.ESTIMATOR_STYLES["ekf"]
    assert styles["dead-reckoning"] == plots.ESTIMATOR_STYLES["dead_reckoning"]
    assert styles["other"] == ("other", plots.OTHER_COLOURS[0])


def test_plot_trajectories(tmp_path):
    t = np.linspace(0.0, 60.0, 200)
    ref = np.column_stack([2.0 * np.cos(t / 10.0), 2.0 * np.sin(t / 10.0)])
    estimates = {"grid": ref * 1.05, "ekf": ref + 0.1, "dead_reckoning": ref * 0.9}
    path = plots.plot_trajectories(tmp_path / "sub" / "traj.png", t, ref, estimates,
                                   tank=(-3.0, 3.0, -3.0, 3.0), title="circle")
    assert path == str(tmp_path / "sub" / "traj.png")
    image = read_png(path)
    for key in ("grid", "ekf", "dead_reckoning"):
        # lines, not only their markers and legend handles (~200 px), carry the colour
        assert pixels_of(image, plots.ESTIMATOR_STYLES[key][1]) > 500, key
    assert pixels_of(image, "black") > 500
    # No reference: estimates alone still plot.
    read_png(plots.plot_trajectories(tmp_path / "noref.png", None, None, {"grid": ref}))


def test_plot_trajectories_rejects_bad_input(tmp_path):
    t = np.arange(5.0)
    xy = np.column_stack([t, t])
    bad = xy.copy()
    bad[2, 0] = np.nan
    with pytest.raises(ValueError, match=r"estimates\['ekf'\].*NaN"):
        plots.plot_trajectories(tmp_path / "x.png", t, xy, {"ekf": bad})
    with pytest.raises(ValueError, match="tank"):
        plots.plot_trajectories(tmp_path / "x.png", t, xy, {"ekf": xy}, tank=(1, 0, 0, 1))
    with pytest.raises(ValueError, match="xy_ref has 5 rows but its times have 4"):
        plots.plot_trajectories(tmp_path / "x.png", t[:4], xy, {"ekf": xy})
    assert not (tmp_path / "x.png").exists()


def test_plot_errors_and_differences(tmp_path):
    t = np.linspace(0.0, 100.0, 300)
    errors = {"grid": 0.01 * t, "ekf": 0.2 + 0.05 * np.sin(t / 5.0), "dead_reckoning": 0.02 * t}
    image = read_png(plots.plot_errors(tmp_path / "errors.png", t, errors, title="errors",
                                       distance_m=40.0))
    for key in errors:
        assert pixels_of(image, plots.ESTIMATOR_STYLES[key][1]) > 400, key
    diff_path = plots.plot_differences(tmp_path / "d" / "diff.png", None,
                                       {"grid vs dead reckoning": (t, 0.001 * t)})
    image = read_png(diff_path)
    assert pixels_of(image, plots.ESTIMATOR_STYLES["grid"][1]) > 50
    with pytest.raises(ValueError, match=r"errors\['grid'\] has 3 samples but its times have 300"):
        plots.plot_errors(tmp_path / "e.png", t, {"grid": [1.0, 2.0, 3.0]})
    with pytest.raises(ValueError, match="distance_m"):
        plots.plot_errors(tmp_path / "e.png", t, errors, distance_m=0.0)


def test_activity_snapshots_on_sheet_and_as_array(tmp_path):
    cells = sheet_cells()
    frames = bump_frames(cells, [(0.2, 0.3), (0.5, 0.4), (0.8, 0.5), (0.4, 0.6), (0.6, 0.2)])
    times = np.array([0.0, 5.0, 10.0, 15.0, 20.0])   # 5 panels: 2 rows, one incomplete
    top = "#fde725"   # viridis maximum (yellow): the bump peaks are drawn
    on_sheet = read_png(plots.plot_activity_snapshots(tmp_path / "a.png", times, frames, cells,
                                                      title="activity"))
    assert pixels_of(on_sheet, top, tol=0.06) > 20
    flat = read_png(plots.plot_activity_snapshots(tmp_path / "flat.png", times[:2],
                                                  frames[:2].reshape(2, -1), cells))
    assert pixels_of(flat, top, tol=0.06) > 20
    as_array = read_png(plots.plot_activity_snapshots(tmp_path / "img.png", times[:3], frames[:3]))
    assert pixels_of(as_array, top, tol=0.06) > 20


def test_activity_snapshots_reject_bad_input(tmp_path):
    cells = sheet_cells()
    frames = bump_frames(cells, [(0.2, 0.3), (0.5, 0.4)])
    with pytest.raises(ValueError, match="times has 3 entries but activities has 2 frames"):
        plots.plot_activity_snapshots(tmp_path / "a.png", [0.0, 1.0, 2.0], frames, cells)
    with pytest.raises(ValueError, match="cell_xy has 10 rows"):
        plots.plot_activity_snapshots(tmp_path / "a.png", [0.0, 1.0], frames, cells[:10])
    with pytest.raises(ValueError, match=r"\(k, ny, nx\)"):
        plots.plot_activity_snapshots(tmp_path / "a.png", [0.0, 1.0], frames.reshape(2, -1))
    frames[1, 3, 4] = np.nan
    with pytest.raises(ValueError, match="activities contains NaN"):
        plots.plot_activity_snapshots(tmp_path / "a.png", [0.0, 1.0], frames, cells)


@pytest.mark.skipif(importlib.util.find_spec("PIL") is None, reason="Pillow not installed")
def test_animate_activity_writes_gif(tmp_path):
    from PIL import Image

    cells = sheet_cells()
    frames = bump_frames(cells, [(0.2, 0.3), (0.5, 0.4), (0.8, 0.5)])
    path = plots.animate_activity(tmp_path / "g" / "activity.gif", [0.0, 1.0, 2.0], frames, cells)
    with open(path, "rb") as fh:
        assert fh.read(6) in (b"GIF89a", b"GIF87a")
    with Image.open(path) as gif:
        assert gif.n_frames == 3
        first = np.asarray(gif.convert("RGB"), dtype=float)
        gif.seek(2)
        last = np.asarray(gif.convert("RGB"), dtype=float)
    assert first.std() > 10.0
    assert np.abs(first - last).mean() > 0.5, "frames do not differ"


def test_animate_activity_without_pillow_warns_and_skips(tmp_path, monkeypatch):
    real_find_spec = importlib.util.find_spec

    def find_spec_without_pillow(name, *args, **kwargs):
        return None if name == "PIL" else real_find_spec(name, *args, **kwargs)

    monkeypatch.setattr(plots.importlib.util, "find_spec", find_spec_without_pillow)
    cells = sheet_cells()
    frames = bump_frames(cells, [(0.2, 0.3)])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert plots.animate_activity(tmp_path / "a.gif", [0.0], frames, cells) is None
    assert any("Pillow" in str(w.message) for w in caught)
    assert not (tmp_path / "a.gif").exists()


# --- figures a navigator reads at a glance (issue 19, item 7) ----------------------------------

@pytest.fixture
def drawn(monkeypatch):
    """The figures the plot functions build, drawn (not cleared) instead of saved."""
    figures = []

    def keep(fig, path, **_):
        fig.canvas.draw()
        figures.append(fig)
        return str(path)

    monkeypatch.setattr(plots, "_save", keep)
    return figures


def _lines_of(ax, colour):
    return [ln for ln in ax.get_lines() if len(ln.get_xdata()) > 2
            and np.allclose(to_rgb(ln.get_color()), to_rgb(colour))]


def test_trajectory_title_fits_and_grid_ekf_stay_distinct(tmp_path, drawn):
    t = np.linspace(0.0, 100.0, 400)
    ref = np.column_stack([t, 5.0 * np.sin(t / 10.0)])
    title = "est1: estimates against dead reckoning (metrics: at the withheld fixes) and more words"
    ekf = ref.copy()
    ekf[200:] += 50.0   # a jump: its note makes the legend label longer
    plots.plot_trajectories(tmp_path / "t.png", t, ref, {"grid cells": ref + 0.01, "EKF": ekf,
                                                         "grid-Kalman fusion": ekf + 0.1, "smoother": ekf},
                            title=title, reference_label="dead reckoning")
    fig = drawn[-1]
    box = fig.bbox
    for legend in fig.legends + [a.get_legend() for a in fig.axes if a.get_legend()]:
        ext = legend.get_window_extent()
        assert box.x0 <= ext.x0 and ext.x1 <= box.x1 and box.y0 <= ext.y0 and ext.y1 <= box.y1
    texts = [x for x in fig.texts + [a.title for a in fig.axes] if x.get_text()]
    assert texts and "".join(x.get_text() for x in texts).replace("\n", " ").startswith("est1:")
    for text in texts:
        ext = text.get_window_extent()
        assert ext.x0 >= box.x0 and ext.x1 <= box.x1 and ext.y1 <= box.y1, text.get_text()
        for legend in fig.legends:   # and no legend over the title
            assert not ext.overlaps(legend.get_window_extent())
    ax = fig.axes[0]
    (grid,) = _lines_of(ax, plots.ESTIMATOR_STYLES["grid"][1])
    (ekf,) = _lines_of(ax, plots.ESTIMATOR_STYLES["ekf"][1])
    assert (grid.get_linestyle(), grid.get_linewidth()) != (ekf.get_linestyle(), ekf.get_linewidth())
    # the wider one underneath, so the narrower one on top leaves it visible
    wide, narrow = sorted((grid, ekf), key=lambda ln: -ln.get_linewidth())
    assert wide.get_linewidth() >= 1.8 * narrow.get_linewidth() and wide.get_zorder() < narrow.get_zorder()


def test_trajectory_jumps_are_not_drawn_as_lines(tmp_path, drawn):
    t = np.linspace(0.0, 100.0, 400)
    ekf = np.column_stack([t * 0.5, np.zeros_like(t)])
    ekf[200:] += [-80.0, 60.0]   # a re-localisation: one step of 100 m, steps of 0.125 m otherwise
    plots.plot_trajectories(tmp_path / "t.png", None, None, {"ekf": ekf})
    (line,) = _lines_of(drawn[-1].axes[0], plots.ESTIMATOR_STYLES["ekf"][1])
    xy = np.column_stack([line.get_xdata(), line.get_ydata()]).astype(float)
    steps = np.hypot(*np.diff(xy, axis=0).T)
    assert np.nanmax(steps) < 1.0          # no straight line across the jump
    assert np.count_nonzero(np.isnan(xy[:, 0])) == 1
    assert np.isfinite(ekf).all()          # the estimate itself is unchanged


def test_fix_markers_distinct_and_outliers_at_the_edge(tmp_path, drawn):
    t = np.linspace(0.0, 100.0, 400)
    path = np.column_stack([t, 0.2 * t])
    wild = path.copy()
    wild[100] = [5000.0, -4000.0]         # one outlying sample of an estimate
    fixes = {"accepted": path[::50], "rejected": np.vstack([path[7:9], [[9000.0, 9000.0]]]),
             "withheld": path[3::4]}
    plots.plot_trajectories(tmp_path / "t.png", None, None, {"grid": path, "ekf": wild}, fixes=fixes,
                            fixes_by="grid cells")
    ax = drawn[-1].axes[0]
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    assert x1 < 500.0 and y0 > -500.0 and y1 < 500.0   # limits from robust percentiles
    marks = {}
    for ln in ax.get_lines():
        for category, (label, *_rest) in plots.FIX_STYLES.items():
            if ln.get_label().startswith(label):
                marks[category] = ln
    assert set(marks) == {"accepted", "rejected", "withheld"}
    styles = {c: (ln.get_marker(), to_rgb(ln.get_color())) for c, ln in marks.items()}
    assert len(set(styles.values())) == 3 and len({m for m, _ in styles.values()}) == 3
    assert marks["accepted"].get_markersize() >= 6 and marks["rejected"].get_markersize() >= 6
    grid_lines = _lines_of(ax, plots.ESTIMATOR_STYLES["grid"][1])
    assert marks["accepted"].get_zorder() > max(ln.get_zorder() for ln in grid_lines)
    # the rejected fix far outside is drawn on the edge of the view, not dropped and not stretching it
    edge = [ln for ln in ax.get_lines() if not ln.get_clip_on() and len(ln.get_xdata()) == 1]
    assert len(edge) == 1
    ex, ey = float(edge[0].get_xdata()[0]), float(edge[0].get_ydata()[0])
    assert x0 <= ex <= x1 and y0 <= ey <= y1
    assert ex == pytest.approx(x1, abs=1e-6) or ey == pytest.approx(y1, abs=1e-6)


def _rug_segments(ax):
    segs = [s for c in ax.collections if hasattr(c, "get_segments")
            and c.get_transform() == ax.get_xaxis_transform() for s in c.get_segments()]
    return np.array(segs)


def test_error_plot_rug_at_the_edge_cdf_panel_and_envelopes(tmp_path, drawn):
    t = np.linspace(10.0, 110.0, 300)
    errors = {"grid": 0.5 + 0.01 * (t - 10), "ekf": 0.2 + 0.05 * np.sin(t / 5.0)}
    fix_times = {"used": t[::30], "withheld": np.r_[-200.0, t[::2], 900.0]}
    plots.plot_errors(tmp_path / "e.png", t, errors, fix_times=fix_times, t0=10.0,
                      envelopes={"grid": 2.0 + 0 * t})
    fig = drawn[-1]
    main = fig.axes[0]
    assert main.get_xlim() == pytest.approx((0.0, 100.0))      # fix times do not stretch the axis
    segs = _rug_segments(main)
    assert len(segs) == 10 + 150
    assert segs[:, :, 1].min() == 0.0 and segs[:, :, 1].max() <= 0.06   # thin, on the bottom edge
    used = [c for c in main.collections if c.get_gid() == "fix rug:used"][0]
    withheld = [c for c in main.collections if c.get_gid() == "fix rug:withheld"][0]
    assert withheld.get_alpha() <= 0.4 and used.get_zorder() > withheld.get_zorder()
    assert main.get_ylim()[1] < 2.0       # the axis follows the errors, not the envelope
    (env,) = [ln for ln in main.get_lines() if ln.get_gid() == "2-sigma:grid"]
    assert np.allclose(env.get_ydata(), 2.0)
    cdf = [a for a in fig.axes if a.get_ylabel().startswith("fraction of samples")]
    assert len(cdf) == 1
    steps = [ln for ln in cdf[0].get_lines() if len(ln.get_xdata()) > 2]
    assert len(steps) == 2
    y = np.asarray(steps[0].get_ydata(), dtype=float)
    assert y[-1] == pytest.approx(1.0) and np.all(np.diff(y) >= 0)
    with pytest.raises(ValueError, match=r"envelopes\['dr'\] has no error series"):
        plots.plot_errors(tmp_path / "e.png", t, errors, envelopes={"dr": t})
    with pytest.raises(ValueError, match=r"envelopes\['grid'\] must be >= 0"):
        plots.plot_errors(tmp_path / "e.png", t, errors, envelopes={"grid": -t})


def test_fusion_plot_fix_ticks_at_the_edge(tmp_path, drawn):
    t = np.linspace(0.0, 100.0, 201)
    plots.plot_fusion_states(tmp_path / "f.png", t, np.radians(2) * (1 - np.exp(-t / 20)),
                             np.full(201, 1e-4), 0.005 * np.ones(201), np.full(201, 1e-6),
                             fix_times={"used": np.r_[t[::20], 400.0], "withheld": np.r_[-50.0, t[5::20]]})
    for ax in drawn[-1].axes:
        assert ax.get_xlim() == pytest.approx((0.0, 100.0))
        segs = _rug_segments(ax)
        assert len(segs) == 11 + 10
        assert segs[:, :, 1].min() == 0.0 and segs[:, :, 1].max() <= 0.06
