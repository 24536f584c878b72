"""CSV logs: a DVL file and a heading (AHRS) file with named columns, plus optional reference,
position-fix and depth files.

Which column holds what, in which unit and convention, is a :class:`CsvMapping`, loaded from a
TOML preset (``python/gridnav/presets/<name>.toml``, by name with :func:`load_mapping`) or any
TOML file of the same layout. ``default`` is a generic layout (``time, vx, vy, vz`` and
``time, yaw``, REP-103 conventions); ``robosub_pool`` reads the RoboSub pool logs.

TOML layout (every key optional; an empty string means "no such column")::

    name = "my_logs"
    description = "free text"
    [frames]     world = "enu"|"ned"   body = "flu"|"frd"   dvl_mounting = "0,0,180deg"   imu_mounting = "identity"
                 dvl_frames = "frd"|"flu"   imu_frames = "ned/frd"|"enu/flu"|...  (per sensor; "": world/body)
    [dvl]        time_column  time_unit ("s"|"ms"|"us"|"ns")  velocity_columns = [x, y, z]
                 velocity_unit ("m/s"|"cm/s"|"mm/s"|"knots")  valid_column  std_columns = [x, y, z]
                 fom_column  altitude_column  velocity_std (m/s, where the file gives none)
                 source_column  source (the sensor whose rows are read, where a column names it)
    [heading]    time_column  time_unit  yaw_column  unit ("rad"|"deg")  roll_column  pitch_column
                 yaw_rate_column  yaw_rate_unit ("rad/s"|"deg/s")  std_column  source_column  source
    [reference]  time_column  time_unit  x_column  y_column  yaw_column
    [fixes]      time_column  time_unit  x_column  y_column  z_column  std_column  std (m, where the
                 file gives none: 2.0)
    [depth]      time_column  time_unit  depth_column  unit ("m"|"cm"|"mm")  positive ("down"|"up")
                 std (m; 0 = unknown: the estimator's default_depth_std)
    [files]      dvl_suffix = "_dvl.csv"  heading_suffix = "_ahrs.csv"  reference_suffix = "_reference.csv"
                 fixes_suffix = "_fixes.csv"  depth_suffix = "_depth.csv"

Conventions: velocities are in the DVL frame with the ``body`` convention (``dvl_frames`` where
given); yaw, roll and pitch are the ZYX Euler angles of the AHRS frame in the ``world`` frame
(``body`` axes; ``imu_frames = "WORLD/BODY"`` where given), converted
with the same chain as bag IMU messages (:mod:`gridnav.io.frames`); a yaw-rate column is the
rate about the AHRS z axis. Reference x, y (m) and yaw are in the ``world`` frame.
Position fixes: x, y and z (m, optional) in the ``world`` frame (converted to ENU: a NED fix
(north, east, down) becomes (east, north, up)), stamped with the measurement time; covariance
``std_column**2 I`` per row, else the constant ``std`` (a non-finite or non-positive std falls
back to it); each fix's source is the file name. Depth: positive down by default (depth below
the surface; ``positive = "up"`` for a z-up column, depth = -value); ``std`` its standard
deviation. A depth column whose median magnitude exceeds 11 km (deeper than the ocean) is
refused as another unit; one that is mostly above the surface (median below -1 m) is a warning
(a z-up column read as depth?).
Covariance: ``std_columns`` (per-axis std, m/s) else ``fom_column`` (cov = fom^2 I) else the
constant ``velocity_std``; a non-finite or non-positive std/fom falls back to ``velocity_std``
(counted in ``dvl_default_cov``). ``valid_column`` accepts 1/0, true/false, yes/no.
Rows with a non-finite heading are dropped and counted; a non-finite velocity marks the sample
invalid. Two sensors in one file (:mod:`gridnav.io.sources`): where ``source_column`` names each
row's sensor, a file whose rows name several is refused listing them, unless ``source`` picks one
(the others are skipped and counted: ``dvl_other_sources_skipped``, ``heading_other_sources_skipped``);
without it, velocities or headings that alternate between two disagreeing values are refused.

Units are checked against the data: a time column whose stamps lie beyond the year 2100, or
whose rate exceeds 10 kHz, is refused naming the unit it more likely has (ms since the epoch
read as s, s read as ms); a rate below 0.05 Hz is a warning. A DVL file whose median horizontal
speed exceeds 10 m/s is refused naming the velocity unit it more likely has (cm/s, mm/s, knots:
:mod:`gridnav.io.velocity_units`). A heading column the mapping calls
radians with values beyond 2 pi is refused as degrees when it stays within +-360 and jumps by
more than pi between rows (a wrapped degree heading), and is a warning otherwise (an unwrapped
multi-turn yaw looks alike); roll or pitch beyond pi rad is refused as degrees. A file that is
not UTF-8, or holds a field beyond the csv module's limit, is refused naming the file and line.
Mapping values of the wrong type (``valid_column = false``, a number for a unit, an empty
required column such as ``yaw_column = ""``) are refused naming the TOML key.

Rows are taken to be in recording order. A file whose time steps back (beyond a few sample
intervals: :data:`gridnav.io.timesync.CLOCK_JUMP_MIN_S`) is refused (LogReadError naming the
file and lines): a CSV has no second clock to say which span is right, and sorting would
interleave two time spans. A forward step of more than a minute is a warning (a pause of the
logger, or a jump). Small reorderings are sorted and counted, as before.
"""
from __future__ import annotations

import csv
import io
import math
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from ..angles import wrap_angle
from ..tomlfile import dumps_toml, read_toml
from . import frames as fr
from .assemble import assemble_log
from .errors import LogReadError
from .pressure import DEPTH_MAX_ABOVE_SURFACE_M, DEPTH_MAX_M
from .rosmsg import ns_to_seconds
from .sources import pick_source

PRESET_DIR = Path(__file__).resolve().parent.parent / "presets"

_TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}
_VELOCITY_UNITS = {"m/s": 1.0, "cm/s": 1e-2, "mm/s": 1e-3, "knots": 0.514444}
_ANGLE_UNITS = {"rad": 1.0, "deg": math.pi / 180.0}
_RATE_UNITS = {"rad/s": 1.0, "deg/s": math.pi / 180.0}
_LENGTH_UNITS = {"m": 1.0, "cm": 1e-2, "mm": 1e-3}
_DEPTH_POSITIVE = ("down", "up")
#: Deeper than the deepest ocean (Challenger Deep, about 10.9 km): another unit; a depth row more
#: than MAX_DEPTH_ABOVE_SURFACE_M above the surface cannot be real either (skipped with a warning).
#: The bounds of every reader and the node (gridnav.io.pressure).
MAX_PLAUSIBLE_DEPTH_M = DEPTH_MAX_M
MAX_DEPTH_ABOVE_SURFACE_M = DEPTH_MAX_ABOVE_SURFACE_M
#: Default fix std (m) of a fix file without a std column (as --fix-std for bags).
DEFAULT_FIX_STD_M = 2.0
#: A time column whose median interval means more samples per second than this is refused
#: (seconds read as milliseconds); fewer than MIN_PLAUSIBLE_RATE_HZ is a warning (milliseconds read
#: as seconds); stamps beyond LATEST_PLAUSIBLE_STAMP_S (the year 2100) are refused (milliseconds
#: since the epoch read as seconds). The messages name the unit the column more likely has.
MAX_PLAUSIBLE_RATE_HZ = 10_000.0
MIN_PLAUSIBLE_RATE_HZ = 0.05
LATEST_PLAUSIBLE_STAMP_S = 4.1e9
_TRUE = {"1", "true", "yes", "y", "t"}
_FALSE = {"0", "false", "no", "n", "f"}


@dataclass(frozen=True)
class CsvMapping:
    """Column names, units and conventions of a CSV log (see the module docstring)."""

    name: str = "default"
    description: str = ""
    # frames
    world: str = "enu"
    body: str = "flu"
    dvl_mounting: str = "identity"
    imu_mounting: str = "identity"
    dvl_frames: str = ""
    imu_frames: str = ""
    # DVL file
    dvl_time_column: str = "time"
    dvl_time_unit: str = "s"
    velocity_columns: Tuple[str, str, str] = ("vx", "vy", "vz")
    velocity_unit: str = "m/s"
    valid_column: Optional[str] = None
    velocity_std_columns: Optional[Tuple[str, str, str]] = None
    fom_column: Optional[str] = None
    altitude_column: Optional[str] = None
    velocity_std: float = fr.DEFAULT_DVL_STD
    dvl_source_column: Optional[str] = None
    dvl_source: str = ""
    # heading file
    heading_time_column: str = "time"
    heading_time_unit: str = "s"
    heading_column: str = "yaw"
    heading_unit: str = "rad"
    roll_column: Optional[str] = None
    pitch_column: Optional[str] = None
    yaw_rate_column: Optional[str] = None
    yaw_rate_unit: str = "rad/s"
    heading_std_column: Optional[str] = None
    heading_source_column: Optional[str] = None
    heading_source: str = ""
    # reference file
    reference_time_column: str = "time"
    reference_time_unit: str = "s"
    reference_x_column: str = "x"
    reference_y_column: str = "y"
    reference_yaw_column: Optional[str] = None
    # position-fix file
    fixes_time_column: str = "time"
    fixes_time_unit: str = "s"
    fixes_x_column: str = "x"
    fixes_y_column: str = "y"
    fixes_z_column: Optional[str] = None
    fixes_std_column: Optional[str] = None
    fixes_std: float = DEFAULT_FIX_STD_M
    # depth file
    depth_time_column: str = "time"
    depth_time_unit: str = "s"
    depth_column: str = "depth"
    depth_unit: str = "m"
    depth_positive: str = "down"
    depth_std: float = 0.0
    # file names in a directory: <run><suffix>
    dvl_suffix: str = "_dvl.csv"
    heading_suffix: str = "_ahrs.csv"
    reference_suffix: str = "_reference.csv"
    fixes_suffix: str = "_fixes.csv"
    depth_suffix: str = "_depth.csv"

    def __post_init__(self) -> None:
        for attr in _OPTIONAL_COLUMNS + ("velocity_std_columns",):
            if getattr(self, attr) in ("", (), []):
                object.__setattr__(self, attr, None)
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in _NUMBERS:
                continue
            if f.name in ("velocity_columns", "velocity_std_columns"):
                if value is None and f.name == "velocity_std_columns":
                    continue
                if (isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple))
                        or len(value) != 3 or not all(isinstance(v, str) and v.strip() for v in value)):
                    raise ValueError(f"{_key(f.name)} must name 3 columns (x, y, z) as a list of 3 "
                                     f"non-empty strings, got {value!r}")
                object.__setattr__(self, f.name, tuple(value))
                continue
            if value is None and f.name in _OPTIONAL_COLUMNS:
                continue
            if not isinstance(value, str):
                what = ("a column name (a string; \"\" for none)" if f.name in _OPTIONAL_COLUMNS
                        else "a string")
                raise ValueError(f"{_key(f.name)} must be {what}, got {value!r} "
                                 f"({type(value).__name__})")
            if f.name in _REQUIRED_TEXT and not value.strip():
                raise ValueError(f"{_key(f.name)} must not be empty: "
                                 + ("it names a column gridnav needs" if f.name.endswith("column")
                                    else "it tells the files of a run apart"))
        suffixes = ("dvl_suffix", "heading_suffix", "reference_suffix", "fixes_suffix", "depth_suffix")
        if len({getattr(self, a) for a in suffixes}) != len(suffixes):
            raise ValueError(f"{', '.join(_key(a) for a in suffixes)} must differ, got "
                             f"{', '.join(repr(getattr(self, a)) for a in suffixes)}")
        checks = (("dvl_time_unit", _TIME_UNITS), ("heading_time_unit", _TIME_UNITS),
                  ("reference_time_unit", _TIME_UNITS), ("velocity_unit", _VELOCITY_UNITS),
                  ("heading_unit", _ANGLE_UNITS), ("yaw_rate_unit", _RATE_UNITS),
                  ("fixes_time_unit", _TIME_UNITS), ("depth_time_unit", _TIME_UNITS),
                  ("depth_unit", _LENGTH_UNITS), ("depth_positive", _DEPTH_POSITIVE))
        for attr, accepted in checks:
            if getattr(self, attr) not in accepted:
                raise ValueError(f"{attr} must be one of {sorted(accepted)}, got "
                                 f"{getattr(self, attr)!r} ({_toml_key(attr)} in a mapping TOML)")
        for attr, unit, allow_zero in (("velocity_std", "m/s", False), ("fixes_std", "m", False),
                                       ("depth_std", "m; 0 = unknown", True)):
            value = getattr(self, attr)
            if not (isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
                    and (value > 0 or (allow_zero and value == 0))):
                raise ValueError(f"{_key(attr)} must be a finite number {'>= 0' if allow_zero else '> 0'} "
                                 f"({unit}), got {value!r}")
        for section, column, value in (("dvl", self.dvl_source_column, self.dvl_source),
                                       ("heading", self.heading_source_column, self.heading_source)):
            if value and not column:
                raise ValueError(f"[{section}] source ({value!r}) picks the rows of one sensor by the "
                                 f"[{section}] source_column, which is not set")
        self.frames()  # validates world, body and the mountings

    def frames(self) -> fr.FrameConfig:
        """The FrameConfig this mapping describes."""
        dvl_body = fr.parse_dvl_frames(self.dvl_frames, "[frames] dvl_frames") if self.dvl_frames else None
        imu_world, imu_body = (fr.parse_imu_frames(self.imu_frames, "[frames] imu_frames")
                               if self.imu_frames else (None, None))
        return fr.FrameConfig(world=self.world, body=self.body, dvl_mounting=self.dvl_mounting,
                              imu_mounting=self.imu_mounting, dvl_body=dvl_body,
                              imu_world=imu_world, imu_body=imu_body)

    def dvl_columns(self) -> List[str]:
        """Every DVL-file column this mapping reads."""
        cols = [self.dvl_time_column, *self.velocity_columns]
        cols += list(self.velocity_std_columns or ())
        cols += [c for c in (self.valid_column, self.fom_column, self.altitude_column,
                             self.dvl_source_column) if c]
        return cols

    def heading_columns(self) -> List[str]:
        """Every heading-file column this mapping reads."""
        return [c for c in (self.heading_time_column, self.heading_column, self.roll_column,
                            self.pitch_column, self.yaw_rate_column, self.heading_std_column,
                            self.heading_source_column) if c]

    def reference_columns(self) -> List[str]:
        return [c for c in (self.reference_time_column, self.reference_x_column,
                            self.reference_y_column, self.reference_yaw_column) if c]

    def fixes_columns(self) -> List[str]:
        """Every fix-file column this mapping reads."""
        return [c for c in (self.fixes_time_column, self.fixes_x_column, self.fixes_y_column,
                            self.fixes_z_column, self.fixes_std_column) if c]

    def depth_columns(self) -> List[str]:
        """Every depth-file column this mapping reads."""
        return [self.depth_time_column, self.depth_column]


_OPTIONAL_COLUMNS = ("valid_column", "fom_column", "altitude_column", "roll_column",
                     "pitch_column", "yaw_rate_column", "heading_std_column",
                     "dvl_source_column", "heading_source_column",
                     "reference_yaw_column", "fixes_z_column", "fixes_std_column")
_REQUIRED_TEXT = ("dvl_time_column", "heading_time_column", "heading_column",
                  "reference_time_column", "reference_x_column", "reference_y_column",
                  "fixes_time_column", "fixes_x_column", "fixes_y_column",
                  "depth_time_column", "depth_column",
                  "dvl_suffix", "heading_suffix", "reference_suffix", "fixes_suffix", "depth_suffix")
#: Numeric mapping fields (checked for range in __post_init__).
_NUMBERS = ("velocity_std", "fixes_std", "depth_std")


def _toml_key(attr: str) -> str:
    """A CsvMapping field's TOML key alone, e.g. "[heading] unit"."""
    for (section, key), name in _TOML_KEYS.items():
        if name == attr:
            return f"[{section}] {key}" if section else key
    return attr


def _key(attr: str) -> str:
    """A CsvMapping field as its TOML key, e.g. "[heading] yaw_column (heading_column)"."""
    for (section, key), name in _TOML_KEYS.items():
        if name == attr:
            where = f"[{section}] {key}" if section else key
            return where if key == attr else f"{where} ({attr})"
    return attr


# TOML (section, key) -> CsvMapping field
_TOML_KEYS: Dict[Tuple[Optional[str], str], str] = {
    (None, "name"): "name", (None, "description"): "description",
    ("frames", "world"): "world", ("frames", "body"): "body",
    ("frames", "dvl_mounting"): "dvl_mounting", ("frames", "imu_mounting"): "imu_mounting",
    ("frames", "dvl_frames"): "dvl_frames", ("frames", "imu_frames"): "imu_frames",
    ("dvl", "time_column"): "dvl_time_column", ("dvl", "time_unit"): "dvl_time_unit",
    ("dvl", "velocity_columns"): "velocity_columns", ("dvl", "velocity_unit"): "velocity_unit",
    ("dvl", "valid_column"): "valid_column", ("dvl", "std_columns"): "velocity_std_columns",
    ("dvl", "fom_column"): "fom_column", ("dvl", "altitude_column"): "altitude_column",
    ("dvl", "velocity_std"): "velocity_std",
    ("dvl", "source_column"): "dvl_source_column", ("dvl", "source"): "dvl_source",
    ("heading", "time_column"): "heading_time_column",
    ("heading", "time_unit"): "heading_time_unit", ("heading", "yaw_column"): "heading_column",
    ("heading", "unit"): "heading_unit", ("heading", "roll_column"): "roll_column",
    ("heading", "pitch_column"): "pitch_column", ("heading", "yaw_rate_column"): "yaw_rate_column",
    ("heading", "yaw_rate_unit"): "yaw_rate_unit", ("heading", "std_column"): "heading_std_column",
    ("heading", "source_column"): "heading_source_column", ("heading", "source"): "heading_source",
    ("reference", "time_column"): "reference_time_column",
    ("reference", "time_unit"): "reference_time_unit",
    ("reference", "x_column"): "reference_x_column", ("reference", "y_column"): "reference_y_column",
    ("reference", "yaw_column"): "reference_yaw_column",
    ("fixes", "time_column"): "fixes_time_column", ("fixes", "time_unit"): "fixes_time_unit",
    ("fixes", "x_column"): "fixes_x_column", ("fixes", "y_column"): "fixes_y_column",
    ("fixes", "z_column"): "fixes_z_column", ("fixes", "std_column"): "fixes_std_column",
    ("fixes", "std"): "fixes_std",
    ("depth", "time_column"): "depth_time_column", ("depth", "time_unit"): "depth_time_unit",
    ("depth", "depth_column"): "depth_column", ("depth", "unit"): "depth_unit",
    ("depth", "positive"): "depth_positive", ("depth", "std"): "depth_std",
    ("files", "dvl_suffix"): "dvl_suffix", ("files", "heading_suffix"): "heading_suffix",
    ("files", "reference_suffix"): "reference_suffix", ("files", "fixes_suffix"): "fixes_suffix",
    ("files", "depth_suffix"): "depth_suffix",
}
_MAPPING_SECTIONS = {s for s, _ in _TOML_KEYS if s}


def mapping_overrides(table: dict, source: str, ignore: Sequence[str] = ()) -> dict:
    """CsvMapping field values from a parsed TOML table; ValueError naming unknown keys."""
    values = {}
    for key, value in table.items():
        if key in ignore:
            continue
        if isinstance(value, dict):
            if key not in _MAPPING_SECTIONS:
                raise ValueError(f"{source}: unknown section [{key}]; accepted: "
                                 f"{', '.join(sorted(_MAPPING_SECTIONS))}")
            for sub, subvalue in value.items():
                if (key, sub) not in _TOML_KEYS:
                    accepted = sorted(k for s, k in _TOML_KEYS if s == key)
                    raise ValueError(f"{source}: unknown key {sub!r} in [{key}]; accepted: "
                                     f"{', '.join(accepted)}")
                values[_TOML_KEYS[(key, sub)]] = subvalue
        elif (None, key) in _TOML_KEYS:
            values[_TOML_KEYS[(None, key)]] = value
        else:
            raise ValueError(f"{source}: unknown top-level key {key!r}")
    return values


def available_presets() -> List[str]:
    """Names of the shipped mapping presets."""
    return sorted(p.stem for p in PRESET_DIR.glob("*.toml"))


def load_mapping(name_or_path: Union[str, Path, CsvMapping, None] = "default") -> CsvMapping:
    """A CsvMapping from a preset name ("default", "robosub_pool") or a TOML file path.

    A CsvMapping passes through unchanged; None means "default". Raises ValueError for an
    unknown preset (listing the available ones), unknown TOML keys or invalid values.
    """
    if isinstance(name_or_path, CsvMapping):
        return name_or_path
    if name_or_path is None:
        name_or_path = "default"
    text = str(name_or_path)
    path = Path(text)
    # A folder of the same name as a preset (a run folder called "default") is not a mapping.
    if not (path.suffix == ".toml" or path.is_file()):
        path = PRESET_DIR / f"{text}.toml"
        if not path.exists():
            raise ValueError(f"mapping {text!r} is neither a TOML file nor a preset; presets: "
                             f"{', '.join(available_presets())}")
    if not path.exists():
        raise ValueError(f"mapping file {path} does not exist")
    values = mapping_overrides(read_toml(path), str(path))
    values.setdefault("name", path.stem)
    try:
        return CsvMapping(**values)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{path}: {err}") from err


# ---------------------------------------------------------------------------------------------
# Reading
# ---------------------------------------------------------------------------------------------

class _Table:
    """A CSV file's header and rows (strings), with row numbers for errors."""

    def __init__(self, path: Path, role: str):
        self.path, self.role = path, role
        if not path.exists():
            raise LogReadError(f"{role} file {path} does not exist")
        if path.is_dir():
            raise LogReadError(f"{role} file {path} is a folder, not a CSV file")
        try:
            raw = path.read_bytes()
        except OSError as err:
            raise LogReadError(f"{role} file {path}: cannot read it ({err.strerror or err})") from err
        try:
            text = raw.decode("utf-8-sig")
        except UnicodeDecodeError as err:
            line = raw.count(b"\n", 0, err.start) + 1
            raise LogReadError(
                f"{role} file {path} line {line}: not UTF-8 text (byte 0x{raw[err.start]:02x} at "
                f"offset {err.start}); gridnav reads CSV logs as UTF-8 (ASCII is UTF-8): save the "
                "file as UTF-8, or check that it is a CSV log at all") from None
        reader = csv.reader(io.StringIO(text, newline=""))
        try:
            lines = [(i + 1, row) for i, row in enumerate(reader)]
        except csv.Error as err:
            raise LogReadError(f"{role} file {path} line {reader.line_num}: not a readable CSV "
                               f"row ({err}); is this a CSV log?") from None
        lines = [(n, row) for n, row in lines if row and any(c.strip() for c in row)]
        if not lines:
            raise LogReadError(f"{role} file {path} is empty (no header, no rows)")
        self.warnings: List[str] = []
        self.header = [c.strip() for c in lines[0][1]]
        self.rows = lines[1:]
        if not self.rows:
            raise LogReadError(f"{role} file {path} has a header ({', '.join(self.header)}) "
                               "but no data rows")
        for line, row in self.rows:
            if len(row) != len(self.header):
                raise LogReadError(f"{role} file {path} line {line}: {len(row)} fields, the "
                                   f"header has {len(self.header)}")

    def require(self, columns: Sequence[str], mapping: CsvMapping, what: str) -> None:
        missing = [c for c in columns if c not in self.header]
        if missing:
            hint = _preset_hint(self.header, self.role)
            raise LogReadError(
                f"{self.role} file {self.path}: missing column(s) {', '.join(map(repr, missing))} "
                f"for {what} (mapping {mapping.name!r}); columns found: "
                f"{', '.join(self.header)}{hint}")

    def numbers(self, column: str, scale: float = 1.0) -> np.ndarray:
        idx = self.header.index(column)
        out = np.empty(len(self.rows))
        for k, (line, row) in enumerate(self.rows):
            cell = row[idx].strip()
            try:
                out[k] = float(cell)
            except ValueError:
                raise LogReadError(f"{self.role} file {self.path} line {line} (data row {k + 1}) "
                                   f"column {column!r}: {cell!r} is not a number") from None
        return out * scale if scale != 1.0 else out

    def times(self, column: str, unit: str) -> np.ndarray:
        if unit == "ns":  # integer ns keep their precision through sec + nsec / 1e9
            idx = self.header.index(column)
            cells = [row[idx].strip() for _, row in self.rows]
            if all(c.lstrip("-").isdigit() for c in cells):
                t = np.array([ns_to_seconds(int(c)) for c in cells])
            else:
                t = self.numbers(column, _TIME_UNITS[unit])
        else:
            t = self.numbers(column, _TIME_UNITS[unit])
        bad = np.flatnonzero(~np.isfinite(t))
        if bad.size:
            line = self.rows[int(bad[0])][0]
            raise LogReadError(f"{self.role} file {self.path} line {line}: time column "
                               f"{column!r} is not finite")
        self._check_exponent_times(t, column, unit)
        self._check_time_unit(t, column, unit)
        return t

    def _check_exponent_times(self, t: np.ndarray, column: str, unit: str) -> None:
        """LogReadError for times written in exponent notation (``1.745022e+09``, as spreadsheets
        export them) with too few digits to tell the rows apart: rows that share a stamp with
        the row before (parsed exactly otherwise)."""
        idx = self.header.index(column)
        exponent = [k for k, (_, row) in enumerate(self.rows) if "e" in row[idx].strip().lower()]
        if not exponent or len(t) < 2:
            return
        repeated = int(np.count_nonzero(np.diff(t) == 0))
        if repeated == 0:
            return
        line, row = self.rows[exponent[0]]
        cell = row[idx].strip()
        mantissa, _, power = cell.lower().partition("e")
        digits = len(mantissa.split(".", 1)[1]) if "." in mantissa else 0
        try:
            resolution = f", a resolution of {10.0 ** (int(power) - digits):g} {unit}"
        except ValueError:
            resolution = ""
        raise LogReadError(
            f"{self.role} file {self.path} column {column!r}: times in exponent notation (line {line}: "
            f"{cell!r}) keep {digits + 1} significant digits{resolution}, too few to tell the rows apart: "
            f"{repeated} of {len(t)} rows share their stamp with the row before; export the times with "
            "all their digits (plain decimals, e.g. 1745022366.125)")

    def _check_time_unit(self, t: np.ndarray, column: str, unit: str) -> None:
        """LogReadError for a time column whose unit is plainly not the mapping's (stamps past
        the year 2100, a rate above MAX_PLAUSIBLE_RATE_HZ); a warning for a rate below
        MIN_PLAUSIBLE_RATE_HZ. Each names the column and the unit it more likely is."""
        scale = _TIME_UNITS[unit]
        raw_t = t / scale
        steps = np.diff(np.sort(raw_t))
        steps = steps[steps > 0]
        raw_dt = float(np.median(steps)) if steps.size else None
        magnitude = float(np.median(np.abs(raw_t)))
        where = f"{self.role} file {self.path} column {column!r} (time_unit {unit!r})"

        def likely() -> str:
            options = []
            for name, sc in _TIME_UNITS.items():
                if name == unit or magnitude * sc > LATEST_PLAUSIBLE_STAMP_S:
                    continue
                if raw_dt is not None:
                    rate = 1.0 / (raw_dt * sc)
                    if not MIN_PLAUSIBLE_RATE_HZ <= rate <= MAX_PLAUSIBLE_RATE_HZ:
                        continue
                    options.append((abs(math.log10(rate / 20.0)), name))
                else:
                    options.append((0.0, name))
            if not options:
                return ""
            name = min(options)[1]
            return f": the column is likely in {name!r} (set time_unit = \"{name}\" in the mapping)"

        if magnitude * scale > LATEST_PLAUSIBLE_STAMP_S:
            raise LogReadError(f"{where}: stamps around {magnitude * scale:.4g} s lie beyond the "
                               f"year 2100 read as {unit!r}{likely() or ''}")
        if raw_dt is None:
            return
        rate = 1.0 / (raw_dt * scale)
        if rate > MAX_PLAUSIBLE_RATE_HZ:
            raise LogReadError(f"{where}: the median interval {raw_dt * scale:.3g} s means "
                               f"{rate:.4g} samples per second, implausible for a "
                               f"{self.role} log{likely() or ''}")
        if rate < MIN_PLAUSIBLE_RATE_HZ:
            self.warnings.append(f"{where}: the median interval is {raw_dt * scale:.4g} s (one "
                                 f"sample every {raw_dt * scale:.3g} s), implausibly slow"
                                 + (likely() or "; check the time unit"))

    def check_angle_unit(self, values: np.ndarray, column: str, unit: str, limit: float) -> None:
        """For an angle column the mapping calls radians: values beyond ``limit`` rad (2 pi for
        a heading, pi for roll and pitch) are degrees or something else. A LogReadError where
        the column is plainly degrees (within +-360 and jumping by more than pi between rows,
        as a wrapped degree heading does), else a warning (an unwrapped multi-turn yaw in
        radians looks the same as a slowly turning one in degrees)."""
        if unit != "rad":
            return
        finite = values[np.isfinite(values)]
        if finite.size == 0 or float(np.max(np.abs(finite))) <= limit * (1 + 1e-9):
            return
        peak = float(np.max(np.abs(finite)))
        count = int(np.count_nonzero(np.abs(finite) > limit))
        where = (f"{self.role} file {self.path} column {column!r}: {count} of {finite.size} values "
                 f"exceed {'2 pi' if limit > 4 else 'pi'} rad in magnitude (largest {peak:.4g})")
        jumpy = finite.size > 1 and bool(np.any(np.abs(np.diff(finite)) > math.pi))
        if peak <= 360.0 * 1.001 and (jumpy or limit < 4):
            raise LogReadError(f"{where}, impossible for this angle in radians: the column is "
                               "likely in degrees (set unit = \"deg\" in the mapping's [heading] "
                               "section)")
        self.warnings.append(f"{where}: an unwrapped multi-turn yaw in radians, or degrees "
                             "(then set unit = \"deg\" in the mapping's [heading] section)")

    def select_source(self, column: Optional[str], wanted: str, section: str) -> int:
        """Keep only the rows whose column `column` holds `wanted` (all rows where wanted is "",
        refused when they name several sources); returns the rows dropped."""
        if not column:
            return 0
        idx = self.header.index(column)
        labels = [row[idx].strip() for _, row in self.rows]
        keep = pick_source(labels, wanted or None, f"{self.role} file {self.path}", f"column {column!r}",
                           f"source ({column!r})",
                           f"source = \"ID\" in the mapping's [{section}] section (e.g. source = "
                           f"\"{sorted(set(labels))[0]}\")", f"[{section}] source")
        dropped = int(np.count_nonzero(~keep))
        self.rows = [r for r, k in zip(self.rows, keep) if k]
        return dropped

    def where(self, keep=None) -> dict:
        """"source" and "lines" (file line of each row kept) for the reader's messages."""
        lines = np.array([line for line, _ in self.rows], dtype=int)
        return {"source": f"{self.role} file {self.path}",
                "lines": lines if keep is None else lines[keep]}

    def flags(self, column: str) -> np.ndarray:
        idx = self.header.index(column)
        out = np.empty(len(self.rows), dtype=bool)
        for k, (line, row) in enumerate(self.rows):
            cell = row[idx].strip().lower()
            if cell in _TRUE:
                out[k] = True
            elif cell in _FALSE:
                out[k] = False
            else:
                raise LogReadError(f"{self.role} file {self.path} line {line} column {column!r}: "
                                   f"{row[idx]!r} is not a flag (1/0, true/false, yes/no)")
        return out


def matching_presets(path) -> List[str]:
    """The shipped presets that can read the CSV log at ``path`` (a DVL or heading file, or a folder
    of runs): its file name ends in the preset's DVL or heading suffix (in a folder: some file's
    does) and that file's header has every column the preset reads from it."""
    path = Path(path)
    out = []
    for name in available_presets():
        try:
            m = load_mapping(name)
        except ValueError:
            continue
        candidates = sorted(path.iterdir()) if path.is_dir() else [path]
        for file in candidates:
            if not file.is_file():
                continue
            role = ("DVL" if file.name.endswith(m.dvl_suffix) else
                    "heading" if file.name.endswith(m.heading_suffix) else None)
            if role is None:
                continue
            try:
                with open(file, newline="", encoding="utf-8-sig") as fh:
                    header = [c.strip() for c in next(csv.reader(fh), [])]
            except (OSError, UnicodeDecodeError, csv.Error):
                continue
            needed = m.dvl_columns() if role == "DVL" else m.heading_columns()
            if needed and all(c in header for c in needed):
                out.append(name)
                break
    return out


def _preset_hint(header: Sequence[str], role: str) -> str:
    matches = []
    for name in available_presets():
        try:
            m = load_mapping(name)
        except ValueError:
            continue
        needed = {"DVL": m.dvl_columns(), "heading": m.heading_columns(),
                  "reference": m.reference_columns(), "fix": m.fixes_columns(),
                  "depth": m.depth_columns()}.get(role, [])
        if needed and all(c in header for c in needed):
            matches.append(name)
    return f" (presets that match this file: {', '.join(matches)})" if matches else ""


def read_csv_log(dvl_csv, heading_csv, mapping: Union[str, Path, CsvMapping, None] = "default",
                 reference_csv=None, name: Optional[str] = None, *,
                 dvl_gap_threshold: Optional[float] = None,
                 imu_gap_threshold: Optional[float] = None,
                 fixes_csv=None, depth_csv=None):
    """Read a DVL CSV and a heading CSV (and optionally a reference CSV, a position-fix CSV and a
    depth CSV) into a SensorLog.

    mapping: a CsvMapping, a preset name or a TOML path (see :func:`load_mapping`).
    name: the log's name (default: the DVL file name without the mapping's DVL suffix).
    fixes_csv: position fixes (``log.fixes``, source = the file name); depth_csv: depth
    (``log.depth``); both read by the mapping's [fixes] and [depth] sections.
    Raises LogReadError for a missing or empty file, a missing column (listing the columns
    found), a non-numeric cell (with its line number) or a ragged row.
    """
    mapping = load_mapping(mapping)
    frames = mapping.frames()
    dvl_path, heading_path = Path(dvl_csv), Path(heading_csv)

    dvl_table = _Table(dvl_path, "DVL")
    dvl_table.require([mapping.dvl_time_column], mapping, "time")
    dvl_table.require(mapping.velocity_columns, mapping, "velocity")
    dvl_table.require(mapping.dvl_columns(), mapping, "optional DVL fields")
    heading_table = _Table(heading_path, "heading")
    heading_table.require(mapping.heading_columns(), mapping, "heading")
    source_skipped = {"dvl": dvl_table.select_source(mapping.dvl_source_column, mapping.dvl_source, "dvl"),
                      "heading": heading_table.select_source(mapping.heading_source_column, mapping.heading_source,
                                                             "heading")}

    dvl = _dvl_arrays(dvl_table, mapping, frames)
    imu, dropped = _heading_arrays(heading_table, mapping, frames)
    if imu is None:
        raise LogReadError(f"heading file {heading_path}: no row has a finite heading in column "
                           f"{mapping.heading_column!r} ({len(heading_table.rows)} rows read)")
    counts = {str(dvl_path): len(dvl_table.rows) + source_skipped["dvl"],
              str(heading_path): len(heading_table.rows) + source_skipped["heading"]}
    tables = [dvl_table, heading_table]
    truth = None
    if reference_csv is not None:
        ref_table = _Table(Path(reference_csv), "reference")
        ref_table.require(mapping.reference_columns(), mapping, "reference")
        truth = _reference_arrays(ref_table, mapping, frames)
        counts[str(reference_csv)] = len(ref_table.rows)
        tables.append(ref_table)
    fixes = None
    if fixes_csv is not None:
        fix_table = _Table(Path(fixes_csv), "fix")
        fix_table.require(mapping.fixes_columns(), mapping, "position fixes")
        fixes = [_fixes_arrays(fix_table, mapping, frames)]
        counts[str(fixes_csv)] = len(fix_table.rows)
        tables.append(fix_table)
    depth = None
    if depth_csv is not None:
        depth_table = _Table(Path(depth_csv), "depth")
        depth_table.require(mapping.depth_columns(), mapping, "depth")
        depth = _depth_arrays(depth_table, mapping)
        counts[str(depth_csv)] = len(depth_table.rows)
        tables.append(depth_table)

    if name is None:
        name = dvl_path.name[:-len(mapping.dvl_suffix)] if dvl_path.name.endswith(
            mapping.dvl_suffix) else dvl_path.stem
    report = {"source": str(dvl_path), "format": "csv", "time_source": "csv",
              "frames": frames.describe(), "mapping": mapping.name, "dvl_file": str(dvl_path),
              "heading_file": str(heading_path),
              "reference_file": None if reference_csv is None else str(reference_csv),
              "messages": counts, "heading_rows_dropped_nonfinite": dropped, "notes": []}
    if fixes is not None:
        report["fixes_file"] = str(fixes_csv)
        report["fixes_default_cov"] = fixes[0].pop("default_count")
        skipped = fixes[0].pop("skipped")
        report["fixes_nonfinite_skipped"] = skipped
        if skipped:
            report["notes"].append(f"{skipped} fix rows had a non-finite x or y and were skipped")
        huge = fixes[0].pop("std_skipped")
        report["fixes_std_unbounded_skipped"] = huge
        if huge:
            report.setdefault("warnings", []).append(
                f"{huge} fix rows of {fixes_csv} have a std (column {mapping.fixes_std_column!r}) whose "
                "square is not a finite number (above about 1e154 m): such a fix carries no information "
                "and was skipped; check the column's unit")
    if depth is not None:
        report["depth_file"] = str(depth_csv)
        report["depth_source"] = (f"column {mapping.depth_column!r} ({mapping.depth_unit}, positive "
                                  f"{mapping.depth_positive})")
        skipped = depth.pop("skipped")
        report["depth_implausible_skipped"] = depth.pop("implausible")
        if skipped:
            report["notes"].append(f"{skipped} depth rows had a non-finite depth and were skipped")
    report["warnings"] = [w for tab in tables for w in tab.warnings] + report.get("warnings", [])
    for section, column, value in (("dvl", mapping.dvl_source_column, mapping.dvl_source),
                                   ("heading", mapping.heading_source_column, mapping.heading_source)):
        if column and value:
            report[f"{section}_source"] = value
            report[f"{section}_other_sources_skipped"] = source_skipped[section]
            if source_skipped[section]:
                report["notes"].append(f"{section} file: {source_skipped[section]} rows of another source than "
                                       f"{value!r} (column {column!r}) were skipped")
    if dropped:
        report["notes"].append(f"{dropped} heading rows had a non-finite heading and were dropped")
    return assemble_log(dvl, imu, truth, name, report, dvl_gap_threshold=dvl_gap_threshold,
                        imu_gap_threshold=imu_gap_threshold, fixes=fixes, depth=depth)


#: How to read one sensor of a CSV file that interleaves two (gridnav.io.sources).
_ONE_SENSOR = "write each sensor's rows to a file of its own and replay one"


def _dvl_arrays(table: _Table, mapping: CsvMapping, frames: fr.FrameConfig) -> dict:
    n = len(table.rows)
    t = table.times(mapping.dvl_time_column, mapping.dvl_time_unit)
    scale = _VELOCITY_UNITS[mapping.velocity_unit]
    v = np.column_stack([table.numbers(c, scale) for c in mapping.velocity_columns])
    valid = table.flags(mapping.valid_column) if mapping.valid_column else np.ones(n, bool)
    fom = table.numbers(mapping.fom_column, scale) if mapping.fom_column else np.full(n, np.nan)
    cov = np.zeros((n, 3, 3))  # zero = unknown -> velocity_std
    if mapping.velocity_std_columns:
        std = np.column_stack([table.numbers(c, scale) for c in mapping.velocity_std_columns])
        ok = np.all(np.isfinite(std) & (std > 0), axis=1)
        cov[ok] = np.einsum("ni,ij->nij", std[ok] ** 2, np.eye(3))
    elif mapping.fom_column:
        ok = np.isfinite(fom) & (fom > 0)
        cov[ok] = (fom[ok] ** 2)[:, None, None] * np.eye(3)
    default_cov = fr.is_unknown_covariance(cov)
    v_body, cov_body = fr.dvl_velocity_to_body(v, cov, frames, default_std=mapping.velocity_std)
    altitude = (table.numbers(mapping.altitude_column) if mapping.altitude_column
                else np.full(n, np.nan))
    altitude = np.where(np.isfinite(altitude) & (altitude >= 0), altitude, np.nan)
    hint = (f"set velocity_unit in the mapping's [dvl] section (now {mapping.velocity_unit!r}; accepted: "
            f"{', '.join(_VELOCITY_UNITS)})")
    return {"t": t, "v_body": v_body, "valid": valid, "cov": cov_body, "fom": fom,
            "altitude": altitude, "default_cov": default_cov, "unit_hint": hint, "source_hint": _ONE_SENSOR,
            **table.where()}


def _heading_arrays(table: _Table, mapping: CsvMapping, frames: fr.FrameConfig):
    t = table.times(mapping.heading_time_column, mapping.heading_time_unit)
    unit = _ANGLE_UNITS[mapping.heading_unit]
    yaw = table.numbers(mapping.heading_column, unit)
    table.check_angle_unit(yaw / unit, mapping.heading_column, mapping.heading_unit, 2 * math.pi)
    m = yaw.size
    roll = table.numbers(mapping.roll_column, unit) if mapping.roll_column else np.zeros(m)
    pitch = table.numbers(mapping.pitch_column, unit) if mapping.pitch_column else np.zeros(m)
    for column, values in ((mapping.roll_column, roll), (mapping.pitch_column, pitch)):
        if column:
            table.check_angle_unit(values / unit, column, mapping.heading_unit, math.pi)
    keep = np.isfinite(yaw) & np.isfinite(roll) & np.isfinite(pitch)
    dropped = int(np.count_nonzero(~keep))
    if not np.any(keep):
        return None, dropped
    roll_b, pitch_b, yaw_b = fr.euler_to_body_rpy(roll[keep], pitch[keep], yaw[keep], frames)
    k = int(np.count_nonzero(keep))
    if mapping.yaw_rate_column:
        rate = table.numbers(mapping.yaw_rate_column, _RATE_UNITS[mapping.yaw_rate_unit])[keep]
        omega = np.column_stack([np.zeros(k), np.zeros(k), rate])
        yaw_rate = fr.imu_yaw_rate_to_body(omega, frames)
    else:
        yaw_rate = np.full(k, np.nan)
    if mapping.heading_std_column:
        std = table.numbers(mapping.heading_std_column, unit)[keep]
        yaw_var = np.where(np.isfinite(std) & (std > 0), std ** 2, np.nan)
    else:
        yaw_var = np.full(k, np.nan)
    if not mapping.roll_column:
        roll_b = np.full(k, np.nan)
    if not mapping.pitch_column:
        pitch_b = np.full(k, np.nan)
    return {"t": t[keep], "yaw": yaw_b, "yaw_rate": yaw_rate, "yaw_var": yaw_var,
            "yaw_rate_var": np.full(k, np.nan), "roll": roll_b, "pitch": pitch_b,
            "source_hint": _ONE_SENSOR, **table.where(keep)}, dropped


def _reference_arrays(table: _Table, mapping: CsvMapping, frames: fr.FrameConfig) -> dict:
    t = table.times(mapping.reference_time_column, mapping.reference_time_unit)
    k = t.size
    p = np.column_stack([table.numbers(mapping.reference_x_column),
                         table.numbers(mapping.reference_y_column), np.zeros(k)])
    xy = fr.world_to_enu_position(p, frames)[:, :2]
    yaw = np.full(k, np.nan)
    if mapping.reference_yaw_column:
        raw = table.numbers(mapping.reference_yaw_column, _ANGLE_UNITS[mapping.heading_unit])
        ok = np.isfinite(raw)
        yaw[ok] = raw[ok] if frames.world == "enu" else fr.ned_to_enu_yaw(raw[ok])
        yaw[ok] = wrap_angle(yaw[ok])
    return {"t": t, "xy": xy, "yaw": yaw, "v_body": np.full((k, 2), np.nan), **table.where()}


def _fixes_arrays(table: _Table, mapping: CsvMapping, frames: fr.FrameConfig) -> dict:
    t = table.times(mapping.fixes_time_column, mapping.fixes_time_unit)
    k = t.size
    z = table.numbers(mapping.fixes_z_column) if mapping.fixes_z_column else np.full(k, np.nan)
    p = np.column_stack([table.numbers(mapping.fixes_x_column), table.numbers(mapping.fixes_y_column),
                         np.where(np.isfinite(z), z, 0.0)])
    xyz = fr.world_to_enu_position(p, frames)  # (a NaN z would spread into x and y through NED)
    xyz[~np.isfinite(z), 2] = np.nan
    if mapping.fixes_std_column:
        std = table.numbers(mapping.fixes_std_column)
        default = ~(np.isfinite(std) & (std > 0))
        std = np.where(default, mapping.fixes_std, std)
    else:
        std = np.full(k, float(mapping.fixes_std))
        default = np.zeros(k, dtype=bool)
    with np.errstate(over="ignore"):  # a std whose square overflows says the fix carries nothing
        var = std ** 2
    unbounded = ~np.isfinite(var)
    std = np.where(unbounded, 1.0, std)
    cov = (std ** 2)[:, None, None] * np.eye(3)
    no_z = ~np.isfinite(xyz[:, 2])
    cov[no_z, 2, :] = np.nan
    cov[no_z, :, 2] = np.nan
    finite = np.all(np.isfinite(xyz[:, :2]), axis=1)
    keep = finite & ~unbounded
    return {"t": t[keep], "xyz": xyz[keep], "cov": cov[keep], "fix_source": table.path.name,
            "default_count": int(np.count_nonzero(default & keep)), "skipped": int(np.count_nonzero(~finite)),
            "std_skipped": int(np.count_nonzero(unbounded & finite)), **table.where(keep)}


def _depth_arrays(table: _Table, mapping: CsvMapping) -> dict:
    t = table.times(mapping.depth_time_column, mapping.depth_time_unit)
    value = table.numbers(mapping.depth_column, _LENGTH_UNITS[mapping.depth_unit])
    depth = value if mapping.depth_positive == "down" else -value
    keep = np.isfinite(depth)
    where = f"depth file {table.path} column {mapping.depth_column!r} (unit {mapping.depth_unit!r})"
    if np.any(keep):
        median = float(np.median(depth[keep]))
        if abs(median) > MAX_PLAUSIBLE_DEPTH_M:
            raw = median / _LENGTH_UNITS[mapping.depth_unit]
            raise LogReadError(f"{where}: the median depth {raw:.6g} {mapping.depth_unit} is deeper than the "
                               "ocean: the column is in another unit (set unit = \"cm\" or \"mm\" in the "
                               "mapping's [depth] section), or holds pressure, not depth")
        if median < -1.0:
            table.warnings.append(f"{where}: the median depth is {median:.3g} m, above the surface (depth is "
                                  "positive down here): if the column is z up, set positive = \"up\" in the "
                                  "mapping's [depth] section")
    finite = keep.copy()
    with np.errstate(invalid="ignore"):
        implausible = finite & ((depth > MAX_PLAUSIBLE_DEPTH_M) | (depth < -MAX_DEPTH_ABOVE_SURFACE_M))
    if np.any(implausible):
        first = int(np.flatnonzero(implausible)[0])
        table.warnings.append(f"{where}: {int(np.count_nonzero(implausible))} rows with an impossible depth (deeper "
                              f"than {MAX_PLAUSIBLE_DEPTH_M:g} m or more than {MAX_DEPTH_ABOVE_SURFACE_M:g} m above "
                              f"the surface) were skipped; the first: {depth[first]:.6g} m at {t[first]:.3f} s")
        keep &= ~implausible
    var = np.full(t.size, mapping.depth_std ** 2 if mapping.depth_std > 0 else np.nan)
    return {"t": t[keep], "depth": depth[keep], "var": var[keep], "skipped": int(np.count_nonzero(~finite)),
            "implausible": int(np.count_nonzero(implausible)), **table.where(keep)}


def mapping_to_toml(mapping: CsvMapping) -> str:
    """The TOML text of a mapping (the preset layout), e.g. to start a new preset from one."""
    values = asdict(mapping)
    top: Dict[str, object] = {}
    for (section, key), attr in _TOML_KEYS.items():
        value = values[attr]
        if value is None:
            value = ""  # the layout's "no such column"
        elif isinstance(value, (tuple, list)):
            value = [str(v) for v in value]
        elif not isinstance(value, str):
            value = float(value)
        (top if section is None else top.setdefault(section, {}))[key] = value
    return dumps_toml(top)


__all__ = ["CsvMapping", "available_presets", "load_mapping", "matching_presets", "mapping_overrides",
           "mapping_to_toml", "read_csv_log"]
