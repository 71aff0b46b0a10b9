"""The catch step: a standing robot pushed past what its soles can hold steps toward the capture point.

Standing, the ankles hold a push until the capture point leaves the soles. Pushed forward or back at 2.75 N s
a stand tipped over its toes or heels within 0.8 s every time (28 of 28, bench/push.py seed 0), whatever the
ankle gains (doubled: the same); pushed sideways or on a diagonal it held (0 of 88 fell), as the two soles side
by side are 19 cm wide and 16 cm long. PlaCo's walk starts a step with 0.45 s of double support, too late
for a robot already over its toes. So the catch step lifts the less loaded foot at once (staggered feet: the
one that can go that way) and swings it along the push, re-aimed while it lifts as the push goes on, to land
under the capture point within lift_s + lower_s, the CoM held where it was; the robot then stands on its new,
longer stance, and steps again only after settle_s. Sideways it does not step: the foot on the side pushed
carries the robot, and lifting it tips the robot over the other foot faster than a step lands.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .planar import min_jerk, rot_z, yaw_rad


@dataclass(frozen=True)
class CatchSettings:
    """When a standing robot steps, and how far and fast [m, s]."""

    # The sagittal capture point error [m] that starts a step: beyond the stand's own sway after a walk or a
    # kick, within what the soles hold.
    trigger_m: float = 0.05
    gain: float = 1.0  # the foot lands at gain x the capture point, seen from the standing sole ...
    max_forward_m: float = 0.10  # ... at most this far ahead of the stance foot (the walk's longest step)
    max_backward_m: float = 0.08  # ... or behind it (a walk's longest backward step)
    max_outward_m: float = 0.04  # a diagonal push also widens the stance, by at most this much
    lift_s: float = 0.12  # foot up and halfway
    lower_s: float = 0.12  # ... and down on the floor
    lift_z_m: float = 0.02  # apex [m] (the walk's foot height)
    # After a catch step, stand this long before another: the first step caught a push back, but the tilt it
    # landed with read as a capture point still beyond the heels, and a second step went on to fall forward.
    settle_s: float = 0.2
    # ... and this long after a kick: a slow long kick (3.5 m) ends pitched 0.2 rad forward and settles on its
    # soles, but the capture point read beyond the toes, and the step it took tipped the robot over (3 falls in
    # about 50 walk-up kicks, seeds 0 and 2; none before the catch step).
    after_kick_s: float = 1.0

    @property
    def duration_s(self) -> float:
        return self.lift_s + self.lower_s


STAGGERED_M = 0.02  # feet this far apart fore and aft are staggered [m]


def catch_swing(settings: CatchSettings, error_xy: np.ndarray, feet_xy: np.ndarray,
                feet_force_n: tuple[float, float]) -> bool | None:
    """Which foot catches (True: the left) for a capture point error (forward, left) [m] from the middle of the
    soles, with the soles' centres `feet_xy` ((left, right) x (forward, left)) [m] in the same frame; None if
    the soles still hold it: it lies within trigger_m beyond the front foot's centre (or the rear one's).
    Feet side by side, the less loaded foot steps; staggered, the rear foot steps forward and the front foot
    back."""
    ex = float(error_xy[0])
    (lx, _), (rx, _) = feet_xy
    if -settings.trigger_m + min(lx, rx) < ex < settings.trigger_m + max(lx, rx):
        return None
    if abs(lx - rx) < STAGGERED_M:
        return bool(feet_force_n[0] < feet_force_n[1])
    return bool((lx < rx) == (ex > 0.0))


class CatchStep:
    """The swing sole's pose over time for one catch step, in PlaCo's world frame: from `T_swing`, aimed (and
    re-aimed while it lifts) at the capture point, seen from `T_stance`, the sole it stands on."""

    def __init__(self, T_stance: np.ndarray, T_swing: np.ndarray, com: np.ndarray, swing_left: bool,
                 settings: CatchSettings | None = None) -> None:
        self.settings = settings or CatchSettings()
        self.swing_left = swing_left
        self.T_stance = T_stance.copy()
        self.com = np.array(com, dtype=float)
        self._yaw = yaw_rad(T_swing)
        self._R = rot_z(yaw_rad(T_stance))
        self._start = T_swing[:3, 3].copy()
        self._start_seen = self._R.T @ (self._start - self.T_stance[:3, 3])  # from the stance sole
        self._goal = self._start.copy()
        self._reach_m = 0.0  # the farthest capture point aimed at yet, along the step

    @property
    def duration_s(self) -> float:
        return self.settings.duration_s

    def aim(self, t: float, capture_xy: np.ndarray) -> None:
        """Aim at the capture point (forward, left) [m] seen from the stance sole, while the foot still lifts
        (t [s] since the step started) and only farther along the step than before: the first reading comes
        in the push, before it has ended."""
        s = self.settings
        if t > s.lift_s:
            return
        start = self._start_seen
        x = float(np.clip(s.gain * capture_xy[0], -s.max_backward_m, s.max_forward_m))
        reach = abs(x - start[0])
        if reach <= self._reach_m:
            return
        self._reach_m = reach
        outward = 1.0 if self.swing_left else -1.0
        y = start[1] + outward * float(np.clip(outward * s.gain * (capture_xy[1] - start[1]), 0.0, s.max_outward_m))
        self._goal = self.T_stance[:3, 3] + self._R @ np.array([x, y, 0.0])
        self._goal[2] = self._start[2]

    def swing_pose(self, t: float) -> np.ndarray:
        """The swing sole's 4x4 pose t [s] after the step started: along the floor by minimum jerk, up and down
        lift_z_m in a minimum-jerk arch."""
        s = self.settings
        u = min_jerk(t / s.duration_s)
        up = min_jerk(t / s.lift_s) if t < s.lift_s else 1.0 - min_jerk((t - s.lift_s) / s.lower_s)
        T = np.eye(4)
        T[:3, :3] = rot_z(self._yaw)
        T[:3, 3] = self._start + u * (self._goal - self._start)
        T[2, 3] += s.lift_z_m * up
        return T
