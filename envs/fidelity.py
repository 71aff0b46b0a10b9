"""How far the tactical world is from physics: the same seeded scenarios played in both, side by side.

    python -m envs.fidelity --scenarios 50 --seed 0 [--kinds shots,passes,duels,matches] [--json]
                            [--match-s 120] [--matches 1] [--out results/fidelity.md]

Scenarios (scenario k of a kind draws its layout from (seed, k), and each world is seeded (seed, k) too, so a
physics scenario varies as its seed says, `envs.variation`):
- shots: a lone shooter 0.45 m behind a ball 1-4 m from the attacked goal, up to 50 degrees off its axis, facing
  the goal; it SHOOTs until it has kicked. Goal or not, and where the ball is 1, 2 and 5 s after the kick;
- passes: a passer 0.45 m behind the ball, a teammate 1-4 m away up to 60 degrees off the passer's facing,
  standing and facing the ball; the passer PASSes until it has kicked. Completed (the ball comes within
  `RECEIVED_M` of the receiver within 8 s), the ball's closest approach to the receiver, the ball after the kick;
- duels: 1 v 1 for a loose ball 1-2 m from each robot, both playing `chaser` for `DUEL_S`: time to the first
  touch, possession changes and falls;
- matches: 4 v 4 scripted matches, `chaser` v `formation` and `formation` v `formation`, `--matches` of each
  pair, `--match-s` long.
Every scenario plays on the 4 v 4 pitch; robots not in a scenario stand in the far corners, facing the field.

Each figure is {"tactical": x, "physics": y, "ratio": y / x}; rates are per minute of play (falls per
robot-minute), from the matches, and also carry each world's count of events and an exact 95% interval on the
ratio (`rate_ratio_interval`): a miss is told from the noise of a few events. The ball position error compares
the two worlds' balls, each measured from its own world's kick. The markdown report goes to --out; --json prints
the figures on the last line.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import stats as scipy_stats
from tqdm import tqdm

from .actions import Action
from .calibration import CONTACT_RANGE_M
from .field import MAX_TEAM_SIZE, MIN_TEAM_SIZE, field_for_team_size
from .locomotion import odometry
from .match import SoccerMatch
from .observation import ObservationBuilder
from .possession import NO_ROBOT, ball_controller, ball_distances_m
from .referee import goal_scored
from .scripted import scripted_team
from .seeding import match_rngs
from .tactical import RobotPairs, TacticalWorld, nearest_contact

KINDS = ("shots", "passes", "duels", "matches")
WORLDS = ("tactical", "physics")
MATCH_PAIRS = (("chaser", "formation"), ("formation", "formation"))
AFTER_KICK_S = (1.0, 2.0, 5.0)  # ball position compared this long after the kick
KICK_TIMEOUT_S = 15.0  # a shooter or passer that has not kicked by then has failed
RECEIVED_M = 0.5  # a pass that comes this close to the receiver is completed
PASS_WAIT_S = 8.0
DUEL_S = 20.0
BEHIND_BALL_M = 0.45
FIDELITY_STREAM = 4  # the scenarios' own random stream (`envs.seeding`; the worlds use 0-3)
REPORT_PATH = Path(__file__).resolve().parent.parent / "results" / "fidelity.md"


@dataclass
class KickTrace:
    """One shot or pass scenario in one world."""

    kicked: bool = False
    touch_s: float = math.nan  # scenario start to the kicker's first touch
    goal: bool = False
    received: bool = False
    closest_m: float = math.nan  # the ball's closest approach to the receiver after the kick
    ball_after_kick: list[list[float]] = field(default_factory=list)  # (x, y) at AFTER_KICK_S


@dataclass
class PlayTrace:
    """A duel or a match in one world: counts over its minutes."""

    seconds: float = 0.0
    robots: int = 0
    goals: int = 0
    shots: int = 0
    passes_completed: int = 0
    passes_attempted: int = 0
    possession_changes: int = 0
    falls: int = 0
    first_touch_s: float = math.nan
    standing_ticks: int = 0  # robot decision ticks standing ...
    contact_ticks: int = 0  # ... and of them with another robot within CONTACT_RANGE_M (the fall model's contact)


def _make_world(name: str, team_size: int):
    """One match of team_size a side on the 4 v 4 pitch (every scenario plays on the pitch the matches use)."""
    pitch = field_for_team_size(4)
    if name == "physics":
        from .physics import PhysicsWorld  # MuJoCo loads only when asked for
        return PhysicsWorld(team_size=team_size, field=pitch)
    return TacticalWorld(1, team_size, field=pitch)


def _parked(team_size: int, field_) -> tuple[np.ndarray, np.ndarray]:
    """(R, 2) corner spots and (R,) headings for robots out of the scenario: team 0 in its own corners."""
    hx, hy = field_.half_length_m - 0.3, field_.half_width_m - 0.3
    xy = np.array([(-hx, hy - 0.5 * k) for k in range(team_size)] + [(hx, -hy + 0.5 * k) for k in range(team_size)])
    return xy, np.where(np.arange(2 * team_size) < team_size, 0.0, math.pi)


def _layout_rng(seed: int, kind: str, k: int) -> np.random.Generator:
    return match_rngs(seed, 1, FIDELITY_STREAM, first_match=KINDS.index(kind) * 100_000 + k)[0]


def shot_layout(rng: np.random.Generator, field_) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(robots xy (2, 2), headings (2,), ball xy (2,)): team size 1, the shooter is robot 0."""
    d, a = rng.uniform(1.0, 4.0), rng.uniform(-math.radians(50), math.radians(50))
    goal = np.array([field_.half_length_m, 0.0])
    ball = goal - d * np.array([math.cos(a), math.sin(a)])
    xy, heading = _parked(1, field_)
    xy[0] = ball - BEHIND_BALL_M * np.array([math.cos(a), math.sin(a)])
    heading[0] = a
    return xy, heading, ball


def pass_layout(rng: np.random.Generator, field_) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Team size 2: robot 0 passes to robot 1."""
    ball = np.array([rng.uniform(-1.0, 0.5), rng.uniform(-0.8, 0.8)])
    facing = rng.uniform(-0.5, 0.5)
    d, bearing = rng.uniform(1.0, 4.0), facing + rng.uniform(-math.radians(60), math.radians(60))
    xy, heading = _parked(2, field_)
    xy[0] = ball - BEHIND_BALL_M * np.array([math.cos(facing), math.sin(facing)])
    heading[0] = facing
    receiver = ball + d * np.array([math.cos(bearing), math.sin(bearing)])
    limit = np.array([field_.half_length_m - 0.3, field_.half_width_m - 0.3])
    xy[1] = np.clip(receiver, -limit, limit)
    heading[1] = math.atan2(*(ball - xy[1])[::-1])
    return xy, heading, ball


def duel_layout(rng: np.random.Generator, field_) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Team size 1: blue and red 1-2 m from a loose ball near the centre, each facing it."""
    ball = rng.uniform([-0.5, -0.5], [0.5, 0.5])
    xy = np.zeros((2, 2))
    for i, base in enumerate((math.pi, 0.0)):  # blue starts on its own side of the ball, red on its own
        d, a = rng.uniform(1.0, 2.0), base + rng.uniform(-1.0, 1.0)
        xy[i] = ball + d * np.array([math.cos(a), math.sin(a)])
    heading = np.array([math.atan2(*(ball - p)[::-1]) for p in xy])
    return xy, heading, ball


def _place(world, xy, heading, ball) -> None:
    one = np.ones(1, dtype=bool)
    xy, heading = world.kick_off_spots(xy[None], heading[None], one)
    world.place_robots(one, xy, heading)
    world.place_ball(one, np.asarray(ball, float)[None])


def play_kick(world, kind: str, field_) -> KickTrace:
    """A shot or pass scenario already placed in `world`: robot 0 SHOOTs or PASSes until it kicks, then all STAY."""
    action = Action.SHOOT if kind == "shots" else Action.PASS
    r = 2 * world.team_size
    ticks_per_s = 1.0 / world.tick_s
    trace, kick_tick, t = KickTrace(), None, 0
    after = [round(s * ticks_per_s) for s in AFTER_KICK_S]
    receiver = world.robot_xy_m[0, 1].copy() if kind == "passes" else None
    limit = round((KICK_TIMEOUT_S + max(AFTER_KICK_S)) * ticks_per_s)
    while t < limit:
        a = np.full((1, r), int(Action.STAY))
        if kick_tick is None:
            a[0, 0] = int(action)
        prev_ball = world.ball_xy_m.copy()
        events = world.step(a)
        t += 1
        if math.isnan(trace.touch_s) and events.toucher[0] == 0:
            trace.touch_s = t * world.tick_s
        if kick_tick is None and events.kicker[0] == 0:
            kick_tick, trace.kicked = t, True
        if goal_scored(prev_ball, world.ball_xy_m, field_, world.ball_radius_m)[0] == 0:
            trace.goal = True
        if kick_tick is not None:
            since = t - kick_tick
            if since in after:
                trace.ball_after_kick.append(world.ball_xy_m[0].tolist())
            if receiver is not None and since <= PASS_WAIT_S * ticks_per_s:
                d = float(np.hypot(*(world.ball_xy_m[0] - receiver)))
                trace.closest_m = d if math.isnan(trace.closest_m) else min(trace.closest_m, d)
            if since >= after[-1]:
                break
        elif t * world.tick_s > KICK_TIMEOUT_S:
            break
    trace.received = bool(trace.closest_m <= RECEIVED_M)
    return trace


def play_duel(world, seconds: float) -> PlayTrace:
    """A duel already placed: both robots play `chaser` (observations built as the match builds them)."""
    n = world.team_size
    builder = ObservationBuilder(n, 1)
    teams = [scripted_team("chaser"), scripted_team("chaser")]
    trace = PlayTrace(seconds=seconds, robots=2 * n)
    owner = NO_ROBOT
    odo = np.zeros((1, 2 * n, 2))
    for t in range(round(seconds / world.tick_s)):
        dist = ball_distances_m(world.robot_xy_m, world.ball_xy_m)
        controller = ball_controller(dist, ~world.robot_fallen)
        obs = builder.build(world.robot_xy_m, world.robot_heading_rad, world.ball_xy_m, controller,
                            world.robot_busy | world.robot_fallen, odo)
        a = np.concatenate([teams[0].act(obs[0, :n]), teams[1].act(obs[0, n:])])[None]
        xy, heading = world.robot_xy_m.copy(), world.robot_heading_rad
        events = world.step(a)
        odo = odometry(xy, heading, world.robot_xy_m, world.robot_heading_rad, world.tick_s)
        trace.falls += int(events.fell.sum())
        if math.isnan(trace.first_touch_s) and events.toucher[0] != NO_ROBOT:
            trace.first_touch_s = (t + 1) * world.tick_s
        c = int(ball_controller(ball_distances_m(world.robot_xy_m, world.ball_xy_m), ~world.robot_fallen)[0])
        if c != NO_ROBOT:
            if owner != NO_ROBOT and c // n != owner // n:
                trace.possession_changes += 1
            owner = c
    return trace


def _count_contacts(trace: PlayTrace, world) -> None:
    near, _ = nearest_contact(world.robot_xy_m, np.zeros_like(world.robot_xy_m), _PAIRS[world.team_size])
    standing = ~world.robot_fallen
    trace.standing_ticks += int(standing.sum())
    trace.contact_ticks += int((standing & (near < CONTACT_RANGE_M)).sum())


_PAIRS = {n: RobotPairs.of_team_size(n) for n in range(MIN_TEAM_SIZE, MAX_TEAM_SIZE + 1)}


def scripted_match(world, blue: str, red: str, seconds: float, seed: int, k: int):
    """Match k of the seed, `blue` v `red` (scripted teams) for `seconds` in `world`: yields (match, None) at the
    kick-off, then (match, tick) after every decision tick, the last at full time."""
    match = SoccerMatch(world, match_length_s=seconds, seed=seed, first_match=k)
    obs = match.reset(seed=seed)
    n, d = world.team_size, obs.shape[-1]
    teams = [scripted_team(blue), scripted_team(red)]
    yield match, None
    while True:
        a = np.concatenate([teams[0].act(obs[0, :n].reshape(-1, d)), teams[1].act(obs[0, n:].reshape(-1, d))])
        tick = match.step(a[None])
        obs = tick.observation
        yield match, tick
        if tick.full_time[0]:
            return


def play_match(world, blue: str, red: str, seconds: float, seed: int, k: int) -> PlayTrace:
    """One scripted 4 v 4 match, match k of the seed, in `world`."""
    n = world.team_size
    trace = PlayTrace(seconds=seconds, robots=2 * n)
    owner = NO_ROBOT
    for match, tick in scripted_match(world, blue, red, seconds, seed, k):
        if tick is None:
            continue
        _count_contacts(trace, world)
        c = int(match.observe()[2][0])
        if c != NO_ROBOT:
            if owner != NO_ROBOT and c // n != owner // n:
                trace.possession_changes += 1
            owner = c
    summary = match.stats.summary(0)
    for team in summary["teams"]:
        trace.goals += team["goals_for"]
        trace.shots += team["shots"]
        trace.passes_completed += team["passes_completed"]
        trace.passes_attempted += team["passes_attempted"]
        trace.falls += team["falls"]
    return trace


@dataclass
class Report:
    """Every scenario's trace in both worlds."""

    kicks: dict[str, dict[str, list[KickTrace]]] = field(default_factory=dict)  # kind -> world -> traces
    plays: dict[str, dict[str, list[PlayTrace]]] = field(default_factory=dict)  # "duels"/"matches" -> world ->


def run(scenarios: int, seed: int, kinds: tuple[str, ...], match_s: float, progress: bool = True,
        matches: int = 1) -> Report:
    """Every kind in both worlds; `matches` of each scripted pair (match k of the seed: pair k % 2)."""
    report = Report()
    total = sum(scenarios if k != "matches" else matches * len(MATCH_PAIRS) for k in kinds) * len(WORLDS)
    with tqdm(total=total, desc="fidelity", unit="scenario", disable=not progress, file=sys.stderr) as bar:
        for kind in kinds:
            for name in WORLDS:
                if kind in ("shots", "passes"):
                    n = 1 if kind == "shots" else 2
                    world = _make_world(name, n)
                    layout = shot_layout if kind == "shots" else pass_layout
                    traces = []
                    for k in range(scenarios):
                        world.seed(seed, k)
                        _place(world, *layout(_layout_rng(seed, kind, k), world.field))
                        traces.append(play_kick(world, kind, world.field))
                        bar.update()
                    report.kicks.setdefault(kind, {})[name] = traces
                elif kind == "duels":
                    world = _make_world(name, 1)
                    traces = []
                    for k in range(scenarios):
                        world.seed(seed, k)
                        _place(world, *duel_layout(_layout_rng(seed, kind, k), world.field))
                        traces.append(play_duel(world, DUEL_S))
                        bar.update()
                    report.plays.setdefault(kind, {})[name] = traces
                else:
                    world = _make_world(name, 4)
                    traces = []
                    for k in range(matches * len(MATCH_PAIRS)):
                        blue, red = MATCH_PAIRS[k % len(MATCH_PAIRS)]
                        traces.append(play_match(world, blue, red, match_s, seed, k))
                        bar.update()
                    report.plays.setdefault(kind, {})[name] = traces
    return report


def _minutes(traces: list[PlayTrace], per_robot: bool = False) -> float:
    return sum(t.seconds for t in traces) / 60.0 * (traces[0].robots if per_robot else 1) if traces else 0.0


def _per_minute(traces: list[PlayTrace], attr: str, per_robot: bool = False) -> float:
    minutes = _minutes(traces, per_robot)
    return sum(getattr(t, attr) for t in traces) / minutes if minutes else math.nan


def rate_ratio_interval(k_tactical: int, minutes_tactical: float, k_physics: int, minutes_physics: float,
                        level: float = 0.95) -> tuple[float, float]:
    """Exact interval on the ratio of two Poisson rates (physics / tactical): given the k_t + k_p events, the
    physics share is binomial, and its Clopper-Pearson bounds give the ratio's. No events at all: (0, inf)."""
    a = 0.5 * (1.0 - level)
    n = k_tactical + k_physics
    low = scipy_stats.beta.ppf(a, k_physics, n - k_physics + 1) if k_physics > 0 else 0.0
    high = scipy_stats.beta.ppf(1.0 - a, k_physics + 1, n - k_physics) if k_tactical > 0 else 1.0
    exposure = minutes_tactical / minutes_physics

    def odds(p: float) -> float:
        return math.inf if p >= 1.0 else float(p / (1.0 - p)) * exposure

    return odds(low), odds(high)


def _median(values) -> float:
    v = [x for x in values if x is not None and math.isfinite(x)]
    return float(np.median(v)) if v else math.nan


def figures(report: Report) -> dict[str, dict]:
    """{figure: {"tactical": x, "physics": y, "ratio": y / x}}; a rate also has "counts" ({world: events}) and
    "ratio_95" ([low, high], the exact 95% interval on its ratio)."""
    out: dict[str, dict] = {}

    def put(name: str, value_of) -> None:
        tac, phys = value_of("tactical"), value_of("physics")
        ratio = phys / tac if tac and math.isfinite(tac) and math.isfinite(phys) else math.nan
        out[name] = {"tactical": tac, "physics": phys, "ratio": ratio}

    def put_rate(name: str, plays: dict[str, list[PlayTrace]], attr: str, per_robot: bool = False) -> None:
        """A per-minute rate, with each world's count of events and the exact 95% interval on the ratio."""
        put(name, lambda w: _per_minute(plays[w], attr, per_robot))
        counts = {w: sum(getattr(t, attr) for t in plays[w]) for w in WORLDS}
        out[name]["counts"] = counts
        out[name]["ratio_95"] = list(rate_ratio_interval(counts["tactical"], _minutes(plays["tactical"], per_robot),
                                                         counts["physics"], _minutes(plays["physics"], per_robot)))

    if "matches" in report.plays:
        m = report.plays["matches"]
        put_rate("goals per minute", m, "goals")
        put_rate("shots per minute", m, "shots")
        put_rate("passes completed per minute", m, "passes_completed")
        put_rate("passes attempted per minute", m, "passes_attempted")
        put_rate("possession changes per minute", m, "possession_changes")
        put_rate("falls per robot-minute", m, "falls", per_robot=True)
        put(f"standing robot-ticks in contact (a robot within {CONTACT_RANGE_M} m) [share]",
            lambda w: sum(t.contact_ticks for t in m[w]) / max(1, sum(t.standing_ticks for t in m[w])))
    if "duels" in report.plays:
        d = report.plays["duels"]
        put("duels: time to first touch [s]", lambda w: _median(t.first_touch_s for t in d[w]))
        put_rate("duels: possession changes per minute", d, "possession_changes")
        put_rate("duels: falls per robot-minute", d, "falls", per_robot=True)
    for kind in ("shots", "passes"):
        if kind not in report.kicks:
            continue
        k = report.kicks[kind]
        put(f"{kind}: kicked [share]", lambda w, k=k: float(np.mean([t.kicked for t in k[w]])))
        put(f"{kind}: time to first touch [s]", lambda w, k=k: _median(t.touch_s for t in k[w]))
        if kind == "shots":
            put("shots: scored [share]", lambda w, k=k: float(np.mean([t.goal for t in k[w]])))
        else:
            put("passes: completed [share]", lambda w, k=k: float(np.mean([t.received for t in k[w]])))
            put("passes: closest approach to the receiver [m]", lambda w, k=k: _median(t.closest_m for t in k[w]))
    errors = _ball_errors(report)
    for i, s in enumerate(AFTER_KICK_S if report.kicks else ()):
        # one number across the worlds: the physics ball's distance from the tactical one (tactical: none)
        out[f"ball position error {s:g} s after a kick [m] (median)"] = {
            "tactical": math.nan, "physics": _median(row[i] for row in errors if len(row) > i), "ratio": math.nan}
    return out


def _ball_errors(report: Report) -> list[list[float]]:
    """Per shot and pass scenario kicked in both worlds, |ball_physics - ball_tactical| at AFTER_KICK_S."""
    rows = []
    for k in report.kicks.values():
        for tac, phys in zip(k["tactical"], k["physics"], strict=True):
            n = min(len(tac.ball_after_kick), len(phys.ball_after_kick))
            rows.append([math.dist(tac.ball_after_kick[i], phys.ball_after_kick[i]) for i in range(n)])
    return rows


def markdown(figs: dict[str, dict], command: str, scenarios: int, seed: int, match_s: float,
             kinds: tuple[str, ...] = KINDS, matches: int = 1) -> str:
    def cell(x: float) -> str:
        return "-" if not math.isfinite(x) else f"{x:.3g}"

    played = []
    scenario_kinds = [k for k in ("shots", "passes", "duels") if k in kinds]
    if scenario_kinds:
        played.append(f"{scenarios} seeded scenarios of each kind ({', '.join(scenario_kinds)})")
    if "matches" in kinds:
        each = f", {matches} of each," if matches > 1 else ""
        played.append(f"the scripted 4 v 4 matches {', '.join(f'`{b}` v `{r}`' for b, r in MATCH_PAIRS)}{each} of "
                      f"{match_s:g} s")
    lines = ["# Fidelity: the tactical world against physics", "",
             f"`{command}`: {', and '.join(played)}, seed {seed}, played in both worlds (`envs.fidelity` says how "
             "each is set up).", "",
             "| figure | tactical | physics | physics / tactical | 95% interval |", "|---|---|---|---|---|"]
    for name, f in figs.items():
        tac, phys = cell(f["tactical"]), cell(f["physics"])
        if "counts" in f:  # a rate: its events beside it, and the interval on the ratio
            tac, phys = f"{tac} ({f['counts']['tactical']})", f"{phys} ({f['counts']['physics']})"
        interval = f"{cell(f['ratio_95'][0])}-{cell(f['ratio_95'][1])}" if "ratio_95" in f else "-"
        lines.append(f"| {name} | {tac} | {phys} | {cell(f['ratio'])} | {interval} |")
    if any("counts" in f for f in figs.values()):
        lines += ["", "A rate's events are in brackets; its interval is exact for the ratio of two Poisson counts "
                  "over the minutes played (`envs.fidelity.rate_ratio_interval`): a rate whose whole interval lies "
                  "above 1.25 or below 0.75 differs between the worlds by more than 25%, beyond its events' noise."]
    return "\n".join(lines) + "\n"


def _finite_or_null(x):
    """NaN and infinity (not measured, no ratio, an unbounded interval) as JSON null."""
    if isinstance(x, dict):
        return {k: _finite_or_null(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_finite_or_null(v) for v in x]
    return None if isinstance(x, float) and not math.isfinite(x) else x


def parse_kinds(text: str) -> tuple[str, ...]:
    kinds = tuple(k.strip() for k in text.split(",") if k.strip())
    unknown = [k for k in kinds if k not in KINDS]
    if unknown or not kinds:
        raise ValueError(f"unknown scenario kind(s) {unknown or [text]}; choose from {list(KINDS)}")
    return kinds


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m envs.fidelity", description=__doc__.splitlines()[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--scenarios", type=int, default=50, help="scenarios of each kind (shots, passes, duels)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--kinds", default=",".join(KINDS), help=f"comma-separated, from {', '.join(KINDS)}")
    parser.add_argument("--match-s", type=float, default=120.0, help="length of each scripted 4 v 4 match [s]")
    parser.add_argument("--matches", type=int, default=1, help="scripted 4 v 4 matches of each pair")
    parser.add_argument("--out", type=Path, default=REPORT_PATH, help="markdown report to write")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON on the last line")
    parser.add_argument("--no-progress", dest="progress", action="store_false")
    args = parser.parse_args(argv)
    if args.scenarios < 1:
        parser.error(f"--scenarios must be a positive count, got {args.scenarios}")
    if args.matches < 1:
        parser.error(f"--matches must be a positive count, got {args.matches}")
    if not (math.isfinite(args.match_s) and args.match_s > 0):
        parser.error(f"--match-s must be a positive number of seconds, got {args.match_s}")
    try:
        kinds = parse_kinds(args.kinds)
    except ValueError as err:
        parser.error(f"--kinds: {err}")
    if not args.out.parent.is_dir():
        parser.error(f"--out: folder {args.out.parent} does not exist")
    report = run(args.scenarios, args.seed, kinds, args.match_s, args.progress, args.matches)
    figs = figures(report)
    command = "python -m envs.fidelity " + " ".join(sys.argv[1:] if argv is None else argv)
    text = markdown(figs, command.strip(), args.scenarios, args.seed, args.match_s, kinds, args.matches)
    args.out.write_text(text)
    print(text)
    print(f"wrote {args.out}")
    if args.json:  # NaN (not measured, or no ratio) as null
        print(json.dumps(_finite_or_null(figs)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
