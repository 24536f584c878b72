"""Markdown report of the estimator comparison: metrics table, figures and notes.

Consumes the metrics document of :mod:`gridnav.metrics` (shape
{"<scenario>": {"grid": M, "ekf": M, "dead_reckoning": M, "grid_vs_dead_reckoning_pct": x}}).
Pure Python; no dependency on the compiled core or on matplotlib.
"""
from __future__ import annotations

import math
import os
from typing import Mapping, Optional, Sequence

from .metrics import CONSISTENCY_KEY, DIVERGENCE_KEY, ESTIMATOR_KEYS, OUTLIERS_KEY
from .outputs import display_path, write_text

#: Display names of the estimator keys.
ESTIMATOR_LABELS = {"grid": "grid cells", "ekf": "EKF", "fusion": "grid-Kalman fusion",
                    "smoothed": "smoother (RTS over the fusion)", "dead_reckoning": "dead reckoning"}
#: Shown for a value that is absent or undefined (None).
MISSING = "—"
#: File extensions embedded as images in the report (others are listed as links).
IMAGE_EXTENSIONS = (".png", ".gif", ".jpg", ".jpeg", ".svg")

_COLUMNS = ("scenario", "estimator", "RMSE [m]", "max [m]", "final [m]",
            "drift [% of distance]", "distance [m]", "grid vs DR [% of distance]")
_ALIGN = (":---", ":---", "---:", "---:", "---:", "---:", "---:", "---:")


def _number(value) -> Optional[float]:
    if value is None or isinstance(value, bool):
        return None
    try:
        v = float(value)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def format_metres(value) -> str:
    """Metres with 3 decimals (millimetre resolution), e.g. 1.234; MISSING if None/NaN."""
    v = _number(value)
    return MISSING if v is None else f"{v:.3f}"


def format_percent(value) -> str:
    """Percentage with 3 significant figures without exponent (12.3, 0.0123, 1234);
    MISSING if None/NaN."""
    v = _number(value)
    if v is None:
        return MISSING
    if v == 0.0:
        return "0.00"
    decimals = max(0, 2 - int(math.floor(math.log10(abs(v)))))
    text = f"{v:.{decimals}f}"
    # Rounding can add a digit (9.996 -> 10.00); recompute from the rounded value.
    rounded = float(text)
    if rounded != 0.0:
        decimals = max(0, 2 - int(math.floor(math.log10(abs(rounded)))))
        text = f"{rounded:.{decimals}f}"
    return text


def _cell(text: str) -> str:
    """Escape characters that would break a Markdown table cell."""
    return str(text).replace("\\", "\\\\").replace("|", "\\|").replace("\n", " ")


def _estimator_keys(entry: Mapping) -> list:
    """Known estimators in report order, then any other dict-valued keys sorted."""
    known = [k for k in ESTIMATOR_KEYS if k in entry]
    extra = sorted(k for k, v in entry.items()
                   if k not in ESTIMATOR_KEYS and k != CONSISTENCY_KEY and isinstance(v, Mapping))
    return known + extra


def metrics_markdown_table(doc: Mapping) -> str:
    """Markdown table with one row per scenario x estimator (scenarios sorted by name,
    estimators in the order grid cells, EKF, dead reckoning).

    Columns: scenario, estimator, RMSE [m], max [m], final [m], drift [% of distance],
    distance [m], grid vs DR [% of distance]. The last is a per-scenario figure (max
    difference of grid cells from dead reckoning over the run) and is shown on the grid-cell
    row only. Metres have 3 decimals, percentages 3 significant figures; absent or
    undefined values show as "—". Returns the table text ending in a newline.
    """
    if not isinstance(doc, Mapping):
        raise ValueError(f"doc must be a mapping scenario -> entry, got {type(doc).__name__}")
    lines = ["| " + " | ".join(_COLUMNS) + " |", "|" + "|".join(_ALIGN) + "|"]
    for scenario in sorted(doc):
        entry = doc[scenario]
        if not isinstance(entry, Mapping):
            raise ValueError(f"doc[{scenario!r}] must be a mapping estimator -> metrics, "
                             f"got {type(entry).__name__}")
        for key in _estimator_keys(entry):
            m = entry[key]
            divergence = format_percent(entry.get(DIVERGENCE_KEY)) if key == "grid" else MISSING
            row = (
                _cell(scenario),
                _cell(ESTIMATOR_LABELS.get(key, key)),
                format_metres(m.get("rmse_m")),
                format_metres(m.get("max_error_m")),
                format_metres(m.get("final_error_m")),
                format_percent(m.get("drift_pct")),
                format_metres(m.get("distance_m")),
                divergence,
            )
            lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def consistency_markdown_table(doc: Mapping) -> str:
    """Markdown table of the entries' "consistency" (gridnav.metrics.consistency): scenario,
    estimator, average NEES (2 degrees of freedom: ideal 2), share inside the 95 % ellipse,
    samples. "" when no entry has one."""
    lines = []
    for scenario in sorted(doc):
        entry = doc[scenario]
        table = entry.get(CONSISTENCY_KEY) if isinstance(entry, Mapping) else None
        if not isinstance(table, Mapping):
            continue
        for key in [k for k in ESTIMATOR_KEYS if k in table]:
            c = table[key]
            nees = _number(c.get("nees"))
            inside = _number(c.get("in_95_pct"))
            lines.append("| " + " | ".join((
                _cell(scenario), _cell(ESTIMATOR_LABELS.get(key, key)),
                MISSING if nees is None else f"{nees:.3g}",
                MISSING if inside is None else f"{inside:.1f}",
                str(int(c.get("samples", 0))))) + " |")
    if not lines:
        return ""
    head = ["| scenario | estimator | average NEES (ideal 2) | inside 95 % ellipse [%] | samples |",
            "|---|---|---:|---:|---:|"]
    return "\n".join(head + lines) + "\n"


_DIST_COLUMNS = ("scenario", "estimator", "median [m]", "p95 [m]", "within 1 m [%]", "within 2 m [%]",
                 "within 5 m [%]", "reference outliers")


def distribution_markdown_table(doc: Mapping) -> str:
    """Markdown table of the error distribution (median, 95th percentile, share of errors within 1,
    2 and 5 m) per scenario x estimator, and the number of flagged reference outliers (on the
    grid-cell row; reference points only); "" when no entry has these figures."""
    lines = []
    for scenario in sorted(doc):
        entry = doc[scenario]
        if not isinstance(entry, Mapping):
            continue
        for key in _estimator_keys(entry):
            m = entry[key]
            if not isinstance(m, Mapping) or "median_error_m" not in m:
                continue
            outliers = entry.get(OUTLIERS_KEY)
            row = (_cell(scenario), _cell(ESTIMATOR_LABELS.get(key, key)),
                   format_metres(m.get("median_error_m")), format_metres(m.get("p95_error_m")),
                   format_percent(m.get("within_1m_pct")), format_percent(m.get("within_2m_pct")),
                   format_percent(m.get("within_5m_pct")),
                   str(int(outliers)) if key == "grid" and outliers is not None else MISSING)
            lines.append("| " + " | ".join(row) + " |")
    if not lines:
        return ""
    head = ["| " + " | ".join(_DIST_COLUMNS) + " |", "|" + "|".join((":---", ":---") + ("---:",) * 6) + "|"]
    return "\n".join(head + lines) + "\n"


def _relative(artefact, out_dir: str) -> str:
    path = os.fspath(artefact)
    if os.path.isabs(path):
        path = os.path.relpath(path, os.path.abspath(out_dir))
    elif not os.path.exists(os.path.join(out_dir, path)) and os.path.exists(path):
        # Given relative to the current directory (e.g. a path a plot function returned).
        path = os.path.relpath(os.path.abspath(path), os.path.abspath(out_dir))
    return path.replace(os.sep, "/")


def _caption(rel_path: str) -> str:
    stem = os.path.splitext(os.path.basename(rel_path))[0]
    return stem.replace("_", " ").replace("-", " ")


def write_report(out_dir, doc: Mapping, artefacts: Sequence = (), notes: Sequence[str] = (),
                 *, title: str = "gridnav estimator comparison", warnings: Sequence[str] = (),
                 failures: Sequence = ()) -> str:
    """Write `out_dir`/report.md and return its path (str). Creates `out_dir`.

    Contents: title; "Warnings" (one bullet per warning: results that may be wrong, such as a
    clock jump the reader worked around) and "Failed inputs" (``(input, reason)`` pairs: logs
    that gave no result), both first so they are not missed; the metrics table
    (:func:`metrics_markdown_table`) with a legend of its columns; "Figures": each artefact
    with an image extension embedded as a Markdown image, others listed as links, all with
    paths relative to `out_dir` (absolute paths are converted; a relative path is taken as
    relative to `out_dir` if it exists there, else as relative to the current directory if it
    exists there, else kept as given);
    "Notes": one bullet per note.
    """
    out_dir = os.fspath(out_dir)
    os.makedirs(out_dir, exist_ok=True)
    parts = [f"# {title}", ""]
    if warnings:
        parts += ["## Warnings", ""] + [f"- WARNING: {w}" for w in map(str, warnings)] + [""]
    if failures:
        parts += ["## Failed inputs", "", "No result was written for these:", ""]
        parts += [f"- `{source}`: {reason}" for source, reason in failures] + [""]
    parts += ["## Metrics", "", metrics_markdown_table(doc).rstrip("\n"), "",
             "RMSE, max and final are position errors against the reference: a trajectory (the truth) "
             "interpolated to the estimate times, or, without one, the position fixes withheld with "
             "--fix-period, against which the estimates are compared at the fixes' own times (the "
             "fixes' noise is part of those errors; the notes say which reference a run has); drift "
             "is the final error as a percentage of the distance travelled. Without a reference only "
             "the distance (dead-reckoning path length) is known. *grid vs DR* is the largest distance "
             "between the grid-cell and the "
             "dead-reckoning estimates over the run, as a percentage of the distance travelled: "
             f"what the network itself adds to the integrated velocity. \"{MISSING}\" marks a "
             "value that is not defined for that row.", ""]
    distribution = distribution_markdown_table(doc)
    if distribution:
        parts += ["### Error distribution", "", distribution.rstrip("\n"), "",
                  "The median and 95th percentile of the same errors and the share of them within 1, 2 and 5 m. "
                  "With withheld fixes as the reference, fixes far from every estimate and from where their "
                  "neighbours put them are flagged as outliers of the reference: counted here and left out of "
                  "max (only of max).", ""]
    consistency = consistency_markdown_table(doc)
    if consistency:
        parts += ["## Covariance consistency", "", consistency.rstrip("\n"), "",
                  "NEES: the position error's normalised squared length e^T S^-1 e against the reference, "
                  "with S the estimator's published covariance (plus the fix's own covariance where the "
                  "reference is withheld fixes); for an honest covariance it averages 2 and 95 % of the "
                  "samples lie inside the 95 % ellipse (NEES <= 5.99). Larger: overconfident.", ""]
    artefacts = list(artefacts)
    if artefacts:
        parts += ["## Figures", ""]
        for artefact in artefacts:
            rel = _relative(artefact, out_dir)
            caption = _caption(rel)
            if rel.lower().endswith(IMAGE_EXTENSIONS):
                parts += [f"![{caption}]({rel})", ""]
            else:
                parts += [f"- [{caption}]({rel})", ""]
    notes = [str(n) for n in notes]
    if notes:
        parts += ["## Notes", ""]
        parts += [f"- {note}" for note in notes]
        parts.append("")
    path = os.path.join(out_dir, "report.md")
    return write_text(path, display_path("\n".join(parts).rstrip("\n") + "\n"))
