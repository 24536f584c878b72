"""ROS 2 bags (rosbag2) for :func:`gridnav.io.bag.read_bag` and :func:`~gridnav.io.bag.bag_info`.

A ROS 2 bag is a folder holding ``metadata.yaml`` and its storage files (``*.db3``, sqlite3
storage, or ``*.mcap``, MCAP storage), or one ``.db3`` / ``.mcap`` file on its own; both are
read with ``rosbags.rosbag2.Reader``. Only the container differs from ROS 1: the topics, the
message types (named ``geometry_msgs/msg/TwistStamped`` in ROS 2, compared without ``/msg/``),
the choice of topics and the conversion of the message fields into samples are those of the
ROS 1 path (:mod:`gridnav.io.bag`, :mod:`gridnav.io.rosmsg`): :class:`Ros2Bag` offers what
:func:`gridnav.io.bag.read_bag` needs of a bag (the rosbags ``reader``, a type store for the
connections read, and the deserialisation, CDR here), as ``gridnav.io.bag`` does for ROS 1.
A converter written for a ROS 1 message therefore reads the ROS 2 message of the same name.

Types: the ROS 2 Humble standard definitions (the same as in every later distribution for
the types gridnav reads) plus ``waterlinked_a50_ros_driver/msg/DVL`` (the ROS 1 A50 driver's
message, as a ROS 1 bag converted with ``rosbags-convert`` has it); a type the bag defines
itself (MCAP schemas, the message_definitions table of newer sqlite3 files) is registered
from the bag. Where the bag records a type hash (RIHS01, rosbag2 metadata version 7 on) for
a type it does not define, it must equal the hash of the definition gridnav uses.

Not read: ``marine_acoustic_msgs/msg/Dvl``, which the Water Linked ROS 2 driver
(``waterlinked_dvl_driver``) publishes on ``~/velocity_report``; that driver also publishes
the same velocity and its covariance as a ``nav_msgs/msg/Odometry`` twist on ``~/odom``,
which gridnav reads (``--dvl-topic .../odom``).

A folder without ``metadata.yaml`` but with exactly one storage file is read from that file
(noted in the report); with several, it is an error (``ros2 bag reindex`` rebuilds the
metadata).
"""
from __future__ import annotations

from pathlib import Path
from typing import Dict, List, Optional

from rosbags.typesys import TypesysError

from . import rosmsg
from .bag_types import make_typestore, register_connection_types, rosbags_type_name
from .errors import LogReadError

#: Added to the unreadable-storage message when a storage file (not a folder) was given.
OLD_ROSBAGS_HINT = "; an older rosbags reads ROS 2 bags as folders only: pass the bag folder"

#: Storage file suffixes of rosbag2 and their storage plugins.
STORAGE_SUFFIXES: Dict[str, str] = {".db3": "sqlite3", ".mcap": "mcap"}

#: Message types gridnav does not read, with what to do instead (named in errors and notes).
UNREAD_TYPES: Dict[str, str] = {
    "marine_acoustic_msgs/Dvl": (
        "marine_acoustic_msgs/Dvl (the Water Linked ROS 2 driver's ~/velocity_report) is not "
        "read; the driver publishes the same velocity and covariance as a nav_msgs/Odometry "
        "twist on ~/odom: pass that topic as the DVL topic"),
}


def storage_files(folder) -> List[Path]:
    """The rosbag2 storage files (``*.db3``, ``*.mcap``) directly in ``folder``, sorted."""
    folder = Path(folder)
    try:
        return sorted(p for p in folder.iterdir() if p.suffix in STORAGE_SUFFIXES and p.is_file())
    except OSError:
        return []


def is_rosbag2(path) -> bool:
    """True for an existing ROS 2 bag: a folder with ``metadata.yaml`` or a storage file in it,
    or a ``.db3`` / ``.mcap`` file."""
    path = Path(path)
    if path.is_dir():
        return (path / "metadata.yaml").is_file() or bool(storage_files(path))
    return path.is_file() and path.suffix in STORAGE_SUFFIXES


def unread_type_hints(types) -> List[str]:
    """Hints for the message types among ``types`` (ROS 1 style names) that gridnav does not
    read but knows a way around (:data:`UNREAD_TYPES`)."""
    return [UNREAD_TYPES[t] for t in sorted(set(types)) if t in UNREAD_TYPES]


def _rosbags_version() -> str:
    try:
        import rosbags
        return str(getattr(rosbags, "__version__", "") or _dist_version())
    except Exception:  # pragma: no cover - rosbags is a dependency
        return "?"


def _dist_version() -> str:
    from importlib.metadata import version
    return version("rosbags")


class Ros2Bag:
    """An open ROS 2 bag for read_bag / bag_info: ``reader`` (a rosbags rosbag2 Reader: topics,
    message_count, start_time, end_time, messages), :meth:`typestore`, :meth:`deserialize`.

    Raises LogReadError naming the bag and the problem when it cannot be opened.
    """

    format = "rosbag2"

    def __init__(self, path) -> None:
        self.path = Path(path)
        try:
            from rosbags.rosbag2 import Reader
        except ImportError as err:  # a dependency of its storage plugins (apsw, zstd) is missing
            raise LogReadError(
                f"{self.path}: cannot read ROS 2 bags: the rosbag2 support of the installed rosbags "
                f"{_rosbags_version()} does not import ({err}); reinstall it with its dependencies "
                "(pip install 'rosbags>=0.9.20,<0.12')") from err
        self.notes: List[str] = []
        target = self._target()
        self.storage: Optional[str] = STORAGE_SUFFIXES.get(target.suffix) if target.is_file() else None
        try:
            reader = Reader(target)
            reader.open()
        except Exception as err:  # rosbags raises ReaderError, FileNotFoundError, sqlite errors ...
            raise self._open_error(target, err) from err
        self.reader = reader
        if self.storage is None:
            self.storage = self._metadata_storage()
        if target.is_dir():
            try:
                self._check_storage_types()
            except BaseException:
                reader.close()
                raise

    def _check_storage_types(self) -> None:
        """LogReadError where a .db3 storage file records a topic under another type than
        metadata.yaml (rosbags then finds no message of the metadata's type on it)."""
        import sqlite3
        listed: Dict[str, set] = {}
        for conn in self.reader.connections:
            listed.setdefault(conn.topic, set()).add(conn.msgtype)
        for db in (f for f in storage_files(self.path) if f.suffix == ".db3"):
            try:
                con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
                try:
                    rows = con.execute("SELECT name, type FROM topics").fetchall()
                finally:
                    con.close()
            except sqlite3.Error:
                continue  # reading reports what is wrong with the file
            for name, kind in rows:
                if name in listed and kind not in listed[name]:
                    raise LogReadError(
                        f"{self.path}: topic {name}: its storage file {db.name} holds messages of type "
                        f"{kind}, but metadata.yaml says {', '.join(sorted(listed[name]))}; `ros2 bag "
                        "reindex` (ROS 2) rebuilds metadata.yaml from the storage, or read the storage "
                        f"file {db.name} on its own")

    # -- opening --------------------------------------------------------------------------

    def _target(self) -> Path:
        """What rosbags opens: the folder, or its single storage file when metadata.yaml is missing."""
        path = self.path
        if not path.is_dir():
            return path
        if (path / "metadata.yaml").exists():
            return path
        files = storage_files(path)
        if len(files) == 1:
            self.notes.append(f"{path} has no metadata.yaml; read its storage file "
                              f"{files[0].name} on its own")
            return files[0]
        raise LogReadError(
            f"{path}: cannot open the ROS 2 bag: metadata.yaml is missing and the folder holds "
            f"{len(files)} storage files ({', '.join(f.name for f in files)}); "
            "`ros2 bag reindex` (ROS 2) rebuilds metadata.yaml, or pass one storage file")

    def _metadata_storage(self) -> Optional[str]:
        kinds = {STORAGE_SUFFIXES[f.suffix] for f in storage_files(self.path)}
        return kinds.pop() if len(kinds) == 1 else None

    def _open_error(self, target: Path, err: Exception) -> LogReadError:
        where = f"{self.path}: cannot open the ROS 2 bag"
        text = (str(err).strip() or type(err).__name__).splitlines()[0].rstrip(":")
        low = text.lower()
        metadata = self.path / "metadata.yaml" if self.path.is_dir() else None
        if "storage plugin" in low or "unrecognized storage format" in low:
            plugin = text.split("'")[1] if text.count("'") >= 2 else target.suffix
            return LogReadError(
                f"{where}: its storage plugin {plugin!r} cannot be read by the installed "
                f"rosbags {_rosbags_version()} (gridnav reads sqlite3 (.db3) and mcap (.mcap) "
                f"storage{'' if target.is_dir() else OLD_ROSBAGS_HINT}; "
                "`ros2 bag convert` (ROS 2) rewrites a bag into one of them)")
        if metadata is not None and target == self.path and (
                "metadata" in low or "yaml" in low or "subscriptable" in low):
            size = metadata.stat().st_size if metadata.exists() else 0
            what = "is empty" if size == 0 else "is damaged or not rosbag2 metadata"
            return LogReadError(f"{where}: {metadata.name} {what} ({text}); `ros2 bag reindex` "
                                "(ROS 2) rebuilds it from the storage files")
        if "database files are missing" in low or isinstance(err, FileNotFoundError):
            return LogReadError(f"{where}: a storage file named in metadata.yaml is missing "
                                f"({text}); present: "
                                f"{', '.join(f.name for f in storage_files(self.path)) or 'none'}")
        files = [target] if target.is_file() else storage_files(self.path)
        sizes = ", ".join(f"{f.name} ({f.stat().st_size} bytes)" for f in files) or "no storage file"
        if any(f.stat().st_size == 0 for f in files):
            return LogReadError(f"{where}: a storage file is empty: {sizes}; nothing was recorded "
                                "in it")
        recover = []
        if any(f.suffix == ".mcap" for f in files):
            recover.append("`mcap recover FILE.mcap -o FIXED.mcap` (the mcap CLI) for an MCAP file")
        if any(f.suffix == ".db3" for f in files):
            recover.append("`sqlite3 FILE.db3 .recover | sqlite3 FIXED.db3` for a .db3 file")
        return LogReadError(
            f"{where} ({type(err).__name__}: {text}). Its storage looks truncated or corrupt "
            f"({sizes}); nothing was read. A recording cut short can often be recovered: "
            + ", ".join(recover) + (", then `ros2 bag reindex` (ROS 2) for metadata.yaml"
                                    if self.path.is_dir() else ""))

    # -- what read_bag needs ----------------------------------------------------------------

    def typestore(self, connections):
        """A ROS 2 type store knowing the types of ``connections`` (see the module docstring)."""
        store = make_typestore(register_a50=False, ros2=True)
        try:
            register_connection_types(store, connections)
            if rosbags_type_name(rosmsg.A50_DVL_TYPE) not in store.fielddefs:
                store = make_typestore(register_a50=True, ros2=True)
                register_connection_types(store, connections)
        except TypesysError as err:
            raise LogReadError(f"{self.path}: {err}") from err
        for conn in connections:
            if conn.msgtype not in store.fielddefs:
                hints = unread_type_hints([rosmsg.ros1_type_name(conn.msgtype)])
                raise LogReadError(f"{self.path}: topic {conn.topic}: unknown message type "
                                   f"{conn.msgtype} and the bag carries no definition for it"
                                   + (f"; {hints[0]}" if hints else ""))
            digest = str(conn.digest or "")
            own = bool(getattr(conn.msgdef, "data", ""))
            if digest.startswith("RIHS01_") and not own and hasattr(store, "hash_rihs01"):
                expected = store.hash_rihs01(conn.msgtype)
                if digest != expected:
                    raise LogReadError(
                        f"{self.path}: topic {conn.topic}: the bag's {conn.msgtype} (type hash "
                        f"{digest}) differs from the definition gridnav knows ({expected}), and "
                        "the bag carries no definition of its own")
        return store

    @staticmethod
    def deserialize(store, data, msgtype: str):
        return store.deserialize_cdr(data, msgtype)

    def close(self) -> None:
        self.reader.close()

    def __enter__(self) -> "Ros2Bag":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
