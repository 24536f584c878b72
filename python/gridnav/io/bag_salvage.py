"""A sequential scan of a damaged ROS 1 bag: what it holds before the damage.

rosbags reads a bag through the index at its end, so a truncated bag (a recording killed
mid-write, a partial copy) cannot be opened at all. To say what was read, this module walks
the records from the start (bag header, then chunks of connection and message records)
until the first record that cannot be read, and counts complete messages per topic. It only
reports; it does not repair the bag (``rosbag reindex`` does that with ROS installed).

The scan is total: whatever the bytes (random data, a truncation anywhere, flipped bits, a
record without its ``conn`` or ``op`` field, a chunk that does not decompress), :func:`scan_bag`
returns its report, with the first problem in ``"problem"``.  Its cost is bounded by the file's
size: a chunk is decompressed to at most the uncompressed size its header declares (another
size is damage), and the declared sizes together may not exceed :data:`MAX_EXPANSION` times the
file size (at least :data:`MIN_SCAN_BUDGET`), :data:`MAX_CHUNK_BYTES` per chunk; a chunk
claiming more stops the scan there, as damage. The only exception it raises is
:class:`gridnav.io.errors.LogReadError`, for a file it cannot open or read at all.
"""
from __future__ import annotations

import bz2
import io
import struct
from collections import Counter
from pathlib import Path
from typing import BinaryIO, Dict, Optional, Tuple

from .errors import LogReadError

_OP_MSGDATA, _OP_BAGHEADER, _OP_CHUNK, _OP_CONNECTION = 2, 3, 5, 7
#: The first line of a ROS 1 bag of the format rosbags and gridnav read.
BAG_MAGIC = b"#ROSBAG V2.0"
#: A chunk that declares more than this uncompressed size is not decompressed (rosbag's chunks
#: are ~768 KiB; one holds a single message larger than that whole).
MAX_CHUNK_BYTES = 1 << 28
#: The scan decompresses at most this many bytes per byte of the file (but at least
#: :data:`MIN_SCAN_BUDGET` bytes): bag chunks compress a few times (bz2, lz4), so a chunk
#: claiming more is damage, and the scan's time and memory stay proportional to the file.
MAX_EXPANSION = 100
MIN_SCAN_BUDGET = 16 << 20


class _Damaged(Exception):
    """A record that cannot be read: truncated, malformed or missing a field."""


def _read_exact(src: BinaryIO, n: int) -> bytes:
    data = src.read(n)
    if len(data) != n:
        raise _Damaged(f"needed {n} bytes, got {len(data)}")
    return data


def _read_record(src: BinaryIO) -> Tuple[Dict[str, bytes], bytes]:
    """(fields dict, data bytes) of the next record; _Damaged at a short read or a bad header."""
    (hlen,) = struct.unpack("<I", _read_exact(src, 4))
    header = _read_exact(src, hlen)
    fields: Dict[str, bytes] = {}
    pos = 0
    while pos < hlen:
        if pos + 4 > hlen:
            raise _Damaged("malformed record header")
        (flen,) = struct.unpack_from("<I", header, pos)
        pos += 4
        if pos + flen > hlen:
            raise _Damaged("malformed record header")
        name, sep, value = header[pos:pos + flen].partition(b"=")
        if not sep:
            raise _Damaged("malformed record header")
        fields[name.decode("latin-1")] = value
        pos += flen
    (dlen,) = struct.unpack("<I", _read_exact(src, 4))
    return fields, _read_exact(src, dlen)


def _op(fields: Dict[str, bytes]) -> Optional[int]:
    value = fields.get("op", b"")
    return value[0] if len(value) == 1 else None


def _conn_id(fields: Dict[str, bytes]) -> int:
    value = fields.get("conn")
    if value is None or len(value) != 4:
        raise _Damaged("record without a valid conn field")
    return struct.unpack("<I", value)[0]


def _topic(fields: Dict[str, bytes]) -> str:
    return fields.get("topic", b"?").decode("utf-8", "replace")


def _declared_size(fields: Dict[str, bytes]) -> int:
    value = fields.get("size")
    if value is None or len(value) != 4:
        raise _Damaged("chunk without a valid size field")
    return struct.unpack("<I", value)[0]


def _decompress(compression: str, data: bytes, declared: int) -> bytes:
    """The chunk's records, at most ``declared`` bytes (its header's uncompressed size):
    _Damaged where the data decompresses to another size."""
    if compression == "none":
        out = data
    elif compression == "bz2":
        out = bz2.BZ2Decompressor().decompress(data, max_length=declared + 1)
    elif compression == "lz4":
        from lz4.frame import LZ4FrameDecompressor  # rosbags depends on lz4
        out = LZ4FrameDecompressor().decompress(data, max_length=declared + 1)
    else:
        raise _Damaged(f"unknown chunk compression {compression!r}")
    if len(out) != declared:
        raise _Damaged(f"decompresses to {'more' if len(out) > declared else len(out)} "
                       f"{'than' if len(out) > declared else 'bytes, not'} its declared {declared} bytes")
    return out


def _scan_chunk(data: bytes, topics: Dict[int, str], counts: Counter) -> Optional[str]:
    """Count messages in one chunk's records; the problem (text) at the first bad record, or None."""
    src = io.BytesIO(data)
    while src.tell() < len(data):
        at = src.tell()
        try:
            fields, payload = _read_record(src)
            op = _op(fields)
            if op == _OP_CONNECTION:
                topics[_conn_id(fields)] = _topic(fields)
            elif op == _OP_MSGDATA:
                conn = _conn_id(fields)
                counts[topics.get(conn, f"connection {conn}")] += 1
            elif op is None:
                raise _Damaged("record without an op field")
        except (_Damaged, struct.error) as err:
            return f"its record at offset {at} is damaged ({err})"
    return None


def _scan(src: BinaryIO, size: int) -> dict:
    counts: Counter = Counter()
    topics: Dict[int, str] = {}
    problem = ""
    complete = True
    partial_at = None
    magic = src.readline(64)
    if not magic.startswith(BAG_MAGIC):
        return {"messages": {}, "bytes_scanned": 0, "file_size": size, "complete": False,
                "problem": "not a ROS 1 (v2.0) bag: bad file magic", "magic": magic[:16]}
    good = src.tell()
    budget = max(MIN_SCAN_BUDGET, MAX_EXPANSION * size)  # bytes the scan may still decompress
    while src.tell() < size:
        try:
            fields, data = _read_record(src)
        except (_Damaged, struct.error) as err:
            problem, complete = f"record at byte {good} is incomplete ({err})", False
            partial_at = good
            break
        try:
            op = _op(fields)
            if op == _OP_CHUNK:
                declared = _declared_size(fields)
                if declared > min(budget, MAX_CHUNK_BYTES):
                    raise _Damaged(
                        f"chunk declares {declared} uncompressed bytes, more than the scan allows "
                        f"({min(budget, MAX_CHUNK_BYTES)} left: at most {MAX_EXPANSION} x the "
                        f"{size}-byte file, {MAX_CHUNK_BYTES} per chunk)")
                budget -= declared
                try:
                    compression = fields.get("compression", b"none").decode("ascii")
                    raw = _decompress(compression, data, declared)
                except _Damaged:
                    raise
                except Exception as err:  # corrupt compressed data, a missing lz4 ...
                    raise _Damaged(f"cannot be decompressed ({type(err).__name__}: {err})") from None
                damage = _scan_chunk(raw, topics, counts)
                if damage:
                    raise _Damaged(f"chunk: {damage}")
            elif op == _OP_CONNECTION:
                topics[_conn_id(fields)] = _topic(fields)
        except (_Damaged, struct.error, UnicodeDecodeError) as err:
            problem, complete = f"record at byte {good}: {err}", False
            break
        good = src.tell()
    # A cut-off chunk: count the messages it still holds (uncompressed chunks only).
    if partial_at is not None:
        src.seek(partial_at)
        try:
            (hlen,) = struct.unpack("<I", _read_exact(src, 4))
            header = _read_exact(src, hlen)
            if b"compression=none" in header:
                src.read(4)
                _scan_chunk(src.read(), topics, counts)
        except (_Damaged, struct.error):
            pass
    return {"messages": dict(sorted(counts.items())), "bytes_scanned": good, "file_size": size,
            "complete": complete, "problem": problem}


def scan_bag(path) -> dict:
    """Scan a bag sequentially. Returns {"messages": {topic: complete messages},
    "bytes_scanned": int, "file_size": int, "complete": bool, "problem": str} (plus "magic",
    the first bytes, for a file that is not a ROS 1 v2.0 bag). Raises only LogReadError, for a
    file that cannot be opened or read."""
    path = Path(path)
    try:
        size = path.stat().st_size
        with path.open("rb") as src:
            return _scan(src, size)
    except OSError as err:
        raise LogReadError(f"{path}: cannot read the file ({err.strerror or err})") from err
    except MemoryError as err:
        raise LogReadError(f"{path}: a record claims more memory than there is; the file is "
                           "damaged") from err
