"""Cost of one grid-cell network iteration: fft vs dense vs a plain NumPy transcription of the paper.

Prints a Markdown table of microseconds per step.  At 30 x 30 (N = 900) it compares
  * method="fft"    (C++, convolution over the offset group, O(N log N)), with the SIMD kernel set
                     in use and with every other one this CPU can run (gridnav.simd_backends()),
  * method="dense"  (C++, explicit N x N weights rebuilt each step, O(N^2)),
  * NumPy           (the paper's equations vectorized: all pair offsets c_i - c_j + u, the
                     7-shift min, exp, then B = A @ W and A' = max(0, (1-tau) B + tau B / sum(A))),
each as a ratio to the fft path measured in the same run; then the fft path at 64 x 64 and
128 x 128 with cost / (N log2 N) normalized to 30 x 30 (1.0 = exact N log N scaling).

Usage:  python bench/bench_step.py [--quick] [--repeats R]
"""
from __future__ import annotations

import argparse
import math
import platform
import statistics
import time

import numpy as np

import gridnav
from gridnav import GridCellNetwork

HALF_SQRT3 = math.sqrt(3.0) / 2.0
SHIFTS = np.array(
    [[0.0, 0.0], [0.5, HALF_SQRT3], [0.5, -HALF_SQRT3], [-0.5, HALF_SQRT3], [-0.5, -HALF_SQRT3],
     [1.0, 0.0], [-1.0, 0.0]]
)


class NumpyPaperNetwork:
    """Guanella et al. (2007) transcribed into NumPy; the weights are recomputed every step."""

    def __init__(self, cells: np.ndarray, A0: np.ndarray, I=0.3, T=0.05, sigma=0.24, tau=0.95):
        self.offsets = cells[:, None, :] - cells[None, :, :]  # (N, N, 2): c_i - c_j
        self.A = A0.copy()
        self.I, self.T, self.inv_s2, self.tau = I, T, 1.0 / sigma**2, tau

    def step(self, u) -> None:
        d = self.offsets + np.asarray(u, dtype=float)
        d2 = ((d[:, :, None, :] + SHIFTS) ** 2).sum(axis=-1).min(axis=-1)
        W = self.I * np.exp(-d2 * self.inv_s2) - self.T
        B = self.A @ W
        self.A = np.maximum(0.0, (1.0 - self.tau) * B + self.tau * B / self.A.sum())


def cpu_name() -> str:
    """The CPU model from /proc/cpuinfo (Linux), else the platform's processor string."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def summary(samples: list) -> tuple:
    """(min, median) of per-step times: min is the least disturbed by other load, median shows the spread."""
    return min(samples), statistics.median(samples)


def time_per_step(step, inputs: np.ndarray, repeats: int) -> tuple:
    """(min, median) over repeats of the mean seconds per call of step(u) over inputs."""
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for u in inputs:
            step(u)
        samples.append((time.perf_counter() - t0) / len(inputs))
    return summary(samples)


def time_step_many(net: GridCellNetwork, inputs: np.ndarray, repeats: int) -> tuple:
    """(min, median) over repeats of seconds per step of net.step_many(inputs) (one C++ call)."""
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        net.step_many(inputs)
        samples.append((time.perf_counter() - t0) / len(inputs))
    return summary(samples)


def shifts(n: int, seed: int = 0) -> np.ndarray:
    """n random bump shifts, |u| <= 0.05 sheet units (a typical path-integration input)."""
    rng = np.random.default_rng(seed)
    angle = rng.uniform(0.0, 2.0 * math.pi, n)
    radius = 0.05 * np.sqrt(rng.uniform(0.0, 1.0, n))
    return np.column_stack([radius * np.cos(angle), radius * np.sin(angle)])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="fewer steps and repeats (about 5 s)")
    parser.add_argument("--repeats", type=int, default=None, help="timing repeats (min and median are reported)")
    args = parser.parse_args()
    repeats = args.repeats or (5 if args.quick else 15)
    fast_steps = 200 if args.quick else 500
    slow_steps = 2 if args.quick else 5

    # (label, sheet, N, (min, median) s per step, ratio to fft 30x30, normalized N log N cost or None);
    # ratios use the min.
    rows = []

    backend = gridnav.simd_backend()
    base = GridCellNetwork(nx=30, ny=30, method="fft")
    base.step_many(shifts(50))  # warm-up: caches, allocations
    t_fft = time_step_many(base, shifts(fast_steps, 1), repeats)
    n30 = 900
    nlogn_30 = n30 * math.log2(n30)
    rows.append((f"C++ fft ({backend} kernels), step_many", "30x30", n30, t_fft, 1.0, 1.0))
    t_fft = t_fft[0]

    # The other kernel sets this CPU can run (the portable "generic" one on an AVX2 machine).
    for other in [name for name in gridnav.simd_backends() if name != backend]:
        gridnav.set_simd_backend(other)
        net = GridCellNetwork(nx=30, ny=30, method="fft")
        net.step_many(shifts(50))
        t = time_step_many(net, shifts(fast_steps, 1), repeats)
        rows.append((f"C++ fft ({other} kernels), step_many", "30x30", n30, t, t[0] / t_fft, None))
    gridnav.set_simd_backend(backend)

    per_call = GridCellNetwork(nx=30, ny=30, method="fft")
    t_fft_call = time_per_step(per_call.step, shifts(fast_steps, 2), repeats)
    rows.append(("C++ fft, step() from Python", "30x30", n30, t_fft_call, t_fft_call[0] / t_fft, None))

    integrator = gridnav.PathIntegrator()  # default 30 x 30 network; each update is one network step
    t_axis = np.arange(fast_steps) * 0.1
    velocities = np.column_stack([-0.2 * np.sin(t_axis / 7.5), 0.2 * np.cos(t_axis / 7.5)])  # 0.2 m/s circle, 10 Hz
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        integrator.run(velocities, 0.1)
        samples.append((time.perf_counter() - t0) / fast_steps)
    t_pi = summary(samples)
    rows.append(("C++ PathIntegrator.run (step + decode)", "30x30", n30, t_pi, t_pi[0] / t_fft, None))

    dense = GridCellNetwork(nx=30, ny=30, method="dense")
    t_dense = time_step_many(dense, shifts(slow_steps, 3), max(3, repeats // 2))
    rows.append(("C++ dense (weights rebuilt per step)", "30x30", n30, t_dense, t_dense[0] / t_fft, None))

    paper = NumpyPaperNetwork(base.cell_positions, GridCellNetwork(nx=30, ny=30).literal_activity())
    t_numpy = time_per_step(paper.step, shifts(slow_steps, 4), max(3, repeats // 2))
    rows.append(("NumPy paper transcription (7-shift)", "30x30", n30, t_numpy, t_numpy[0] / t_fft, None))

    for side in (64, 128):
        net = GridCellNetwork(nx=side, ny=side, method="fft")
        net.step_many(shifts(10))
        n_steps = max(20, fast_steps * 900 // (side * side))
        t = time_step_many(net, shifts(n_steps, side), repeats)
        n = side * side
        normalized = (t[0] / (n * math.log2(n))) / (t_fft / nlogn_30)
        rows.append((f"C++ fft ({backend} kernels), step_many", f"{side}x{side}", n, t, t[0] / t_fft, normalized))

    print(f"gridnav network step cost ({cpu_name()}, {platform.machine()}, {platform.python_implementation()} "
          f"{platform.python_version()}, NumPy {np.__version__}; {repeats} repeats (slow paths fewer); "
          f"{'quick' if args.quick else 'full'} run)\n")
    print("| path | sheet | N | us / step (min) | us / step (median) | ratio to fft 30x30 "
          "| cost / (N log2 N), 30x30 = 1 |")
    print("|---|---|---:|---:|---:|---:|---:|")
    for label, sheet, n, (t_min, t_median), ratio, normalized in rows:
        norm = f"{normalized:.2f}" if normalized is not None else "-"
        print(f"| {label} | {sheet} | {n} | {t_min * 1e6:,.1f} | {t_median * 1e6:,.1f} | {ratio:,.2f} | {norm} |")


if __name__ == "__main__":
    main()
