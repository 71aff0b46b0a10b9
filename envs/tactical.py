"""TacticalWorld: B matches of 2-D primitive-level bodies stepped together in numpy (for training)."""

from __future__ import annotations

import math

import numpy as np

from nao_wbc.primitives import Primitive

from .calibration import Calibration, load_calibration, validate_calibration
from .field import Field, check_team_size, field_for_team_size
from .possession import NO_ROBOT
from .world import WorldEvents

DECISION_TICK_S = 0.2  # one decision tick: each robot gets one primitive per tick [s]

_WALK, _LEFT, _RIGHT, _KICK = int(Primitive.WALK), int(Primitive.TURN_LEFT), int(Primitive.TURN_RIGHT), int(
    Primitive.KICK)


class TacticalWorld:
    """B matches, 2N disc-shaped robots and a ball each; every step is array arithmetic over (B, 2N).

    WALK moves a robot along its heading at walk speed, TURN_* turn it in place, KICK makes it busy for the
    kick's duration and, at the foot's contact time, launches the ball along the heading (speed and
    direction drawn from the calibration) if the ball is within reach and in front. Footprints never
    overlap (pairs are pushed apart); the ball rolls with constant deceleration, is swept against the
    footprints and bounces off them with restitution relative to the robot's motion, so a robot walking
    into the ball pushes it ahead (dribbling). A walking robot pushing another may fall (calibrated chance),
    then lies for the recovery time. Robots stay on the field and its border strip; the ball is left to the
    referee once it crosses a line.
    """

    def __init__(self, num_matches: int, team_size: int, field: Field | None = None,
                 calibration: Calibration | None = None, seed: int | None = 0, tick_s: float = DECISION_TICK_S):
        if isinstance(num_matches, bool) or not isinstance(num_matches, (int, np.integer)) or num_matches < 1:
            raise ValueError(f"num_matches must be an integer >= 1, got {num_matches!r}")
        self.num_matches = int(num_matches)
        self.team_size = check_team_size(team_size)
        self.field = field or field_for_team_size(self.team_size)
        self.calibration = validate_calibration(calibration or load_calibration())
        self.tick_s = float(tick_s)
        self.ball_radius_m = self.calibration.ball_radius_m
        self._derive_constants()
        b, r = self.num_matches, 2 * self.team_size
        self._xy = np.zeros((b, r, 2))
        self._heading = np.zeros((b, r))
        self._kick_left = np.zeros((b, r), dtype=np.int32)  # ticks of the current kick still to run
        self._down_left = np.zeros((b, r), dtype=np.int32)  # ticks a fallen robot still lies
        self._ball_xy = np.zeros((b, 2))
        self._ball_v = np.zeros((b, 2))
        self._rows = np.arange(b)
        self._make_pairs(r)
        self.seed(seed)

    def _derive_constants(self) -> None:
        c, dt = self.calibration, self.tick_s
        self._walk_step_m = c.walk_speed_mps * dt
        self._turn_step_rad = c.turn_rate_radps * dt
        self._kick_ticks = max(1, math.ceil(c.kick_duration_s / dt - 1e-9))
        self._contact_left = self._kick_ticks - min(self._kick_ticks - 1, round(c.kick_contact_s / dt))
        self._down_ticks = max(1, math.ceil(c.fall_recovery_s / dt - 1e-9))
        self._body_gap_m = 2.0 * c.robot_radius_m
        self._bounce_gap_m = c.robot_radius_m + c.ball_radius_m
        self._kick_range_m = self._bounce_gap_m + c.kick_reach_m
        self._cos_cone = math.cos(c.kick_cone_rad)
        self._x_limit_m = self.field.half_length_m + self.field.border_strip_m - c.robot_radius_m
        self._y_limit_m = self.field.half_width_m + self.field.border_strip_m - c.robot_radius_m

    def _make_pairs(self, r: int) -> None:
        """Every pair (i < j) of robots once, the +1/-1 matrix that hands a pair's push to both, and a fixed
        direction to separate two robots standing exactly on one spot."""
        self._pair_i, self._pair_j = np.triu_indices(r, k=1)
        p = self._pair_i.size
        self._pair_sign = np.zeros((p, r))
        self._pair_sign[np.arange(p), self._pair_i] = 1.0
        self._pair_sign[np.arange(p), self._pair_j] = -1.0
        angle = np.arange(p) * 2.399963  # golden angle spreads the pairs' directions
        self._pair_dir = np.stack([np.cos(angle), np.sin(angle)], axis=1)

    # --- the World interface ---
    @property
    def robot_xy_m(self) -> np.ndarray:
        return self._xy

    @property
    def robot_heading_rad(self) -> np.ndarray:
        return self._heading

    @property
    def robot_busy(self) -> np.ndarray:
        return self._kick_left > 0

    @property
    def robot_fallen(self) -> np.ndarray:
        return self._down_left > 0

    @property
    def ball_xy_m(self) -> np.ndarray:
        return self._ball_xy

    @property
    def ball_velocity_mps(self) -> np.ndarray:
        return self._ball_v

    def seed(self, seed: int | None) -> None:
        self.rng = np.random.default_rng(seed)

    def place_robots(self, mask: np.ndarray, xy_m: np.ndarray, heading_rad: np.ndarray) -> None:
        """Stand the robots of the masked matches at xy_m (B or 1, R, 2), heading_rad; kicks and falls end."""
        m = np.asarray(mask, dtype=bool)
        self._xy[m] = np.broadcast_to(xy_m, self._xy.shape)[m]
        self._heading[m] = np.broadcast_to(heading_rad, self._heading.shape)[m]
        self._kick_left[m] = 0
        self._down_left[m] = 0

    def place_ball(self, mask: np.ndarray, xy_m: np.ndarray) -> None:
        """Put the ball of the masked matches at xy_m (B or 1, 2), at rest."""
        m = np.asarray(mask, dtype=bool)
        self._ball_xy[m] = np.broadcast_to(xy_m, self._ball_xy.shape)[m]
        self._ball_v[m] = 0.0

    # --- one decision tick ---
    def step(self, primitives: np.ndarray) -> WorldEvents:
        """Run one decision tick for all matches; primitives (B, R) of Primitive values (busy/fallen ignored)."""
        a = np.asarray(primitives)
        free = (self._kick_left == 0) & (self._down_left == 0)
        start_xy = self._xy.copy()
        self._turn(a, free)
        walking = free & (a == _WALK)
        self._walk(walking)
        self._kick_left[free & (a == _KICK)] = self._kick_ticks
        pushed = self._separate_robots()
        self._keep_on_pitch()
        robot_v = (self._xy - start_xy) * (1.0 / self.tick_s)
        kicker = self._kick_ball()
        toucher = self._roll_ball(robot_v)
        toucher = np.where(kicker != NO_ROBOT, kicker, toucher)
        fell = self._falls(walking & pushed)
        self._kick_left -= self._kick_left > 0
        self._down_left -= self._down_left > 0
        return WorldEvents(kicker=kicker, toucher=toucher, fell=fell)

    def _turn(self, a: np.ndarray, free: np.ndarray) -> None:
        turn = (free & (a == _LEFT)).astype(np.float64) - (free & (a == _RIGHT))
        h = self._heading + turn * self._turn_step_rad
        self._heading = (h + math.pi) % (2.0 * math.pi) - math.pi

    def _walk(self, walking: np.ndarray) -> None:
        step = walking * self._walk_step_m
        self._xy[..., 0] += step * np.cos(self._heading)
        self._xy[..., 1] += step * np.sin(self._heading)

    def _separate_robots(self) -> np.ndarray:
        """Push overlapping footprints apart, each by half the overlap; (B, R) bool: robots that were pushed."""
        i, j = self._pair_i, self._pair_j
        x, y = self._xy[..., 0], self._xy[..., 1]
        dx = x[:, i] - x[:, j]  # (B, P) from j to i, over the R (R - 1) / 2 pairs
        dy = y[:, i] - y[:, j]
        dist2 = dx * dx + dy * dy
        touching = dist2 < self._body_gap_m**2
        if not touching.any():
            return np.zeros(self._xy.shape[:2], dtype=bool)
        dist = np.sqrt(dist2)
        apart = dist > 1e-9
        half_overlap = np.where(touching, 0.5 * (self._body_gap_m - dist), 0.0)
        scale = half_overlap / np.where(apart, dist, 1.0)
        px = np.where(apart, dx * scale, half_overlap * self._pair_dir[:, 0])
        py = np.where(apart, dy * scale, half_overlap * self._pair_dir[:, 1])
        self._xy[..., 0] += px @ self._pair_sign
        self._xy[..., 1] += py @ self._pair_sign
        return (touching.astype(np.float64) @ np.abs(self._pair_sign)) > 0.0

    def _keep_on_pitch(self) -> None:
        np.clip(self._xy[..., 0], -self._x_limit_m, self._x_limit_m, out=self._xy[..., 0])
        np.clip(self._xy[..., 1], -self._y_limit_m, self._y_limit_m, out=self._xy[..., 1])

    def _kick_ball(self) -> np.ndarray:
        """Robots whose foot meets the ball now launch it; (B,) kicker index or NO_ROBOT."""
        contact = self._kick_left == self._contact_left
        if not contact.any():
            return np.full(self.num_matches, NO_ROBOT)
        to_ball = self._ball_xy[:, None, :] - self._xy
        dist = np.sqrt(to_ball[..., 0] ** 2 + to_ball[..., 1] ** 2)
        c, s = np.cos(self._heading), np.sin(self._heading)
        ahead = to_ball[..., 0] * c + to_ball[..., 1] * s
        reach = contact & (dist <= self._kick_range_m) & (ahead >= self._cos_cone * dist)
        score = np.where(reach, dist, np.inf)
        kicker = np.argmin(score, axis=1)
        kicked = np.isfinite(score[self._rows, kicker])
        cal = self.calibration
        noise = self.rng.standard_normal((2, self.num_matches))
        speed = np.maximum(0.0, cal.ball_launch_speed_mps + cal.ball_launch_speed_std_mps * noise[0])
        direction = self._heading[self._rows, kicker] + cal.kick_direction_std_rad * noise[1]
        launch = np.stack([speed * np.cos(direction), speed * np.sin(direction)], axis=1)
        self._ball_v = np.where(kicked[:, None], launch, self._ball_v)
        return np.where(kicked, kicker, NO_ROBOT)

    def _roll_ball(self, robot_v: np.ndarray) -> np.ndarray:
        """Roll the ball one tick, swept against the footprints; (B,) index of a robot it bounced off, or -1."""
        dt, decel = self.tick_s, self.calibration.ball_rolling_decel_mps2
        v = self._ball_v
        speed = np.sqrt(v[:, 0] ** 2 + v[:, 1] ** 2)
        moving_s = np.minimum(dt, speed / decel)
        travel = speed * moving_s - 0.5 * decel * moving_s**2
        scale = np.where(speed > 0.0, travel / np.where(speed > 0.0, speed, 1.0), 0.0)
        disp = v * scale[:, None]  # (B, 2) this tick's roll [m]
        v_after = v * (np.maximum(0.0, speed - decel * dt) / np.where(speed > 0.0, speed, 1.0))[:, None]
        t_hit, robot = self._first_contact(disp)
        hit = t_hit <= 1.0
        self._ball_xy = self._ball_xy + disp * np.minimum(t_hit, 1.0)[:, None]
        self._ball_v = v_after
        if hit.any():
            self._bounce(hit, robot, robot_v)
        return np.where(hit, robot, NO_ROBOT)

    def _first_contact(self, disp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Fraction of this tick's roll at which the ball first meets a footprint (inf if none), and which."""
        rel = self._ball_xy[:, None, :] - self._xy  # (B, R, 2)
        gap2 = self._bounce_gap_m**2
        cc = rel[..., 0] ** 2 + rel[..., 1] ** 2 - gap2
        a = (disp[:, 0] ** 2 + disp[:, 1] ** 2)[:, None]
        b = 2.0 * (rel[..., 0] * disp[:, None, 0] + rel[..., 1] * disp[:, None, 1])
        disc = b * b - 4.0 * a * cc
        approaching = (b < 0.0) & (disc >= 0.0) & (a > 0.0)
        t = np.where(approaching, (-b - np.sqrt(np.maximum(disc, 0.0))) / (2.0 * np.where(a > 0.0, a, 1.0)), np.inf)
        t = np.where(cc <= 0.0, 0.0, t)
        t = np.where(t >= 0.0, t, np.inf)
        robot = np.argmin(t, axis=1)
        return t[self._rows, robot], robot

    def _bounce(self, hit: np.ndarray, robot: np.ndarray, robot_v: np.ndarray) -> None:
        """Move the ball out of the footprint it hit and reflect its velocity relative to that robot's."""
        rows = self._rows[hit]
        r = robot[hit]
        centre = self._xy[rows, r]
        n = self._ball_xy[rows] - centre
        norm = np.sqrt(n[:, 0] ** 2 + n[:, 1] ** 2)
        n = np.where((norm > 1e-9)[:, None], n / np.maximum(norm, 1e-9)[:, None], np.array([1.0, 0.0]))
        self._ball_xy[rows] = centre + n * (self._bounce_gap_m + 1e-6)
        rel = self._ball_v[rows] - robot_v[rows, r]
        vn = rel[:, 0] * n[:, 0] + rel[:, 1] * n[:, 1]
        impulse = np.where(vn < 0.0, -(1.0 + self.calibration.ball_restitution) * vn, 0.0)
        self._ball_v[rows] += impulse[:, None] * n

    def _falls(self, pushing: np.ndarray) -> np.ndarray:
        chance = self.calibration.fall_chance_per_contact_tick
        if chance <= 0.0 or not pushing.any():
            return np.zeros_like(pushing)
        fell = pushing & (self.rng.random(pushing.shape) < chance)
        self._down_left[fell] = self._down_ticks
        self._kick_left[fell] = 0
        return fell
