"""Run one primitive (or random switching) on N robots on a floor and print what the body achieved.

    python -m nao_wbc.trial --primitive walk --seconds 20 --robots 1 --seed 0 [--json]
    python -m nao_wbc.trial --primitive walk --vx 0 --vy 0.12 --wz 0     (omnidirectional WALK)
    python -m nao_wbc.trial --primitive kick_at --seconds 600 [--strength-m 3]
    python -m nao_wbc.trial --primitive kick --seconds 60 --strength-m 1.5   (a standing kick of a given roll-out)

`kick` trials put a ball in front of a foot (alternating feet), kick where the robot stands, let the ball
roll out, measure, and put it back: a ball boy, so a 60 s trial is many kicks. `kick_at` trials are the
walk-up kick: the ball boy puts the ball at a random spot within KICK_AT_RANGE_M and +-60 degrees of the
robot's facing, picks a target direction within +-90 degrees, and the robot walks up and kicks; it sees the
ball again every SIGHTING_PERIOD_S while it walks, as it would with its camera. `random` switches primitive
at random every 0.5-3 s (seeded), walk-up kicks at a ball placed before it included (half the strongest kick,
half passes of RANDOM_PASS_M). --push-n N pushes every
robot's torso with a horizontal impulse of N newton-seconds (over 50 ms, `Squad.push`) in a random direction
every 2-4 s, during any primitive, and counts the pushes it survived: no fall within 2 s (a push trial:
`python -m nao_wbc.trial --primitive walk --push-n 2 --robots 4 --seconds 120`; bench/push.py sweeps N).
With --json the summary is one JSON object on the last line.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from tqdm import tqdm

from .controller import CONTROL_DT_S, kick_target_ahead
from .kick import KickSettings
from .planar import in_frame, wrap_rad
from .primitives import Command, Primitive
from .squad import Squad, getup_figures

PRIMITIVES = [*Primitive.choices(), "kick_at", "random"]
BALL_SETTLE_S = 0.3  # before each kick, the ball lies still this long
BALL_ROLL_S = 6.0  # a kicked ball is measured when it stops, or after this long
KICK_AT_RANGE_M = (0.18, 0.6)  # ball distance from the torso for kick_at (nearer would overlap the feet)
KICK_AT_BALL_ANGLE_RAD = math.radians(60.0)
KICK_AT_TARGET_ANGLE_RAD = math.radians(90.0)
KICK_AT_TARGET_M = 3.0  # the target lies this far beyond the ball
KICK_AT_GIVE_UP_S = 12.0  # no contact by then: the trial counts a failure and places the ball anew
SIGHTING_PERIOD_S = 0.1
SUCCESS_ANGLE_RAD = math.radians(10.0)  # a kick succeeds if the ball goes within this of the target
CONTACT_MOVE_M = 0.005  # the ball has been touched once it moved this far
RANDOM_PASS_M = (1.0, 3.5)  # `random`: half the kicks are passes of a random strength in this range [m]
PUSH_PERIOD_S = (2.0, 4.0)  # --push-n: each robot is pushed at random intervals this long, in a random direction
PUSH_WATCH_S = 2.0  # a fall within this of a push is the push's (a robot pushed over is down within ~1 s)


@dataclass
class BallBoy:
    """Where the ball boy is with one robot's ball: what he is doing, for how long, where the ball started."""

    phase: str = "place"
    timer_s: float = 0.0
    start_xy: np.ndarray = field(default_factory=lambda: np.zeros(2))


@dataclass
class KickTrack(BallBoy):
    """The ball boy's state for one robot in a kick trial, and what it measured."""

    facing_rad: float = 0.0
    left: bool = True
    travels_m: list[float] = field(default_factory=list)
    errors_rad: list[float] = field(default_factory=list)
    durations_s: list[float] = field(default_factory=list)


def _kick_tick(squad: Squad, i: int, track: KickTrack, strength_m: float | None) -> None:
    nao, ctrl = squad.robots[i], squad.controllers[i]
    track.timer_s += CONTROL_DT_S
    if track.phase == "place":
        squad.place_ball_before_foot(i, i, track.left)
        track.phase, track.timer_s = "settle", 0.0
    elif track.phase == "settle" and track.timer_s >= BALL_SETTLE_S and not ctrl.busy:
        track.facing_rad = nao.yaw_rad()
        squad.kick_at_ball(i, i, track.facing_rad, strength_m)
        track.start_xy = squad.ball_xy(i)
        track.phase, track.timer_s = "kicking", 0.0
    elif track.phase == "kicking" and not ctrl.busy and track.timer_s > 0.05:
        track.durations_s.append(track.timer_s)
        track.phase, track.timer_s = "rolling", 0.0
    elif track.phase == "rolling" and (squad.ball_speed_mps(i) < 0.01 or track.timer_s > BALL_ROLL_S):
        d = squad.ball_xy(i) - track.start_xy
        track.travels_m.append(float(np.linalg.norm(d)))
        track.errors_rad.append(abs(wrap_rad(math.atan2(d[1], d[0]) - track.facing_rad)))
        track.left = not track.left
        track.phase, track.timer_s = "place", 0.0


@dataclass
class KickAtTrack(BallBoy):
    """The ball boy's state for one robot in a kick_at trial, and what it measured."""

    target_rad: float = 0.0
    ball_offset: tuple[float, float] = (0.0, 0.0)  # the ball in the robot's frame when commanded
    contact_s: float | None = None
    roll_s: float = 0.0
    kicks: list[dict] = field(default_factory=list)


def _robot_frame(squad: Squad, i: int, xy: np.ndarray) -> tuple[float, float]:
    nao = squad.robots[i]
    return tuple(float(v) for v in in_frame(np.array([*nao.position_xy(), nao.yaw_rad()]), xy))


def _place_kick_at_ball(squad: Squad, i: int, track: KickAtTrack, rng: np.random.Generator) -> None:
    """Ball i at a random spot in reach of robot i, and a random target direction for it (kick_at's ranges)."""
    nao = squad.robots[i]
    yaw = nao.yaw_rad()
    dist = float(rng.uniform(*KICK_AT_RANGE_M))
    angle = yaw + float(rng.uniform(-KICK_AT_BALL_ANGLE_RAD, KICK_AT_BALL_ANGLE_RAD))
    squad.place_ball(i, *(nao.position_xy() + dist * np.array([math.cos(angle), math.sin(angle)])))
    track.target_rad = yaw + float(rng.uniform(-KICK_AT_TARGET_ANGLE_RAD, KICK_AT_TARGET_ANGLE_RAD))


def _kick_at_command(squad: Squad, i: int, track: KickAtTrack, strength_m: float | None) -> Command:
    ball = squad.ball_xy(i)
    target = ball + KICK_AT_TARGET_M * np.array([math.cos(track.target_rad), math.sin(track.target_rad)])
    return Command(Primitive.KICK, ball_xy_m=_robot_frame(squad, i, ball), target_xy_m=_robot_frame(squad, i, target),
                   strength_m=strength_m)


def _kick_at_tick(squad: Squad, i: int, track: KickAtTrack, rng: np.random.Generator,
                  strength_m: float | None) -> None:
    ctrl = squad.controllers[i]
    track.timer_s += CONTROL_DT_S
    if track.phase == "place" and not ctrl.busy and ctrl.mode == "stand":
        _place_kick_at_ball(squad, i, track, rng)
        track.start_xy = squad.ball_xy(i)
        track.ball_offset = _robot_frame(squad, i, track.start_xy)
        ctrl.kick_outcome = None
        squad.set_command(i, _kick_at_command(squad, i, track, strength_m))
        track.phase, track.timer_s, track.contact_s = "approach", 0.0, None
    elif track.phase == "approach":
        moved = float(np.linalg.norm(squad.ball_xy(i) - track.start_xy))
        if track.contact_s is None and moved > CONTACT_MOVE_M:
            track.contact_s = track.timer_s
        if ctrl.kick_outcome is not None and not ctrl.busy or track.timer_s > KICK_AT_GIVE_UP_S:
            track.phase, track.roll_s = "rolling", 0.0
        elif not ctrl.busy and round(track.timer_s / CONTROL_DT_S) % round(SIGHTING_PERIOD_S / CONTROL_DT_S) == 0:
            command = _kick_at_command(squad, i, track, strength_m)
            if ctrl.walking_up or kick_target_ahead(command):
                squad.set_command(i, command)
            else:  # the walk-up ended in a fall, and the robot now faces away from the target: place anew
                track.phase, track.roll_s = "rolling", 0.0
    elif track.phase == "rolling":
        track.roll_s += CONTROL_DT_S
        if squad.ball_speed_mps(i) < 0.01 or track.roll_s > BALL_ROLL_S:
            d = squad.ball_xy(i) - track.start_xy
            travel = float(np.linalg.norm(d))
            error = wrap_rad(math.atan2(d[1], d[0]) - track.target_rad) if travel > 0.05 else math.pi
            track.kicks.append({"outcome": ctrl.kick_outcome or "no contact", "contact_s": track.contact_s,
                                "travel_m": travel, "direction_error_rad": error,
                                "ball_offset_m": track.ball_offset, "in_walk": ctrl.kicked_from_walk})
            squad.set_command(i, Command(Primitive.STAY))
            track.phase, track.timer_s = "place", 0.0


def _kick_at_summary(tracks: list[KickAtTrack], strength_m: float | None) -> dict:
    kicks = [k for t in tracks for k in t.kicks]
    if not kicks:
        return {"kick_success_rate": None, "kick_direction_error_sd_rad": None, "time_to_contact_s": None,
                "ball_travel_error_rel": None, "in_walk_kicks": 0, "in_walk_ball_travel_m": None}
    kicked = [k for k in kicks if k["outcome"] == "kicked" and k["travel_m"] > 0.05]
    ok = [k for k in kicked if abs(k["direction_error_rad"]) <= SUCCESS_ANGLE_RAD]
    contact = np.array([k["contact_s"] for k in kicks if k["contact_s"] is not None])
    near = np.array([k["contact_s"] for k in kicks if k["contact_s"] is not None
                     and math.hypot(*k["ball_offset_m"]) <= 0.2 and abs(k["ball_offset_m"][1]) <= 0.08])
    far = np.array([k["contact_s"] for k in kicks if k["contact_s"] is not None
                    and math.hypot(*k["ball_offset_m"]) >= 0.5])

    def spread(v: np.ndarray) -> dict | None:
        return {"median": float(np.median(v)), "p90": float(np.percentile(v, 90)), "n": len(v)} if len(v) else None

    errors = np.array([k["direction_error_rad"] for k in kicked])
    travel = np.array([k["travel_m"] for k in kicked])
    return {
        "kick_success_rate": len(ok) / len(kicks),
        "kick_direction_error_sd_rad": float(np.sqrt(np.mean(errors ** 2))) if len(errors) else None,
        "time_to_contact_s": spread(contact),
        "time_to_contact_near_s": spread(near),
        "time_to_contact_far_s": spread(far),
        "kicks_given_up": sum(k["outcome"].startswith("gave up") for k in kicks),
        "in_walk_kicks": sum(k["in_walk"] for k in kicked),
        "in_walk_ball_travel_m": _mean_or_none([k["travel_m"] for k in kicked if k["in_walk"]]),
        "ball_travel_m": float(np.mean(travel)) if len(travel) else None,
        "ball_travel_error_rel": _roll_out_error(travel, strength_m),
    }


def _mean_or_none(values: list[float]) -> float | None:
    return float(np.mean(values)) if values else None


def _roll_out_error(travel_m: np.ndarray, strength_m: float | None) -> float | None:
    """Mean |roll-out - asked| / asked over the kicks (None without an asked strength or a kick)."""
    if strength_m is None or not len(travel_m):
        return None
    return float(np.mean(np.abs(travel_m - strength_m)) / strength_m)


def _closest_pair_m(squad: Squad) -> float:
    """Smallest torso-to-torso distance [m] between two robots (inf for one robot)."""
    xy = np.array([n.position_xy() for n in squad.robots])
    d = np.linalg.norm(xy[:, None, :] - xy[None, :, :], axis=-1)
    d[np.diag_indices(len(xy))] = np.inf
    return float(d.min())


def _random_command(squad: Squad, i: int, rng: np.random.Generator) -> Command:
    """A random primitive for the soak; WALK with a random velocity half the time, KICK at a ball put down
    within reach toward a random target."""
    primitive = Primitive(int(rng.integers(len(Primitive))))
    if primitive is Primitive.WALK and rng.random() < 0.5:
        s = squad.controllers[i].settings
        return Command(Primitive.WALK, velocity=(float(rng.uniform(-s.max_backward_speed_mps, s.max_speed_mps)),
                                                 float(rng.uniform(-1, 1) * s.max_sideways_speed_mps),
                                                 float(rng.uniform(-1, 1) * s.max_turn_rate_radps * 0.75)))
    if primitive is Primitive.KICK:  # the strongest kick (stopping first) or a pass (most kicked from the walk)
        track = KickAtTrack()
        _place_kick_at_ball(squad, i, track, rng)
        strength_m = None if rng.random() < 0.5 else float(rng.uniform(*RANDOM_PASS_M))
        return _kick_at_command(squad, i, track, strength_m)
    return Command(primitive)


def _check_trial(primitive: str, seconds: float, robots: int, velocity, strength_m, push_ns=None) -> None:
    if primitive not in PRIMITIVES:
        raise ValueError(f"unknown primitive {primitive!r}; choose one of {', '.join(PRIMITIVES)}")
    if not (seconds > 0 and math.isfinite(seconds)):
        raise ValueError(f"--seconds must be a positive number, got {seconds}")
    if not 1 <= robots <= 30:
        raise ValueError(f"--robots must be in 1..30, got {robots}")
    if velocity is not None and primitive != "walk":
        raise ValueError(f"--vx/--vy/--wz are for --primitive walk, not {primitive}")
    if strength_m is not None and primitive not in ("kick", "kick_at"):
        raise ValueError(f"--strength-m is for --primitive kick or kick_at, not {primitive}")
    if push_ns is not None and not (math.isfinite(push_ns) and push_ns > 0):
        raise ValueError(f"--push-n must be a positive, finite impulse in newton-seconds, got {push_ns}")


def run_trial(primitive: str, seconds: float, robots: int, seed: int, progress: bool = False,
              spacing_m: float = 10.0, velocity: tuple[float, float, float] | None = None,
              strength_m: float | None = None, kick: KickSettings | None = None, push_ns: float | None = None,
              watch: Callable[[Squad], None] | None = None) -> dict:
    """Run the trial and return the summary (see the module docstring for the keys). `kick` replaces the
    default kick settings (bench/kick_strength.py measures the strength table with it); push_ns [N s] pushes
    every robot every 2-4 s; `watch` sees the squad after every tick (bench/getup_replay.py saves the falls)."""
    _check_trial(primitive, seconds, robots, velocity, strength_m, push_ns)
    rng = np.random.default_rng(seed)
    kicking = primitive == "kick"
    squad = Squad(robots, balls=robots if primitive in ("kick", "kick_at", "random") else 0, spacing_m=spacing_m,
                  kick=kick)
    for i in range(len(squad.ball_qpos)):  # balls start out of the way, behind their robot
        squad.place_ball(i, *(squad.robots[i].position_xy() + np.array([-3.0, 0.0])))
    at_tracks = [KickAtTrack() for _ in range(robots)]
    start_xy = [n.position_xy() for n in squad.robots]
    start_yaw = [n.yaw_rad() for n in squad.robots]
    yaw_total = [0.0] * robots
    prev_yaw = list(start_yaw)
    tracks = [KickTrack() for _ in range(robots)]
    next_switch = [0.0] * robots
    if primitive not in ("random", "kick", "kick_at"):
        for i in range(robots):  # validated here: a bad velocity is a clear error before any simulation
            squad.set_command(i, Command(Primitive.parse(primitive), velocity=velocity))
    pushes = Pushes(robots, push_ns, seed) if push_ns is not None else None
    n_ticks = round(seconds / CONTROL_DT_S)
    closest_m = math.inf
    t0 = time.perf_counter()
    for _ in tqdm(range(n_ticks), desc=f"{primitive} x{robots}", unit="tick", disable=not progress,
                  file=sys.stderr, mininterval=1.0):
        for i in range(robots):
            if kicking:
                _kick_tick(squad, i, tracks[i], strength_m)
            elif primitive == "kick_at":
                _kick_at_tick(squad, i, at_tracks[i], rng, strength_m)
            elif primitive == "random" and squad.time_s >= next_switch[i] and not squad.controllers[i].busy:
                squad.set_command(i, _random_command(squad, i, rng))
                next_switch[i] = squad.time_s + float(rng.uniform(0.5, 3.0))
        if pushes is not None:
            pushes.tick(squad)
        squad.tick()
        if watch is not None:
            watch(squad)
        for i, nao in enumerate(squad.robots):
            y = nao.yaw_rad()
            yaw_total[i] += wrap_rad(y - prev_yaw[i])
            prev_yaw[i] = y
        closest_m = min(closest_m, _closest_pair_m(squad))
    wall = time.perf_counter() - t0
    sim_s = n_ticks * CONTROL_DT_S
    forward = [float((n.position_xy() - p) @ np.array([math.cos(y0), math.sin(y0)])) / sim_s
               for n, p, y0 in zip(squad.robots, start_xy, start_yaw, strict=True)]
    sideways = [float((n.position_xy() - p) @ np.array([-math.sin(y0), math.cos(y0)])) / sim_s
                for n, p, y0 in zip(squad.robots, start_xy, start_yaw, strict=True)]
    travels = [v for t in tracks for v in t.travels_m]
    errors = [v for t in tracks for v in t.errors_rad]
    durations = [v for t in tracks for v in t.durations_s]
    stats = [c.stats for c in squad.controllers]
    kick_at = _kick_at_summary(at_tracks, strength_m) if primitive == "kick_at" else {}
    n_kicks = len(travels) if kicking else sum(len(t.kicks) for t in at_tracks)
    summary = {
        "primitive": primitive, "seconds": sim_s, "robots": robots, "seed": seed,
        "falls": squad.falls,
        "max_tilt_rad": max(r.max_tilt_rad for r in squad.records),
        "forward_speed_mps": float(np.mean(forward)),
        "sideways_speed_mps": float(np.mean(sideways)),
        "yaw_rate_radps": float(np.mean(yaw_total)) / sim_s,
        "ball_travel_m": float(np.mean(travels)) if travels else None,
        "kick_direction_error_rad": float(np.mean(errors)) if errors else None,
        "kicks": n_kicks,
        "min_ball_travel_m": float(np.min(travels)) if travels else None,
        "max_kick_direction_error_rad": float(np.max(errors)) if errors else None,
        "kick_duration_s": float(np.mean(durations)) if durations else None,
        "min_robot_distance_m": closest_m if robots > 1 else None,
        "solve_ms": 1e3 * sum(s.solve_s for s in stats) / max(1, sum(s.ticks for s in stats)),
        "pushes_felt": sum(s.pushes_felt for s in stats), "capture_steps": sum(s.capture_steps for s in stats),
        "catch_steps": sum(s.catch_steps for s in stats),
        "kick_realignments": sum(s.kick_realignments for s in stats),
        "rtf": sim_s / wall,
        "kick_success_rate": None, "kick_direction_error_sd_rad": None, "time_to_contact_s": None,
        "ball_travel_error_rel": _roll_out_error(np.array(travels), strength_m) if kicking else None,
    }
    summary.update(kick_at)
    summary.update(pushes.summary() if pushes is not None else Pushes.summary_of())
    summary.update(getup_figures(squad.records))
    return summary


class Pushes:
    """--push-n: who is pushed when and which way (a stream of the seed's own, so every primitive of a seed gets
    the same schedule until a robot falls), and which pushes the robots survived. A robot stood up after a fall
    is first pushed PUSH_PERIOD_S[0] later."""

    def __init__(self, robots: int, impulse_ns: float, seed: int) -> None:
        self.impulse_ns = impulse_ns
        self.rng = np.random.default_rng([seed, 1])
        self.next_s = self.rng.uniform(*PUSH_PERIOD_S, size=robots)
        self.last_s = np.full(robots, -np.inf)  # the last push, while it is being watched
        self.falls_then = np.zeros(robots, dtype=int)
        self.given = self.survived = 0

    def tick(self, squad: Squad) -> None:
        for i, rec in enumerate(squad.records):
            if self.last_s[i] > -np.inf:
                if rec.falls > self.falls_then[i]:  # down: the push it is watching failed
                    self.last_s[i] = -np.inf
                elif squad.time_s - self.last_s[i] >= PUSH_WATCH_S:
                    self.survived += 1
                    self.last_s[i] = -np.inf
            if rec.down:  # the next push comes a while after it stands again
                self.next_s[i] = max(self.next_s[i], squad.time_s + PUSH_PERIOD_S[0])
            elif squad.time_s >= self.next_s[i] and self.last_s[i] == -np.inf:
                angle = self.rng.uniform(0.0, 2.0 * math.pi)
                squad.push(i, self.impulse_ns * np.array([math.cos(angle), math.sin(angle)]))
                self.given += 1
                self.last_s[i], self.falls_then[i] = squad.time_s, rec.falls
                self.next_s[i] = squad.time_s + self.rng.uniform(*PUSH_PERIOD_S)

    def summary(self) -> dict:
        watched = self.given - int((self.last_s > -np.inf).sum())  # pushes still inside their watch are not counted
        return self.summary_of(self.impulse_ns, watched, self.survived)

    @staticmethod
    def summary_of(impulse_ns: float | None = None, pushes: int = 0, survived: int = 0) -> dict:
        """The summary's push keys (by default: a trial without pushes)."""
        return {"push_impulse_ns": impulse_ns, "pushes": pushes, "pushes_survived": survived,
                "push_survival_rate": survived / pushes if pushes else None}


def _print_summary(r: dict) -> None:
    def fmt(v, unit=""):
        return "-" if v is None else f"{v:.3f}{unit}"

    print(f"primitive {r['primitive']}, {r['robots']} robot(s), {r['seconds']:.1f} s simulated, seed {r['seed']}")
    print(f"  falls                      {r['falls']}")
    if r["falls"]:
        times = " / ".join(fmt(r[k], " s") for k in ("getup_time_front_s", "getup_time_back_s"))
        first = "-" if r["getup_success_rate"] is None else f"{r['getup_success_rate']:.1%}"
        print(f"  get-ups                    {r['getups']} ({first} of the finished at the first try, "
              f"{r['failed_getups']} failed tries); median {times} from the front / back")
        print(f"  referee placements         {r['referee_placements']}")
    print(f"  max torso tilt             {fmt(r['max_tilt_rad'], ' rad')}")
    print(f"  mean forward speed         {fmt(r['forward_speed_mps'], ' m/s')}")
    print(f"  mean sideways speed (left) {fmt(r['sideways_speed_mps'], ' m/s')}")
    print(f"  mean yaw rate (+ = left)   {fmt(r['yaw_rate_radps'], ' rad/s')}")
    print(f"  kicks                      {r['kicks']}")
    print(f"  ball travel (mean / min)   {fmt(r['ball_travel_m'], ' m')} / {fmt(r['min_ball_travel_m'], ' m')}")
    print(f"  kick direction error       {fmt(r['kick_direction_error_rad'], ' rad')} mean, "
          f"{fmt(r['max_kick_direction_error_rad'], ' rad')} max")
    print(f"  kick duration              {fmt(r['kick_duration_s'], ' s')}")
    if r["kick_success_rate"] is not None:
        def spread(v):
            return "-" if v is None else f"{v['median']:.2f} s median, {v['p90']:.2f} s p90 ({v['n']} kicks)"
        print(f"  walk-up kick success       {r['kick_success_rate']:.1%} within 10 deg of the target "
              f"({r['kicks_given_up']} given up)")
        print(f"  kick direction error (rms) {fmt(r['kick_direction_error_sd_rad'], ' rad')}")
        print(f"  kicked from the walk       {r['in_walk_kicks']} "
              f"(ball travel {fmt(r['in_walk_ball_travel_m'], ' m')} mean)")
        print(f"  command to ball contact    {spread(r['time_to_contact_s'])}")
        print(f"    ball within 0.2 m ahead  {spread(r['time_to_contact_near_s'])}")
        print(f"    ball 0.5 m or farther    {spread(r['time_to_contact_far_s'])}")
        print(f"  roll-out error (relative)  {fmt(r['ball_travel_error_rel'])}")
    if r["pushes"]:
        print(f"  pushes of {r['push_impulse_ns']:g} N s survived {r['pushes_survived']} of {r['pushes']} "
              f"({r['push_survival_rate']:.1%})")
    if r["pushes_felt"]:
        print(f"  walks stopped by a push    {r['pushes_felt']} ({r['capture_steps']} replans toward the capture "
              "point)")
    if r["catch_steps"]:
        print(f"  catch steps from a stand   {r['catch_steps']}")
    print(f"  closest two robots came    {fmt(r['min_robot_distance_m'], ' m')}")
    print(f"  controller tick (QP)       {fmt(r['solve_ms'], ' ms')}")
    print(f"  real-time factor           {fmt(r['rtf'], 'x')}")


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """--help with each default, except an option's None: its help says what it stands for."""

    def _get_help_string(self, action):
        return action.help if action.default is None else super()._get_help_string(action)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m nao_wbc.trial", description=__doc__.splitlines()[0],
                                     formatter_class=_HelpFormatter)
    parser.add_argument("--primitive", required=True, choices=PRIMITIVES, default=argparse.SUPPRESS,
                        help="what every robot does")
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated time [s]")
    parser.add_argument("--robots", type=int, default=1, help="robots on the floor, in a row (1..30)")
    parser.add_argument("--spacing", type=float, default=10.0,
                        help="distance between neighbours [m]; far enough that 10 min of random walk "
                             "does not bring two together (the summary reports the closest approach)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random schedule and ball placements")
    parser.add_argument("--vx", type=float, default=None,
                        help="WALK forward speed [m/s] (with --vy, --wz; none of the three: the straight walk)")
    parser.add_argument("--vy", type=float, default=None, help="WALK leftward speed [m/s]")
    parser.add_argument("--wz", type=float, default=None, help="WALK turn rate [rad/s], + = left")
    parser.add_argument("--strength-m", type=float, default=None,
                        help="kick, kick_at: how far the ball should roll [m]; default the strongest kick")
    parser.add_argument("--push-n", type=float, default=None,
                        help="push every robot's torso every 2-4 s with this horizontal impulse [N s]")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON on the last line")
    args = parser.parse_args(argv)
    try:
        if not args.spacing > 0.5:
            raise ValueError(f"--spacing must be above 0.5 m (robots would start overlapping), got {args.spacing}")
        given = (args.vx, args.vy, args.wz)
        velocity = None if given == (None, None, None) else tuple(v or 0.0 for v in given)
        result = run_trial(args.primitive, args.seconds, args.robots, args.seed, progress=True,
                           spacing_m=args.spacing, velocity=velocity, strength_m=args.strength_m,
                           push_ns=args.push_n)
    except ValueError as e:
        parser.error(str(e))
    _print_summary(result)
    if args.json:
        print(json.dumps(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
