"""Measure the tactical world's parameters from the body: the primitives of nao_wbc run in MuJoCo.

    python -m envs.calibrate [--kicks 24] [--falls 16] [--seed 0] [--ramp-s 120] [--match-s 1920]
                             [--out envs/calibration.json] [--json]

Experiments, each on its own floor (one robot unless stated):
  - walk: WALK for 14 s; speed along the heading from 4 s on (the start-up is not the gait);
  - turn: TURN_LEFT and TURN_RIGHT for 10 s each; the mean |yaw rate| from 3 s on;
  - ramps: `--ramp-s` of random WALK, TURN_LEFT, TURN_RIGHT and STAY, each held 1-5 decision ticks (seeded),
    from standing; the distance and turn of every tick. The command's delay (0-2 decision ticks) and the walk's
    and the turn's accelerations are the `envs.locomotion` model that replays those ticks best (least rms
    error of the distance and of the turn over 1 s windows, each relative to that of rates taken at once and
    summed; for each delay the two accelerations are fitted apart, as they ramp apart). A fall ends the run
    (the ticks from 1 s before it are left out);
  - walk-up kicks (SHOOT and PASS): `--kicks` kicks at a ball 0.25-1.0 m away, up to 60 degrees off the
    facing, toward a target up to 60 degrees off it, at strengths 1.0-3.0 m and the strongest (all seeded);
    the KICK is sent afresh every decision tick as the worlds do. Per kick: the walk-up time (command to lined
    up, i.e. busy) against the ball's distance, the time from lined up to the ball's first motion and to the
    kick's end (timed apart for SHOOT, the strongest kick, which stops and kicks standing, and PASS, the
    strengths that the body mostly kicks from the walk), the launch speed and its direction against the target
    line, and the roll-out against the asked strength. The rolling deceleration is v0^2 / (2 d), the constant
    deceleration that matches launch speed and roll-out; the walk-up speed is the median of (distance to the kick
    pose) / (walk-up time);
  - reach: single standing kicks with the ball further ahead of or beside the foot; the farthest and widest
    ball positions still kicked (ball travel > KICKED_TRAVEL_M) give reach and cone;
  - bounce: a ball rolled at a standing robot's feet; restitution = speed out / speed in (the ball
    runs up the toe box and rolls back, which returns about all of its speed);
  - falls in play: `--match-s` of scripted 4 v 4 matches (`formation` v `formation` and `chaser` v
    `formation` in turn, 120 s each, seeded), on a full pitch; for every standing robot and decision tick,
    whether another robot is within CONTACT_RANGE_M (in contact), the speed at which it and the nearest one
    closed in over the tick before (`envs.tactical.nearest_contact`), and whether it fell in the next tick.
    The chance alone is falls / ticks out of contact; in contact, the chance a + b x closing speed of most
    likelihood (a, b >= 0). With no fall seen a chance is written as 0 and the note gives the 95% upper bound;
  - get-ups: `--falls` pushes that topple a standing robot, forward and backward in turn (seeded impulse and
    direction), every other pair of them with a second robot standing 0.45-0.75 m away where it falls (most
    failed tries in matches are robots lying against another); per fall, the time out of play (the fall to
    standing again), the tries and whether the referee had to stand it up (`nao_wbc.squad.GETUP_TRIES`).
The robot's footprint radius is geometry (half the NAO's 0.275 m width), not measured here.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass, field, replace
from datetime import date
from pathlib import Path

import numpy as np
from tqdm import tqdm

from nao_wbc.approach import ApproachSettings
from nao_wbc.controller import CONTROL_DT_S
from nao_wbc.mujoco_model import BALL_RADIUS_M
from nao_wbc.planar import in_frame, wrap_rad
from nao_wbc.primitives import Command, Primitive
from nao_wbc.squad import GETUP_TRIES, KICK_BALL_GAP_M, Squad

from .actions import Action
from .calibration import (
    CONTACT_RANGE_M,
    DEFAULT_CALIBRATION_PATH,
    ROBOT_RADIUS_M,
    Calibration,
    validate_calibration,
    write_calibration,
)
from .fidelity import scripted_match
from .locomotion import replay
from .physics import SOFTEST_WALK_KICK_M, STRONGEST_KICK_M, PhysicsWorld
from .tactical import DECISION_TICK_S, RobotPairs, nearest_contact

KICKED_TRAVEL_M = 0.3  # a ball that moved less than this was not kicked
BALL_STILL_MPS = 0.01  # a rolling ball slower than this has stopped
BALL_MOVING_MPS = 0.05  # the first tick the ball moves faster than this is the foot's contact
REACH_GAPS_M = (0.0, 0.03, 0.06, 0.09, 0.12)  # ball's gap ahead of the toe, for the reach experiment
CONE_OFFSETS_M = (0.0, 0.03, 0.06, 0.09)  # ball's lateral offset outward of the kicking foot
RAMP_COMMANDS = (Primitive.WALK, Primitive.TURN_LEFT, Primitive.TURN_RIGHT, Primitive.STAY)
RAMP_HOLD_TICKS = (1, 5)  # each random command is held this many decision ticks (both ends included)
RAMP_WINDOW_TICKS = 5  # the ramps are fitted to the distance and turn over 1 s windows
RAMP_DELAYS_TICKS = (0, 1, 2)  # the command delays tried
WALK_ACCEL_GRID_MPS2 = np.round(np.arange(0.05, 3.0001, 0.05), 3)
TURN_ACCEL_GRID_RADPS2 = np.round(np.arange(0.25, 12.0001, 0.25), 3)
PLAY_PAIRINGS = (("formation", "formation"), ("chaser", "formation"))  # the fidelity report's 4 v 4 matches
PLAY_MATCH_S = 120.0  # falls in play: each match this long (the last one what is left of --match-s)
PLACED_STEP_M = 0.3  # a robot that moved farther in a tick was set down by the referee: no closing speed then


@dataclass
class KickRecord:
    busy_s: float
    contact_s: float
    launch_speed_mps: float
    direction_error_rad: float
    travel_m: float
    ball_from_torso_m: float
    ball_bearing_rad: float


@dataclass
class WalkUpRecord:
    ball_distance_m: float  # from the torso when commanded
    pose_distance_m: float  # from the stance to where it lined up
    asked_m: float  # the strength asked (the strongest kick's roll-out for SHOOT)
    outcome: str  # "kicked", "gave up: ...", or "timed out"
    shot: bool = False  # SHOOT's kick (the strongest); else a pass's
    from_walk: bool = False  # kicked from the walk (`nao_wbc.kick.InWalkKick`), not standing
    walk_up_s: float = math.nan  # command to lined up (busy)
    contact_s: float = math.nan  # lined up to the ball's first motion
    busy_s: float = math.nan  # lined up to the kick's end
    launch_speed_mps: float = 0.0
    direction_error_rad: float = math.nan  # launch direction against the line to the target
    travel_m: float = 0.0


@dataclass
class FallRecord:
    forward: bool  # pushed forward (it lies on its front), else backward
    beside_robot: bool  # another robot stood where it fell
    out_s: float  # the fall to standing again, by itself or by the referee
    tries: int  # get-up tries it made
    placed: bool  # the referee stood it up after GETUP_TRIES failed tries


@dataclass
class PlayTicks:
    """Standing robot decision ticks of the scripted matches (falls in play), one entry each."""

    contact: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))  # another robot within range
    closing_mps: np.ndarray = field(default_factory=lambda: np.zeros(0))  # ... closing in this fast
    fell: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))  # it fell in the next tick
    seconds: float = 0.0  # of play


@dataclass
class Measurements:
    walk_speed_mps: float = 0.0
    turn_rates_radps: list[float] = field(default_factory=list)
    kicks: list[WalkUpRecord] = field(default_factory=list)
    reach_hits: list[KickRecord] = field(default_factory=list)
    restitutions: list[float] = field(default_factory=list)
    walk_pushes_mps: list[float] = field(default_factory=list)
    ramp_ticks: list[tuple[int, float, float]] = field(default_factory=list)  # (Action, distance [m], turn [rad])
    ramp_fell: bool = False
    walk_round: list[tuple[float, float]] = field(default_factory=list)  # (gap ahead [m], side speed [m/s])
    play: PlayTicks = field(default_factory=PlayTicks)
    falls: list[FallRecord] = field(default_factory=list)


def _run(squad: Squad, seconds: float, each_tick=None) -> None:
    for _ in range(round(seconds / CONTROL_DT_S)):
        squad.tick()
        if each_tick is not None:
            each_tick()


# ----------------------------------------------------------------- locomotion
def measure_walk_speed() -> float:
    squad = Squad(1)
    nao = squad.robots[0]
    squad.set_command(0, Command(Primitive.WALK))
    _run(squad, 4.0)
    x0, yaw0 = nao.position_xy(), nao.yaw_rad()
    _run(squad, 10.0)
    return float((nao.position_xy() - x0) @ np.array([math.cos(yaw0), math.sin(yaw0)])) / 10.0


def measure_turn_rate(primitive: Primitive) -> float:
    squad = Squad(1)
    nao = squad.robots[0]
    squad.set_command(0, Command(primitive))
    _run(squad, 3.0)
    turned = [0.0]
    prev = [nao.yaw_rad()]

    def track() -> None:
        y = nao.yaw_rad()
        turned[0] += wrap_rad(y - prev[0])
        prev[0] = y

    _run(squad, 7.0, track)
    return abs(turned[0]) / 7.0


def measure_ramps(seconds: float, rng: np.random.Generator) -> tuple[list[tuple[int, float, float]], bool]:
    """Random WALK / TURN_* / STAY commands from standing: (the command's `Action`, distance along the heading
    at the tick's start [m], turn [rad]) of each decision tick, and whether the robot fell (the ticks from 1 s
    before the fall are dropped)."""
    squad = Squad(1)
    nao = squad.robots[0]
    ticks: list[tuple[int, float, float]] = []
    per_tick = round(DECISION_TICK_S / CONTROL_DT_S)
    total = round(seconds / DECISION_TICK_S)
    while len(ticks) < total:
        primitive = RAMP_COMMANDS[int(rng.integers(len(RAMP_COMMANDS)))]
        for _ in range(int(rng.integers(RAMP_HOLD_TICKS[0], RAMP_HOLD_TICKS[1] + 1))):
            squad.set_command(0, Command(primitive))
            xy0, yaw0 = nao.position_xy(), nao.yaw_rad()
            for _ in range(per_tick):
                squad.tick()
            if squad.records[0].down:
                return ticks[:max(0, len(ticks) - round(1.0 / DECISION_TICK_S))], True
            went = float((nao.position_xy() - xy0) @ np.array([math.cos(yaw0), math.sin(yaw0)]))
            ticks.append((int(Action[primitive.name]), went, wrap_rad(nao.yaw_rad() - yaw0)))
    return ticks[:total], False


def _window_rms(error: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.convolve(error, np.ones(RAMP_WINDOW_TICKS), "valid") ** 2)))


def fit_ramps(ticks: list[tuple[int, float, float]], walk_speed_mps: float, turn_rate_radps: float
              ) -> tuple[float, float, float, dict[str, float]]:
    """(command delay [s], walk acceleration [m/s^2], turn acceleration [rad/s^2], rms errors over 1 s windows of
    the fit and of instant rates) that replay the measured ticks best."""
    actions = np.array([t[0] for t in ticks])
    went, turned = np.array([t[1] for t in ticks]), np.array([t[2] for t in ticks])

    def errors(walk_accel: float, turn_accel: float, delay: int) -> tuple[float, float]:
        w, t = replay(actions, walk_speed_mps, turn_rate_radps, walk_accel, turn_accel, delay, DECISION_TICK_S)
        return _window_rms(w - went), _window_rms(t - turned)

    instant = errors(1e9, 1e9, 0)
    fits = []
    for delay in RAMP_DELAYS_TICKS:
        walk_accel = float(min(WALK_ACCEL_GRID_MPS2, key=lambda a, d=delay: errors(a, 1.0, d)[0]))
        turn_accel = float(min(TURN_ACCEL_GRID_RADPS2, key=lambda a, d=delay: errors(1.0, a, d)[1]))
        e = errors(walk_accel, turn_accel, delay)
        fits.append((e[0] / max(instant[0], 1e-12) + e[1] / max(instant[1], 1e-12), delay, walk_accel, turn_accel, e))
    _, delay, walk_accel, turn_accel, fit = min(fits)
    return delay * DECISION_TICK_S, walk_accel, turn_accel, {
        "walk_m": fit[0], "turn_rad": fit[1], "instant_walk_m": instant[0], "instant_turn_rad": instant[1]}


# ----------------------------------------------------------------- kicks
def kick_once(squad: Squad, left: bool, gap_m: float, outward_m: float) -> KickRecord:
    """Place the ball `gap_m` ahead of the left/right toe and `outward_m` outward, kick, let it roll out.

    Direction and bearing are measured in the robot's frame at placement (it sways a little while the ball settles).
    """
    nao, ctrl = squad.robots[0], squad.controllers[0]
    yaw = nao.yaw_rad()
    squad.place_ball_before_foot(0, 0, left, gap_m, outward_m)
    _run(squad, 0.3)
    start = squad.ball_xy(0)
    ball_from_torso_m = float(np.linalg.norm(start - nao.position_xy()))
    ball_x, ball_y = squad.kick_at_ball(0, 0, yaw)
    t, busy_s, contact_s, v0, v_dir = 0.0, None, None, 0.0, 0.0
    while t < 10.0:
        squad.tick()
        t += CONTROL_DT_S
        speed = squad.ball_speed_mps(0)
        if contact_s is None and speed > BALL_MOVING_MPS:
            contact_s = t
        if contact_s is not None and t - contact_s < 0.3 and speed > v0:
            v = squad.data.qvel[squad.ball_dof[0]:squad.ball_dof[0] + 2]
            v0, v_dir = speed, math.atan2(v[1], v[0])
        if busy_s is None and t > 0.05 and not ctrl.busy:
            busy_s = t
        if busy_s is not None and speed < BALL_STILL_MPS and (contact_s is None or t - contact_s > 0.3):
            break
    travel = float(np.linalg.norm(squad.ball_xy(0) - start))
    return KickRecord(busy_s=busy_s or t, contact_s=contact_s or math.nan, launch_speed_mps=v0,
                      direction_error_rad=wrap_rad(v_dir - yaw), travel_m=travel,
                      ball_from_torso_m=ball_from_torso_m, ball_bearing_rad=math.atan2(ball_y, ball_x))


WALK_UP_DISTANCE_M = (0.25, 1.0)  # ball distance from the torso for the walk-up kicks
WALK_UP_ANGLE_RAD = math.radians(60.0)  # ball bearing and target direction at most this far off the facing
# None: the strongest kick (SHOOT); any 2 kicks time both. A pass is asked at least SOFTEST_WALK_KICK_M, as PASS is.
WALK_UP_STRENGTHS_M = (None, 1.0, 1.5, 2.0, 2.5, 3.0)
WALK_UP_TIMEOUT_S = 15.0


def walk_up_kick(squad: Squad, ball_xy: np.ndarray, target_rad: float, strength_m: float | None) -> WalkUpRecord:
    """One walk-up kick by robot 0 standing at the origin facing +x: the KICK re-sent every decision tick until
    the robot is lined up; then watch the kick and the roll-out."""
    nao, ctrl = squad.robots[0], squad.controllers[0]
    squad.stand_robot(0, 0.0, 0.0, 0.0)
    squad.place_ball(0, float(ball_xy[0]), float(ball_xy[1]))
    _run(squad, 0.3)
    ball0 = squad.ball_xy(0)
    line = np.array([math.cos(target_rad), math.sin(target_rad)])
    asked = strength_m if strength_m is not None else STRONGEST_KICK_M
    rec = WalkUpRecord(ball_distance_m=float(np.linalg.norm(ball0 - nao.position_xy())), pose_distance_m=math.nan,
                       asked_m=asked, outcome="timed out", shot=strength_m is None)
    start_xy, per_tick = nao.position_xy(), round(DECISION_TICK_S / CONTROL_DT_S)
    ctrl.kick_outcome = None
    t, committed, contact, v0, v_dir = 0.0, None, None, 0.0, 0.0
    for tick in range(round(WALK_UP_TIMEOUT_S / CONTROL_DT_S)):
        if committed is None and tick % per_tick == 0:
            if ctrl.kick_outcome is not None:
                break  # gave up
            pose = np.array([*nao.position_xy(), nao.yaw_rad()])
            ball = squad.ball_xy(0)
            squad.set_command(0, Command(Primitive.KICK, ball_xy_m=tuple(in_frame(pose, ball)),
                                         target_xy_m=tuple(in_frame(pose, ball + 3.0 * line)), strength_m=strength_m))
        squad.tick()
        t += CONTROL_DT_S
        if committed is None and ctrl.busy:
            committed = t
            rec.pose_distance_m = float(np.linalg.norm(nao.position_xy() - start_xy))
        speed = squad.ball_speed_mps(0)
        if committed is not None and contact is None and speed > BALL_MOVING_MPS:
            contact = t
        if contact is not None and t - contact < 0.3 and speed > v0:
            v = squad.data.qvel[squad.ball_dof[0]:squad.ball_dof[0] + 2]
            v0, v_dir = speed, math.atan2(v[1], v[0])
        if committed is not None and not ctrl.busy and math.isnan(rec.busy_s):
            rec.busy_s = t - committed
        if contact is not None and t - contact > 0.3 and speed < BALL_STILL_MPS:
            break
    if committed is not None:
        rec.walk_up_s = committed
    if ctrl.kick_outcome is not None:
        rec.outcome, rec.from_walk = ctrl.kick_outcome, ctrl.kicked_from_walk
    if contact is not None:
        rec.contact_s = contact - committed
        rec.launch_speed_mps, rec.direction_error_rad = v0, wrap_rad(v_dir - target_rad)
        rec.travel_m = float(np.linalg.norm(squad.ball_xy(0) - ball0))
    squad.set_command(0, Command(Primitive.STAY))
    return rec


def measure_kicks(n: int, rng: np.random.Generator, bar: tqdm) -> list[WalkUpRecord]:
    squad = Squad(1, balls=1)
    out = []
    for k in range(n):
        dist, bearing = rng.uniform(*WALK_UP_DISTANCE_M), rng.uniform(-WALK_UP_ANGLE_RAD, WALK_UP_ANGLE_RAD)
        target_rad = float(rng.uniform(-WALK_UP_ANGLE_RAD, WALK_UP_ANGLE_RAD))
        ball = dist * np.array([math.cos(bearing), math.sin(bearing)])
        strength = WALK_UP_STRENGTHS_M[k % len(WALK_UP_STRENGTHS_M)]
        strength = None if strength is None else max(strength, SOFTEST_WALK_KICK_M)
        out.append(walk_up_kick(squad, ball, target_rad, strength))
        bar.update()
    return out


def measure_reach(bar: tqdm) -> list[KickRecord]:
    """Kicks with the ball ever further ahead, then ever further outward; those that moved the ball."""
    hits = []
    for gap, outward in [(g, 0.0) for g in REACH_GAPS_M] + [(KICK_BALL_GAP_M, o) for o in CONE_OFFSETS_M[1:]]:
        squad = Squad(1, balls=1)
        record = kick_once(squad, left=True, gap_m=gap, outward_m=outward)
        bar.update()
        if record.travel_m > KICKED_TRAVEL_M:
            hits.append(record)
    return hits


# ----------------------------------------------------------------- ball on robots
def measure_restitution(bar: tqdm) -> list[float]:
    """Roll the ball at 1 m/s into a standing robot's feet; speed out over speed in, along the approach."""
    out = []
    for lateral in (0.0, 0.03, -0.03):
        squad = Squad(1, balls=1)
        _run(squad, 0.3)
        squad.place_ball(0, 0.45, lateral)
        dof = squad.ball_dof[0]
        squad.data.qvel[dof:dof + 3] = [-1.0, 0.0, 0.0]
        vx = []
        for _ in range(round(1.5 / CONTROL_DT_S)):
            squad.tick()
            vx.append(float(squad.data.qvel[dof]))
        vx = np.array(vx)
        back = np.flatnonzero(vx > 0.0)
        if back.size and back[0] >= 10:
            v_in = -vx[back[0] - 10]  # 0.1 s before it comes back: still rolling in, not yet squashed
            out.append(float(vx[back[0]:].max()) / v_in)
        bar.update()
    return out


WALK_PUSH_OFFSETS_M = (-0.06, -0.04, -0.02, 0.0, 0.02, 0.04, 0.06)  # ball across the walking robot's path


def measure_walk_pushes(bar: tqdm) -> list[float]:
    """A robot walking (WALK, at speed after 2 s) into a ball at rest 0.35 m ahead, at each offset across its path;
    the ball's top speed in the 0.5 s after it starts to move [m/s] (a dribble's push: the swing foot meets it)."""
    out = []
    for lateral in WALK_PUSH_OFFSETS_M:
        squad = Squad(1, balls=1)
        squad.set_command(0, Command(Primitive.WALK))
        _run(squad, 2.0)
        nao = squad.robots[0]
        yaw = nao.yaw_rad()
        ahead, left = np.array([math.cos(yaw), math.sin(yaw)]), np.array([-math.sin(yaw), math.cos(yaw)])
        squad.place_ball(0, *(nao.position_xy() + 0.35 * ahead + lateral * left))
        dof = squad.ball_dof[0]
        speeds = []
        for _ in range(round(3.0 / CONTROL_DT_S)):
            squad.tick()
            speeds.append(float(np.hypot(*squad.data.qvel[dof:dof + 2])))
        moving = np.flatnonzero(np.array(speeds) > 0.05)
        if moving.size:
            out.append(max(speeds[moving[0]:moving[0] + round(0.5 / CONTROL_DT_S)]))
        bar.update()
    return out


# ----------------------------------------------------------------- walking round a robot
WALK_ROUND_OFFSETS_M = (0.0, 0.06, 0.12)  # the standing robot's offset across the walking one's path
WALK_ROUND_S = 6.0
WALK_ROUND_CORRIDOR_M = 0.4  # a robot this far across the walking one's path or nearer is in its way


def walk_round_once(offset_m: float) -> tuple[float, float]:
    """A robot walking (WALK) from 0.6 m behind a standing one, offset_m across its path: (the least distance
    ahead to the standing one's centre while in its way [m], its mean side speed while within 0.1 m of that)."""
    squad = Squad(2)
    squad.stand_robot(0, -0.5, 0.0, 0.0)
    squad.stand_robot(1, 0.1, offset_m, math.pi)
    squad.set_command(0, Command(Primitive.WALK))
    ahead, across, sideways = [], [], []
    per_tick = round(DECISION_TICK_S / CONTROL_DT_S)
    for _ in range(round(WALK_ROUND_S / DECISION_TICK_S)):
        start = squad.robots[0].position_xy()
        for _ in range(per_tick):
            squad.tick()
        nao = squad.robots[0]
        yaw = nao.yaw_rad()
        h, left = np.array([math.cos(yaw), math.sin(yaw)]), np.array([-math.sin(yaw), math.cos(yaw)])
        rel = squad.robots[1].position_xy() - nao.position_xy()
        ahead.append(float(rel @ h))
        across.append(float(rel @ left))
        sideways.append(abs(float((nao.position_xy() - start) @ left)) / DECISION_TICK_S)
    ahead, across, sideways = np.array(ahead), np.array(across), np.array(sideways)
    in_way = (ahead > 0.0) & (np.abs(across) < WALK_ROUND_CORRIDOR_M)
    if not in_way.any():
        raise RuntimeError(f"the walking robot never had the standing one ahead (offset {offset_m} m)")
    gap = float(ahead[in_way].min())
    return gap, float(sideways[in_way & (ahead < gap + 0.1)].mean())


def measure_walk_round(bar: tqdm) -> list[tuple[float, float]]:
    out = []
    for offset in WALK_ROUND_OFFSETS_M:
        out.append(walk_round_once(offset))
        bar.update()
    return out


# ----------------------------------------------------------------- falls in play
def _tick_start(world, pairs: RobotPairs, xy_before: np.ndarray) -> tuple:
    """What a decision tick begins with: who stands, each robot's nearest contact (distance, closing speed over
    the tick before, from xy_before) and every robot's falls so far."""
    xy = world.robot_xy_m.copy()
    v = (xy - xy_before) / world.tick_s
    v[np.hypot(v[..., 0], v[..., 1]) * world.tick_s > PLACED_STEP_M] = 0.0
    near, closes = nearest_contact(xy, v, pairs)
    return xy, ~world.robot_fallen[0], near[0], closes[0], np.array([r.falls for r in world.squad.records])


def play_one(seconds: float, seed: int, k: int, blue: str, red: str) -> PlayTicks:
    """Match k of the seed, `blue` v `red` for `seconds` in physics: every standing robot's decision ticks."""
    world = PhysicsWorld(team_size=4, seed=seed)
    pairs = RobotPairs.of_team_size(world.team_size)
    contact, closing, fell = [], [], []
    start = None
    for _, tick in scripted_match(world, blue, red, seconds, seed, k):
        if tick is None:  # the kick-off: robots at rest
            start = _tick_start(world, pairs, world.robot_xy_m.copy())
            continue
        xy, standing, near, closes, falls = start
        contact.append((near < CONTACT_RANGE_M)[standing])
        closing.append(closes[standing])
        fell.append((np.array([r.falls for r in world.squad.records]) > falls)[standing])
        start = _tick_start(world, pairs, xy)
    return PlayTicks(np.concatenate(contact), np.concatenate(closing), np.concatenate(fell), seconds)


def measure_play_falls(seconds: float, seed: int, bar: tqdm) -> PlayTicks:
    """`seconds` of scripted 4 v 4 physics matches (PLAY_PAIRINGS in turn, PLAY_MATCH_S each)."""
    parts, k = [], 0
    while seconds - k * PLAY_MATCH_S > 1e-9:
        blue, red = PLAY_PAIRINGS[k % len(PLAY_PAIRINGS)]
        parts.append(play_one(min(PLAY_MATCH_S, seconds - k * PLAY_MATCH_S), seed, k, blue, red))
        k += 1
        bar.update()
    return PlayTicks(*(np.concatenate([getattr(p, f) for p in parts]) for f in ("contact", "closing_mps", "fell")),
                     sum(p.seconds for p in parts))


def fit_contact_falls(closing_mps: np.ndarray, fell: np.ndarray, alone: float) -> tuple[float, float]:
    """(a, b) >= 0 of most likelihood for falls in contact with chance alone + a + b x closing speed, over a grid
    refined three times about the best point (the speeds binned to 0.01 m/s)."""
    if not fell.any():
        return 0.0, 0.0
    speeds, index = np.unique(np.round(closing_mps, 2), return_inverse=True)
    ticks, falls = np.bincount(index, minlength=speeds.size), np.bincount(index, fell, minlength=speeds.size)
    rate = fell.mean()
    a_range, b_range = (0.0, 4.0 * rate), (0.0, 4.0 * rate / max(float(closing_mps.mean()), 1e-3))
    for _ in range(4):
        a = np.linspace(*a_range, 41)[:, None, None]
        b = np.linspace(*b_range, 41)[None, :, None]
        p = np.clip(alone + a + b * speeds, 1e-12, 1.0 - 1e-12)
        loglik = (falls * np.log(p) + (ticks - falls) * np.log1p(-p)).sum(axis=2)
        i, j = np.unravel_index(np.argmax(loglik), loglik.shape)
        best_a, best_b = float(a[i, 0, 0]), float(b[0, j, 0])
        da, db = (a_range[1] - a_range[0]) / 10, (b_range[1] - b_range[0]) / 10
        a_range, b_range = (max(0.0, best_a - da), best_a + da), (max(0.0, best_b - db), best_b + db)
    return best_a, best_b


# ----------------------------------------------------------------- getting up
FALL_PUSH_NS = (9.0, 12.0)  # impulse range that topples a standing NAO (WBC notes: 9 N s did, forward and back)
FALL_WITHIN_S = 3.0  # a push that has not toppled the robot by then did not (left out)
GETUP_WITHIN_S = 60.0  # GETUP_TRIES tries take well under this


def fall_and_get_up(rng: np.random.Generator, forward: bool, beside_robot: bool) -> FallRecord | None:
    """Push a standing robot over and wait until it stands again; None if the push did not topple it."""
    squad = Squad(2 if beside_robot else 1)
    squad.stand_robot(0, 0.0, 0.0, 0.0)
    direction = (0.0 if forward else math.pi) + rng.uniform(-0.4, 0.4)
    along, across = rng.uniform(0.45, 0.75), rng.uniform(-0.2, 0.2)
    if beside_robot:
        c, s = math.cos(direction), math.sin(direction)
        squad.stand_robot(1, along * c - across * s, along * s + across * c, rng.uniform(-math.pi, math.pi))
    impulse = rng.uniform(*FALL_PUSH_NS)
    _run(squad, 0.3)
    squad.push(0, (impulse * math.cos(direction), impulse * math.sin(direction)))
    rec, fell_s = squad.records[0], None
    while squad.time_s < GETUP_WITHIN_S:
        squad.tick()
        if fell_s is None and rec.down:
            fell_s = squad.time_s
        elif fell_s is None and squad.time_s > FALL_WITHIN_S:
            return None
        elif fell_s is not None and not rec.down:
            tries = GETUP_TRIES if rec.placements else rec.failed_getups + 1
            return FallRecord(forward, beside_robot, squad.time_s - fell_s, tries, bool(rec.placements))
    raise RuntimeError(f"a fallen robot neither got up nor was stood up within {GETUP_WITHIN_S} s")


def measure_falls(n: int, rng: np.random.Generator, bar: tqdm) -> list[FallRecord]:
    out = []
    for k in range(n):
        record = fall_and_get_up(rng, forward=k % 2 == 0, beside_robot=k % 4 >= 2)
        if record is not None:
            out.append(record)
        bar.update()
    return out


# ----------------------------------------------------------------- the file
def measure(kicks: int, seed: int, falls: int = 16, progress: bool = True, ramp_s: float = 120.0,
            match_s: float = 1920.0) -> Measurements:
    rng = np.random.default_rng(seed)
    matches = math.ceil(match_s / PLAY_MATCH_S - 1e-9)
    steps = (4 + kicks + len(REACH_GAPS_M) + len(CONE_OFFSETS_M) - 1 + 3 + len(WALK_PUSH_OFFSETS_M)
             + len(WALK_ROUND_OFFSETS_M) + matches + falls)
    m = Measurements()
    with tqdm(total=steps, desc="calibrating", unit="trial", disable=not progress, file=sys.stderr) as bar:
        m.walk_speed_mps = measure_walk_speed()
        bar.update()
        for p in (Primitive.TURN_LEFT, Primitive.TURN_RIGHT):
            m.turn_rates_radps.append(measure_turn_rate(p))
            bar.update()
        m.ramp_ticks, m.ramp_fell = measure_ramps(ramp_s, np.random.default_rng([seed, 2]))  # its own stream too
        bar.update()
        m.kicks = measure_kicks(kicks, rng, bar)
        m.reach_hits = measure_reach(bar)
        m.restitutions = measure_restitution(bar)
        m.walk_pushes_mps = measure_walk_pushes(bar)
        m.walk_round = measure_walk_round(bar)
        m.play = measure_play_falls(match_s, seed, bar)
        m.falls = measure_falls(falls, np.random.default_rng([seed, 1]), bar)  # its own stream: kicks stay as they were
    return m


def walk_up_table(kicks: list[WalkUpRecord]) -> str:
    """Median walk-up time per band of the ball's distance, as the calibration's note gives it."""
    rows = []
    for low, high in ((0.25, 0.5), (0.5, 0.75), (0.75, 1.0)):
        t = [k.walk_up_s for k in kicks if low <= k.ball_distance_m < high and math.isfinite(k.walk_up_s)]
        rows.append(f"{low}-{high} m: {np.median(t):.2f} s (n={len(t)})" if t else f"{low}-{high} m: none")
    return ", ".join(rows)


def getup_table(falls: list[FallRecord]) -> str:
    """Per kind of fall: how many, got up at the first try, median time out of play."""
    rows = []
    for forward in (True, False):
        for beside in (False, True):
            group = [f for f in falls if f.forward == forward and f.beside_robot == beside]
            if not group:
                continue
            first = sum(f.tries == 1 and not f.placed for f in group)
            rows.append(f"{'front' if forward else 'back'}{' beside a robot' if beside else ''}: {first} of "
                        f"{len(group)} at the first try, median {np.median([f.out_s for f in group]):.2f} s")
    return "; ".join(rows)


def _upper_bound(falls: int, ticks: int) -> str:
    return f"; none seen, 95% upper bound {3.0 / max(ticks, 1):.2g}" if falls == 0 else ""


CLOSING_BANDS_MPS = (0.0, 0.15, math.inf)  # the note's bands of closing speed


def _closing_table(play: PlayTicks) -> str:
    """Falls / ticks in contact per band of closing speed, as the note gives them."""
    out = []
    for lo, hi in zip(CLOSING_BANDS_MPS[:-1], CLOSING_BANDS_MPS[1:], strict=True):
        band = play.contact & (play.closing_mps >= lo) & (play.closing_mps < hi)
        out.append(f"closing {lo:g}-{hi:g} m/s: {int(play.fell[band].sum())} in {int(band.sum())}")
    return "; ".join(out)


def calibration_from(m: Measurements) -> tuple[Calibration, dict[str, str]]:
    """The tactical parameters, and a note per field saying how it was obtained."""
    good = [k for k in m.kicks if k.outcome == "kicked" and k.travel_m > KICKED_TRAVEL_M]
    if not good:
        raise RuntimeError("no walk-up kick moved the ball: the body's kick is broken, nothing to calibrate from")
    v0 = np.array([k.launch_speed_mps for k in good])
    travel = np.array([k.travel_m for k in good])
    ratio = travel / np.array([k.asked_m for k in good])
    decel = float(np.mean(v0**2 / (2.0 * travel)))
    speed = float(np.median([k.pose_distance_m / k.walk_up_s for k in good]))
    reach_m = max(0.0, max(k.ball_from_torso_m for k in m.reach_hits) - ROBOT_RADIUS_M - BALL_RADIUS_M)
    cone = max(abs(k.ball_bearing_rad) for k in m.reach_hits)
    play = m.play
    alone_ticks, alone_falls = int((~play.contact).sum()), int(play.fell[~play.contact].sum())
    contact_ticks, contact_falls = int(play.contact.sum()), int(play.fell[play.contact].sum())
    fall_alone = alone_falls / max(alone_ticks, 1)
    fall_contact, fall_closing = fit_contact_falls(play.closing_mps[play.contact], play.fell[play.contact],
                                                   fall_alone)
    restitution = float(np.mean(m.restitutions)) if m.restitutions else Calibration().ball_restitution
    if not m.falls:
        raise RuntimeError("no push toppled the robot: nothing to measure get-ups from")
    tries = sum(f.tries for f in m.falls)
    failed = sum(f.tries - (not f.placed) for f in m.falls)
    one_try = [f.out_s for f in m.falls if f.tries == 1]
    shots, passes = [k for k in good if k.shot], [k for k in good if not k.shot]
    for kind, kicks in (("SHOOT (the strongest kick)", shots), ("PASS (a pass's strength)", passes)):
        if not kicks:
            raise RuntimeError(f"no walk-up kick for {kind} moved the ball: nothing to time it from (kick more)")
    if len(m.ramp_ticks) < 2 * RAMP_WINDOW_TICKS:
        raise RuntimeError(f"only {len(m.ramp_ticks)} ticks of random commands before the robot fell: nothing to "
                           "fit the walk's ramps to (run longer, or see why the walk falls)")
    turn_rate = float(np.mean(m.turn_rates_radps))
    walk_delay, walk_accel, turn_accel, ramp_errors = fit_ramps(m.ramp_ticks, m.walk_speed_mps, turn_rate)
    approach = ApproachSettings()
    cal = replace(
        Calibration(),
        walk_speed_mps=m.walk_speed_mps,
        turn_rate_radps=turn_rate,
        walk_delay_s=walk_delay,
        walk_accel_mps2=walk_accel,
        turn_accel_radps2=turn_accel,
        approach_speed_mps=speed,
        approach_turn_radps=approach.max_turn_radps,
        walk_up_reach_m=approach.reach_m,
        kick_duration_s=float(np.nanmean([k.busy_s for k in shots])),
        kick_contact_s=float(np.nanmean([k.contact_s for k in shots])),
        pass_duration_s=float(np.nanmean([k.busy_s for k in passes])),
        pass_contact_s=float(np.nanmean([k.contact_s for k in passes])),
        kick_reach_m=reach_m,
        kick_cone_rad=max(cone, 0.05),
        strongest_kick_m=STRONGEST_KICK_M,
        softest_pass_m=SOFTEST_WALK_KICK_M,
        kick_roll_ratio=float(ratio.mean()),
        kick_roll_ratio_std=float(ratio.std(ddof=1)) if len(ratio) > 1 else 0.0,
        kick_direction_std_rad=float(np.sqrt(np.mean([k.direction_error_rad**2 for k in good]))),
        ball_rolling_decel_mps2=decel,
        ball_restitution=min(max(restitution, 0.0), 1.0),
        walk_push_ratio=(float(np.mean(m.walk_pushes_mps)) / m.walk_speed_mps if m.walk_pushes_mps
                         else Calibration().walk_push_ratio),
        robot_radius_m=ROBOT_RADIUS_M,
        avoid_gap_m=float(np.mean([g for g, _ in m.walk_round])) if m.walk_round else Calibration().avoid_gap_m,
        avoid_side_mps=float(np.mean([v for _, v in m.walk_round])) if m.walk_round else Calibration().avoid_side_mps,
        fall_chance_per_tick=fall_alone,
        fall_chance_per_contact_tick=fall_contact,
        fall_chance_per_closing_mps=fall_closing,
        getup_try_s=sum(f.out_s for f in m.falls) / tries,
        getup_try_std_s=float(np.std(one_try, ddof=1)) if len(one_try) > 1 else 0.0,
        getup_failure_chance=failed / tries,
        getup_tries=GETUP_TRIES,
    )
    given_up = sum(k.outcome != "kicked" for k in m.kicks)
    notes = {
        "walk_speed_mps": "measured: WALK 14 s, speed along the heading from 4 s on",
        "turn_rate_radps": "measured: mean |yaw rate| of TURN_LEFT {:.3f} and TURN_RIGHT {:.3f} rad/s, 3-10 s".format(
            *m.turn_rates_radps),
        "walk_delay_s": (f"fitted: with walk_accel_mps2 and turn_accel_radps2, of delays {RAMP_DELAYS_TICKS} "
                         "decision ticks"),
        "walk_accel_mps2": (f"fitted: the `envs.locomotion` model that replays {len(m.ramp_ticks)} decision ticks of "
                            f"random WALK / TURN_* / STAY (held {RAMP_HOLD_TICKS[0]}-{RAMP_HOLD_TICKS[1]} ticks each, "
                            "from standing" + ("; the robot fell, and the ticks from 1 s before are left out"
                                               if m.ramp_fell else "") +
                            f") best: rms error of the distance over 1 s windows {ramp_errors['walk_m']:.3f} m "
                            f"(walking and turning at once at full rate: {ramp_errors['instant_walk_m']:.3f} m)"),
        "turn_accel_radps2": (f"fitted: as walk_accel_mps2, rms error of the turn over 1 s windows "
                              f"{ramp_errors['turn_rad']:.3f} rad (at once: "
                              f"{ramp_errors['instant_turn_rad']:.3f} rad)"),
        "approach_speed_mps": (f"measured: median (distance walked to the kick pose) / (walk-up time) over {len(good)} "
                               f"walk-up kicks; walk-up time by ball distance: {walk_up_table(m.kicks)}; "
                               f"{given_up} of {len(m.kicks)} not kicked"),
        "approach_turn_radps": "nao_wbc.approach.ApproachSettings.max_turn_radps: the walk-up's turn limit",
        "walk_up_reach_m": "nao_wbc.approach.ApproachSettings.reach_m: a farther ball is not walked up to",
        "kick_duration_s": (f"measured: mean time from lined up (busy) to the kick's end, {len(shots)} walk-up kicks "
                            "at the strongest (SHOOT's; the body stops and kicks standing)"),
        "kick_contact_s": "measured: mean time from lined up to the ball's first motion, the same kicks",
        "pass_duration_s": (f"measured: as kick_duration_s, {len(passes)} walk-up kicks at a pass's strength, "
                            f"{sum(k.from_walk for k in passes)} of them kicked from the walk (no stop)"),
        "pass_contact_s": "measured: as kick_contact_s, the same kicks",
        "kick_reach_m": f"measured: farthest of the ball positions {REACH_GAPS_M} m ahead of the toe still kicked",
        "kick_cone_rad": f"measured: widest bearing of the ball positions {CONE_OFFSETS_M} m outward still kicked",
        "strongest_kick_m": "nao_wbc.kick.WALK_UP_ROLL_OUT: the strongest walk-up kick's roll-out, what SHOOT asks for",
        "softest_pass_m": ("nao_wbc.kick.IN_WALK_ROLL_OUT: the softest kick from the walk's roll-out, the least PASS "
                           "asks for"),
        "kick_roll_ratio": (f"measured: mean roll-out / asked strength over {len(good)} walk-up kicks at "
                            f"{WALK_UP_STRENGTHS_M} m, at least {SOFTEST_WALK_KICK_M} m (None: the strongest)"),
        "kick_roll_ratio_std": "measured: sample std of roll-out / asked strength",
        "kick_direction_std_rad": "measured: rms angle between the launch direction and the line to the target",
        "ball_rolling_decel_mps2": f"measured: mean v0^2/(2 d) over the kicks (mean roll-out {travel.mean():.2f} m)",
        "walk_push_ratio": (f"measured: a robot walking into a ball at rest, {len(m.walk_pushes_mps)} trials with the "
                            f"ball {WALK_PUSH_OFFSETS_M} m across its path: the ball's top speed (mean "
                            f"{np.mean(m.walk_pushes_mps):.2f} m/s, {min(m.walk_pushes_mps):.2f}-"
                            f"{max(m.walk_pushes_mps):.2f}) over the walk speed: the swinging foot meets it, "
                            "faster than the body") if m.walk_pushes_mps else "default",
        "ball_restitution": (f"measured: ball rolled at 1 m/s into a standing robot's feet, {len(m.restitutions)} "
                             f"trials, speed out / in = {np.mean(m.restitutions):.2f} (clipped to [0, 1]): the ball "
                             "runs up the toe and rolls back, it does not bounce") if m.restitutions else "default",
        "robot_radius_m": "geometry: half the NAO V5's 0.275 m width (Aldebaran datasheet)",
        "avoid_gap_m": (f"measured: a robot walking (WALK) into a standing one {WALK_ROUND_S:g} s, the standing one "
                        f"({', '.join(f'{o:g}' for o in WALK_ROUND_OFFSETS_M)}) m across its path: the mean of the "
                        "least distance ahead to its centre while in the way ("
                        + ", ".join(f"{g:.3f}" for g, _ in m.walk_round) + " m)") if m.walk_round else "default",
        "avoid_side_mps": ("measured: the same walks, the mean side speed while within 0.1 m of that least distance ("
                           + ", ".join(f"{v:.3f}" for _, v in m.walk_round) + " m/s)") if m.walk_round else "default",
        "fall_chance_per_tick": (
            f"measured: {alone_falls} falls in {alone_ticks} standing robot decision ticks out of contact (no robot "
            f"within {CONTACT_RANGE_M} m) of {play.seconds:g} s of scripted 4 v 4 physics matches "
            f"({' and '.join(' v '.join(p) for p in PLAY_PAIRINGS)} in turn); "
            f"{int(play.fell.sum())} falls in {play.fell.size} ticks in all, "
            f"{60.0 * play.fell.sum() / max(play.fell.size * DECISION_TICK_S, 1e-9):.3f} per robot-minute"
            + _upper_bound(alone_falls, alone_ticks)),
        "fall_chance_per_contact_tick": (
            f"fitted: falls in contact, {contact_falls} in {contact_ticks} ticks ({_closing_table(play)}), "
            "chance = fall_chance_per_tick + this + fall_chance_per_closing_mps x closing speed, most likely"
            + _upper_bound(contact_falls, contact_ticks)),
        "fall_chance_per_closing_mps": "fitted: as fall_chance_per_contact_tick, per m/s of closing speed",
        "getup_try_s": (f"measured: time out of play over get-up tries, {len(m.falls)} falls ({tries} tries); "
                        f"{getup_table(m.falls)}"),
        "getup_try_std_s": f"measured: sample std of the time out of play of the {len(one_try)} falls got up from "
                           "at the first try",
        "getup_failure_chance": (f"measured: {failed} of {tries} get-up tries failed; "
                                 f"{sum(f.placed for f in m.falls)} of {len(m.falls)} falls ended in the referee's "
                                 "placement"),
        "getup_tries": "nao_wbc.squad.GETUP_TRIES: failed tries after which the referee stands a robot up",
        "ball_radius_m": "nao_wbc.mujoco_model.BALL_RADIUS_M",
    }
    return validate_calibration(cal), notes


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m envs.calibrate", description=__doc__.splitlines()[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--kicks", type=int, default=24, help="walk-up kicks for the launch distribution (2..200)")
    parser.add_argument("--falls", type=int, default=16, help="pushed falls for the get-up figures (2..200)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the ball placement and push jitter")
    parser.add_argument("--ramp-s", type=float, default=120.0,
                        help="seconds of random commands the walk's ramps are fitted to (2..600)")
    parser.add_argument("--match-s", type=float, default=1920.0,
                        help="seconds of scripted 4 v 4 physics matches the fall chances are measured in (2..7200)")
    parser.add_argument("--out", type=Path, default=DEFAULT_CALIBRATION_PATH, help="calibration file to write")
    parser.add_argument("--json", action="store_true", help="print the written document as JSON on the last line")
    args = parser.parse_args(argv)
    if not 2 <= args.kicks <= 200:
        parser.error(f"--kicks must be in 2..200, got {args.kicks}")
    if not 2 <= args.falls <= 200:
        parser.error(f"--falls must be in 2..200, got {args.falls}")
    if not 2.0 <= args.ramp_s <= 600.0:
        parser.error(f"--ramp-s must be in 2..600, got {args.ramp_s}")
    if not 2.0 <= args.match_s <= 7200.0:
        parser.error(f"--match-s must be in 2..7200, got {args.match_s}")
    if not args.out.parent.is_dir():
        parser.error(f"--out: folder {args.out.parent} does not exist")
    m = measure(args.kicks, args.seed, args.falls, ramp_s=args.ramp_s, match_s=args.match_s)
    cal, notes = calibration_from(m)
    source = (f"measured by `python -m envs.calibrate --kicks {args.kicks} --falls {args.falls} --seed {args.seed} "
              f"--ramp-s {args.ramp_s:g} --match-s {args.match_s:g}` "
              f"on {date.today()}: "
              "nao_wbc's primitives in MuJoCo (see each note)")
    write_calibration(args.out, cal, source, notes)
    for name, value in vars(cal).items():
        print(f"  {name:30s} {value:.4g}")
    print(f"wrote {args.out}")
    if args.json:
        print(json.dumps({"source": source, "parameters": vars(cal), "notes": notes}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
