"""TacticalWorld: B matches of 2-D primitive-level bodies stepped together in numpy (for training)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nao_wbc import avoidance
from nao_wbc.approach import ApproachSettings, ball_in_the_way

from .actions import Action, KickRule, kick_targets, team_sign, within_kick_cone
from .calibration import CONTACT_RANGE_M, Calibration, load_calibration, validate_calibration
from .field import Field, check_team_size, field_for_team_size
from .locomotion import commanded_rates, ramp_rates
from .observation import viewing_order
from .possession import NO_ROBOT, tied_for_least, uncontested_robot
from .referee import NO_TEAM, goal_scored
from .seeding import TEAM_STREAMS, match_rngs
from .variation import KICK_OFF_JITTER_M
from .world import WorldEvents

DECISION_TICK_S = 0.2  # one decision tick: each robot gets one action per tick [s]

_SHOOT, _STAY, _PASS = (int(a) for a in (Action.SHOOT, Action.STAY, Action.PASS))
_APPROACH = ApproachSettings()  # the body's walk-up: where it lines up, how it goes round the ball
_NO_WALK_UP = -1


@dataclass(frozen=True)
class RobotPairs:
    """Every pair (i < j) of R robots once, and for each robot the others as it sees them (teammates, then
    opponents: an order the mirror maps onto itself), as (R, R - 1) indices into the pair list, with +1/-1 for
    the side of the pair it is on."""

    i: np.ndarray
    j: np.ndarray
    seen: np.ndarray
    side: np.ndarray

    @classmethod
    def of_team_size(cls, team_size: int) -> RobotPairs:
        r = 2 * team_size
        i, j = np.triu_indices(r, k=1)
        pair_of = np.zeros((r, r), dtype=np.int64)
        pair_of[i, j] = pair_of[j, i] = np.arange(i.size)
        others = viewing_order(team_size)[:, 1:]
        return cls(i, j, pair_of[np.arange(r)[:, None], others], np.where(np.arange(r)[:, None] < others, 1.0, -1.0))


def nearest_contact(xy: np.ndarray, v: np.ndarray, pairs: RobotPairs) -> tuple[np.ndarray, np.ndarray]:
    """Each robot's nearest other robot, as the fall model sees it in both worlds: (distance [m], the speed at
    which the two close in [m/s], 0 when they part), each (B, R), from positions xy and velocities v (B, R, 2).
    A tie goes to the first in the order each robot sees the others (one the mirror keeps)."""
    x, y, vx, vy = xy[..., 0], xy[..., 1], v[..., 0], v[..., 1]
    dx, dy = x[:, pairs.j] - x[:, pairs.i], y[:, pairs.j] - y[:, pairs.i]  # (B, P) from i to j
    d = np.sqrt(dx * dx + dy * dy)
    closing = ((vx[:, pairs.i] - vx[:, pairs.j]) * dx + (vy[:, pairs.i] - vy[:, pairs.j]) * dy) / np.maximum(d, 1e-9)
    near, near_closing = d[:, pairs.seen[:, 0]], closing[:, pairs.seen[:, 0]]
    for k in range(1, pairs.seen.shape[1]):  # over the others, as seen (numpy's argmin on a short axis is slow)
        dk = d[:, pairs.seen[:, k]]
        nearer = dk < near
        near, near_closing = np.where(nearer, dk, near), np.where(nearer, closing[:, pairs.seen[:, k]], near_closing)
    return near, np.maximum(0.0, near_closing)


class TacticalWorld:
    """B matches, 2N disc-shaped robots and a ball each; every step is array arithmetic over (B, 2N).

    WALK moves a robot along its heading, TURN_* turn it in place, both through the body's delay and ramps
    (`envs.locomotion`). SHOOT and PASS are the walk-up kick (`envs.actions`): a robot within reach of the ball
    steps toward its kick pose behind the ball on the line to the target (round the ball, if it stands in front
    of it) and turns onto that line, busy (committed) until it gives up or lines up; then it is busy for the
    kick's duration and, at the foot's contact time, launches the ball along the line (strength, roll-out and
    direction drawn from the calibration) if the ball is still within reach and in front. A robot stepping
    forward (walking or walking up) slows and side-steps round a robot in its way, as the body's walk does
    (`_walk_round`); footprints never overlap (pairs are pushed apart); the ball rolls with constant
    deceleration, is swept against the footprints and bounces off them with restitution relative to the
    robot's motion, so a robot walking into the ball pushes it ahead (dribbling); a moving robot's footprint
    meets the ball at its feet's speed, `walk_push_ratio / (1 + restitution)` times its own, so a ball walked
    into leaves at the calibrated push speed. A standing robot falls with a calibrated chance each tick, higher
    in contact with another robot and the higher the faster the two closed in (`_fall_chances`), then lies
    while it gets up (tries of calibrated length and failure chance). Robots stay on the field and its border
    strip; the ball is left to the referee once it crosses a line, but a ball rolled into a goal stops in its
    net as the physics goal's walls stop it (`_catch_in_net`; in a match the referee restarts play at once).

    Fair by construction: no rule looks at a robot's index or team. A ball met by robots of both teams at
    once (a squeeze, two kicks) bounces off all of them and is credited to nobody (`envs.possession`); two
    robots on one spot part along their headings. Each team's robots draw their falls and kick spreads from
    the team's own random stream (`team_rng`), so the mirrored state with the two streams swapped plays the
    mirrored match, step for step (tested). To the last bit: headings are kept as unit vectors (the half turn
    negates them exactly, where h + pi would round) and every sum over robots runs in an order that the
    mirror maps onto itself.
    """

    def __init__(self, num_matches: int, team_size: int, field: Field | None = None,
                 calibration: Calibration | None = None, seed: int | None = 0, tick_s: float = DECISION_TICK_S,
                 first_match: int = 0):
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
        self._facing = np.zeros((b, r, 2))  # unit vector of each heading (cos, sin)
        self._facing[..., 0] = 1.0
        self._speed = np.zeros((b, r))  # forward speed [m/s] and turn rate [rad/s] of the walk (`envs.locomotion`)
        self._turn_rate = np.zeros((b, r))
        # the commands given but not yet reaching the walk, oldest first (`walk_delay_s`)
        self._walk_commands = [np.full((b, r), _STAY, dtype=np.int8) for _ in range(self._walk_delay_ticks)]
        self._kick_left = np.zeros((b, r), dtype=np.int32)  # ticks of the current kick still to run
        self._contact_left = np.zeros((b, r), dtype=np.int32)  # ... when the foot meets the ball (SHOOT or PASS's)
        self._kick_line = np.zeros((b, r, 2))  # unit vector from the ball toward the current kick's target
        self._kick_passing = np.zeros((b, r), dtype=bool)  # the current kick is a PASS (else a SHOOT)
        self._kick_strength_m = np.zeros((b, r))  # how far the current kick is asked to roll the ball
        self._down_left = np.zeros((b, r), dtype=np.int32)  # ticks a fallen robot still lies
        self._walk_up_kind = np.full((b, r), _NO_WALK_UP, dtype=np.int8)  # SHOOT or PASS a robot walks up for
        self._walk_up_ticks = np.zeros((b, r), dtype=np.int32)  # ticks it has walked up so far
        self._walk_up_ball = np.zeros((b, r, 2))  # the ball where it last saw it
        self._ball_xy = np.zeros((b, 2))
        self._ball_v = np.zeros((b, 2))
        self._pairs = RobotPairs.of_team_size(self.team_size)
        self._others = viewing_order(self.team_size)[:, 1:]  # (R, R - 1) the other robots, as each sees them
        self.seed(seed, first_match)

    def _derive_constants(self) -> None:
        c, dt = self.calibration, self.tick_s
        self._kick_rule = KickRule.from_calibration(c)
        self._walk_delay_ticks = round(c.walk_delay_s / dt)
        # SHOOT's and PASS's (kick ticks, ticks still to run when the foot meets the ball): contact at least a
        # tick after the kick starts and on its last tick at the latest
        self._kick_timing = {}
        for kind, duration_s, contact_s in ((_SHOOT, c.kick_duration_s, c.kick_contact_s),
                                            (_PASS, c.pass_duration_s, c.pass_contact_s)):
            ticks = max(1, math.ceil(duration_s / dt - 1e-9))
            self._kick_timing[kind] = (ticks, ticks - min(ticks - 1, round(contact_s / dt)))
        self._body_gap_m = 2.0 * c.robot_radius_m
        self._bounce_gap_m = c.robot_radius_m + c.ball_radius_m
        self._feet_speed_ratio = c.walk_push_ratio / (1.0 + c.ball_restitution)  # feet over body, at the ball
        self._kick_range_m = self._bounce_gap_m + c.kick_reach_m
        self._kick_pose_gap_m = self._bounce_gap_m + 0.5 * c.kick_reach_m  # lined up: robot centre to ball
        self._approach_step_m = c.approach_speed_mps * dt
        self._approach_turn_rad = c.approach_turn_radps * dt
        self._walk_up_timeout_ticks = math.ceil(_APPROACH.timeout_s / dt - 1e-9)
        self._cos_cone = math.cos(c.kick_cone_rad)
        self._x_limit_m = self.field.half_length_m + self.field.border_strip_m - c.robot_radius_m
        self._y_limit_m = self.field.half_width_m + self.field.border_strip_m - c.robot_radius_m

    # --- the World interface ---
    @property
    def robot_xy_m(self) -> np.ndarray:
        return self._xy

    @property
    def robot_heading_rad(self) -> np.ndarray:
        return np.arctan2(self._facing[..., 1], self._facing[..., 0])

    @property
    def robot_busy(self) -> np.ndarray:
        return (self._kick_left > 0) | (self._walk_up_kind != _NO_WALK_UP)

    @property
    def robot_fallen(self) -> np.ndarray:
        return self._down_left > 0

    @property
    def ball_xy_m(self) -> np.ndarray:
        return self._ball_xy

    @property
    def ball_velocity_mps(self) -> np.ndarray:
        return self._ball_v

    def seed(self, seed: int | None, first_match: int = 0) -> None:
        """One random stream per team and match (`envs.seeding`): team t's falls and kicks in match b draw from
        team_rng[b][t], and only in ticks where that match needs them, so a match plays alike in any batch."""
        streams = [match_rngs(seed, self.num_matches, s, first_match) for s in TEAM_STREAMS]
        self.team_rng = list(zip(*streams, strict=True))
        # each robot falls when the hazard it has run up (-log(1 - chance) a tick) passes a unit exponential draw:
        # a fall in each tick with its chance, and a draw only after a fall (`_falls`; the first on the first tick)
        self._fall_budget = None

    def place_robots(self, mask: np.ndarray, xy_m: np.ndarray, heading_rad: np.ndarray) -> None:
        """Stand the robots of the masked matches at xy_m (B or 1, R, 2), heading_rad; kicks and falls end."""
        m = np.asarray(mask, dtype=bool)
        self._xy[m] = np.broadcast_to(xy_m, self._xy.shape)[m]
        self._facing[m] = facing_of(np.broadcast_to(heading_rad, self._xy.shape[:2])[m])
        self._speed[m] = 0.0
        self._turn_rate[m] = 0.0
        for pending in self._walk_commands:
            pending[m] = _STAY
        self._kick_left[m] = 0
        self._down_left[m] = 0
        self._walk_up_kind[m] = _NO_WALK_UP

    def kick_off_spots(self, xy_m: np.ndarray, heading_rad: np.ndarray,
                       mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Robots of the masked matches stand for a kick-off within the physics world's jitter of their spots
        (`envs.variation`: a referee sets them down by hand), drawn from each team's stream in the masked
        matches only, in the team's own frame (so the mirror gets the mirrored spots); headings exact. Without
        it, a match in which nobody kicks or falls replays the same match whatever its seed."""
        xy = np.array(np.broadcast_to(xy_m, self._xy.shape), dtype=float)
        rows = np.flatnonzero(np.broadcast_to(mask, self.num_matches))
        jitter = self._team_draws(rows, lambda rng, n: rng.uniform(-1.0, 1.0, (2, n)), (2,))
        xy[rows] += KICK_OFF_JITTER_M * np.moveaxis(jitter, 0, -1) * team_sign(self.team_size)[None, :, None]
        return xy, heading_rad

    def place_ball(self, mask: np.ndarray, xy_m: np.ndarray) -> None:
        """Put the ball of the masked matches at xy_m (B or 1, 2), at rest."""
        m = np.asarray(mask, dtype=bool)
        self._ball_xy[m] = np.broadcast_to(xy_m, self._ball_xy.shape)[m]
        self._ball_v[m] = 0.0

    # --- one decision tick ---
    def step(self, actions: np.ndarray) -> WorldEvents:
        """Run one decision tick for all matches; actions (B, R) of `Action` values (busy/fallen ignored)."""
        free = (self._kick_left == 0) & (self._down_left == 0)
        a = np.where(self._walk_up_kind != _NO_WALK_UP, self._walk_up_kind, np.asarray(actions))  # committed
        start_xy = self._xy.copy()
        self._locomote(a, free)
        self._walk_up(a, free)
        self._separate_robots()
        self._keep_on_pitch()
        robot_v = (self._xy - start_xy) * (1.0 / self.tick_s)
        kicker, launched = self._kick_ball()
        passing = (kicker != NO_ROBOT) & self._kick_passing[np.arange(self.num_matches), np.maximum(kicker, 0)]
        ball_before = self._ball_xy.copy()
        toucher = self._roll_ball(robot_v)
        self._catch_in_net(ball_before)
        toucher = np.where(kicker != NO_ROBOT, kicker, toucher)
        fell = self._falls(self._fall_chances(robot_v))
        self._kick_left -= self._kick_left > 0
        self._down_left -= self._down_left > 0
        return WorldEvents(kicker=kicker, toucher=toucher, fell=fell, launched=launched, passing=passing)

    def _locomote(self, a: np.ndarray, free: np.ndarray) -> None:
        """WALK, TURN_* and STAY through the body's delay and ramps (`envs.locomotion`): turn, then step along
        the new heading. A robot kicking, lying, or told SHOOT or
        PASS (it walks up, or stands) has stopped, and has STAY on the way to its walk."""
        c = self.calibration
        walks = free & (a != _SHOOT) & (a != _PASS)
        command = np.where(walks, a, _STAY).astype(np.int8)
        if self._walk_commands:
            self._walk_commands.append(command)
            command = self._walk_commands.pop(0)
        want_speed, want_turn, stop = commanded_rates(command, c.walk_speed_mps, c.turn_rate_radps)
        speed, turn, went, turned = ramp_rates(self._speed, self._turn_rate, want_speed, want_turn, stop,
                                               c.walk_accel_mps2, c.turn_accel_radps2, self.tick_s)
        self._speed, self._turn_rate = np.where(walks, speed, 0.0), np.where(walks, turn, 0.0)
        turning = walks & (turned != 0.0)
        if turning.any():
            angle = turned[turning]
            c_, s_ = np.cos(angle), np.sin(angle)
            fx, fy = self._facing[turning, 0], self._facing[turning, 1]
            self._facing[turning] = _unit(np.stack([c_ * fx - s_ * fy, s_ * fx + c_ * fy], axis=-1))
        b, r = np.nonzero(walks & (went > 0.0))
        if b.size:
            free, side = self._walk_round(b, r)
            fx, fy = self._facing[b, r, 0], self._facing[b, r, 1]
            step = went[b, r] * free
            self._xy[b, r] += np.stack([step * fx - side * fy, step * fy + side * fx], axis=-1)

    def _walked_round(self, b: np.ndarray, r: np.ndarray, xy_next: np.ndarray) -> np.ndarray:
        """(K, 2) where the walking-up robots (b, r) step to, xy_next, with a forward step slowed and side-stepped
        round a robot ahead as the body's walk-up is (`_walk_round`)."""
        facing = self._facing[b, r]
        step = xy_next - self._xy[b, r]
        fwd = step[:, 0] * facing[:, 0] + step[:, 1] * facing[:, 1]
        k = np.flatnonzero(fwd > 0.0)
        if not k.size:
            return xy_next
        free, side = self._walk_round(b[k], r[k])
        slowed = free < 1.0
        k, free, side = k[slowed], free[slowed], side[slowed]
        # the others keep their step to the bit, so a match steps alike in any batch
        xy_next = xy_next.copy()
        fk, start = facing[k], self._xy[b[k], r[k]]
        ahead = fwd[k] * free
        xy_next[k, 0] = start[:, 0] + ahead * fk[:, 0] - side * fk[:, 1]
        xy_next[k, 1] = start[:, 1] + ahead * fk[:, 1] + side * fk[:, 0]
        return xy_next

    def _walk_round(self, b: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The body's walk round robots ahead (`nao_wbc.avoidance`), for the centres of the stepping robots (b, r):
        (K,) the share of its forward step each takes (in quarters, none with a robot's centre `avoid_gap_m` ahead
        in the corridor) and (K,) its side step this tick [m, left +], away from that robot's side while slowed.
        A robot beyond the ball in the corridor does not count: it is contested, not walked round."""
        # the body slows over LOOK_AHEAD_M - STOP_M in SPEED_LEVELS steps and takes no step in the last one, so a
        # walker stops with the other's centre `avoid_gap_m` ahead when its slowing starts `band` farther in
        band = (avoidance.LOOK_AHEAD_M - avoidance.STOP_M) / avoidance.SPEED_LEVELS
        start = self.calibration.avoid_gap_m - band  # where free would reach zero
        look = start + avoidance.LOOK_AHEAD_M - avoidance.STOP_M
        # the body sees the other robot's body points: they reach half its width round its centre
        reach = self.calibration.robot_radius_m
        half_width = avoidance.CORRIDOR_HALF_WIDTH_M + reach
        xs, ys = self._xy[..., 0].ravel(), self._xy[..., 1].ravel()
        row = b * self._xy.shape[1]
        x, y = xs.take(row + r), ys.take(row + r)
        fx, fy = self._facing[b, r, 0], self._facing[b, r, 1]

        def ahead(px: np.ndarray, py: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            dx, dy = px - x, py - y
            return dx * fx + dy * fy, dy * fx - dx * fy

        bx, by = ahead(self._ball_xy[b, 0], self._ball_xy[b, 1])
        ball_ahead = (bx > 0.0) & (np.abs(by) < avoidance.CORRIDOR_HALF_WIDTH_M)
        limit = np.where(ball_ahead, np.minimum(bx + reach, look), look)
        near_x, near_y = np.full(x.shape, np.inf), np.zeros(x.shape)
        others = self._others[r]
        for k in range(others.shape[1]):
            other = row + others[:, k]
            ax, ay = ahead(xs.take(other), ys.take(other))
            nearer = (ax > 0.0) & (np.abs(ay) < half_width) & (ax < limit) & (ax < near_x)
            near_x, near_y = np.where(nearer, ax, near_x), np.where(nearer, ay, near_y)
        free = np.clip((near_x - start) / (look - start), 0.0, 1.0)
        free = np.floor(free * avoidance.SPEED_LEVELS) / avoidance.SPEED_LEVELS
        side = np.where(near_y > 0.0, -1.0, 1.0) * self.calibration.avoid_side_mps * self.tick_s * (1.0 - free)
        return free, side

    def _walk_up(self, a: np.ndarray, free: np.ndarray) -> None:
        """Step the robots told to SHOOT or PASS, or walking up already, toward their kick poses; those lined up
        start the kick. A walk-up is committed until then, or until it gives up as the body's does: the ball out
        of reach, moved away since the last tick, or not lined up in time (the robot stands that tick)."""
        c = self.calibration
        b, r = np.nonzero(free & ((a == _SHOOT) | (a == _PASS)))
        ball, xy = self._ball_xy[b], self._xy[b, r]
        going = self._walk_up_kind[b, r] != _NO_WALK_UP
        gave_up = going & ((np.hypot(*(ball - self._walk_up_ball[b, r]).T) > _APPROACH.ball_moved_m)
                           | (self._walk_up_ticks[b, r] >= self._walk_up_timeout_ticks))
        keep = ~gave_up & (np.hypot(*(ball - xy).T) <= c.walk_up_reach_m)
        b, r, ball, xy = b[keep], r[keep], ball[keep], xy[keep]
        ticks = self._walk_up_ticks[b, r] + 1
        self._walk_up_kind.fill(_NO_WALK_UP)
        self._walk_up_ticks.fill(0)
        if not b.size:
            return
        self._walk_up_kind[b, r], self._walk_up_ticks[b, r] = a[b, r], ticks
        self._walk_up_ball[b, r] = ball
        facing = self._facing[b, r]
        target, strength = kick_targets(self._xy[b], r, ball, self.field, self._kick_rule, a[b, r] == _PASS)
        target = within_kick_cone(ball, target, facing)
        line = target - ball
        length = np.hypot(line[:, 0], line[:, 1])
        u = np.where((length > 1e-9)[:, None], line / np.maximum(length, 1e-9)[:, None], facing)
        xy_next = self._walked_round(b, r, _step_toward(xy, self._walk_up_waypoint(xy, ball, u),
                                                              self._approach_step_m))
        facing_next, error = _turn_toward(facing, u, self._approach_turn_rad)
        pose = ball - u * self._kick_pose_gap_m
        # lined up: on the pose to within half the kick's reach (so the foot meets a ball that stays put), and
        # facing the line as the body must
        lined_up = (np.hypot(*(pose - xy_next).T) <= 0.5 * c.kick_reach_m) & (error <= _APPROACH.lined_up_yaw_rad)
        self._xy[b, r], self._facing[b, r] = xy_next, facing_next
        kick = lined_up.nonzero()[0]
        passing = a[b[kick], r[kick]] == _PASS
        (shot_ticks, shot_contact), (pass_ticks, pass_contact) = self._kick_timing[_SHOOT], self._kick_timing[_PASS]
        self._kick_left[b[kick], r[kick]] = np.where(passing, pass_ticks, shot_ticks)
        self._contact_left[b[kick], r[kick]] = np.where(passing, pass_contact, shot_contact)
        self._kick_line[b[kick], r[kick]] = u[kick]
        self._kick_passing[b[kick], r[kick]] = passing
        self._kick_strength_m[b[kick], r[kick]] = strength[kick]
        self._walk_up_kind[b[kick], r[kick]] = _NO_WALK_UP
        self._walk_up_ticks[b[kick], r[kick]] = 0

    def _walk_up_waypoint(self, xy: np.ndarray, ball: np.ndarray, u: np.ndarray) -> np.ndarray:
        """(K, 2) where a robot walking up goes next: its kick pose, or, while the ball is in its way (not yet
        behind it, and near the kick line: the body's rule, `nao_wbc.approach.BallApproach`), a point beside the
        ball on its own side, `beside_back_m` farther back than "behind", so that reaching it counts as behind (at
        exactly `behind_m` back, rounding could hold a robot there until the walk-up timed out)."""
        rel = xy - ball
        along = rel[:, 0] * u[:, 0] + rel[:, 1] * u[:, 1]
        across = u[:, 0] * rel[:, 1] - u[:, 1] * rel[:, 0]
        side = np.where(across >= 0.0, 1.0, -1.0)
        perp = np.stack([-u[:, 1], u[:, 0]], axis=1) * side[:, None]
        around = ball - u * (_APPROACH.behind_m + _APPROACH.beside_back_m) + perp * _APPROACH.detour_m
        pose = ball - u * self._kick_pose_gap_m
        return np.where(ball_in_the_way(along, across, _APPROACH)[:, None], around, pose)

    def _separate_robots(self) -> None:
        """Push overlapping footprints apart, each by half the overlap. Only the matches with a touching pair do
        the arithmetic (a few in a hundred)."""
        i, j = self._pairs.i, self._pairs.j
        x, y = self._xy[..., 0], self._xy[..., 1]
        dx = x[:, i] - x[:, j]  # (B, P) from j to i, over the R (R - 1) / 2 pairs
        dy = y[:, i] - y[:, j]
        dist2 = dx * dx + dy * dy
        touching = dist2 < self._body_gap_m**2
        rows = np.flatnonzero(touching.any(axis=1))
        if not rows.size:
            return
        dx, dy, touching = dx[rows], dy[rows], touching[rows]
        dist = np.sqrt(dist2[rows])
        apart = dist > 1e-9
        half_overlap = np.where(touching, 0.5 * (self._body_gap_m - dist), 0.0)
        scale = half_overlap / np.where(apart, dist, 1.0)
        px, py = dx * scale, dy * scale
        if (touching & ~apart).any():  # two robots on one spot
            part = self._parting_directions(rows) * half_overlap[..., None]
            px = np.where(apart, px, part[..., 0])
            py = np.where(apart, py, part[..., 1])
        push = np.stack([px, py], axis=-1)[:, self._pairs.seen] * self._pairs.side[..., None]  # (M, R, R - 1, 2)
        self._xy[rows] += push.sum(axis=2)

    def _parting_directions(self, rows: np.ndarray) -> np.ndarray:
        """(M, P, 2) unit direction in which pair (i, j) of the matches `rows` would move i away from j, were
        they on one spot: along the difference of their headings, else (facing alike) sideways to it, to the left
        for the lower-numbered teammate, and between opponents to the left for the one attacking the half the
        spot is in (none on the halfway line). Every choice maps onto itself in the mirror: no team is favoured."""
        i, j = self._pairs.i, self._pairs.j
        facing, xy = self._facing[rows], self._xy[rows]
        u = facing[:, i] - facing[:, j]
        norm = np.sqrt(u[..., 0] ** 2 + u[..., 1] ** 2)
        left = np.stack([-facing[:, i, 1], facing[:, i, 0]], axis=-1)
        n = self.team_size
        attack = np.where(i < n, 1.0, -1.0)  # i's attacking direction along x
        side = np.where(i // n == j // n, 1.0, np.sign(xy[:, i, 0] * attack))
        return np.where((norm > 1e-9)[..., None], u / np.maximum(norm, 1e-9)[..., None], side[..., None] * left)

    def _keep_on_pitch(self) -> None:
        np.clip(self._xy[..., 0], -self._x_limit_m, self._x_limit_m, out=self._xy[..., 0])
        np.clip(self._xy[..., 1], -self._y_limit_m, self._y_limit_m, out=self._xy[..., 1])

    def _kick_ball(self) -> tuple[np.ndarray, np.ndarray]:
        """The nearest robot whose foot meets the ball now launches it; (B,) kicker index or NO_ROBOT, and (B,)
        whether the ball was launched.

        Robots kicking it at the same distance launch it together (the mean of their launches: kicks from
        both sides block each other), and a kick contested by both teams is nobody's.
        """
        contact = (self._kick_left == self._contact_left) & (self._kick_left > 0)
        kicker, kicked = np.full(self.num_matches, NO_ROBOT), np.zeros(self.num_matches, dtype=bool)
        rows = np.flatnonzero(contact.any(axis=1))  # only the matches with a foot at the ball this tick
        if not rows.size:
            return kicker, kicked
        to_ball = self._ball_xy[rows, None, :] - self._xy[rows]
        facing = self._facing[rows]
        dist = np.sqrt(to_ball[..., 0] ** 2 + to_ball[..., 1] ** 2)
        ahead = to_ball[..., 0] * facing[..., 0] + to_ball[..., 1] * facing[..., 1]
        reach = contact[rows] & (dist <= self._kick_range_m) & (ahead >= self._cos_cone * dist)
        score = np.where(reach, dist, np.inf)
        kicking = tied_for_least(score)
        hit = kicking.any(axis=1)
        launch = self._sum_over_robots(self._launch_velocities(rows, hit) * kicking[..., None])
        launch /= np.maximum(kicking.sum(axis=1), 1)[:, None]
        self._ball_v[rows[hit]] = launch[hit]
        kicker[rows], kicked[rows] = uncontested_robot(score, self.team_size), hit
        return kicker, kicked

    def _launch_velocities(self, rows: np.ndarray, kicked: np.ndarray) -> np.ndarray:
        """(M, R, 2) the ball's launch velocity in the matches `rows` if each robot kicked it now [m/s], drawn in
        the kicked (M,) ones only; a team's spread draws from its own stream (`seed`)."""
        cal = self.calibration
        noise = np.zeros((2, len(rows), 2 * self.team_size))
        noise[:, kicked] = self._team_draws(rows[kicked], lambda rng, n: rng.standard_normal((2, n)), (2,))
        ratio = np.maximum(0.0, cal.kick_roll_ratio + cal.kick_roll_ratio_std * noise[0])
        roll_m = np.minimum(self._kick_strength_m[rows], cal.strongest_kick_m) * ratio
        speed = np.sqrt(2.0 * cal.ball_rolling_decel_mps2 * roll_m)  # rolls roll_m at the constant deceleration
        turn = cal.kick_direction_std_rad * noise[1]
        c, s = np.cos(turn), np.sin(turn)
        fx, fy = self._kick_line[rows, :, 0], self._kick_line[rows, :, 1]
        return speed[..., None] * np.stack([c * fx - s * fy, s * fx + c * fy], axis=-1)

    def _catch_in_net(self, ball_before: np.ndarray) -> None:
        """A ball in a goal (it crossed the goal line between the posts, by the referee's rule, and was not behind
        the net a tick ago) stays in it: it stops where its path meets the back wall, goal_depth_m behind the
        line, and once in, the side walls keep it in. Cut along its own path, a ball keeps the point where it
        crossed the line, so the referee's call is the one its free roll gets (cut square at the wall, it moved
        that point and counted balls that passed outside a post). It matters only where no referee restarts play
        (the fidelity scenarios): there the physics ball lies in the net 5 s after a goal, where a tactical ball
        without one rolled on 1-2 m (the median error at 5 s was 1.17 m)."""
        f, r = self.field, self.ball_radius_m
        x0, x1 = np.abs(ball_before[:, 0]), np.abs(self._ball_xy[:, 0])
        back = f.half_length_m + f.goal_depth_m - r
        if not (x1 > f.half_length_m + r).any():  # no ball over a goal line: most ticks end here
            return
        inside = (goal_scored(ball_before, self._ball_xy, f, r) != NO_TEAM) & (x0 <= back)
        if not inside.any():
            return
        at_back = inside & (x1 >= back)
        along = np.where(at_back, (back - x0) / np.maximum(x1 - x0, 1e-12), 1.0)[:, None]
        self._ball_xy[:] = np.where(at_back[:, None], ball_before + along * (self._ball_xy - ball_before),
                                    self._ball_xy)
        side = f.goal_half_width_m - r
        was_in = inside & (x0 > f.half_length_m + r)  # its crossing judged a tick ago
        at_side = was_in & (np.abs(self._ball_xy[:, 1]) > side)
        self._ball_xy[:, 1] = np.where(at_side, np.copysign(side, self._ball_xy[:, 1]), self._ball_xy[:, 1])
        self._ball_v[at_back] = 0.0
        self._ball_v[at_side & ~at_back, 1] = 0.0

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
        t = self._contact_fractions(disp)
        meets = tied_for_least(t) & (t <= 1.0)  # (B, R) the footprints it meets first (several in a squeeze)
        hit = meets.any(axis=1)
        t_hit = np.where(hit, t.min(axis=1), 1.0)
        self._ball_xy = self._ball_xy + disp * t_hit[:, None]
        self._ball_v = v_after
        if hit.any():
            rows = np.flatnonzero(hit)
            self._bounce(rows, meets[rows], robot_v[rows])
        return uncontested_robot(np.where(meets, t, np.inf), self.team_size)

    def _contact_fractions(self, disp: np.ndarray) -> np.ndarray:
        """(B, R) fraction of this tick's roll at which the ball meets each footprint: 0 if it already overlaps
        it, inf if it never does."""
        rel = self._ball_xy[:, None, :] - self._xy  # (B, R, 2)
        gap2 = self._bounce_gap_m**2
        cc = rel[..., 0] ** 2 + rel[..., 1] ** 2 - gap2
        a = (disp[:, 0] ** 2 + disp[:, 1] ** 2)[:, None]
        b = 2.0 * (rel[..., 0] * disp[:, None, 0] + rel[..., 1] * disp[:, None, 1])
        disc = b * b - 4.0 * a * cc
        approaching = (b < 0.0) & (disc >= 0.0) & (a > 0.0)
        t = np.where(approaching, (-b - np.sqrt(np.maximum(disc, 0.0))) / (2.0 * np.where(a > 0.0, a, 1.0)), np.inf)
        t = np.where(cc <= 0.0, 0.0, t)
        return np.where(t >= 0.0, t, np.inf)

    def _bounce(self, rows: np.ndarray, meets: np.ndarray, robot_v: np.ndarray) -> None:
        """Move the ball of the matches `rows` out of the footprints it meets (M, R) and reflect its velocity
        relative to each robot's feet (robot_v (M, R, 2), the body's velocity).

        Several footprints at once (a squeeze) act together: their corrections and impulses add up.
        """
        n = self._ball_xy[rows, None, :] - self._xy[rows]  # (M, R, 2) from each robot's centre to the ball
        norm = np.sqrt(n[..., 0] ** 2 + n[..., 1] ** 2)
        centred = self._facing[rows]  # a ball on a robot's centre goes out ahead
        n = np.where((norm > 1e-9)[..., None], n / np.maximum(norm, 1e-9)[..., None], centred)
        depth = np.where(meets, self._bounce_gap_m + 1e-6 - norm, 0.0)
        rel = self._ball_v[rows, None, :] - self._feet_speed_ratio * robot_v
        vn = rel[..., 0] * n[..., 0] + rel[..., 1] * n[..., 1]
        impulse = np.where(meets & (vn < 0.0), -(1.0 + self.calibration.ball_restitution) * vn, 0.0)
        self._ball_xy[rows] += self._sum_over_robots(depth[..., None] * n)
        self._ball_v[rows] += self._sum_over_robots(impulse[..., None] * n)

    def _team_draws(self, rows: np.ndarray, draw, lead: tuple[int, ...]) -> np.ndarray:
        """(*lead, M, R) draws in the matches `rows` (M,), from both teams' streams (draw(rng, N) -> (*lead, N)):
        a match's streams move only on its own events."""
        n = self.team_size
        out = np.zeros((*lead, len(rows), 2 * n))
        for k, b in enumerate(rows):
            for t, rng in enumerate(self.team_rng[b]):
                out[..., k, t * n:(t + 1) * n] = draw(rng, n)
        return out

    def _sum_over_robots(self, per_robot: np.ndarray) -> np.ndarray:
        """(B, R, ...) -> (B, ...): each team's sum, then the two added (the same rounding in the mirror)."""
        n = self.team_size
        return per_robot[:, :n].sum(axis=1) + per_robot[:, n:].sum(axis=1)

    def _fall_chances(self, robot_v: np.ndarray) -> np.ndarray:
        """(B, R) each standing robot's chance to fall this tick (the calibration's model): alone, plus, with
        another robot within CONTACT_RANGE_M, the contact's and its closing speed's share. The nearest other robot
        is the contact (a fallen one too: lying there, it is in the way); robot_v (B, R, 2) the robots'
        velocities over the tick."""
        c = self.calibration
        near, closing = nearest_contact(self._xy, robot_v, self._pairs)
        contact = near < CONTACT_RANGE_M
        chance = c.fall_chance_per_tick + np.where(
            contact, c.fall_chance_per_contact_tick + c.fall_chance_per_closing_mps * closing, 0.0)
        return np.where(self._down_left == 0, np.minimum(chance, 1.0), 0.0)

    def _falls(self, chance: np.ndarray) -> np.ndarray:
        """Who falls this tick, each with its chance (B, R); those that do lie for their get-up and draw their
        next fall's budget (from the team's stream, in the matches with a fall only)."""
        if self._fall_budget is None:
            self._fall_budget = self._team_draws(np.arange(self.num_matches),
                                                 lambda rng, n: rng.standard_exponential(n), ())
        self._fall_budget -= -np.log1p(-np.minimum(chance, 1.0 - 1e-12))
        fell = (chance > 0.0) & (self._fall_budget <= 0.0)
        rows = np.flatnonzero(fell.any(axis=1))
        if rows.size:
            down = fell[rows]
            self._down_left[rows] = np.where(down, self._getup_ticks(rows), self._down_left[rows])
            self._kick_left[fell] = 0
            self._walk_up_kind[fell] = _NO_WALK_UP
            budget = self._team_draws(rows, lambda rng, n: rng.standard_exponential(n), ())
            self._fall_budget[rows] = np.where(down, budget, self._fall_budget[rows])
        return fell

    def _getup_ticks(self, rows: np.ndarray) -> np.ndarray:
        """(M, R) ticks each robot of the matches `rows` (M,) with a fall would lie and get up: get-up tries of
        drawn length until one succeeds, or until the calibrated number failed and the referee stands it up
        (drawn from the team's stream)."""
        c = self.calibration
        tries = int(c.getup_tries)
        draws = self._team_draws(rows, lambda rng, n: np.concatenate(
            [rng.standard_normal((tries, n)), rng.random((tries, n))]), (2 * tries,))
        try_s = np.maximum(self.tick_s, c.getup_try_s + c.getup_try_std_s * draws[:tries])  # (tries, M, R)
        failed = draws[tries:] < c.getup_failure_chance
        made = np.cumprod(np.concatenate([np.ones_like(failed[:1]), failed[:-1]]), axis=0)  # the tries before failed
        seconds = (try_s * made).sum(axis=0)
        return np.maximum(1, np.ceil(seconds / self.tick_s - 1e-9)).astype(np.int32)


def facing_of(heading_rad: np.ndarray) -> np.ndarray:
    """(..., 2) unit vectors (cos, sin) of headings, reduced to a half turn either side of the nearer of 0 and pi,
    so that 0 and pi give exact negatives ((1, 0) and (-1, -0), not sin(pi) = 1.2e-16): the kick-off layouts
    (all robots facing along x) stay mirror images to the bit. Other pairs h, h + pi only round to negatives."""
    h = (np.asarray(heading_rad, dtype=np.float64) + math.pi) % (2.0 * math.pi) - math.pi
    back = np.abs(h) > 0.5 * math.pi
    r = np.where(back, h - np.copysign(math.pi, h), h)
    v = np.stack([np.cos(r), np.sin(r)], axis=-1)
    return np.where(back[..., None], -v, v)


def _step_toward(xy: np.ndarray, goal: np.ndarray, step_m: float) -> np.ndarray:
    """(K, 2) xy moved toward goal by at most step_m (onto it when nearer)."""
    d = goal - xy
    dist = np.hypot(d[:, 0], d[:, 1])
    return np.where((dist <= step_m)[:, None], goal, xy + d * (step_m / np.maximum(dist, 1e-12))[:, None])


def _turn_toward(facing: np.ndarray, u: np.ndarray, step_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """(K, 2) unit facings turned toward the unit vectors u by at most step_rad, and (K,) the error left [rad]."""
    error = np.arctan2(facing[:, 0] * u[:, 1] - facing[:, 1] * u[:, 0], facing[:, 0] * u[:, 0] + facing[:, 1] * u[:, 1])
    turn = np.clip(error, -step_rad, step_rad)
    c, s = np.cos(turn), np.sin(turn)
    turned = _unit(np.stack([c * facing[:, 0] - s * facing[:, 1], s * facing[:, 0] + c * facing[:, 1]], axis=-1))
    return turned, np.abs(error - turn)


def _unit(v: np.ndarray) -> np.ndarray:
    """(..., 2) vectors scaled to length 1 (turning keeps headings unit vectors against rounding drift)."""
    return v / np.sqrt(v[..., 0] ** 2 + v[..., 1] ** 2)[..., None]
