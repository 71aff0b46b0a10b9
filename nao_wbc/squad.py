"""Several NAOs on one floor, each under its own controller: the 100 Hz loop, falls, get-ups, the referee, balls.

A fallen robot (see `balance`) is counted and gets up by itself (`getup`): it lies still, plays the motion for
the way it lies, and checks it stands; a failed try is tried again. After `GETUP_TRIES` failed tries the
referee stands it up facing the way it faced, its controller restarted: where it lay if that spot is clear of
every other robot, else at the nearest clear spot (`clear_spot`). Falls, get-ups, their times, failed tries
and placements are counted per robot.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np

from .balance import FALL_TILT_RAD, FALL_TORSO_HEIGHT_M
from .body import SimulatedNao
from .controller import CONTROL_DT_S, WalkSettings, WholeBodyController
from .getup import GetUp
from .kick import STRENGTH_TOE_GAP_M, KickSettings
from .mujoco_model import BALL_RADIUS_M, floor_scene
from .nao_v5 import FOOT_LENGTH_M
from .primitives import Command, Primitive

GETUP_TRIES = 3  # failed get-up tries after which the referee stands a robot up
# A robot is stood up where no part of another robot (standing or lying: each of its bodies' centres) is
# nearer than this to its feet's centre: a NAO's shoulders reach 0.14 m out, a limb's half width adds ~0.05 m.
PLACEMENT_CLEARANCE_M = 0.25
PLACEMENT_RING_STEP_M = 0.05  # the spots tried lie on rings this far apart around the fall spot ...
PLACEMENT_RING_SPOTS = 24  # ... this many to a ring
PLACEMENT_MAX_SHIFT_M = 2.0  # and no farther out
PUSH_DURATION_S = 0.05  # a push (`Squad.push`) is a constant horizontal force on the torso this long [s]
KICK_BALL_GAP_M = STRENGTH_TOE_GAP_M  # a ball set up for a kick lies this far ahead of the toe [m]


@dataclass
class RobotRecord:
    falls: int = 0
    getups: int = 0  # falls the robot got up from by itself
    first_try_getups: int = 0  # ... of them at the first try
    failed_getups: int = 0  # tries that did not end on its feet
    # how long each successful try took, from the start of its motion to standing checked [s], by how it lay
    getup_times_s: dict[str, list[float]] = field(default_factory=dict)
    placements: int = 0  # times the referee stood the robot up
    placement_shift_m: float = 0.0  # the farthest a placement moved it from where it lay to a clear spot
    down: bool = False  # fallen: lying, getting up, or waiting for the referee
    max_tilt_rad: float = 0.0


class Squad:
    """N robots in a row on a floor (1.5 m apart, facing +x), plus `balls` balls.

    `scene` replaces the plain floor: a spec from `floor_scene(n_robots, balls=balls)` that the caller has
    added to (pitch markings, goals); the robots are stood in their row either way.
    """

    def __init__(self, n_robots: int, balls: int = 0, spacing_m: float = 1.5,
                 settings: WalkSettings | None = None, kick: KickSettings | None = None,
                 scene: mujoco.MjSpec | None = None) -> None:
        self.model = (scene or floor_scene(n_robots, spacing_m=spacing_m, balls=balls)).compile()
        self.data = mujoco.MjData(self.model)
        self.substeps = round(CONTROL_DT_S / self.model.opt.timestep)
        if not math.isclose(self.substeps * self.model.opt.timestep, CONTROL_DT_S):
            raise ValueError("the control period must be a whole number of physics steps")
        self.robots = [SimulatedNao(self.model, self.data, i) for i in range(n_robots)]
        self.controllers = [WholeBodyController(settings, kick) for _ in range(n_robots)]
        self.getups = [GetUp(ctrl.joint_positions(), ctrl.motor_names) for ctrl in self.controllers]
        self.records = [RobotRecord() for _ in range(n_robots)]
        self.commands = [Command(Primitive.STAY)] * n_robots  # each robot's standing order (`set_command`)
        self.avoid_robots = True  # each controller sees the others and walks round them (`avoidance`)
        self._push_left_s = np.zeros(n_robots)  # time left of each robot's push [s]
        self._seeing = False
        # every robot's bodies, and for each robot which of them are the others' (looked up once a tick)
        self._body_ids = np.concatenate([nao.body_ids for nao in self.robots])
        owner = np.repeat(np.arange(n_robots), [len(nao.body_ids) for nao in self.robots])
        self._others_of = [np.flatnonzero(owner != i) for i in range(n_robots)]
        self._owner_of_others = [owner[others] for others in self._others_of]
        self.ball_qpos = [self.model.jnt_qposadr[self.model.joint(f"ball{k}").id] for k in range(balls)]
        self.ball_dof = [self.model.jnt_dofadr[self.model.joint(f"ball{k}").id] for k in range(balls)]
        self._ball_xy_qpos = np.add.outer(np.array(self.ball_qpos, dtype=int), [0, 1])  # (balls, 2) x, y in qpos
        for i, (nao, ctrl) in enumerate(zip(self.robots, self.controllers, strict=True)):
            nao.place_standing(ctrl, 0.0, (i - (n_robots - 1) / 2) * spacing_m, 0.0)
        mujoco.mj_forward(self.model, self.data)
        self.time_s = 0.0

    def set_command(self, i: int, command: Command) -> None:
        """Robot i's order; it holds through a fall: a robot back on its feet walks (or turns) on as told."""
        self.controllers[i].set_command(command)
        self.commands[i] = command

    def _restart_controller(self, i: int) -> None:
        """A robot stood up again: its controller starts from the stand pose and takes up its order again, but
        not a kick (the ball has moved on while it lay)."""
        ctrl = self.controllers[i]
        ctrl.reset()
        if self.commands[i].primitive is not Primitive.KICK:
            ctrl.set_command(self.commands[i])

    def tick(self) -> None:
        """One control period: every standing robot senses (itself and where the others are) and acts, then
        physics runs 10 ms."""
        seeing = self.avoid_robots and len(self.robots) > 1
        points = self.data.xpos[self._body_ids, :2].copy() if seeing else None
        balls = self.data.qpos[self._ball_xy_qpos] if seeing and self.ball_qpos else None
        if not seeing and self._seeing:  # nothing left over from when they looked
            for ctrl in self.controllers:
                ctrl.see_robots(np.empty((0, 2)))
        self._seeing = seeing
        if seeing:  # every robot's view at once: all bodies and balls in each robot's frame, and who lies fallen
            seen = self._in_each_frame(points if balls is None else np.concatenate([points, balls]))
            down = np.array([rec.down for rec in self.records])
        for i, (nao, ctrl) in enumerate(zip(self.robots, self.controllers, strict=True)):
            if self.records[i].down:
                nao.apply(self.getups[i].step(nao.read_sensors(), nao.joint_positions(), nao.motors.temperature_rise))
                continue
            if seeing:
                ctrl.see_robots(seen[i, self._others_of[i]],
                                None if balls is None else _nearest(seen[i, len(points):]),
                                down[self._owner_of_others[i]])
            nao.apply(ctrl.step(nao.read_sensors()))
        for nao in self.robots:
            nao.update_motors()
        mujoco.mj_step(self.model, self.data, nstep=self.substeps)
        self.time_s += CONTROL_DT_S
        self._end_pushes()
        for i, (nao, rec) in enumerate(zip(self.robots, self.records, strict=True)):
            if rec.down:
                continue
            tilt = nao.tilt_rad()
            rec.max_tilt_rad = max(rec.max_tilt_rad, tilt)
            if tilt > FALL_TILT_RAD or nao.torso_height_m() < FALL_TORSO_HEIGHT_M:
                rec.falls += 1
                rec.down = True
                self.getups[i].start(nao.joint_positions())
        self._end_getups()

    def _in_each_frame(self, points_xy: np.ndarray) -> np.ndarray:
        """(robots, K, 2) [m]: the points (K, 2) in each robot's frame (forward, left), as `planar.in_frame`."""
        pose = np.array([(*nao.position_xy(), nao.yaw_rad()) for nao in self.robots])
        c = np.array([math.cos(yaw) for yaw in pose[:, 2]])[:, None]
        s = np.array([math.sin(yaw) for yaw in pose[:, 2]])[:, None]
        dx, dy = points_xy[None, :, 0] - pose[:, :1], points_xy[None, :, 1] - pose[:, 1:2]
        return np.stack([c * dx + s * dy, -s * dx + c * dy], axis=-1)

    def push(self, i: int, impulse_xy_ns) -> None:
        """Push robot i's torso with a horizontal impulse (x, y) [N s] in the world frame, as a constant force
        over the next PUSH_DURATION_S."""
        impulse = np.asarray(impulse_xy_ns, dtype=float).reshape(2)
        if not np.isfinite(impulse).all():
            raise ValueError(f"a push's impulse must be finite, got {impulse.tolist()} N s")
        self.data.xfrc_applied[self.robots[i].torso_id, :2] = impulse / PUSH_DURATION_S
        self._push_left_s[i] = PUSH_DURATION_S

    def _end_pushes(self) -> None:
        pushing = self._push_left_s > 0
        if not pushing.any():
            return
        self._push_left_s[pushing] -= CONTROL_DT_S
        for i in np.flatnonzero(pushing & (self._push_left_s <= 1e-9)):
            self.data.xfrc_applied[self.robots[i].torso_id, :] = 0.0
            self._push_left_s[i] = 0.0

    def _end_getups(self) -> None:
        """Hand the robots that got up back to their controllers, and have the referee stand up those that failed
        GETUP_TRIES times, each at a spot clear of the others as they lie or stand before any of them is moved (so
        who is placed first does not matter)."""
        given_up = []
        for i, (rec, getup) in enumerate(zip(self.records, self.getups, strict=True)):
            if not rec.down:
                continue
            if getup.standing:
                rec.down = False
                rec.getups += 1
                rec.first_try_getups += getup.failed_tries == 0
                rec.failed_getups += getup.failed_tries
                rec.getup_times_s.setdefault(getup.lying.value, []).append(round(getup.try_s, 2))
                self._restart_controller(i)  # it stands in the controller's stand pose: the walk starts from there
            elif getup.failed_tries >= GETUP_TRIES:
                given_up.append(i)
        if not given_up:
            return
        bodies = self.data.xpos[self._body_ids, :2].copy()
        spots = {i: clear_spot(self.robots[i].position_xy(), bodies[self._others_of[i]]) for i in given_up}
        for i, spot in spots.items():
            rec, nao = self.records[i], self.robots[i]
            rec.failed_getups += self.getups[i].failed_tries
            rec.placements += 1
            rec.placement_shift_m = max(rec.placement_shift_m, float(np.linalg.norm(spot - nao.position_xy())))
            self.stand_robot(i, float(spot[0]), float(spot[1]), nao.yaw_rad())

    def stand_robot(self, i: int, x_m: float, y_m: float, yaw_rad: float) -> None:
        """Stand robot i at (x, y) [m] facing yaw [rad], at rest, its controller restarted (a get-up abandoned)."""
        self._restart_controller(i)
        self.robots[i].place_standing(self.controllers[i], x_m, y_m, yaw_rad)
        self.records[i].down = False
        self.getups[i].reset()
        mujoco.mj_forward(self.model, self.data)

    # ------------------------------------------------------------------ balls
    def place_ball(self, k: int, x_m: float, y_m: float) -> None:
        a, v = self.ball_qpos[k], self.ball_dof[k]
        self.data.qpos[a:a + 7] = [x_m, y_m, BALL_RADIUS_M, 1.0, 0.0, 0.0, 0.0]
        self.data.qvel[v:v + 6] = 0.0

    def place_ball_before_foot(self, k: int, i: int, left: bool, gap_m: float = KICK_BALL_GAP_M,
                               outward_m: float = 0.0) -> None:
        """Put ball k at rest `gap_m` ahead of robot i's left (or right) toe along its heading, and `outward_m`
        [m] to that foot's outer side."""
        nao = self.robots[i]
        foot = nao.data.site_xpos[nao.model.site(f"{nao.prefix}{'left' if left else 'right'}_foot").id]
        fwd, side = _heading_axes(nao.yaw_rad())
        ahead = FOOT_LENGTH_M / 2 + BALL_RADIUS_M + gap_m
        self.place_ball(k, *(foot[:2] + ahead * fwd + (outward_m if left else -outward_m) * side))

    def kick_at_ball(self, k: int, i: int, heading_rad: float | None = None,
                     strength_m: float | None = None) -> tuple[float, float]:
        """Command robot i to KICK ball k where it lies (to roll `strength_m` [m]; None: the strongest kick);
        returns the ball in the robot's frame (x forward, y left) [m] as sent. The frame is the torso's, turned to
        `heading_rad` (by default the robot's heading now)."""
        nao = self.robots[i]
        fwd, side = _heading_axes(nao.yaw_rad() if heading_rad is None else heading_rad)
        rel = self.ball_xy(k) - nao.position_xy()
        ball_xy_m = (float(rel @ fwd), float(rel @ side))
        self.set_command(i, Command(Primitive.KICK, ball_xy_m=ball_xy_m, strength_m=strength_m))
        return ball_xy_m

    def ball_xy(self, k: int) -> np.ndarray:
        a = self.ball_qpos[k]
        return self.data.qpos[a:a + 2].copy()

    def ball_speed_mps(self, k: int) -> float:
        v = self.ball_dof[k]
        return float(np.linalg.norm(self.data.qvel[v:v + 2]))

    @property
    def falls(self) -> int:
        return sum(r.falls for r in self.records)


def getup_figures(records: Sequence[RobotRecord]) -> dict:
    """The body's falls and get-ups over these robots: how many get-ups it made by itself, the share of the
    finished falls (got up from, or given up to the referee) got up from at the first try, failed tries, the
    median try time by how the robot lay [s] (None without one), and the referee's placements."""
    getups = sum(r.getups for r in records)
    placements = sum(r.placements for r in records)
    finished = getups + placements
    times = {side: [t for r in records for t in r.getup_times_s.get(side, [])] for side in ("front", "back")}
    return {
        "falls": sum(r.falls for r in records),
        "getups": getups,
        "getup_success_rate": sum(r.first_try_getups for r in records) / finished if finished else None,
        "failed_getups": sum(r.failed_getups for r in records),
        "getup_time_front_s": float(np.median(times["front"])) if times["front"] else None,
        "getup_time_back_s": float(np.median(times["back"])) if times["back"] else None,
        "referee_placements": placements,
    }


def _nearest(points_xy: np.ndarray) -> np.ndarray:
    """The point (K, 2) nearest the origin."""
    if len(points_xy) == 1:  # one ball on the pitch
        return points_xy[0]
    return points_xy[int(np.argmin(points_xy[:, 0] ** 2 + points_xy[:, 1] ** 2))]


def _heading_axes(yaw_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors (x, y) forward along a heading [rad] and to its left."""
    return np.array([math.cos(yaw_rad), math.sin(yaw_rad)]), np.array([-math.sin(yaw_rad), math.cos(yaw_rad)])


def clear_spot(xy: np.ndarray, others_xy: np.ndarray, clearance_m: float = PLACEMENT_CLEARANCE_M) -> np.ndarray:
    """Where to stand a robot that lies at xy [m]: xy itself if every point of others_xy (M, 2) [m] is at least
    clearance_m away, else the spot of the nearest ring around it (`PLACEMENT_RING_STEP_M` apart) that is; of a
    ring's clear spots the one farthest from its nearest point; with none clear within PLACEMENT_MAX_SHIFT_M,
    the clearest spot tried (a crowded pitch must not end the match). Only distances decide, so the rule treats
    every robot and both teams alike, and a mirrored pitch gets the mirrored spot (but for exact ties between a
    ring's spots, which go to the first, world +x). It knows nothing of the pitch: the ball, the lines and the
    goals do not count, so a robot that fell by a line can be stood up beyond it."""
    xy = np.asarray(xy, dtype=float)
    if len(others_xy) == 0:
        return xy
    angles = np.linspace(0.0, 2.0 * math.pi, PLACEMENT_RING_SPOTS, endpoint=False)
    ring = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    best, best_gap = xy, -1.0
    for radius in np.arange(0.0, PLACEMENT_MAX_SHIFT_M + 1e-9, PLACEMENT_RING_STEP_M):
        spots = xy + radius * ring if radius > 0 else xy[None]
        gaps = np.linalg.norm(spots[:, None] - others_xy[None], axis=2).min(axis=1)
        k = int(np.argmax(gaps))
        if gaps[k] >= clearance_m:
            return spots[k]
        if gaps[k] > best_gap:
            best, best_gap = spots[k], float(gaps[k])
    return best
