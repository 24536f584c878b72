"""Rate maps, autocorrelograms and grid scores of recorded cells, written as PNGs and JSON.

Used by ``gridnav ratemap`` and ``gridnav demo``; works on any trajectory and any
:class:`~gridnav.analysis.recording.ActivityRecord`-like activity (positions (n, 2) m, world
ENU; activity (n, K); dt (n,) s).
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import List, Optional, Sequence, Tuple

import numpy as np

from .figures import plot_cells
from .gridness import GridScore, grid_score
from .ratemap import Autocorrelogram, RateMap, autocorrelogram, rate_map
from .recording import ActivityRecord

__all__ = ["CellMaps", "analyse_cells", "write_cell_maps", "write_module_cell_maps", "expected_spacing_m",
           "module_label", "GRIDNESS_VARIANT", "MAX_OVERVIEW_CELLS"]

GRIDNESS_VARIANT = "min(r60, r120) - max(r30, r90, r150) (Sargolini et al. 2006)"
#: An overview figure holds at most this many cells (each cell also gets its own PNG).
MAX_OVERVIEW_CELLS = 6


@dataclass
class CellMaps:
    """Maps and scores of K cells: maps (RateMap, K cells), autocorrelograms and scores (K each),
    cells (K,) flat indices, parameters (dict of what was used)."""

    maps: RateMap
    autocorrelograms: List[Autocorrelogram]
    scores: List[GridScore]
    cells: np.ndarray
    parameters: dict = field(default_factory=dict)


def analyse_cells(position, record: ActivityRecord, *, bin_size: float = 0.05, smoothing: float = 0.05,
                  min_occupancy: float = 0.0, min_overlap: int = 20,
                  extent: Optional[Sequence[float]] = None) -> CellMaps:
    """Rate map (see :func:`rate_map`), autocorrelogram and :func:`grid_score` of each recorded cell.

    position: (n, 2) metres, world ENU, the trajectory the maps are drawn over (the record's own
    position, or a reference at the record's times); record: the cells' activity and dt.
    """
    maps = rate_map(position, record.activity, record.dt, bin_size=bin_size, smoothing=smoothing, extent=extent,
                    min_occupancy=min_occupancy)
    acs = [autocorrelogram(maps.cell(k), min_overlap=min_overlap) for k in range(maps.n_cells)]
    scores = [grid_score(ac) for ac in acs]
    params = {"bin_size_m": maps.bin_size, "smoothing_m": maps.smoothing,
              "smoothing_kind": "Gaussian standard deviation",
              "min_occupancy_s": maps.min_occupancy, "min_overlap_bins": int(min_overlap),
              "extent_m": list(maps.extent), "gridness_variant": GRIDNESS_VARIANT,
              "annulus": "central field (radial mean < 0.1 or first minimum) to the six nearest peaks + that radius",
              "unvisited_bins": "NaN; smoothing normalized by the smoothed occupancy"}
    return CellMaps(maps=maps, autocorrelograms=acs, scores=scores, cells=np.asarray(record.cells), parameters=params)


def _num(v):
    return None if v is None or not math.isfinite(float(v)) else float(v)


def write_cell_maps(out_dir, result: CellMaps, record: ActivityRecord, *, nx: int, title: str = "",
                    path_xy=None, predicted: bool = True, info: Optional[dict] = None,
                    per_cell: bool = True, json_name: str = "scores.json",
                    overview_name: str = "ratemaps.png", own_positions: bool = True) -> tuple:
    """Write cell_<j>.png per cell (rate map + autocorrelogram), an overview of up to
    MAX_OVERVIEW_CELLS cells and a JSON of the scores into out_dir; returns (doc, files).

    nx: cells per sheet row (to report ix, iy); path_xy: (n, 2) m drawn faintly; predicted:
    overlay the field centres predicted from each cell's sheet position (valid in the frame of
    the record's own positions); info: merged into the JSON document (source, configuration);
    own_positions: the maps are drawn over the record's own positions (expected spacing gamma),
    else over positions in the input's frame (truth, dead reckoning: expected spacing 1/alpha).
    One module's cells; :func:`write_module_cell_maps` writes several modules' together.
    """
    return write_module_cell_maps(out_dir, [(result, record)], nx=nx, title=title, path_xy=path_xy,
                                  predicted=predicted, info=info, per_cell=per_cell, json_name=json_name,
                                  overview_name=overview_name, own_positions=own_positions, name_modules=False)


def expected_spacing_m(record: ActivityRecord, own_positions: bool = True) -> float:
    """The spacing (m) the record's fields should have: gamma over its own positions, else 1/alpha."""
    return record.field_spacing_m if own_positions else record.input_spacing_m


def module_label(record: ActivityRecord, own_positions: bool = True) -> str:
    """'module 1: expected 1.41 m, 35.8 deg' (spacing and orientation -beta_m mod 60 deg)."""
    return (f"module {record.module}: expected {expected_spacing_m(record, own_positions):.2f} m, "
            f"{math.degrees(record.field_orientation_rad):.1f}\u00b0")


def _stack(maps: Sequence[RateMap]) -> RateMap:
    """One RateMap of all cells of several maps over the same bins (occupancy of the first)."""
    first = maps[0]
    for m in maps[1:]:
        if m.rate.shape[-2:] != first.rate.shape[-2:] or not (np.allclose(m.x_edges, first.x_edges)
                                                             and np.allclose(m.y_edges, first.y_edges)):
            raise ValueError("the modules' maps must share their bins to go into one figure: give analyse_cells "
                             "the same extent and bin_size for every module")
    rates = [m.rate[None] if m.rate.ndim == 2 else m.rate for m in maps]
    rate = np.concatenate(rates)
    return RateMap(rate[0] if len(rate) == 1 else rate, first.occupancy, first.x_edges, first.y_edges,
                   first.bin_size, first.smoothing, first.min_occupancy)


def write_module_cell_maps(out_dir, groups: Sequence[Tuple[CellMaps, ActivityRecord]], *, nx: int,
                           title: str = "", path_xy=None, predicted: bool = True, info: Optional[dict] = None,
                           per_cell: bool = True, json_name: str = "scores.json",
                           overview_name: str = "ratemaps.png", own_positions: bool = True,
                           name_modules: bool = True) -> tuple:
    """Maps, figures and scores of the cells of one or more grid modules; returns (doc, files).

    groups: (CellMaps, ActivityRecord) per module, the maps of each over the same bins when they
    are to share an overview. Files in out_dir: per cell (per_cell) a rate map + autocorrelogram
    PNG, ``module<m>_cell_<j>.png`` (name_modules) or ``cell_<j>.png``, j the index within the
    module; an overview: ``overview_name`` with every cell when there are 2 .. MAX_OVERVIEW_CELLS
    of them (or one and no per-cell figure), else one ``<stem>_module<m>.png`` per module of 2 ..
    MAX_OVERVIEW_CELLS cells; and ``json_name``: per cell module, cell (within the module),
    flat_cell (m nx ny + j, the estimator's record_cells number), ix, iy, the grid scores
    (gridness, spacing_m, orientation_rad ...), expected_spacing_m (gamma over the record's own
    positions, 1/alpha_m otherwise, see own_positions), expected_orientation_rad / _deg
    (-beta_m mod 60 deg), spacing_error_pct (100 (measured - expected) / expected),
    orientation_error_deg (measured - expected, wrapped to [-30, 30) deg), peak_rate.
    nx: cells per sheet row; name_modules: name the module in the file names and panel titles
    (False: one module's files as write_cell_maps names them).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if not groups:
        raise ValueError("groups must hold at least one (CellMaps, ActivityRecord) pair")
    files: List[str] = []
    note = "; orange +: predicted field centres" if predicted else ""
    full_title = (title + note) if title else note.lstrip("; ")
    cells_doc = []
    panels = []  # (group index, k, label, centres)
    for g, (result, record) in enumerate(groups):
        k = result.maps.n_cells
        spacing = expected_spacing_m(record, own_positions)
        orientation = record.field_orientation_rad
        for j in range(k):
            cell = int(result.cells[j])
            label = f"cell {cell} (ix {cell % nx}, iy {cell // nx})"
            if name_modules:
                label = (f"module {record.module}, {label}\n"
                         f"expected {spacing:.2f} m, {math.degrees(orientation):.1f}\u00b0")
            centres = record.field_centres(j, result.maps.extent) if predicted else None
            panels.append((g, j, label, centres))
            name = f"module{record.module}_cell_{cell}.png" if name_modules else f"cell_{cell}.png"
            score = result.scores[j]
            if per_cell:
                cell_title = full_title
                if name_modules:
                    cell_title = (f"{module_label(record, own_positions)}\n{full_title}" if full_title
                                  else module_label(record, own_positions))
                files.append(plot_cells(out / name, result.maps.cell(j), [label], [result.autocorrelograms[j]],
                                        [score], title=cell_title, path_xy=path_xy,
                                        centres=None if centres is None else [centres]))
            entry = {"cell": cell, "ix": cell % nx, "iy": cell // nx, "module": int(record.module),
                     "flat_cell": cell + int(record.flat_offset)}
            entry.update(score.as_dict())
            entry["expected_spacing_m"] = float(spacing)
            entry["expected_orientation_rad"] = float(orientation)
            entry["expected_orientation_deg"] = math.degrees(orientation)
            measured = score.spacing_m
            entry["spacing_error_pct"] = (_num(100.0 * (measured - spacing) / spacing) if math.isfinite(measured)
                                          else None)
            if math.isfinite(score.orientation_rad):
                wrapped = (score.orientation_rad - orientation + math.pi / 6) % (math.pi / 3) - math.pi / 6
                entry["orientation_error_deg"] = math.degrees(wrapped)
            else:
                entry["orientation_error_deg"] = None
            finite = result.maps.cell(j).rate[np.isfinite(result.maps.cell(j).rate)]
            entry["peak_rate"] = _num(finite.max()) if finite.size else None
            if per_cell:
                entry["figure"] = name
            cells_doc.append(entry)

    def overview(path, chosen):
        maps = _stack([groups[g][0].maps.cell(j) for g, j, _, _ in chosen])
        acs = [groups[g][0].autocorrelograms[j] for g, j, _, _ in chosen]
        scores = [groups[g][0].scores[j] for g, j, _, _ in chosen]
        centres = None if not predicted else [c for _, _, _, c in chosen]
        return plot_cells(path, maps, [lab for _, _, lab, _ in chosen], acs, scores, title=full_title,
                          path_xy=path_xy, centres=centres)

    total = len(panels)
    if 1 < total <= MAX_OVERVIEW_CELLS or (total == 1 and not per_cell):
        files.append(overview(out / overview_name, panels))
    elif total > MAX_OVERVIEW_CELLS and len(groups) > 1:
        stem, suffix = Path(overview_name).stem, Path(overview_name).suffix or ".png"
        for g, (_, record) in enumerate(groups):
            chosen = [p for p in panels if p[0] == g]
            if 1 < len(chosen) <= MAX_OVERVIEW_CELLS or (len(chosen) == 1 and not per_cell):
                files.append(overview(out / f"{stem}_module{record.module}{suffix}", chosen))
    doc = dict(info or {})
    doc["parameters"] = {**doc.get("parameters", {}), **groups[0][0].parameters}
    doc["coverage"] = _num(groups[0][0].maps.coverage)
    doc["cells"] = cells_doc
    (out / json_name).write_text(json.dumps(doc, indent=2, sort_keys=False, default=_json_default, allow_nan=False))
    files.append(str(out / json_name))
    return doc, files


def _json_default(value):
    if isinstance(value, np.generic):
        return _num(value) if isinstance(value, np.floating) else value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, float):
        return _num(value)
    return str(value)
