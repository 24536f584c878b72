"""Named simulator scenarios: the Scenario dataclass, TOML reading/writing and checks.

A scenario file is TOML (read and written by gridnav.tomlfile)::

    name = "circle"                 # optional, defaults to the file stem
    description = "..."
    base = "circle"                 # optional: start from a built-in scenario
    seed = 1
    duration_s = 60.0               # optional: absent = until the mission is complete
    dt_s = 0.01
    truth_rate_hz = 50.0
    tank = [-3.0, 3.0, -2.0, 2.0]   # xmin, xmax, ymin, ymax [m]; absent or [] = no tank
    datum_lat_deg = 47.6            # WGS-84 datum of the local ENU frame (GPS fixes, bags)
    datum_lon_deg = -122.35

    [initial]      # InitialState     [path]        # PathConfig
    [vehicle]      # VehicleParams    [controller]  # ControllerParams
    [disturbance]  # DisturbanceParams
    [dvl]          # DvlParams        [imu]         # ImuParams
    [dive]         # DiveParams (depth profile; off by default)
    [usbl]         # UsblParams       [gps]         # GpsParams
    [depth_sensor] # DepthSensorParams                (all three off by default)

Every key is optional (the dataclass default applies); unknown keys, wrong types and
out-of-range values raise ValueError naming the dotted key. The built-in scenarios live
in gridnav/scenarios/*.toml.
"""
from __future__ import annotations

import copy
import math
import os
from dataclasses import dataclass, field, fields, asdict
from pathlib import Path
from typing import Any, Dict, Optional, Tuple, Union

from ..tomlfile import dumps_toml, read_toml
from . import params as P
from .params import (ControllerParams, DepthSensorParams, DisturbanceParams, DiveParams,
                     DvlParams, GpsParams, ImuParams, InitialState, PathConfig, UsblParams,
                     VehicleParams, param, validate_section)
from .vehicle import top_speeds
from .water import wavenumber

BUILTIN_DIR = Path(__file__).resolve().parent.parent / "scenarios"


@dataclass
class Scenario:
    """A complete simulation setup. Nested sections: see gridnav.sim.params.

    tank: (xmin, xmax, ymin, ymax) in metres, world ENU, or None (open water); used for
    plots and to check that the path fits. duration_s None means "until the mission is
    complete" (circle laps flown, last waypoint reached), capped at 3x the nominal time
    plus 60 s.
    """

    name: str = param("custom", "", "scenario name (SensorLog.name)", kind=P.STR)
    description: str = param("", "", "one-line description", kind=P.STR)
    seed: int = param(0, "", "seed of all random streams", kind=P.INT, lo=0, hi=2**32 - 1)
    duration_s: Optional[float] = param(None, "s", "simulated time; absent: until the mission "
                                        "is complete", kind=P.OPT_FLOAT, lo=0.1, hi=1e6)
    dt_s: float = param(0.01, "s", "fixed RK4 step", lo=1e-3, hi=0.05)
    truth_rate_hz: float = param(50.0, "Hz", "rate of the truth trajectory", lo=1.0, hi=1000.0)
    tank: Optional[Tuple[float, float, float, float]] = param(None, "m", "tank outline "
                                                              "(xmin, xmax, ymin, ymax)",
                                                              kind=P.BOX)
    datum_lat_deg: float = param(0.0, "deg", "WGS-84 latitude of the ENU origin (GPS fixes, "
                                 "NavSatFix in bags); set per scenario", lo=-89.0, hi=89.0)
    datum_lon_deg: float = param(0.0, "deg", "WGS-84 longitude of the ENU origin", lo=-180.0,
                                 hi=180.0)
    datum_alt_m: float = param(0.0, "m", "WGS-84 ellipsoidal height of the ENU origin (the "
                               "still water surface)", lo=-1000.0, hi=10000.0)
    initial: InitialState = field(default_factory=InitialState)
    path: PathConfig = field(default_factory=PathConfig)
    vehicle: VehicleParams = field(default_factory=VehicleParams)
    controller: ControllerParams = field(default_factory=ControllerParams)
    disturbance: DisturbanceParams = field(default_factory=DisturbanceParams)
    dvl: DvlParams = field(default_factory=DvlParams)
    imu: ImuParams = field(default_factory=ImuParams)
    dive: DiveParams = field(default_factory=DiveParams)
    usbl: UsblParams = field(default_factory=UsblParams)
    gps: GpsParams = field(default_factory=GpsParams)
    depth_sensor: DepthSensorParams = field(default_factory=DepthSensorParams)

    def validate(self) -> "Scenario":
        """Check ranges and cross-field constraints; raise ValueError naming the key."""
        validate_section("", self)
        for section in P.SECTIONS:
            validate_section(section, getattr(self, section))
        _validate_cross(self)
        return self

    def to_dict(self) -> Dict[str, Any]:
        """Plain dict (tuples as lists), the same layout as the TOML file."""
        def plain(x):
            if isinstance(x, (list, tuple)):
                return [plain(i) for i in x]
            if isinstance(x, dict):
                return {k: plain(v) for k, v in x.items()}
            return x
        return plain(asdict(self))

    def to_toml(self) -> str:
        """TOML text that load_scenario reads back into an equal Scenario (unset optional
        fields, None, are left out and named in a comment)."""
        return dumps_toml(self.to_dict())

    def __str__(self) -> str:
        return self.to_toml()


def _scalar_fields(cls) -> Dict[str, Any]:
    return {f.name: f for f in fields(cls) if "kind" in f.metadata}


def builtin_scenarios() -> list:
    """Names of the built-in scenarios (files gridnav/scenarios/*.toml), sorted."""
    return sorted(p.stem for p in BUILTIN_DIR.glob("*.toml"))


def load_scenario(name_or_path: Union[str, os.PathLike],
                  overrides: Optional[Dict[str, Any]] = None) -> Scenario:
    """A built-in scenario by name, or a TOML file by path, with optional overrides.

    overrides: dotted keys, e.g. {"duration_s": 60, "seed": 3, "dvl.noise_std": 0.01}, or
    nested dicts {"dvl": {"noise_std": 0.01}}; None clears an optional field (tank,
    duration_s). Raises FileNotFoundError (naming the path and the built-ins) and
    ValueError (TOML syntax with the path, unknown keys with the allowed ones, wrong types,
    out-of-range values with the dotted key).
    """
    data, source = _read_with_base(str(name_or_path), seen=())
    data.setdefault("name", _default_name(source))
    scenario = _build(data, source)
    if overrides:
        scenario = apply_overrides(scenario, overrides)
    try:
        return scenario.validate()
    except ValueError as exc:
        with_overrides = (f" (with overrides {', '.join(_flatten(overrides))})"
                          if overrides else "")
        raise ValueError(f"{source}{with_overrides}: {exc}") from None


def apply_overrides(scenario: Scenario, overrides: Dict[str, Any]) -> Scenario:
    """A copy of scenario with dotted-key overrides applied and type-checked (not validated)."""
    out = copy.deepcopy(scenario)
    for key, value in _flatten(overrides).items():
        parts = key.split(".")
        if len(parts) == 1:
            target, name, allowed = out, parts[0], _scalar_fields(Scenario)
            if name in P.SECTIONS:
                raise ValueError(f"override {key!r} names a section; use '{name}.<key>'")
        elif len(parts) == 2 and parts[0] in P.SECTIONS:
            target = getattr(out, parts[0])
            name, allowed = parts[1], {f.name: f for f in fields(type(target))}
        else:
            raise ValueError(f"unknown override key {key!r}; use a top-level key "
                             f"({', '.join(_scalar_fields(Scenario))}) or "
                             f"'<section>.<key>' with section in {', '.join(P.SECTIONS)}")
        if name not in allowed:
            raise ValueError(f"unknown override key {key!r}; allowed keys"
                             f"{' in [' + parts[0] + ']' if len(parts) == 2 else ''}: "
                             f"{', '.join(allowed)}")
        setattr(target, name, coerce_value(key, value, allowed[name].metadata["kind"],
                                           allow_none=True))
    return out


# ----------------------------------------------------------------------------- reading

def _default_name(source: str) -> str:
    return Path(source).stem if source.endswith(".toml") else source


def _resolve(name_or_path: str) -> Path:
    if name_or_path in builtin_scenarios():
        return BUILTIN_DIR / f"{name_or_path}.toml"
    path = Path(name_or_path).expanduser()
    if path.is_file():
        return path
    if path.exists():
        raise ValueError(f"scenario path {str(path)!r} is not a file")
    raise FileNotFoundError(
        f"scenario {name_or_path!r}: no such file ({path.resolve()}) and not a built-in "
        f"scenario (built-ins: {', '.join(builtin_scenarios())})")


def _read_with_base(name_or_path: str, seen: tuple) -> Tuple[Dict[str, Any], str]:
    path = _resolve(name_or_path)
    if str(path) in seen:
        raise ValueError(f"{path}: 'base' chain loops: {' -> '.join(seen + (str(path),))}")
    data = read_toml(path)
    base = data.pop("base", None)
    if base is None:
        return data, str(path)
    if not isinstance(base, str):
        raise ValueError(f"{path}: base must be a scenario name or path string, got {base!r}")
    base_data, _ = _read_with_base(base, seen + (str(path),))
    base_data.pop("name", None)
    for key, value in data.items():
        if isinstance(value, dict) and isinstance(base_data.get(key), dict):
            base_data[key].update(value)
        else:
            base_data[key] = value
    return base_data, str(path)


def _build(data: Dict[str, Any], source: str) -> Scenario:
    top = _scalar_fields(Scenario)
    allowed_top = list(top) + list(P.SECTIONS)
    scenario = Scenario()
    for key, value in data.items():
        if key in P.SECTIONS:
            if not isinstance(value, dict):
                raise ValueError(f"{source}: [{key}] must be a table, got {value!r}")
            setattr(scenario, key, _build_section(key, value, source))
        elif key in top:
            setattr(scenario, key, coerce_value(key, value, top[key].metadata["kind"],
                                                source=source))
        else:
            raise ValueError(f"{source}: unknown key {key!r}; allowed top-level keys: "
                             f"{', '.join(allowed_top + ['base'])}")
    return scenario


def _build_section(section: str, table: Dict[str, Any], source: str):
    cls = P.SECTIONS[section]
    allowed = {f.name: f for f in fields(cls)}
    values = {}
    for key, value in table.items():
        if key not in allowed:
            raise ValueError(f"{source}: unknown key '{section}.{key}'; allowed keys in "
                             f"[{section}]: {', '.join(allowed)}")
        values[key] = coerce_value(f"{section}.{key}", value, allowed[key].metadata["kind"],
                                   source=source)
    return cls(**values)


def _flatten(d: Dict[str, Any], prefix: str = "") -> Dict[str, Any]:
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


def _number(key: str, value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{where}{key} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"{where}{key} must be finite, got {value!r}")
    return float(value)


def coerce_value(key: str, value: Any, kind: str, source: str = "",
                 allow_none: bool = False) -> Any:
    """Check the type of one configuration value and convert it (ints to floats etc.).

    Raises ValueError '<source>: <key> must be ..., got ...'.
    """
    where = f"{source}: " if source else ""
    if value is None:
        if kind in (P.OPT_FLOAT, P.BOX) and allow_none:
            return None
        raise ValueError(f"{where}{key} must not be empty")
    if kind in (P.FLOAT, P.OPT_FLOAT):
        return _number(key, value, where)
    if kind == P.INT:
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"{where}{key} must be an integer, got {value!r}")
        return value
    if kind == P.BOOL:
        if not isinstance(value, bool):
            raise ValueError(f"{where}{key} must be true or false, got {value!r}")
        return value
    if kind == P.STR:
        if not isinstance(value, str):
            raise ValueError(f"{where}{key} must be a string, got {value!r}")
        return value
    if kind == P.XY:
        if not isinstance(value, (list, tuple)) or len(value) != 2:
            raise ValueError(f"{where}{key} must be a pair [x, y], got {value!r}")
        return tuple(_number(f"{key}[{i}]", v, where) for i, v in enumerate(value))
    if kind == P.XY_LIST:
        if not isinstance(value, (list, tuple)):
            raise ValueError(f"{where}{key} must be a list of [x, y] pairs, got {value!r}")
        return [coerce_value(f"{key}[{i}]", v, P.XY, source) for i, v in enumerate(value)]
    if kind == P.BOX:
        if isinstance(value, (list, tuple)) and len(value) == 0:
            return None
        if not isinstance(value, (list, tuple)) or len(value) != 4:
            raise ValueError(f"{where}{key} must be [xmin, xmax, ymin, ymax] (or [] for "
                             f"none), got {value!r}")
        return tuple(_number(f"{key}[{i}]", v, where) for i, v in enumerate(value))
    raise AssertionError(f"unknown kind {kind}")  # pragma: no cover


# ----------------------------------------------------------------------------- checks

def _inside(tank, x: float, y: float, margin: float = 0.0) -> bool:
    return (tank[0] + margin <= x <= tank[1] - margin) and (tank[2] + margin <= y <= tank[3] - margin)


def _validate_cross(s: Scenario) -> None:
    """Constraints that involve several fields."""
    if s.tank is not None:
        xmin, xmax, ymin, ymax = s.tank
        if not (xmin < xmax and ymin < ymax):
            raise ValueError(f"tank must satisfy xmin < xmax and ymin < ymax, got {list(s.tank)}")
    rate_cap = 1.0 / s.dt_s
    for key, rate in (("imu.rate_hz", s.imu.rate_hz), ("dvl.rate_hz", s.dvl.rate_hz),
                      ("truth_rate_hz", s.truth_rate_hz), ("usbl.rate_hz", s.usbl.rate_hz),
                      ("gps.rate_hz", s.gps.rate_hz),
                      ("depth_sensor.rate_hz", s.depth_sensor.rate_hz)):
        if rate > rate_cap * (1 + 1e-9):
            raise ValueError(f"{key} = {rate:g} Hz exceeds the simulation rate 1/dt_s = "
                             f"{rate_cap:g} Hz; lower it or dt_s")

    p, init = s.path, s.initial
    surge_top, sway_top, _ = top_speeds(s.vehicle)
    speed_cap = 0.9 * surge_top
    check_range_msg = (f" (90 % of the {surge_top:.2f} m/s top speed that "
                       f"vehicle.max_surge_n = {s.vehicle.max_surge_n:g} N gives)")
    if p.speed_mps > speed_cap:
        raise ValueError(f"path.speed_mps must be in [0.01, {speed_cap:.3f}]{check_range_msg}, "
                         f"got {p.speed_mps:g}")
    if s.controller.heading_mode == "fixed" and p.speed_mps > 0.9 * sway_top:
        raise ValueError(f"path.speed_mps must be <= {0.9 * sway_top:.3f} in "
                         f"controller.heading_mode = 'fixed' (the vehicle also moves sideways; "
                         f"sway top speed {sway_top:.2f} m/s), got {p.speed_mps:g}")
    if p.kind == "idle" and s.duration_s is None:
        raise ValueError("duration_s must be set for path.kind = 'idle' (no mission end)")
    if p.kind == "waypoints":
        if not p.waypoints:
            raise ValueError("path.waypoints must hold at least one [x, y] pair for "
                             "path.kind = 'waypoints'")
        if abs(p.laps - round(p.laps)) > 1e-9 or round(p.laps) < 1:
            raise ValueError(f"path.laps must be a whole number >= 1 for path.kind = "
                             f"'waypoints', got {p.laps:g}")
    if p.kind == "circle" and s.tank is not None:
        cx, cy = p.center_xy
        r = p.radius_m
        if not (_inside(s.tank, cx - r, cy - r) and _inside(s.tank, cx + r, cy + r)):
            raise ValueError(f"path: circle centre ({cx:g}, {cy:g}) radius {r:g} m does not "
                             f"fit in tank {list(s.tank)}")
    if p.kind in ("waypoints", "lawnmower") and s.tank is not None:
        from .control import route_waypoints
        for i, (x, y) in enumerate(route_waypoints(init.x_m, init.y_m, p)):
            if not _inside(s.tank, x, y):
                label = (f"path.waypoints[{i % max(1, len(p.waypoints))}]"
                         if p.kind == "waypoints" else f"lawnmower point {i}")
                raise ValueError(f"{label} = ({x:g}, {y:g}) lies outside tank {list(s.tank)}")
    if s.tank is not None and not _inside(s.tank, init.x_m, init.y_m):
        raise ValueError(f"initial position ({init.x_m:g}, {init.y_m:g}) lies outside tank "
                         f"{list(s.tank)}")

    d = s.disturbance
    altitude = d.water_depth_m - d.vehicle_depth_m
    if altitude < 0.05:
        raise ValueError(f"disturbance.vehicle_depth_m = {d.vehicle_depth_m:g} m leaves "
                         f"{altitude:g} m above the floor in disturbance.water_depth_m = "
                         f"{d.water_depth_m:g} m; the A50 needs >= 0.05 m")
    if d.wave_height_m > 0.0:
        k = wavenumber(2.0 * math.pi * d.wave_frequency_hz, d.water_depth_m)
        steepness = d.wave_height_m * k / (2.0 * math.pi)
        if steepness > 0.142:
            raise ValueError(f"disturbance.wave_height_m = {d.wave_height_m:g} m at "
                             f"{d.wave_frequency_hz:g} Hz is steeper (H/L = {steepness:.3f}) "
                             "than the breaking limit 0.142 (wavelength "
                             f"{2 * math.pi / k:.3g} m)")
        if d.vehicle_depth_m < 0.5 * d.wave_height_m:
            raise ValueError(f"disturbance.vehicle_depth_m = {d.vehicle_depth_m:g} m is above "
                             f"the wave troughs (wave_height_m / 2 = "
                             f"{0.5 * d.wave_height_m:g} m)")

    dive = s.dive
    if dive.enabled:
        if d.wave_height_m > 0.0:
            raise ValueError("dive.enabled needs calm water (disturbance.wave_height_m = 0): the "
                             "wave model is for a vehicle at the constant depth "
                             "disturbance.vehicle_depth_m")
        if dive.surface_depth_m > d.vehicle_depth_m:
            raise ValueError(f"dive.surface_depth_m = {dive.surface_depth_m:g} m must not exceed "
                             f"the dive depth disturbance.vehicle_depth_m = "
                             f"{d.vehicle_depth_m:g} m")
    if dive.excursions:
        if d.wave_height_m > 0.0:
            raise ValueError("dive.excursions need calm water (disturbance.wave_height_m = 0): "
                             "the wave model is for a vehicle at a constant depth")
        previous_end = -math.inf
        for i, (start, length) in enumerate(sorted(dive.excursions)):
            if start < 0.0 or length <= 0.0:
                raise ValueError(f"dive.excursions[{i}] = [{start:g}, {length:g}] must have "
                                 "start_s >= 0 and length_s > 0")
            if start < previous_end:
                raise ValueError(f"dive.excursions[{i}] = [{start:g}, {length:g}] overlaps the "
                                 f"excursion before it (ends at {previous_end:g} s)")
            previous_end = start + length
        deepest = d.vehicle_depth_m + dive.excursion_depth_m
        if d.water_depth_m - deepest < 0.05:
            raise ValueError(f"dive.excursion_depth_m = {dive.excursion_depth_m:g} m below "
                             f"disturbance.vehicle_depth_m = {d.vehicle_depth_m:g} m leaves "
                             f"{d.water_depth_m - deepest:g} m above the floor in "
                             f"disturbance.water_depth_m = {d.water_depth_m:g} m; the A50 "
                             "needs >= 0.05 m")
    u = s.usbl
    if u.jump_max_m < u.jump_min_m:
        raise ValueError(f"usbl.jump_max_m = {u.jump_max_m:g} must be >= usbl.jump_min_m = "
                         f"{u.jump_min_m:g}")
    if u.latency_max_s < u.latency_min_s:
        raise ValueError(f"usbl.latency_max_s = {u.latency_max_s:g} must be >= "
                         f"usbl.latency_min_s = {u.latency_min_s:g}")

    v = s.dvl
    total = v.invalid_prob + (v.wave_invalid_prob if d.wave_height_m > 0 else 0.0)
    reachable = v.invalid_burst_mean / (v.invalid_burst_mean + 1.0)
    if total > min(0.9, reachable):
        raise ValueError(f"dvl.invalid_prob + dvl.wave_invalid_prob = {total:g} must be <= "
                         f"{min(0.9, reachable):.3g} (with dvl.invalid_burst_mean = "
                         f"{v.invalid_burst_mean:g})")
    max_speed = math.hypot(surge_top, sway_top) + s.disturbance.current_speed_mps
    if v.max_velocity_mps < max_speed:
        raise ValueError(f"dvl.max_velocity_mps must be >= {max_speed:.2f} (the vehicle's top "
                         f"speed plus current), got {v.max_velocity_mps:g}")


def describe_parameters() -> str:
    """Markdown table of every scenario parameter: key, default, unit, range, source."""
    rows = ["| key | default | unit | range | meaning / source |", "|---|---|---|---|---|"]

    def add(prefix, cls):
        for f in fields(cls):
            m = f.metadata
            if "kind" not in m:
                continue
            rng = (" / ".join(m["choices"]) if m.get("choices") else
                   (f"[{P._fmt(m['lo'])}, {P._fmt(m['hi'])}]" if m.get("lo") is not None
                    else ""))
            cells = [prefix + f.name, _fmt_default(f), m["unit"], rng, m["doc"]]
            rows.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")

    add("", Scenario)
    for name, cls in P.SECTIONS.items():
        add(name + ".", cls)
    return "\n".join(rows) + "\n"


def _fmt_default(f) -> str:
    from dataclasses import MISSING
    if f.default is not MISSING:
        return "none" if f.default is None else str(f.default)
    return str(f.default_factory())
