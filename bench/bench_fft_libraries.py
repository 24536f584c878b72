"""Library FFTs from Python (NumPy's and SciPy's pocketfft) against a gridnav network step.

Everything is timed in the same run and reported as a ratio to the reference, one 30 x 30
gridnav network step (FFT method, ``step_many``, so no Python call per step).  Rows:

  * gridnav: a whole step through ``step_many`` (the reference) and through ``step()`` (one
    Python call per step);
  * ``numpy.fft.fft2`` and ``scipy.fft.fft2`` on one (30, 30) complex128 array per call (Python
    call overhead included), and batched: one call on a (batch, 30, 30) array, divided by the
    batch (overhead spread over the batch, so about the transform's own cost);
  * the same library call on a (2, 2) array: the fixed cost of one call, whatever the size;
  * the twisted forward transform a network step needs (FFT along x, twiddle exp(i pi kx iy/ny),
    FFT along y; docs/model.md), composed from ``numpy.fft`` calls, one array and batched;
  * a whole step written in NumPy on pocketfft (the twisted real-input convolution: one batched
    forward for activity and kernel, half-spectrum product, inverse, relu), with the kernel
    values given rather than evaluated, so a lower bound for a NumPy step; it is checked
    against gridnav's dense O(N^2) step before it is timed.

With ``--pieces PATH`` (the ``gridnav_bench_pieces`` tool, built with
``-DGRIDNAV_BUILD_BENCH=ON``) the C++ timings of the whole step and of gridnav's own forward
transform are run in the same session and added as rows, so transform can be compared with
transform.  SciPy rows are skipped when SciPy is not installed.

Usage:  python bench/bench_fft_libraries.py [--quick] [--repeats R] [--batch B] [--pieces PATH]
"""
from __future__ import annotations

import argparse
import math
import platform
import re
import statistics
import subprocess
import time

import numpy as np

import gridnav
from gridnav import GridCellNetwork

try:
    import scipy
    import scipy.fft as scipy_fft
except ImportError:  # SciPy is optional here: its rows are skipped
    scipy = None
    scipy_fft = None

NX = NY = 30


def cpu_name() -> str:
    """The CPU model, family and model number from /proc/cpuinfo (Linux), else the platform string."""
    info = {}
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if ":" in line:
                    key, value = (s.strip() for s in line.split(":", 1))
                    info.setdefault(key, value)
                if not line.strip() and info:
                    break
    except OSError:
        pass
    if "model name" not in info:
        return platform.processor() or "unknown CPU"
    return f"{info['model name']} (family {info.get('cpu family', '?')}, model {info.get('model', '?')})"


def time_calls(body, calls: int, repeats: int, per: int = 1) -> tuple:
    """(min, median) over repeats of seconds per item: `calls` calls of body, each covering `per` items."""
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(calls):
            body()
        samples.append((time.perf_counter() - t0) / (calls * per))
    return min(samples), statistics.median(samples)


def shifts(n: int, seed: int = 0) -> np.ndarray:
    """n random bump shifts, |u| <= 0.05 sheet units (as bench_step.py)."""
    rng = np.random.default_rng(seed)
    angle = rng.uniform(0.0, 2.0 * math.pi, n)
    radius = 0.05 * np.sqrt(rng.uniform(0.0, 1.0, n))
    return np.column_stack([radius * np.cos(angle), radius * np.sin(angle)])


class NumpyTwistedStep:
    """One network step on NumPy's pocketfft, arrays x-major (ix, iy) as gridnav's FFT path.

    The offsets form the group Z^2 / <(nx, 0), (nx/2, ny)>; its characters are
    exp(2 pi i (kx ix/nx + (m - kx/2) iy/ny)), so the forward transform is an FFT along x, a
    twiddle exp(i pi kx iy / ny) and an FFT along y.  Activity and kernel are real: rfft along x
    keeps kx <= nx/2, and after the inverse y transform and the untwiddle every row's x-spectrum
    is Hermitian again, so irfft along x closes the loop.  The kernel G(f) (f = j - i, the
    nearest-image Gaussian) is given, not evaluated: this times the transforms and the rest.
    """

    def __init__(self, nx: int, ny: int, I: float, T: float):
        self.nx, self.ny, self.I, self.T = nx, ny, I, T
        kx = np.arange(nx // 2 + 1)[:, None]
        iy = np.arange(ny)[None, :]
        self.tw = np.exp(1j * np.pi * kx * iy / ny)
        self.untw = np.conj(self.tw)

    def forward_half(self, x: np.ndarray) -> np.ndarray:
        """Half spectrum (kx <= nx/2, m) of real x-major signals (..., nx, ny)."""
        return np.fft.fft(np.fft.rfft(x, axis=-2) * self.tw, axis=-1)

    def step(self, a: np.ndarray, kernel: np.ndarray) -> np.ndarray:
        spectra = self.forward_half(np.stack([a, kernel]))  # one batched call for both
        conv = np.fft.irfft(np.fft.ifft(spectra[0] * spectra[1], axis=-1) * self.untw, n=self.nx, axis=-2)
        b = np.maximum(self.I * conv - self.T * a.sum(), 0.0)
        return b / b.sum()


def twisted_forward(x: np.ndarray, tw_full: np.ndarray) -> np.ndarray:
    """Full twisted forward transform of complex x-major signals (..., nx, ny) with numpy.fft."""
    return np.fft.fft(np.fft.fft(x, axis=-2) * tw_full, axis=-1)


def check_numpy_step(u: np.ndarray) -> float:
    """Largest difference between the NumPy/pocketfft step and gridnav's dense step (same input)."""
    dense = GridCellNetwork(nx=NX, ny=NY, method="dense")
    for _ in range(50):
        dense.step([0.0, 0.0])
    a_flat = dense.activity.copy()
    W = dense.weights(u)  # row 0: w_0j = I G(c_0 - c_j + u) - T, j = offset f from cell 0
    kernel_flat = (W[0] + dense.T) / dense.I
    def xmajor(v):  # flat iy * nx + ix -> (ix, iy)
        return v.reshape(NY, NX).T.copy()
    stepper = NumpyTwistedStep(NX, NY, dense.I, dense.T)
    ours = stepper.step(xmajor(a_flat), xmajor(kernel_flat))
    dense.step(u)
    return float(np.abs(ours - xmajor(dense.activity)).max())


def run_pieces(path: str) -> dict:
    """Rows of gridnav_bench_pieces' table, {piece: microseconds}."""
    out = subprocess.run([path], check=True, capture_output=True, text=True).stdout
    rows = {}
    for line in out.splitlines():
        m = re.match(r"\|\s*(.+?)\s*\|\s*([0-9.]+)\s*\|\s*[0-9.]+\s*\|$", line)
        if m:
            rows[m.group(1).replace("&nbsp;", "").strip()] = float(m.group(2))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="fewer calls and repeats (a few seconds)")
    parser.add_argument("--repeats", type=int, default=None, help="timing repeats (min and median are reported)")
    parser.add_argument("--batch", type=int, default=32,
                        help="arrays per batched library call (default 32: in and out stay in L2)")
    parser.add_argument("--pieces", default=None, help="path of gridnav_bench_pieces, for the C++ transform rows")
    args = parser.parse_args()
    repeats = args.repeats or (5 if args.quick else 15)
    calls = 300 if args.quick else 2000
    batch_calls = max(2, (calls * 4) // args.batch)

    # Numerical check first: the NumPy step must be the same model as gridnav's.
    u_check = np.array([0.03, -0.02])
    error = check_numpy_step(u_check)
    if not error < 1e-12:
        raise SystemExit(f"NumPy twisted step disagrees with gridnav's dense step by {error:g}")

    rng = np.random.default_rng(0)
    one = rng.standard_normal((NX, NY)) + 1j * rng.standard_normal((NX, NY))
    many = rng.standard_normal((args.batch, NX, NY)) + 1j * rng.standard_normal((args.batch, NX, NY))
    tiny = one[:2, :2].copy()
    kx = np.arange(NX)[:, None]
    iy = np.arange(NY)[None, :]
    tw_full = np.exp(1j * np.pi * kx * iy / NY)

    rows = []  # (label, (min, median) s per item)

    net = GridCellNetwork(nx=NX, ny=NY, method="fft")
    net.step_many(shifts(300))  # settle, warm caches
    inputs = shifts(calls, 1)
    ref = time_calls(lambda: net.step_many(inputs), 1, repeats, per=calls)
    rows.append((f"gridnav step, step_many ({gridnav.simd_backend()} kernels) [reference]", ref))
    per_call_net = GridCellNetwork(nx=NX, ny=NY, method="fft")
    per_call_net.step_many(shifts(300))
    u0 = shifts(1, 2)[0]
    rows.append(("gridnav step, one step() call from Python",
                 time_calls(lambda: per_call_net.step(u0), calls, repeats)))

    libraries = [("numpy.fft.fft2", np.fft.fft2)]
    if scipy_fft is not None:
        libraries.append(("scipy.fft.fft2", lambda x: scipy_fft.fft2(x, workers=1)))
    for name, fft2 in libraries:
        fft2(one)
        rows.append((f"{name}, one (30, 30) array per call", time_calls(lambda: fft2(one), calls, repeats)))
        rows.append((f"{name}, batched ({args.batch}, 30, 30), per array",
                     time_calls(lambda: fft2(many), batch_calls, repeats, per=args.batch)))
        rows.append((f"{name}, one (2, 2) array per call (fixed cost of a call)",
                     time_calls(lambda: fft2(tiny), calls, repeats)))

    rows.append(("numpy twisted forward (fft x, twiddle, fft y), one array",
                 time_calls(lambda: twisted_forward(one, tw_full), calls, repeats)))
    rows.append((f"numpy twisted forward, batched ({args.batch}, 30, 30), per array",
                 time_calls(lambda: twisted_forward(many, tw_full), batch_calls, repeats, per=args.batch)))

    stepper = NumpyTwistedStep(NX, NY, net.I, net.T)
    a0 = net.activity.reshape(NY, NX).T.copy()
    k0 = ((net.weights(u0)[0] + net.T) / net.I).reshape(NY, NX).T.copy()
    rows.append(("numpy step on pocketfft (kernel given, not evaluated)",
                 time_calls(lambda: stepper.step(a0, k0), calls, repeats)))

    pieces = {}
    if args.pieces:
        pieces = run_pieces(args.pieces)

    t_ref = ref[0]
    print(f"FFT libraries against a gridnav step, {NX} x {NY}, complex128 ({cpu_name()}, {platform.machine()}, "
          f"{platform.python_implementation()} {platform.python_version()}, NumPy {np.__version__}, "
          f"SciPy {scipy.__version__ if scipy is not None else 'not installed (rows skipped)'}; "
          f"{repeats} repeats, {'quick' if args.quick else 'full'} run)")
    print(f"NumPy step checked against gridnav's dense step: max |difference| = {error:.1e}\n")
    print("| what | us (min) | us (median) | ratio to the gridnav step (min) |")
    print("|---|---:|---:|---:|")
    for label, (t_min, t_median) in rows:
        print(f"| {label} | {t_min * 1e6:,.2f} | {t_median * 1e6:,.2f} | {t_min / t_ref:,.2f} |")
    if pieces:
        # The C++ tool times its own whole step too: ratios within its run are the fair ones.
        whole = pieces.get("whole step")
        print(f"\nC++ timings from {args.pieces} (same session, best of its trials):\n")
        print("| C++ piece | us | ratio to its whole step |")
        print("|---|---:|---:|")
        for piece in ("whole step", "forward transform (x pass, twiddle-transpose, y pass)",
                      "Hermitian inverse transform"):
            if piece in pieces and whole:
                print(f"| {piece} | {pieces[piece]:.2f} | {pieces[piece] / whole:.2f} |")
        forward = pieces.get("forward transform (x pass, twiddle-transpose, y pass)")
        if forward and whole:
            # Transform against transform, bridged by the whole step both tools time: the C++
            # forward's share of its step, applied to the step measured here.
            fwd_here = forward / whole * t_ref
            print(f"\nPer transform, against gridnav's forward transform ({forward / whole:.2f} of a step, "
                  f"so {fwd_here * 1e6:.2f} us here):\n")
            print("| library transform | ratio to gridnav's forward transform |")
            print("|---|---:|")
            for label, (t_min, _) in rows:
                if "fft2" in label or "twisted forward" in label:
                    print(f"| {label} | {t_min / fwd_here:,.2f} |")


if __name__ == "__main__":
    main()
