"""The kick: a keyframed motion of the centre of mass and the kicking foot, tracked by PlaCo's QP.

PlaCo has no kick (its C++ kick is commented out), so this is ours. The CoM moves over the support
foot, the kicking foot winds back and up, swings through the ball, returns and is put down beside the
support foot (a walk can stop with one foot ahead or turned; kicking from there pitched the torso
0.2 rad, against 0.13 from feet side by side), then the CoM returns between the feet. Every keyframe
is expressed in the support foot's frame at kick start, and consecutive keyframes are joined by
minimum-jerk blends, so velocities are zero at each keyframe and the QP never sees a jump.

A pass can also be kicked from the walk (`InWalkKick`): no kick motion, but a run ahead added to one planned swing
of the walk, through the ball and back onto its footstep.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from .planar import rot_z, wrap_rad, yaw_rad


@dataclass(frozen=True)
class InWalkKickSettings:
    """The kick from a walk (B-Human's in-walk kicks): one walking step whose swing foot runs ahead through the
    ball and back onto its footstep, so the foot meets the ball about 0.1 s after the swing begins, without a stop.
    Distances [m] are along the support foot's heading at the swing's start."""

    enabled: bool = True  # False: every walk-up kick stops and kicks standing (`KickMotion`), as before 2026-12-24
    peak_phase: float = 0.5  # of the swing, when the foot is farthest ahead (then it returns to its footstep)
    lift_m: float = 0.02  # the foot swings this much higher than a walking step, at mid-swing
    # The ball lies this far ahead of the toe where the planned swing would be farthest ahead: nearer, the walking
    # step itself meets it; farther, the foot lags its longer run and meets the ball slower (kick_at trials at
    # 2 and 3 m/s: balls 0.10 m or more ahead rolled 1.5 and 2.5 m, those nearer 2.4-2.5 and 3.5-3.7 m) ...
    min_gap_m: float = 0.0
    max_gap_m: float = 0.10
    # ... and the foot's run ahead (to the ball and on through it) is at most this long, and runs at least this far
    # past the ball's back: a slow kick's short run barely reaches it (at 1.25 m/s, 1.5 cm through: 22% of the balls
    # sent more than 10 deg off; at 1.5 m/s none, so the weakest kick from a walk is IN_WALK_ROLL_OUT's last).
    max_run_m: float = 0.18
    min_through_m: float = 0.015
    max_across_m: float = 0.025  # the ball within this of the swing foot's centre line, sideways
    max_facing_error_rad: float = 0.07  # the support foot faces the kick line within this
    contact_mps: float | None = None  # the foot's speed at the ball [m/s]; None: from the strength (IN_WALK_ROLL_OUT)


@dataclass(frozen=True)
class KickSettings:
    """Timing [s] and geometry [m] of the kick (WBC notes: a first probe of this shape stayed upright)."""

    shift_s: float = 0.55  # CoM to the support foot (0.35 reached the ball in 0.61 s but hopped: both feet off)
    lift_s: float = 0.25  # kicking foot back and up
    swing_s: float = 0.12  # through the ball
    retract_s: float = 0.25  # back above its start
    lower_s: float = 0.2  # down on the floor
    unshift_s: float = 0.45  # CoM back between the feet
    com_inset_m: float = 0.012  # CoM target this far from the support foot centre, toward the other foot
    windup_x_m: float = -0.05
    lift_z_m: float = 0.03
    # The swing ends this far ahead of the support foot and this high [m]. With the stall torques, 0.15 and 0.045
    # rolled the ball 4.39 m (0.12 and 0.035: 3.60 m); 0.16 tilted the torso 0.22 rad, 0.18 (5.4 m) fell.
    swing_x_m: float = 0.15
    swing_z_m: float = 0.045
    aim_limit_m: float = 0.04  # the foot aims sideways at the ball by at most this much outward ...
    # ... and this much toward the support foot: the soles stand 1.2 cm apart (0.10 m spacing, 0.088 m soles),
    # and a foot aimed farther in caught the support ankle and shin and fell.
    inward_aim_limit_m: float = 0.006
    max_reach_shift_m: float = 0.05  # the swing moves ahead at most this far for a ball off the toe
    # The kicking foot stays at least this far out: its ankle caught the support ankle as the CoM shifted.
    lift_clearance_m: float = 0.01  # (1.5 cm hopped the support foot off the floor in a standing kick)
    # The swing meets the ball squarely when the toe starts this far behind it (standing kicks, 0-6 cm: WBC probe;
    # the swing reaches 12 cm past the toe). The far end takes in an approach's lined-up tolerance (3 cm behind).
    min_toe_gap_m: float = -0.005
    max_toe_gap_m: float = 0.085
    in_walk: InWalkKickSettings = field(default_factory=InWalkKickSettings)  # the kick from a walk

    @property
    def duration_s(self) -> float:
        return self.shift_s + self.lift_s + self.swing_s + self.retract_s + self.lower_s + self.unshift_s


STRENGTH_TOE_GAP_M = 0.01  # the kicks below met a ball this far ahead of the toe [m]
# The pass's swing (swing_x_m, swing_z_m): a slow swing that reached as far as the long kick's fell in 3-6 of 16
# walk-up kicks, so the weaker kicks swing shorter and lower.
PASS_SWING_M = (0.12, 0.035)
# A swing slower than SLOW_SWING_S (every pass, and the long kick at 3.5 m) aims at most SLOW_SWING_AIM_LIMIT_M
# outward [m] (the quick long kick: KickSettings.aim_limit_m), and a ball farther out is stepped up to: a slow
# swing held 3 cm or more outward of the support foot rolled the robot over that way, every time; the quick swing
# does not (at 2.5 cm it fell 3 times in 465 walk-up kicks, at 4 cm never).
SLOW_SWING_S = 0.2
SLOW_SWING_AIM_LIMIT_M = 0.025
# How far the ball rolls [m] after a standing kick with each swing time [s], long kick (KickSettings' swing) or
# pass (PASS_SWING_M); strongest first. Measured with `python bench/kick_strength.py --measure-table` (the ball
# where `kick` trials put it, STRENGTH_TOE_GAP_M off the toe); without the flag it checks that asked strengths
# still roll as far. A slow swing pushes the ball off the foot at the foot's top speed, so the passes from 0.35 s
# on roll the shorter the slower; faster passes do not roll in order (2.4-3.2 m: the ball leaves the foot at
# different phases of the swing), and neither do long kicks between 0.12 and 0.40 s (3.0-3.5 m).
KICK_ROLL_OUT = ((4.39, 0.12, "long"), (3.50, 0.40, "long"), (3.20, 0.35, "pass"), (2.66, 0.45, "pass"),
                 (2.30, 0.5, "pass"), (1.71, 0.6, "pass"), (1.31, 0.7, "pass"), (1.11, 0.8, "pass"),
                 (0.81, 1.0, "pass"), (0.63, 1.2, "pass"))
# The same swings kicked after walking up to the ball (`approach`), the kick every match plays: the ball rolls
# 6-26% less than after a standing kick (the most at 0.45-0.6 s), so passes asked from the standing table rolled
# 19-26% short at 1-2.5 m. The approach lines the toe up 5 cm behind the ball, within 3 cm, and a standing 2 m
# pass with the ball 1, 3, 5 and 7 cm off the toe rolled 0.98, 0.94, 0.90 and 0.78 of the table's distance: the
# gap is part of it (the rest, the walk just stopped or the ball off the foot's centre, is not taken apart).
# Measured with `python bench/kick_strength.py --measure-table --walk-up --seeds 0,1` (kick_at trials, 2 robots
# x 300 s a seed: about 100 kicks a swing), with 0.30 s walking steps; with 0.22 s steps, on held-out seeds 2 and 3,
# the asked 1-4 m rolled 0.91-1.03 of it (`bench/kick_strength.py --walk-up --seeds 2,3`).
WALK_UP_ROLL_OUT = ((4.11, 0.12, "long"), (3.31, 0.40, "long"), (2.97, 0.35, "pass"), (2.04, 0.45, "pass"),
                    (1.71, 0.5, "pass"), (1.35, 0.6, "pass"), (1.11, 0.7, "pass"), (0.92, 0.8, "pass"),
                    (0.69, 1.0, "pass"), (0.56, 1.2, "pass"))


def roll_out_table(walk_up: bool) -> tuple[tuple[float, float, str], ...]:
    """(roll-out [m], swing time [s], kind) of each measured kick, strongest first: after a walk-up, or standing."""
    return WALK_UP_ROLL_OUT if walk_up else KICK_ROLL_OUT


def kick_for_strength(strength_m: float | None, walk_up: bool = False) -> tuple[float, str]:
    """(swing time [s], "long" or "pass") of the kick whose roll-out is nearest `strength_m` [m] (None: the
    strongest), from the table for a kick after a walk-up or a standing one. Between passes it interpolates;
    above them the nearest measured kick serves, and a strength outside the table gets its strongest or weakest
    kick."""
    table = roll_out_table(walk_up)
    if strength_m is None or strength_m >= table[0][0]:
        return table[0][1], table[0][2]
    passes = [row for row in table if row[2] == "pass"]
    if strength_m <= passes[0][0]:
        roll_outs, times = zip(*[(r, t) for r, t, _ in reversed(passes)], strict=True)
        return float(np.interp(strength_m, roll_outs, times)), "pass"
    _, swing_s, kind = min(table, key=lambda row: abs(row[0] - strength_m))
    return swing_s, kind


def settings_for_strength(settings: KickSettings, strength_m: float | None, walk_up: bool = False) -> KickSettings:
    """The kick that rolls the ball `strength_m` [m] (None: the settings as they are), after a walk-up or not."""
    if strength_m is None:
        return settings
    return settings_for_kick(settings, *kick_for_strength(strength_m, walk_up))


def settings_for_kick(settings: KickSettings, swing_s: float, kind: str) -> KickSettings:
    """The settings with a swing time [s], the pass's swing if `kind` is "pass", and a slow swing's aim limit."""
    aim_limit_m = min(settings.aim_limit_m, SLOW_SWING_AIM_LIMIT_M) if swing_s > SLOW_SWING_S else settings.aim_limit_m
    if kind == "pass":
        return replace(settings, swing_s=swing_s, swing_x_m=PASS_SWING_M[0], swing_z_m=PASS_SWING_M[1],
                       aim_limit_m=aim_limit_m)
    return replace(settings, swing_s=swing_s, aim_limit_m=aim_limit_m)


def _min_jerk(u: float) -> float:
    """planar.min_jerk in the arithmetic the kick's figures were measured with: it rounds differently in the
    last bit, and with planar's a kick_at trial (seed 0) took another course (1 fall in 248 kicks, not 0 in 250)."""
    u = min(max(u, 0.0), 1.0)
    return u * u * u * (10.0 + u * (-15.0 + 6.0 * u))


class KickMotion:
    """Foot and CoM targets over time for one kick, in PlaCo's world frame.

    T_support, T_kick: 4x4 poses of the two soles at kick start; com0: CoM [m] at start; kick_left: which foot
    kicks; aim_y_m: lateral offset of the ball from the kicking foot [m]; toe_gap_m: how far the ball lies ahead
    of the toe [m] (None: STRENGTH_TOE_GAP_M).

    The foot moves over behind the ball while it winds up (but stays `lift_clearance_m` clear of the support
    foot), then swings straight ahead: a swing that moved 4 cm sideways sent the ball off by up to 25 degrees,
    while the flat front sends a ball met up to 3 cm off its centre along its own normal. (Turning the foot
    onto the kick line as well, to take up the support foot's facing error, fell 3 times in 17 walk-up kicks.)
    The swing moves ahead by the ball's extra distance from the toe (up to max_reach_shift_m), to meet it where
    the strength table was measured: a walk-up kick asked for 3 m rolled 13.5% short without it, 7.3% with it
    (1.5 m: 22% and 16%).
    """

    def __init__(self, T_support: np.ndarray, T_kick: np.ndarray, com0: np.ndarray, kick_left: bool,
                 aim_y_m: float = 0.0, settings: KickSettings | None = None, toe_gap_m: float | None = None) -> None:
        s = self.settings = settings or KickSettings()
        self.kick_left = kick_left
        self.T_support = T_support.copy()
        R = T_support[:3, :3]
        outward = 1.0 if kick_left else -1.0  # the kicking foot's side, seen from the support foot
        over_support = T_support[:3, 3] + R @ np.array([0.0, outward * s.com_inset_m, 0.0])
        z = com0[2]
        aim = outward * float(np.clip(outward * aim_y_m, -s.inward_aim_limit_m, s.aim_limit_m))  # + is outward
        fwd = R[:, 0]
        side = R[:, 1]
        up = np.array([0.0, 0.0, 1.0])
        start = T_kick[:3, 3]
        k0 = T_support[:3, 3] + ((start - T_support[:3, 3]) @ side) * side  # beside the support foot
        self._yaw0, self._yaw_support = yaw_rad(T_kick), yaw_rad(T_support)
        mid = 0.5 * (T_support[:3, 3] + k0)
        # (time at which the keyframe is reached, CoM target, kicking-foot position)
        t = np.cumsum([0.0, s.shift_s, s.lift_s, s.swing_s, s.retract_s, s.lower_s, s.unshift_s])
        com_over = np.array([over_support[0], over_support[1], z])
        com_mid = np.array([mid[0], mid[1], z])
        self._times = t
        self._com = [np.array([com0[0], com0[1], z]), com_over, com_over, com_over, com_over, com_over, com_mid]
        reach = 0.0 if toe_gap_m is None else float(np.clip(toe_gap_m - STRENGTH_TOE_GAP_M, 0.0, s.max_reach_shift_m))
        behind_ball = k0 + outward * max(outward * aim, s.lift_clearance_m) * side + reach * fwd
        self._foot = [start, start, behind_ball + s.windup_x_m * fwd + s.lift_z_m * up,
                      behind_ball + s.swing_x_m * fwd + s.swing_z_m * up,
                      k0 + s.lift_z_m * up, k0, k0]

    @property
    def duration_s(self) -> float:
        return float(self._times[-1])

    def single_support(self, t: float) -> bool:
        """True while the kicking foot is off the floor (lift to lower)."""
        return self._times[1] <= t < self._times[5]

    def targets(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(CoM target, kicking sole pose) at time t [s] since the kick started."""
        t = min(max(t, 0.0), self.duration_s)
        i = min(int(np.searchsorted(self._times, t, side="right")) - 1, len(self._times) - 2)
        u = _min_jerk((t - self._times[i]) / (self._times[i + 1] - self._times[i]))
        com = self._com[i] + u * (self._com[i + 1] - self._com[i])
        T = np.eye(4)
        yaw = self._yaw_support
        if i <= 1:  # turns to the support foot's heading while lifting
            yaw = self._yaw0 + (u if i == 1 else 0.0) * wrap_rad(self._yaw_support - self._yaw0)
        T[:3, :3] = rot_z(yaw)
        T[:3, 3] = self._foot[i] + u * (self._foot[i + 1] - self._foot[i])
        return com, T


# ----------------------------------------------------------------------------- the kick from a walk
class InWalkKick:
    """The run ahead that one swing of a walk adds to its foot to kick a ball `gap_m` [m] ahead of the toe at its
    farthest planned point: out through the ball, meeting it at `contact_mps` [m/s], to `run_m` ahead at the peak
    phase, up by lift_m at mid-swing, and back onto the planned footstep by touchdown (minimum-jerk both ways, so
    the foot moves as the walk's at both ends of the swing). t0, t1: the swing's start and touchdown on the walk's
    clock [s]; heading_rad: the support foot's, the kick's direction."""

    def __init__(self, t0: float, t1: float, kick_left: bool, heading_rad: float, gap_m: float, contact_mps: float,
                 settings: InWalkKickSettings | None = None) -> None:
        self.settings = s = settings or InWalkKickSettings()
        self.t0, self.t1, self.kick_left, self.gap_m = t0, t1, kick_left, gap_m
        self.run_m = run_for_contact_speed(gap_m, contact_mps, s.peak_phase * (t1 - t0))
        self._fwd = np.array([math.cos(heading_rad), math.sin(heading_rad), 0.0])

    @property
    def within_reach(self) -> bool:
        """The ball lies within the gaps the kick serves, and the run is short enough to stay upright (max_run_m)
        and runs far enough past the ball to meet it (min_through_m)."""
        s = self.settings
        return (s.min_gap_m <= self.gap_m <= s.max_gap_m and self.run_m <= s.max_run_m
                and self.run_m - self.gap_m >= s.min_through_m)

    def over(self, t: float) -> bool:
        return t >= self.t1

    def offset(self, t: float) -> np.ndarray:
        """(x, y, z) [m] to add to the swing foot's planned position at time t on the walk's clock."""
        u = min(max((t - self.t0) / (self.t1 - self.t0), 0.0), 1.0)
        p = self.settings.peak_phase
        ahead = _min_jerk(u / p) if u < p else 1.0 - _min_jerk((u - p) / (1.0 - p))
        return self.run_m * ahead * self._fwd + np.array([0.0, 0.0, self.settings.lift_m * math.sin(math.pi * u)])


# How far the ball rolls [m] after a kick from a walk (kick_at trials: walk-ups with 0.22 s steps) with each
# planned contact speed [m/s], strongest first. Measured with `python bench/kick_strength.py --measure-table
# --in-walk --seeds 0,1`. Weaker and stronger kicks are standing kicks (`kick_for_strength`).
IN_WALK_ROLL_OUT = ((3.69, 3.0), (3.19, 2.5), (2.46, 2.0), (1.36, 1.5))


def in_walk_contact_speed(strength_m: float | None, settings: InWalkKickSettings) -> float | None:
    """The planned foot speed at the ball [m/s] of a kick from a walk that rolls the ball `strength_m` [m], or None
    where a standing kick serves: the strongest kick (None), a strength outside IN_WALK_ROLL_OUT, or the kick from a
    walk turned off."""
    if not settings.enabled:
        return None
    if settings.contact_mps is not None:
        return settings.contact_mps
    roll_outs, speeds = zip(*reversed(IN_WALK_ROLL_OUT), strict=True)
    if strength_m is None or not roll_outs[0] <= strength_m <= roll_outs[-1]:
        return None
    return float(np.interp(strength_m, roll_outs, speeds))


def run_for_contact_speed(gap_m: float, speed_mps: float, out_s: float) -> float:
    """How far [m] a kick from a walk runs its foot ahead (minimum-jerk over `out_s` [s]) to pass a ball `gap_m`
    [m] ahead of the toe at `speed_mps` [m/s]. The speed at the ball grows with the run (as run^(1/3) for a long
    one), so bisection finds it. A ball at the toe is met as the run starts, at rest: no run up to 1 m reaches the
    speed, and 1 m is returned."""
    def speed_at_ball(run_m: float) -> float:
        lo, hi = 0.0, 1.0  # the phase at which the foot reaches the ball
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if run_m * _min_jerk(mid) < gap_m else (lo, mid)
        u = 0.5 * (lo + hi)
        return run_m / out_s * 30.0 * u * u * (1.0 - u) * (1.0 - u)
    lo, hi = max(gap_m, 1e-3), 1.0
    if speed_at_ball(hi) < speed_mps:
        return hi
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if speed_at_ball(mid) < speed_mps else (lo, mid)
    return hi
