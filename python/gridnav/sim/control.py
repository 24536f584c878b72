"""Guidance (line of sight) and PID control of the simulated BlueROV2.

Guidance gives a desired course chi_d (direction of the velocity over ground), a speed
U_d and a yaw-rate feedforward, from the true position (world ENU):

* circle, centre c, radius R: polar angle theta of the vehicle about c, path tangent
  alpha = theta +- pi/2 (ccw / cw), cross-track error to the left of the path
  e = +-(R - |p - c|), chi_d = alpha - atan(e / Delta) (Fossen 2011, ch. 10, lookahead
  Delta), yaw-rate feedforward +-U_d / R.
* waypoints: segment k from p_k to p_k+1 with angle alpha_k, along-track s and left
  cross-track e, the same LOS law; switch to the next segment when |p - p_k+1| < R_acc or
  s passes the segment length. After the last waypoint the vehicle holds it.

Control (all three planar degrees of freedom; the BlueROV2 Heavy's four vectored
horizontal thrusters make it fully actuated in the plane):

* heading reference psi_ref: chi_d ("course" mode: bow along the course) or a fixed
  heading ("fixed" mode, the vehicle crabs/strafes), rate-limited;
* desired velocity over ground V_d = U (cos chi_d, sin chi_d), rotated into the body
  frame, (u_d, v_d). In course mode U = U_d max(0, cos(chi_d - psi)): the vehicle slows
  down while it turns at a corner;
* surge and sway: PI on u_d - u, v_d - v (velocity over ground), heading: PID on
  wrap(psi_ref - psi) with the D term on r_ref - r; plus (optional) feedforward of the
  model damping and Coriolis terms at the desired velocity;
* saturation: tau scaled down so |tau_u|/F_u + |tau_v|/F_v + |tau_r|/N_r <= 1, which is
  exact for the symmetric X layout of the horizontal thrusters; integrators freeze while
  saturated (anti-windup).

Station keeping (Controller.hold, after the last waypoint and, with the dive profile, at the
start point before the path): V_d = hold_gain (p_hold - p), capped at U_d, heading held.

The controller runs once per simulation step (zero-order hold over the RK4 step) and uses
the true state (see ControllerParams).
"""
from __future__ import annotations

import math
from typing import List, Sequence, Tuple

from ..angles import TWO_PI, wrap_angle
from .params import ControllerParams, PathConfig, VehicleParams
from .vehicle import RigidBodyModel


def lawnmower_waypoints(x0: float, y0: float, p: PathConfig) -> List[Tuple[float, float]]:
    """Waypoints of a lawnmower survey starting at (x0, y0), world ENU [m].

    Lanes of p.lane_length_m along p.lane_heading_deg, stepping p.lane_spacing_m to the
    left or right (p.turn) between lanes; the first point is the end of the first lane.
    """
    h = math.radians(p.lane_heading_deg)
    d = (math.cos(h), math.sin(h))
    side = 1.0 if p.turn == "left" else -1.0
    n = (-side * d[1], side * d[0])
    pts = []
    x, y = x0, y0
    for lane in range(p.lanes):
        sign = 1.0 if lane % 2 == 0 else -1.0
        x, y = x + sign * p.lane_length_m * d[0], y + sign * p.lane_length_m * d[1]
        pts.append((x, y))
        if lane < p.lanes - 1:
            x, y = x + p.lane_spacing_m * n[0], y + p.lane_spacing_m * n[1]
            pts.append((x, y))
    return pts


def route_waypoints(x0: float, y0: float, p: PathConfig) -> List[Tuple[float, float]]:
    """The waypoint sequence flown for kind 'waypoints' (repeated laps) or 'lawnmower'."""
    if p.kind == "lawnmower":
        return lawnmower_waypoints(x0, y0, p)
    return [tuple(map(float, w)) for w in p.waypoints] * int(round(p.laps))


def nominal_path_length(x0: float, y0: float, p: PathConfig) -> float:
    """Length [m] of the commanded path from the initial position (0 for 'idle')."""
    if p.kind == "circle":
        to_circle = abs(math.hypot(x0 - p.center_xy[0], y0 - p.center_xy[1]) - p.radius_m)
        return to_circle + p.laps * TWO_PI * p.radius_m
    if p.kind == "idle":
        return 0.0
    pts = [(x0, y0)] + route_waypoints(x0, y0, p)
    return sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(pts[:-1], pts[1:]))


class Guidance:
    """Line-of-sight guidance along a circle or a waypoint route (see module docstring).

    reference(x, y) -> (chi_d [rad], speed [m/s], yaw-rate feedforward [rad/s]).
    done: True once the circle laps are flown or the last waypoint is reached.
    holding: True after the last waypoint (the controller then station-keeps).
    """

    def __init__(self, path: PathConfig, lookahead_m: float, acceptance_radius_m: float,
                 x0: float, y0: float):
        self.kind = path.kind
        self.speed = path.speed_mps
        self.lookahead = lookahead_m
        self.acceptance = acceptance_radius_m
        self.done = False
        self.holding = False
        if self.kind == "circle":
            self.cx, self.cy = map(float, path.center_xy)
            self.radius = path.radius_m
            self.sense = 1.0 if path.direction == "ccw" else -1.0
            self.target_angle = path.laps * TWO_PI
            self.swept = 0.0
            self.last_theta = math.atan2(y0 - self.cy, x0 - self.cx)
        elif self.kind in ("waypoints", "lawnmower"):
            self.points: Sequence[Tuple[float, float]] = route_waypoints(x0, y0, path)
            self.index = 0  # segment from start point to points[index]
            self.start = (x0, y0)
            self.reached: List[int] = []

    def reference(self, x: float, y: float) -> Tuple[float, float, float]:
        if self.kind == "circle":
            return self._circle(x, y)
        return self._waypoints(x, y)

    def _circle(self, x: float, y: float) -> Tuple[float, float, float]:
        dx, dy = x - self.cx, y - self.cy
        theta = math.atan2(dy, dx)
        self.swept += self.sense * wrap_angle(theta - self.last_theta)
        self.last_theta = theta
        if self.swept >= self.target_angle:
            self.done = True
        alpha = theta + self.sense * 0.5 * math.pi
        e_left = self.sense * (self.radius - math.hypot(dx, dy))
        chi = alpha - math.atan(e_left / self.lookahead)
        return chi, self.speed, self.sense * self.speed / self.radius

    def _waypoints(self, x: float, y: float) -> Tuple[float, float, float]:
        while not self.holding:
            ax, ay = self.start
            bx, by = self.points[self.index]
            sx, sy = bx - ax, by - ay
            length = math.hypot(sx, sy)
            if length < 1e-9:
                self._advance()
                continue
            tx, ty = sx / length, sy / length
            along = (x - ax) * tx + (y - ay) * ty
            if math.hypot(bx - x, by - y) < self.acceptance or along >= length:
                self._advance()
                continue
            e_left = -(x - ax) * ty + (y - ay) * tx
            chi = math.atan2(ty, tx) - math.atan(e_left / self.lookahead)
            return chi, self.speed, 0.0
        return math.nan, 0.0, 0.0

    def _advance(self) -> None:
        self.reached.append(self.index)
        self.start = self.points[self.index]
        self.index += 1
        if self.index >= len(self.points):
            self.index = len(self.points) - 1
            self.done = True
            self.holding = True

    @property
    def hold_point(self) -> Tuple[float, float]:
        return self.points[-1]

    def __repr__(self) -> str:
        if self.kind == "circle":
            return (f"Guidance(circle, R={self.radius:g} m, swept={self.swept:.3g} rad of "
                    f"{self.target_angle:.3g}, done={self.done})")
        return (f"Guidance({self.kind}, segment {self.index + 1}/{len(self.points)}, "
                f"done={self.done})")


class Controller:
    """PI velocity (surge, sway) and PID heading control with saturation (see module docstring).

    step(x, y, psi, u, v, r, dt) -> (tau_u [N], tau_v [N], tau_r [N m]), body FLU, where
    (u, v) is the velocity over ground in the body frame and r the yaw rate.
    """

    def __init__(self, c: ControllerParams, vehicle: VehicleParams, path: PathConfig,
                 x0: float, y0: float, psi0: float):
        self.p = c
        self.model = RigidBodyModel.from_params(vehicle)
        self.limits = (vehicle.max_surge_n, vehicle.max_sway_n, vehicle.max_yaw_nm)
        self.idle = path.kind == "idle"
        self.guidance = None if self.idle else Guidance(path, c.lookahead_m,
                                                        c.acceptance_radius_m, x0, y0)
        self.fixed = c.heading_mode == "fixed"
        self.psi_ref = math.radians(c.fixed_heading_deg) if self.fixed else psi0
        self.r_ref_max = math.radians(c.max_yaw_rate_ref_deg_s)
        self.int_u = self.int_v = self.int_psi = 0.0
        self.saturated_steps = 0

    @property
    def done(self) -> bool:
        return self.guidance is not None and self.guidance.done

    def step(self, x: float, y: float, psi: float, u: float, v: float, r: float,
             dt: float) -> Tuple[float, float, float]:
        if self.idle:
            return 0.0, 0.0, 0.0
        g = self.guidance
        chi, speed, r_ff = g.reference(x, y)
        if g.holding:
            return self.hold(x, y, psi, u, v, r, dt, g.hold_point)
        psi_target = self.psi_ref if self.fixed else chi
        if not self.fixed:
            speed *= max(0.0, math.cos(wrap_angle(chi - psi)))
        vx, vy = speed * math.cos(chi), speed * math.sin(chi)
        return self._command(psi, u, v, r, dt, vx, vy, psi_target, r_ff)

    def hold(self, x: float, y: float, psi: float, u: float, v: float, r: float, dt: float,
             point: Tuple[float, float]) -> Tuple[float, float, float]:
        """Station keeping at point (world ENU) with the heading reference held: desired
        velocity hold_gain x (point - p), capped at the path speed. step() uses it after the
        last waypoint; the simulator calls it before the path starts (dive profile)."""
        if self.idle:
            return 0.0, 0.0, 0.0
        c, g = self.p, self.guidance
        hx, hy = point
        vx, vy = c.hold_gain * (hx - x), c.hold_gain * (hy - y)
        norm = math.hypot(vx, vy)
        if norm > g.speed:
            vx, vy = vx * g.speed / norm, vy * g.speed / norm
        return self._command(psi, u, v, r, dt, vx, vy, self.psi_ref, 0.0)

    def _command(self, psi: float, u: float, v: float, r: float, dt: float, vx: float,
                 vy: float, psi_target: float, r_ff: float) -> Tuple[float, float, float]:
        """Thrust for a desired velocity over ground (vx, vy) [m/s, world ENU] and heading
        target [rad] with yaw-rate feedforward r_ff [rad/s]: PI / PID, feedforward, saturation."""
        c = self.p
        cpsi, spsi = math.cos(psi), math.sin(psi)
        # Rate-limited heading reference; the circle's turn rate is fed forward.
        step = wrap_angle(psi_target - self.psi_ref)
        max_step = self.r_ref_max * dt
        step = max(-max_step, min(max_step, step))
        self.psi_ref = wrap_angle(self.psi_ref + step)
        r_ref = step / dt
        if abs(r_ff) > 0.0 and abs(step) < max_step:
            r_ref = r_ff

        u_d = cpsi * vx + spsi * vy
        v_d = -spsi * vx + cpsi * vy
        e_u, e_v = u_d - u, v_d - v
        e_psi = wrap_angle(self.psi_ref - psi)
        tau_u = c.surge_kp * e_u + c.surge_ki * self.int_u
        tau_v = c.sway_kp * e_v + c.sway_ki * self.int_v
        tau_r = c.heading_kp * e_psi + c.heading_ki * self.int_psi + c.heading_kd * (r_ref - r)
        if c.feedforward:
            m = self.model
            fu, fv, fr = m.damping_force(u_d, v_d, r_ref)
            tau_u += fu - m.m22 * v_d * r_ref
            tau_v += fv + m.m11 * u_d * r_ref
            tau_r += fr + (m.m22 - m.m11) * u_d * v_d

        load = (abs(tau_u) / self.limits[0] + abs(tau_v) / self.limits[1]
                + abs(tau_r) / self.limits[2])
        if load > 1.0:
            tau_u, tau_v, tau_r = tau_u / load, tau_v / load, tau_r / load
            self.saturated_steps += 1
        else:
            self.int_u += e_u * dt
            self.int_v += e_v * dt
            self.int_psi += e_psi * dt
        return tau_u, tau_v, tau_r

    def __repr__(self) -> str:
        mode = "idle" if self.idle else self.p.heading_mode
        return (f"Controller(mode={mode}, psi_ref={math.degrees(self.psi_ref):.1f} deg, "
                f"saturated_steps={self.saturated_steps}, guidance={self.guidance!r})")
