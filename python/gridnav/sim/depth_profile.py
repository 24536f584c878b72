"""Kinematic depth of the simulated vehicle: the planar model has no vertical channel.

With dive.enabled (gridnav.sim.params.DiveParams) the depth d(t), positive down, is::

    d(t) = d_s + min( r_d (t - t_0)^+ ,  r_a (t_1 - t)^+ ,  D - d_s )

d_s = surface_depth_m, D = disturbance.vehicle_depth_m (the hold depth), r_d / r_a the descent
and ascent rates, t_0 = surface_start_s the start of the dive, t_1 = t_a + (D - d_s) / r_a the
time the vehicle is back at the surface after an ascent that starts at t_a, and (.)^+ = max(0, .).
The three branches are the descent, the ascent and the hold; taking their minimum keeps d(t)
continuous when a short run makes them overlap (the vehicle then turns back before reaching D).
The vertical velocity is the slope of the active branch (up positive: w = -d'(t)), piecewise
constant. Truth z (up) = -d(t). Roll and pitch are zero, so the body z axis is the world up axis
and the DVL's body z velocity gains w.

When the profile is off, d(t) = D for all t and w = 0 (the model as it always was).

Excursions (dive.excursions, independent of dive.enabled): short dives [s_i, s_i + L_i] of extra
depth E = excursion_depth_m added to the depth above, each a trapezoid::

    e_i(t) = min( r_d (t - s_i)^+ ,  r_a (s_i + L_i - t)^+ ,  E )      (0 outside the window)

d(t) += sum_i e_i(t), w gains -de_i/dt (-r_d going down, +r_a coming up). A vehicle working near
the surface that ducks under loses its GPS while d(t) > gps.max_depth_m.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np

from .params import DiveParams


class DepthProfile:
    """d(t) and w(t) of the module docstring.

    hold_depth: D [m]. ascent_start: t_a [s] (inf: no ascent). Attributes in SI units.
    """

    def __init__(self, p: DiveParams, hold_depth: float, ascent_start: float = math.inf):
        self.enabled = bool(p.enabled)
        self.hold_depth = float(hold_depth)
        self.surface = float(p.surface_depth_m) if self.enabled else self.hold_depth
        self.rate_down = float(p.descent_rate_mps)
        self.rate_up = float(p.ascent_rate_mps)
        self.dive_start = float(p.surface_start_s)
        self.span = self.hold_depth - self.surface
        self.ascent_start = float(ascent_start)
        self.back_at_surface = self.ascent_start + self.span / self.rate_up
        self.excursions = [(float(a), float(b)) for a, b in p.excursions]
        self.excursion_depth = float(p.excursion_depth_m)

    @property
    def varies(self) -> bool:
        """True when the depth is not the constant D (the profile or excursions are on)."""
        return self.enabled or bool(self.excursions)

    def _excursion_branches(self, t: np.ndarray, start: float, length: float):
        down = self.rate_down * np.maximum(0.0, t - start)
        up = self.rate_up * np.maximum(0.0, start + length - t)
        return down, up

    def _excursion_depth(self, t: np.ndarray) -> np.ndarray:
        extra = np.zeros(t.shape)
        for start, length in self.excursions:
            down, up = self._excursion_branches(t, start, length)
            extra += np.minimum(np.minimum(down, up), self.excursion_depth)
        return extra

    def _excursion_w(self, t: np.ndarray) -> np.ndarray:
        w = np.zeros(t.shape)
        for start, length in self.excursions:
            down, up = self._excursion_branches(t, start, length)
            inside = (t >= start) & (t < start + length)
            going_down = inside & (down < up) & (down < self.excursion_depth)
            coming_up = inside & (up <= down) & (up < self.excursion_depth)
            w += np.where(going_down, -self.rate_down, np.where(coming_up, self.rate_up, 0.0))
        return w

    @staticmethod
    def start_hold_s(p: DiveParams, hold_depth: float) -> float:
        """Time [s] the vehicle holds its initial position before flying the path: the surface
        wait plus the descent (0 when the profile is off)."""
        if not p.enabled:
            return 0.0
        return p.surface_start_s + (hold_depth - p.surface_depth_m) / p.descent_rate_mps

    @staticmethod
    def end_extension_s(p: DiveParams, hold_depth: float) -> float:
        """Time [s] the run goes on after the mission is complete: ascent plus surface wait
        (0 when the profile is off)."""
        if not p.enabled:
            return 0.0
        return (hold_depth - p.surface_depth_m) / p.ascent_rate_mps + p.surface_end_s

    @classmethod
    def for_run(cls, p: DiveParams, hold_depth: float, t_end: float,
                t_done: Optional[float]) -> "DepthProfile":
        """The profile of a finished run: the ascent starts when the mission is complete
        (t_done, None if never) or in time to be at the surface surface_end_s before t_end,
        whichever is earlier."""
        if not p.enabled:
            return cls(p, hold_depth)
        latest = t_end - cls.end_extension_s(p, hold_depth)
        start = latest if t_done is None else min(float(t_done), latest)
        return cls(p, hold_depth, start)

    def _branches(self, t: np.ndarray):
        down = self.rate_down * np.maximum(0.0, t - self.dive_start)
        up = self.rate_up * np.maximum(0.0, self.back_at_surface - t)
        return down, up

    def depth(self, t) -> np.ndarray:
        """Depth below the still surface [m], positive down, at times t [s]."""
        t = np.asarray(t, dtype=float)
        if not self.enabled:
            base = np.full(t.shape, self.hold_depth)
        else:
            down, up = self._branches(t)
            base = self.surface + np.minimum(np.minimum(down, up), self.span)
        return base + self._excursion_depth(t) if self.excursions else base

    def z(self, t) -> np.ndarray:
        """Height, up [m] (world ENU z) = -depth."""
        return -self.depth(t)

    def vertical_velocity(self, t) -> np.ndarray:
        """w = dz/dt [m/s], up positive: -r_d while descending, +r_a while ascending, else 0
        (the slope of the branch that is the minimum, the right-hand slope at the corners)."""
        t = np.asarray(t, dtype=float)
        if not self.enabled:
            base = np.zeros(t.shape)
        else:
            down, up = self._branches(t)
            descending = (down < up) & (down < self.span) & (t >= self.dive_start)
            ascending = (up <= down) & (t >= self.ascent_start) & (t < self.back_at_surface)
            base = np.where(descending, -self.rate_down,
                            np.where(ascending, self.rate_up, 0.0))
        return base + self._excursion_w(t) if self.excursions else base

    def summary(self) -> dict:
        return {"enabled": self.enabled, "hold_depth_m": self.hold_depth,
                "surface_depth_m": self.surface, "dive_start_s": self.dive_start,
                "bottom_reached_s": (self.dive_start + self.span / self.rate_down
                                     if self.enabled else None),
                "ascent_start_s": self.ascent_start if self.enabled else None,
                "surface_reached_s": self.back_at_surface if self.enabled else None,
                **({"excursions": [[a, b] for a, b in self.excursions],
                    "excursion_depth_m": self.excursion_depth} if self.excursions else {})}
