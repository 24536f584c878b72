"""Occupancy-normalized, smoothed rate maps and their spatial autocorrelograms.

Inputs are a trajectory and the activity of cells over time, whatever produced them (one
grid module, several, a recording):

* ``position`` (n, 2): world ENU metres, x east, y north, one row per sample;
* ``activity`` (n,) or (n, K): the activity of one or K cells at those samples (any unit;
  the map has the same unit);
* ``dt`` (n,) or scalar: the time in seconds each sample stands for (None: every sample 1).

Maps are indexed ``[iy, ix]``: rows are y (north), columns x (east), so
``imshow(rate, origin="lower", extent=m.extent)`` draws them the right way up.

References: Hafting, Fyhn, Molden, Moser & Moser (2005), *Microstructure of a spatial map in the
entorhinal cortex*, Nature 436, 801-806; Sargolini, Fyhn, Hafting, McNaughton, Witter, Moser &
Moser (2006), *Conjunctive representation of position, direction, and velocity in entorhinal
cortex*, Science 312, 758-762 (rate maps and autocorrelograms; supporting online material).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Sequence, Tuple, Union

import numpy as np
from scipy import ndimage

__all__ = ["MAX_BINS", "RateMap", "rate_map", "Autocorrelogram", "autocorrelogram", "bin_size_range",
           "check_bin_size"]

ArrayLike = Union[np.ndarray, Sequence]


def _positive(name: str, value, *, allow_zero: bool = False) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    ok = math.isfinite(x) and (x >= 0.0 if allow_zero else x > 0.0)
    if not ok:
        rng = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} must be finite and {rng}, got {value!r}")
    return x


@dataclass
class RateMap:
    """A rate map over a regular grid of square bins.

    rate: (ny, nx) for one cell or (K, ny, nx) for K cells, in the unit of the activity; NaN
        in unvisited bins.
    occupancy: (ny, nx) seconds spent in each bin (raw, unsmoothed; sample counts when dt was None).
    x_edges: (nx + 1,), y_edges: (ny + 1,) bin edges, metres, world ENU.
    bin_size, smoothing: metres (smoothing is the Gaussian standard deviation; 0: none).
    min_occupancy: seconds; bins with less occupancy count as unvisited.
    """

    rate: np.ndarray
    occupancy: np.ndarray
    x_edges: np.ndarray
    y_edges: np.ndarray
    bin_size: float
    smoothing: float
    min_occupancy: float

    @property
    def visited(self) -> np.ndarray:
        """(ny, nx) bool: bins with occupancy above min_occupancy (those with a value)."""
        return self.occupancy > self.min_occupancy if self.min_occupancy > 0 else self.occupancy > 0

    @property
    def coverage(self) -> float:
        """Fraction of the bins inside the extent that were visited."""
        return float(self.visited.mean())

    @property
    def x_centres(self) -> np.ndarray:
        return 0.5 * (self.x_edges[:-1] + self.x_edges[1:])

    @property
    def y_centres(self) -> np.ndarray:
        return 0.5 * (self.y_edges[:-1] + self.y_edges[1:])

    @property
    def extent(self) -> Tuple[float, float, float, float]:
        """(xmin, xmax, ymin, ymax) metres, for matplotlib's imshow."""
        return (float(self.x_edges[0]), float(self.x_edges[-1]), float(self.y_edges[0]), float(self.y_edges[-1]))

    @property
    def n_cells(self) -> int:
        return 1 if self.rate.ndim == 2 else int(self.rate.shape[0])

    def cell(self, k: int) -> "RateMap":
        """The map of the k-th cell (column k of the activity) as a single-cell RateMap."""
        if self.rate.ndim == 2:
            if k not in (0, -1):
                raise ValueError(f"k must be 0 for a single-cell map, got {k}")
            return self
        if not -self.n_cells <= k < self.n_cells:
            raise ValueError(f"k must be in [0, {self.n_cells}), got {k}")
        return RateMap(self.rate[k], self.occupancy, self.x_edges, self.y_edges, self.bin_size, self.smoothing,
                       self.min_occupancy)


def _edges(lo: float, hi: float, bin_size: float) -> np.ndarray:
    n = max(1, int(math.ceil((hi - lo) / bin_size - 1e-9)))
    return lo + bin_size * np.arange(n + 1)


#: The most bins a rate map may have (memory and time grow with them).
MAX_BINS = 4_000_000


def bin_size_range(width: float, height: float) -> Tuple[float, float]:
    """(smallest, largest) bin size in metres for an extent of width x height metres: at most
    :data:`MAX_BINS` bins, and at least two along the longer side (a rate map of one bin has no
    fields, and predicted field centres over a bin far larger than the run cost memory in
    proportion to the bin's area). (nan, 0) for an extent of no size."""
    width, height = max(float(width), 0.0), max(float(height), 0.0)
    longest = max(width, height)
    if not (longest > 0 and math.isfinite(longest)):
        return math.nan, 0.0
    # (w / b + 1) (h / b + 1) <= MAX_BINS bounds the number of bins; solve for u = 1 / b.
    a, b, c = width * height, width + height, 1.0 - MAX_BINS
    u = (-c / b) if a == 0 else (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)
    return 1.0 / u, longest / 2.0


def check_bin_size(bin_size: float, width: float, height: float, name: str = "bin_size",
                   allow_static: bool = False) -> float:
    """``bin_size`` (m) if it lies within :func:`bin_size_range` of the extent, else ValueError
    naming ``name``, the accepted range and the extent. An extent of no size (positions that
    do not move) is an error unless allow_static (then any bin size: the map is one bin)."""
    lo, hi = bin_size_range(width, height)
    if not hi > 0:
        if allow_static:
            return bin_size
        raise ValueError(f"{name}: the positions span {width:.3g} m x {height:.3g} m (the run does not move), "
                         "so there is no rate map to draw")
    if not lo <= bin_size <= hi:
        raise ValueError(f"{name} must be in [{lo:.3g}, {hi:.3g}] m for this run's extent ({width:.3g} m x "
                         f"{height:.3g} m: at most {MAX_BINS:.0e} bins, at least 2 along the longer side), "
                         f"got {bin_size:g}")
    return bin_size


def rate_map(position: ArrayLike, activity: ArrayLike, dt: Union[None, float, ArrayLike] = None, *,
             bin_size: float = 0.05, smoothing: float = 0.05,
             extent: Optional[Sequence[float]] = None, min_occupancy: float = 0.0) -> RateMap:
    """Occupancy-normalized, Gaussian-smoothed rate map of one or more cells along a trajectory.

    position: (n, 2) metres, world ENU (x east, y north).
    activity: (n,) one cell, or (n, K) K cells; finite.
    dt: seconds each sample stands for: a scalar, (n,) (>= 0, finite), or None (weight 1 per
        sample, occupancy in samples; for a constant sampling rate the map is the same).
    bin_size: side of the square bins, metres, > 0, within :func:`bin_size_range` of the extent
        (at most :data:`MAX_BINS` bins, at least 2 along the longer side; any, for positions
        that do not move: one bin).
    smoothing: standard deviation of the Gaussian kernel, metres, >= 0 (0: no smoothing). The
        kernel is truncated at 4 standard deviations.
    extent: (xmin, xmax, ymin, ymax) metres, xmax > xmin, ymax > ymin; default: the extent of
        the positions. The grid starts at xmin, ymin; its last bin may reach past xmax, ymax.
        Samples outside the grid are ignored.
    min_occupancy: seconds (samples when dt is None), >= 0: bins with no more occupancy than
        this count as unvisited (0: any visit counts).

    Procedure: in every bin, the activity integrated over time, sum_k a_k dt_k, and the time
    spent there, sum_k dt_k, are accumulated; both are smoothed with the same Gaussian (zero
    outside the grid and in unvisited bins), and the map is their ratio,
    rate = G * (a dt) / G * (dt): the time-weighted mean activity, with the smoothing normalized
    by the smoothed occupancy so that sparse sampling does not bias it. Unvisited bins are NaN
    (they get no value from their neighbours). Without smoothing the map is the plain
    occupancy-normalized one, sum(a dt) / sum(dt) per bin.

    Returns a :class:`RateMap` (rate (ny, nx) or (K, ny, nx), bin edges in metres).
    Raises ValueError naming a bad argument and its accepted range.
    """
    bin_size = _positive("bin_size (m)", bin_size)
    smoothing = _positive("smoothing (m)", smoothing, allow_zero=True)
    min_occupancy = _positive("min_occupancy", min_occupancy, allow_zero=True)
    pos = np.asarray(position, dtype=float)
    if pos.ndim != 2 or pos.shape[1] != 2 or len(pos) == 0:
        raise ValueError(f"position must have shape (n, 2) with n >= 1 (metres), got {pos.shape}")
    if not np.all(np.isfinite(pos)):
        raise ValueError("position must be finite")
    n = len(pos)
    act = np.asarray(activity, dtype=float)
    single = act.ndim == 1
    if single:
        act = act[:, None]
    if act.ndim != 2 or act.shape[0] != n or act.shape[1] == 0:
        raise ValueError(f"activity must have shape ({n},) or ({n}, K) with K >= 1, got {np.shape(activity)}")
    if not np.all(np.isfinite(act)):
        raise ValueError("activity must be finite")
    if dt is None:
        w = np.ones(n)
    else:
        w = np.broadcast_to(np.asarray(dt, dtype=float), (n,)) if np.ndim(dt) == 0 else np.asarray(dt, dtype=float)
        if w.shape != (n,):
            raise ValueError(f"dt must be a scalar or have shape ({n},) (seconds), got {np.shape(dt)}")
        if not (np.all(np.isfinite(w)) and np.all(w >= 0)):
            raise ValueError("dt must be finite and >= 0 (seconds)")
    if extent is None:
        lo, hi = pos.min(axis=0), pos.max(axis=0)
        span = hi - lo
        check_bin_size(bin_size, float(span[0]), float(span[1]), allow_static=True)
        xmin, xmax, ymin, ymax = lo[0], max(hi[0], lo[0] + bin_size), lo[1], max(hi[1], lo[1] + bin_size)
    else:
        ext = np.asarray(extent, dtype=float)
        if ext.shape != (4,) or not np.all(np.isfinite(ext)) or ext[1] <= ext[0] or ext[3] <= ext[2]:
            raise ValueError(f"extent must be (xmin, xmax, ymin, ymax) metres with xmax > xmin and ymax > ymin, "
                             f"got {extent!r}")
        xmin, xmax, ymin, ymax = ext
        check_bin_size(bin_size, float(xmax - xmin), float(ymax - ymin))
    x_edges, y_edges = _edges(xmin, xmax, bin_size), _edges(ymin, ymax, bin_size)
    nbx, nby = len(x_edges) - 1, len(y_edges) - 1
    if nbx * nby > MAX_BINS:  # check_bin_size's range keeps within this; a guard for rounding
        raise ValueError(f"bin_size {bin_size} m gives {nbx} x {nby} bins over the extent; at most {MAX_BINS:.0e} bins")
    ix = np.floor((pos[:, 0] - x_edges[0]) / bin_size).astype(np.int64)
    iy = np.floor((pos[:, 1] - y_edges[0]) / bin_size).astype(np.int64)
    # A sample exactly on the upper edge of the extent belongs to the last bin.
    ix[(ix == nbx) & (pos[:, 0] <= x_edges[-1])] = nbx - 1
    iy[(iy == nby) & (pos[:, 1] <= y_edges[-1])] = nby - 1
    inside = (ix >= 0) & (ix < nbx) & (iy >= 0) & (iy < nby)
    flat = (iy * nbx + ix)[inside]
    occupancy = np.bincount(flat, weights=w[inside], minlength=nbx * nby).reshape(nby, nbx)
    weighted = act[inside] * w[inside, None]
    summed = np.stack([np.bincount(flat, weights=weighted[:, k], minlength=nbx * nby).reshape(nby, nbx)
                       for k in range(act.shape[1])])
    visited = occupancy > min_occupancy if min_occupancy > 0 else occupancy > 0
    occ = np.where(visited, occupancy, 0.0)
    summed = np.where(visited, summed, 0.0)
    if smoothing > 0:
        s = smoothing / bin_size
        occ_s = ndimage.gaussian_filter(occ, s, mode="constant", cval=0.0, truncate=4.0)
        summed = np.stack([ndimage.gaussian_filter(m, s, mode="constant", cval=0.0, truncate=4.0) for m in summed])
    else:
        occ_s = occ
    with np.errstate(invalid="ignore", divide="ignore"):
        rate = np.where(visited, summed / np.where(visited, occ_s, 1.0), np.nan)
    return RateMap(rate=rate[0] if single else rate, occupancy=occupancy, x_edges=x_edges, y_edges=y_edges,
                   bin_size=bin_size, smoothing=smoothing, min_occupancy=min_occupancy)


def _fast_length(n: int) -> int:
    """The smallest 2^a 3^b 5^c >= n (a fast FFT length)."""
    best = 1 << (n - 1).bit_length()
    p5 = 1
    while p5 < best:
        p35 = p5
        while p35 < best:
            v = p35
            while v < n:
                v *= 2
            best = min(best, v)
            p35 *= 3
        p5 *= 5
    return best


@dataclass
class Autocorrelogram:
    """Spatial autocorrelogram of a rate map.

    r: (2 ny - 1, 2 nx - 1) Pearson correlation in [-1, 1] at every 2-D lag, NaN where fewer
        than min_overlap bin pairs overlap (or the overlap is constant). r[ny - 1, nx - 1] is lag
        (0, 0); r[ny - 1 + j, nx - 1 + i] is the lag (i, j) bins, i along x (east), j along y (north).
    overlap: same shape, the number of valid bin pairs behind each value.
    bin_size: metres per lag step.
    """

    r: np.ndarray
    overlap: np.ndarray
    bin_size: float

    @property
    def centre(self) -> Tuple[int, int]:
        """Index (row, column) of lag (0, 0)."""
        return (self.r.shape[0] - 1) // 2, (self.r.shape[1] - 1) // 2

    @property
    def lags_x(self) -> np.ndarray:
        """(2 nx - 1,) lag of each column, metres (east)."""
        c = self.centre[1]
        return (np.arange(self.r.shape[1]) - c) * self.bin_size

    @property
    def lags_y(self) -> np.ndarray:
        """(2 ny - 1,) lag of each row, metres (north)."""
        c = self.centre[0]
        return (np.arange(self.r.shape[0]) - c) * self.bin_size

    @property
    def extent(self) -> Tuple[float, float, float, float]:
        """(xmin, xmax, ymin, ymax) metres of lag, for imshow (bins centred on the lags)."""
        h = 0.5 * self.bin_size
        return (float(self.lags_x[0] - h), float(self.lags_x[-1] + h), float(self.lags_y[0] - h),
                float(self.lags_y[-1] + h))

    def radius(self) -> np.ndarray:
        """Distance of every lag from the centre, metres, shape of r."""
        return np.hypot(self.lags_x[None, :], self.lags_y[:, None])


def autocorrelogram(rate: Union[RateMap, ArrayLike], bin_size: Optional[float] = None, *,
                    min_overlap: int = 20) -> Autocorrelogram:
    """Spatial autocorrelogram: Pearson correlation of a map with itself at every 2-D lag.

    rate: a single-cell :class:`RateMap` (its bin size is used) or a 2-D array (ny, nx) with
        NaN in unvisited bins (then bin_size, metres > 0, is needed; default 1: lags in bins).
    min_overlap: int >= 2, the least number of valid bin pairs a lag needs; fewer give NaN.

    At lag (i, j) the map is compared with itself shifted by i bins east and j bins north,
    over the bins valid in both (Hafting et al. 2005; Sargolini et al. 2006, SOM):

        r(i, j) = (n sum(x y) - sum(x) sum(y)) / sqrt((n sum(x^2) - sum(x)^2) (n sum(y^2) - sum(y)^2)),

    x the map at (ix, iy), y the map at (ix + i, iy + j), n the number of such pairs. All six sums
    are cross-correlations of the zero-filled map, its square and the validity mask, computed
    with zero-padded FFTs (no circular wrap); the map's mean is removed first, which leaves
    every r unchanged, for precision.
    The result is symmetric, r(-i, -j) = r(i, j), and r(0, 0) = 1.
    """
    if isinstance(rate, RateMap):
        if rate.rate.ndim != 2:
            raise ValueError(f"rate must be a single-cell map; this one has {rate.n_cells} cells (use .cell(k))")
        bin_size = rate.bin_size if bin_size is None else bin_size
        values = rate.rate
    else:
        values = np.asarray(rate, dtype=float)
    bin_size = _positive("bin_size (m)", 1.0 if bin_size is None else bin_size)
    if values.ndim != 2 or min(values.shape) < 1:
        raise ValueError(f"rate must be a 2-D map (ny, nx), got shape {values.shape}")
    if isinstance(min_overlap, bool) or not isinstance(min_overlap, (int, np.integer)) or min_overlap < 2:
        raise ValueError(f"min_overlap must be an integer >= 2 (bin pairs), got {min_overlap!r}")
    if np.any(np.isinf(values)):
        raise ValueError("rate must not hold +-Inf (NaN marks unvisited bins)")
    valid = np.isfinite(values)
    m = valid.astype(float)
    x = np.where(valid, values, 0.0)
    if valid.any():
        x = np.where(valid, x - x[valid].mean(), 0.0)
        scale = np.abs(x).max()
        if scale > 0:
            x = x / scale
    x2 = x * x

    ny, nx = values.shape
    shape = (2 * ny - 1, 2 * nx - 1)
    fft_shape = tuple(_fast_length(s) for s in shape)
    spectra = {}

    def spectrum(name, a):
        if name not in spectra:
            spectra[name] = np.fft.rfft2(a, fft_shape)
        return spectra[name]

    def corr(a_name, a, b_name, b):  # out[d] = sum_l a[l + d] b[l], d from -(ny-1, nx-1) to (ny-1, nx-1)
        full = np.fft.irfft2(spectrum(a_name, a) * np.conj(spectrum(b_name, b)), fft_shape)
        # Circular lags: d >= 0 at [d], d < 0 at [size + d]; roll lag -(n-1) to index 0.
        full = np.roll(full, (ny - 1, nx - 1), axis=(0, 1))
        return full[:shape[0], :shape[1]]

    n = np.rint(corr("m", m, "m", m))
    sx, sy = corr("m", m, "x", x), corr("x", x, "m", m)
    sxx, syy = corr("m", m, "x2", x2), corr("x2", x2, "m", m)
    sxy = corr("x", x, "x", x)
    with np.errstate(invalid="ignore", divide="ignore"):
        num = n * sxy - sx * sy
        vx = n * sxx - sx * sx
        vy = n * syy - sy * sy
        # FFT round-off is ~1e-12 of the largest sums: a variance below that is a constant overlap.
        tol = 1e-9 * max(1.0, float(np.max(n)) * float(np.max(sxx)))
        r = num / np.sqrt(vx * vy)
        r[(n < min_overlap) | (vx <= tol) | (vy <= tol)] = np.nan
    r = np.clip(r, -1.0, 1.0)
    cy, cx = values.shape[0] - 1, values.shape[1] - 1
    if np.isfinite(r[cy, cx]):
        r[cy, cx] = 1.0
    return Autocorrelogram(r=r, overlap=n.astype(np.int64), bin_size=bin_size)
