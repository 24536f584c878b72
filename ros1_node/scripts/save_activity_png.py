#!/usr/bin/env python3
"""Save the gridnav node's activity image (sensor_msgs/Image) as PNG files, without rqt.

usage: save_activity_png.py [--topic TOPIC] [--out FILE.png] [--count N] [--scale K]
                            [--timeout S]

Subscribes to TOPIC (default /gridnav/activity; the node publishes it only while someone
subscribes, at its ~activity_image_rate) and writes the next N images it receives:
FILE.png for N = 1, else FILE_000.png, FILE_001.png, ... (N = 0: until Ctrl-C).
Each image is the ny x nx network sheet, image row iy, column ix, as 8-bit grey: mono8 as
published, 32FC1 scaled so that its peak is 255 (as the node's mono8; the separator columns
between module sheets white, as in mono8). --scale K enlarges each cell to K x K pixels
(nearest neighbour) so the bump is visible in an image viewer.
Prints one line per file written. Needs a running master; --help does not.
Exit status: 0 when all N images were written, 1 when --timeout s (wall clock) passed first
or the images cannot be read, 2 for bad arguments.
"""
import argparse
import os
import struct
import sys
import threading
import zlib

import numpy as np


def sheet_pixels(msg) -> np.ndarray:
    """(height, width) uint8 of a mono8 or 32FC1 sensor_msgs/Image (32FC1: peak -> 255)."""
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    data = bytes(msg.data)
    if msg.encoding == "mono8":
        rows = np.frombuffer(data, dtype=np.uint8, count=h * step).reshape(h, step)
        return rows[:, :w].copy()
    if msg.encoding == "32FC1":
        dtype = ">f4" if msg.is_bigendian else "<f4"
        rows = np.frombuffer(data, dtype=np.uint8, count=h * step).reshape(h, step)
        a = rows[:, :4 * w].copy().view(dtype).reshape(h, w).astype(float)
        peak = float(np.max(a)) if a.size else 0.0
        if not (peak > 0 and np.isfinite(peak)):
            return np.zeros((h, w), dtype=np.uint8)
        pixels = np.clip(np.rint(a / peak * 255.0), 0, 255).astype(np.uint8)
        pixels[a < 0] = 255  # the node's separator columns between module sheets (-1.0), white as in mono8
        return pixels
    raise ValueError(f"encoding {msg.encoding!r} is not supported (mono8 or 32FC1)")


def png_bytes(pixels: np.ndarray) -> bytes:
    """An 8-bit greyscale PNG of a (height, width) uint8 array (zlib only, no imaging library)."""
    pixels = np.ascontiguousarray(pixels, dtype=np.uint8)
    h, w = pixels.shape

    def chunk(kind: bytes, body: bytes) -> bytes:
        return (struct.pack(">I", len(body)) + kind + body
                + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF))

    raw = b"".join(b"\x00" + pixels[r].tobytes() for r in range(h))  # filter type 0 per row
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


def output_path(out: str, index: int, count: int) -> str:
    if count == 1:
        return out
    root, ext = os.path.splitext(out)
    return f"{root}_{index:03d}{ext or '.png'}"


def parse_args(argv):
    first, _, rest = __doc__.partition("\n\n")
    parser = argparse.ArgumentParser(
        prog="save_activity_png.py", formatter_class=argparse.RawDescriptionHelpFormatter,
        description=first + "\n\n" + rest.partition("\n\n")[2].strip(),
        epilog="example: save_activity_png.py --topic /gridnav/activity --out sheet.png --count 5")
    parser.add_argument("--topic", default="/gridnav/activity", help="image topic (default %(default)s)")
    parser.add_argument("--out", default="activity.png", help="PNG file (default %(default)s)")
    parser.add_argument("--count", type=int, default=1, help="images to save, 0 = until Ctrl-C (default 1)")
    parser.add_argument("--scale", type=int, default=8, help="pixels per cell (default %(default)s)")
    parser.add_argument("--timeout", type=float, default=30.0,
                        help="give up after this many seconds, wall clock (default %(default)s; "
                             "0 = never; not used with --count 0)")
    args = parser.parse_args(argv)
    if args.count < 0 or args.scale < 1 or args.timeout < 0:
        parser.error("--count must be >= 0, --scale >= 1, --timeout >= 0")
    return args


def main(argv=None) -> int:
    argv = sys.argv if argv is None else argv
    import rospy  # after --help: no master needed for that
    from sensor_msgs.msg import Image

    args = parse_args(rospy.myargv(argv)[1:])
    rospy.init_node("save_activity_png", anonymous=True)
    lock = threading.Lock()
    done = threading.Event()
    state = {"saved": 0, "error": None}

    def callback(msg):
        with lock:
            if done.is_set():
                return
            try:
                pixels = sheet_pixels(msg)
            except ValueError as err:
                state["error"] = f"{args.topic}: {err}"
                done.set()
                return
            if args.scale > 1:
                pixels = np.kron(pixels, np.ones((args.scale, args.scale), dtype=np.uint8))
            path = output_path(args.out, state["saved"], args.count)
            tmp = path + ".tmp"
            with open(tmp, "wb") as f:
                f.write(png_bytes(pixels))
            os.replace(tmp, path)
            state["saved"] += 1
            print(f"saved {path} ({msg.width} x {msg.height} {msg.encoding}, stamp "
                  f"{msg.header.stamp.secs}.{msg.header.stamp.nsecs:09d} s, scale {args.scale})",
                  flush=True)
            if args.count and state["saved"] >= args.count:
                done.set()

    rospy.Subscriber(args.topic, Image, callback, queue_size=args.count or 10)
    rospy.on_shutdown(done.set)
    finished = done.wait((args.timeout or None) if args.count else None)  # count 0: until Ctrl-C
    rospy.signal_shutdown("done")
    if state["error"]:
        print(state["error"], file=sys.stderr)
        return 1
    if not finished and args.count:
        print(f"timed out after {args.timeout:g} s: {state['saved']} of {args.count} image(s) saved "
              f"from {args.topic} (is the node running, with ~activity_image_rate > 0?)", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    if any(a in ("-h", "--help") for a in sys.argv[1:]):
        parse_args(["--help"])
    sys.exit(main())
