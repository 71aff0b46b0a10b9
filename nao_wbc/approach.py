"""Walking up to a ball and lining a foot up behind it: the approach half of the walk-up kick.

As in SPL behaviours (B-Human's walk-to-ball-and-kick), the robot walks to a kick pose: its stance (the frame
between its soles) placed so that the kicking sole sits behind the ball on the line to the target, facing
along that line. It walks there
with omnidirectional steps: far away it turns toward where it is going, near the pose it side-steps and turns
onto the pose's heading. A ball that lies between the robot and the pose is walked round, not through: the
robot first goes to a point beside and behind it, which is how it circles the ball to kick sideways. The foot
is the one whose pose is nearer. Everything here is in the controller's plan frame (x, y [m], yaw [rad]).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .mujoco_model import BALL_RADIUS_M
from .nao_v5 import FOOT_LENGTH_M
from .planar import in_frame, wrap_rad


@dataclass(frozen=True)
class ApproachSettings:
    """How the robot walks up to the ball (distances [m], angles [rad], speeds [m/s, rad/s])."""

    # Lined up, the toe is this far behind the ball: the last steps and the stop's closing step overshoot by a
    # few cm (at 0.02 m they pushed the ball away), and the swing reaches 0.12 m past the toe.
    toe_gap_m: float = 0.05
    # ... and the ball this far outward of its centre: the stop leaves the kicking foot 1-2 cm out from where the
    # approach steered it, and the kick aims out 4 cm (a slow swing 2.5) but in only 6 mm (8 of 16 walk-up kicks
    # stepped up again).
    ball_outward_m: float = 0.015
    reach_m: float = 1.2  # a ball farther than this from the stance is out of reach: the KICK gives up
    # Lined up: the stance within these of the kick pose, along and across the line (the kick's aim takes up
    # what is left), and facing the line within this.
    lined_up_x_m: float = 0.03
    lined_up_y_m: float = 0.03  # the foot inward of its place (the kick aims it out at the ball) ...
    lined_up_outward_y_m: float = 0.006  # ... or outward (it aims in: kick.inward_aim_limit_m, the soles 1.2 cm apart)
    lined_up_yaw_rad: float = 0.06
    kick_facing_tolerance_rad: float = 0.09  # stopped, the support foot faces the kick line within this, or re-align
    position_gain_per_s: float = 1.6  # walking speed per metre of distance to the pose
    # Turn rate per radian of heading error: 2.5 turned past the pose once side-stepping turns were planned in
    # full (the controller's _configure_planner), 1.2 converged slower.
    heading_gain_per_s: float = 1.6
    max_forward_mps: float = 0.25  # a walk that turns (max_curve_speed_mps)
    max_backward_mps: float = 0.15
    # Side-stepping at 0.12 m/s, turning as well, the last steps before the ball swayed the torso past push
    # recovery's threshold: 75-83 walks stopped for a push in a kick_at trial (4 robots x 700 s), and each stop and
    # capture step moved the feet off the line: 90-95% of the kicks aimed within 10 deg; at 0.10: 21-27 stops,
    # 95.6-97.6% (seeds 0-3), the median command to contact the same.
    max_sideways_mps: float = 0.10
    max_turn_radps: float = 1.8
    face_travel_beyond_m: float = 0.35  # farther than this the robot faces where it walks ...
    face_pose_within_m: float = 0.15  # ... nearer than this it faces along the kick line; blended between
    detour_m: float = 0.22  # a ball in the way is passed this far to its side (robot radius + ball + margin)
    behind_m: float = 0.12  # the robot is behind the ball once this far back along the kick line
    beside_back_m: float = 0.05  # the point beside the ball lies this much farther back, so reaching it is behind
    ball_moved_m: float = 0.15  # a sighting this far from the last one: the ball has moved away
    timeout_s: float = 10.0  # not lined up by then: give up
    switch_foot_m: float = 0.05  # the other foot takes over only if its pose is this much nearer
    # Lined up while walking (at a strength the kick from a walk serves), the walk goes on, held on the pose, for
    # this many swings of the kicking foot, to kick from one, before it stops and kicks standing. Stopping at once,
    # the stop's slowed turn carried the feet off the line and the robot stood and stepped to kick: kick_at trials
    # at 2.5 m, seeds 0-3, balls 0.5 m or farther met in 3.15-3.34 s median before, 2.90-3.11 after (one swing:
    # 2.90-3.00 on seeds 0 and 1, and more of the circling walk-ups stopped).
    walk_on_kick_swings: int = 2


def ball_in_the_way(along_m, across_m, settings: ApproachSettings):
    """Whether a robot at (along_m, across_m) [m] from the ball, along and across the kick line, has the ball in its
    way and walks round it: not yet behind it, and near the line. Floats or arrays (the tactical world's walk-up)."""
    return (along_m > -settings.behind_m) & (np.abs(across_m) < settings.detour_m + settings.behind_m)


def foot_to_ball_m(settings: ApproachSettings) -> float:
    """Distance [m] along the kick line from the kicking sole's centre to the ball's centre when lined up."""
    return FOOT_LENGTH_M / 2 + settings.toe_gap_m + BALL_RADIUS_M


def kick_pose(ball_xy: np.ndarray, direction_rad: float, left_foot: bool, foot_in_stance: np.ndarray,
              settings: ApproachSettings) -> np.ndarray:
    """(x, y, yaw) of the stance that puts the kicking sole's centre behind the ball on the kick line.

    foot_in_stance: the left sole centre's (forward, left) offset from the stance [m] (the right one mirrors it).
    """
    fwd = np.array([math.cos(direction_rad), math.sin(direction_rad)])
    left = np.array([-fwd[1], fwd[0]])
    outward = left if left_foot else -left
    foot = ball_xy - foot_to_ball_m(settings) * fwd - settings.ball_outward_m * outward
    side = foot_in_stance[1] if left_foot else -foot_in_stance[1]
    stance = foot - foot_in_stance[0] * fwd - side * left
    return np.array([stance[0], stance[1], direction_rad])


class BallApproach:
    """One walk-up: the ball and target it aims for, the foot it chose, how long it has walked."""

    def __init__(self, ball_xy: np.ndarray, target_xy: np.ndarray, foot_in_stance: np.ndarray,
                 stance: np.ndarray, settings: ApproachSettings | None = None) -> None:
        self.settings = settings or ApproachSettings()
        self.foot_in_stance = foot_in_stance
        self.elapsed_s = 0.0
        self.kick_left: bool | None = None
        self.committed = False  # lined up: the robot kicks (from the walk, or it stops first), whatever it is told
        self.walked = False  # it stepped toward the ball: the kick's strength comes from the walk-up table
        self.stepped = False  # lined up standing, it stepped in place to kick from the step (tried once a ball)
        self.kick_swings_left = 0  # lined up walking: the kicking foot's swings left to kick from (the walk goes on)
        self.sight(ball_xy, target_xy, stance)

    # ------------------------------------------------------------------ what it aims for
    def sight(self, ball_xy: np.ndarray, target_xy: np.ndarray, stance: np.ndarray) -> None:
        """A (new) sighting of the ball and the target; picks the kicking foot (with hysteresis)."""
        self.ball_xy, self.target_xy = np.asarray(ball_xy, float), np.asarray(target_xy, float)
        d = self.target_xy - self.ball_xy
        self.direction_rad = math.atan2(d[1], d[0])
        poses = {left: self.pose_for(left) for left in (True, False)}
        dist = {left: float(np.hypot(*(p[:2] - stance[:2]))) + 0.1 * abs(wrap_rad(p[2] - stance[2]))
                for left, p in poses.items()}
        best = min(dist, key=lambda k: (dist[k], not k))
        if self.kick_left is None or dist[best] < dist[self.kick_left] - self.settings.switch_foot_m:
            self.kick_left = best
        self.pose = poses[self.kick_left]  # the stance's kick pose (x, y, yaw), until the next sighting

    def pose_for(self, left: bool) -> np.ndarray:
        return kick_pose(self.ball_xy, self.direction_rad, left, self.foot_in_stance, self.settings)

    def give_up_reason(self, stance: np.ndarray, new_ball_xy: np.ndarray | None = None) -> str | None:
        """Why this approach should stop now, or None."""
        s = self.settings
        if new_ball_xy is not None and np.hypot(*(new_ball_xy - self.ball_xy)) > s.ball_moved_m:
            return f"the ball moved away ({np.hypot(*(new_ball_xy - self.ball_xy)):.2f} m since the last sighting)"
        dist = float(np.hypot(*(self.ball_xy - stance[:2])))
        if dist > s.reach_m:
            return f"the ball is out of reach ({dist:.2f} m away, reach {s.reach_m:.2f} m)"
        if self.elapsed_s > s.timeout_s:
            return f"not lined up after {s.timeout_s:.0f} s"
        return None

    # ------------------------------------------------------------------ how it walks there
    def lined_up(self, stance: np.ndarray) -> bool:
        s = self.settings
        err = in_frame(self.pose, stance[:2])
        outward = err[1] if self.kick_left else -err[1]
        return (abs(err[0]) <= s.lined_up_x_m and -s.lined_up_y_m <= outward <= s.lined_up_outward_y_m
                and abs(wrap_rad(stance[2] - self.pose[2])) <= s.lined_up_yaw_rad)

    def waypoint(self, stance: np.ndarray) -> np.ndarray:
        """The kick pose, or a point beside and behind the ball when the ball lies in the way."""
        s = self.settings
        pose = self.pose
        rel = in_frame(np.array([*self.ball_xy, self.direction_rad]), stance[:2])  # robot seen from the ball
        if ball_in_the_way(rel[0], rel[1], s):
            side = math.copysign(1.0, rel[1]) if abs(rel[1]) > 1e-3 else (1.0 if not self.kick_left else -1.0)
            fwd = np.array([math.cos(self.direction_rad), math.sin(self.direction_rad)])
            left = np.array([-fwd[1], fwd[0]])
            beside = self.ball_xy - (s.behind_m + s.beside_back_m) * fwd + side * s.detour_m * left
            return np.array([beside[0], beside[1], pose[2]])
        return pose

    def velocity(self, stance: np.ndarray, decel: tuple[float, float, float] = (np.inf, np.inf, np.inf)
                 ) -> tuple[float, float, float]:
        """(forward [m/s], leftward [m/s], turn [rad/s]) in the stance's frame toward the waypoint.

        stance: where the feet will stand once the step in the air lands (that step can no longer change).
        decel: how fast the walk can slow down (its step ramps) in m/s^2, m/s^2, rad/s^2: no speed is asked that
        could not be stopped within the error left, or the robot turns past the pose while its turn ramps down,
        and swings back."""
        s = self.settings
        goal = self.waypoint(stance)
        err = in_frame(stance, goal[:2])
        dist = float(np.hypot(*err))
        # Far: face where the robot walks; near: face along the kick line.
        w = min(max((dist - s.face_pose_within_m) / (s.face_travel_beyond_m - s.face_pose_within_m), 0.0), 1.0)
        heading_err = wrap_rad(goal[2] - stance[2])
        if w > 0:
            travel_err = math.atan2(err[1], err[0])
            heading_err = wrap_rad(heading_err + w * wrap_rad(travel_err - heading_err))
        wz = _braked(s.heading_gain_per_s * heading_err, heading_err, decel[2], s.max_turn_radps)
        vx = _braked(s.position_gain_per_s * err[0], err[0], decel[0], s.max_forward_mps, s.max_backward_mps)
        vy = _braked(s.position_gain_per_s * err[1], err[1], decel[1], s.max_sideways_mps)
        if abs(heading_err) > 0.6:  # turn first, then walk
            vx *= max(0.0, 1.0 - (abs(heading_err) - 0.6) / 0.6)
        # Full side steps and full turns together fell in the stop that followed: keep them inside an ellipse.
        combined = math.hypot(vy / s.max_sideways_mps, wz / s.max_turn_radps)
        if combined > 1.0:
            vy, wz = vy / combined, wz / combined
        return vx, vy, wz


def _braked(v: float, error: float, decel: float, top: float, top_back: float | None = None) -> float:
    """v clipped to [-top_back, top] and to the speed that can still stop within |error|."""
    stoppable = math.sqrt(2.0 * decel * abs(error)) if math.isfinite(decel) else math.inf
    hi = min(top, stoppable)
    lo = min(top if top_back is None else top_back, stoppable)
    return float(min(max(v, -lo), hi))
