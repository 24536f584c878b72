"""Small inputs and parameters cost time and memory in proportion to the data (issue 15, item 8):
the salvage scan of a damaged ROS 1 bag decompresses no more than its chunks declare and a
budget proportional to the file allows; a rate map's grid of bins is bounded up front."""
from __future__ import annotations

import bz2
import struct
from pathlib import Path

import numpy as np
import pytest

from gridnav import cli
from gridnav.analysis.ratemap import MAX_BINS, bin_size_range, rate_map
from gridnav.io import LogReadError, bag_info
from gridnav.io.bag_salvage import scan_bag


def _record(fields: dict, data: bytes) -> bytes:
    header = b"".join(struct.pack("<I", len(k) + 1 + len(v)) + k + b"=" + v for k, v in fields.items())
    return struct.pack("<I", len(header)) + header + struct.pack("<I", len(data)) + data


def _bag(tmp_path, chunks) -> Path:
    head = _record({b"op": b"\x03", b"index_pos": struct.pack("<Q", 0), b"conn_count": struct.pack("<I", 0),
                    b"chunk_count": struct.pack("<I", 0)}, b" " * 100)
    body = b"".join(_record({b"op": b"\x05", b"compression": b"bz2", b"size": struct.pack("<I", declared)}, data)
                    for declared, data in chunks)
    path = tmp_path / "damaged.bag"
    path.write_bytes(b"#ROSBAG V2.0\n" + head + body)
    return path


def test_a_chunk_that_decompresses_past_its_declared_size_is_damage(tmp_path):
    zeros = bz2.compress(bytes(1 << 21))  # 2 MiB of zeros in about 100 bytes, declared as 1000
    path = _bag(tmp_path, [(1000, zeros)])
    scan = scan_bag(path)
    assert not scan["complete"] and "decompresses to more than its declared 1000 bytes" in scan["problem"], scan


def test_chunks_declaring_more_than_the_file_can_hold_stop_the_scan(tmp_path):
    # As reproduced: a few KB of bz2 chunks, each 256 MiB of zeros (here declared, small in fact).
    small = bz2.compress(bytes(64))
    path = _bag(tmp_path, [(1 << 28, small)] * 12)
    scan = scan_bag(path)
    assert scan["bytes_scanned"] < 300 and "more than the scan allows" in scan["problem"], scan
    with pytest.raises(LogReadError, match="more than the scan allows"):
        bag_info(path)


def test_records_without_an_op_in_a_chunk_are_damage(tmp_path):
    path = _bag(tmp_path, [(4096, bz2.compress(bytes(4096)))])
    assert "record without an op field" in scan_bag(path)["problem"]


@pytest.mark.parametrize("bin_size", [10000.0, 1e6, 1e-7])
def test_a_rate_map_grid_is_bounded_by_the_bin_size_range(bin_size):
    xy = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 4.0], [0.0, 4.0]] * 50)  # 2 m x 4 m
    lo, hi = bin_size_range(2.0, 4.0)
    assert hi == 2.0 and (2.0 / lo + 1) * (4.0 / lo + 1) == pytest.approx(MAX_BINS)
    with pytest.raises(ValueError, match=r"bin_size must be in \[.*, 2\] m for this run's extent \(2 m x 4 m"):
        rate_map(xy, np.ones(len(xy)), bin_size=bin_size)
    m = rate_map(xy, np.ones(len(xy)), bin_size=hi)
    assert m.rate.size >= 2 and m.rate.shape[0] >= 2


def test_ratemap_names_bin_size_and_its_range(tmp_path, capsys):
    out = tmp_path / "rm"
    assert cli.main(["ratemap", "circle", "--duration", "5", "-q", "--param", "settle_steps=50",
                     "--bin-size", "10000", "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--bin-size must be in [" in err and "got 10000" in err and "Traceback" not in err, err
    assert not out.exists()
    assert cli.main(["ratemap", "circle", "--bin-size", "nan", "-q", "-o", str(out)]) == 2
    assert "--bin-size must be a finite number" in capsys.readouterr().err
