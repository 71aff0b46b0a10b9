"""The body in a crowd: 8 NAOs in the physics world, both teams `chaser` (all eight go for the ball).

    python bench/crowd.py [--seconds 300] [--seed K] [--home chaser] [--away chaser] [--no-avoidance] [--json]

Prints falls per robot-minute, the get-ups (a fallen robot gets up by itself: `nao_wbc.getup`): how many, the
share of finished falls got up from at the first try, the median try time from the front and from the back; the
referee's placements (after `nao_wbc.squad.GETUP_TRIES` failed tries, clear of the others) and how far one had to
move a robot, ball contacts per minute (a robot's contact with the ball that was not touching it the control tick
before) and the real-time factor. --no-avoidance turns off walking round other robots and keeping off fallen
ones (`nao_wbc.avoidance`), for the same match without them. A seed varies the kick-off's coin toss and
placement, the sensors, the servos and the ball (`envs.variation`), so every seed plays its own match.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core: the figure is the body's, not the thread pool's

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

import envs  # noqa: E402
from envs.scripted import SCRIPTED_TEAMS  # noqa: E402
from nao_wbc.controller import CONTROL_DT_S  # noqa: E402
from nao_wbc.squad import getup_figures  # noqa: E402
from tactics.match_loop import play_out  # noqa: E402
from tactics.policy import load_policy  # noqa: E402

TEAM_SIZE = 4


def crowd(seconds: float, seed: int, home: str = "chaser", away: str = "chaser", avoidance: bool = True,
          progress: bool = True) -> dict:
    match = envs.make_match("physics", team_size=TEAM_SIZE, seed=seed, match_length_s=seconds)
    world, n = match.world, TEAM_SIZE
    world.squad.avoid_robots = avoidance
    touching = np.zeros(2 * n, dtype=bool)
    contacts = [0]

    def count_contacts(data, time_s: float) -> None:
        now = np.isfinite(world.ball_contact_depths())
        contacts[0] += int((now & ~touching).sum())
        touching[:] = now

    world.control_tick_listeners.append(count_contacts)
    bar = tqdm(total=round(seconds / CONTROL_DT_S), desc=f"crowd seed {seed}", unit="tick", disable=not progress,
               file=sys.stderr, mininterval=0.5)
    world.control_tick_listeners.append(lambda data, time_s: bar.update())
    blue, red, obs = load_policy(home), load_policy(away), match.reset(seed=seed)
    start = time.perf_counter()
    summary = play_out(match, obs, blue, red, seed)[0]
    bar.close()
    wall_s = time.perf_counter() - start
    records = world.squad.records
    robot_minutes = 2 * n * seconds / 60.0
    figures = getup_figures(records)
    return {"seconds": seconds, "seed": seed, "teams": [home, away], "robots": 2 * n, "avoidance": avoidance,
            **figures, "falls_per_robot_minute": figures["falls"] / robot_minutes,
            "placement_max_shift_m": max(r.placement_shift_m for r in records),
            "ball_contacts": contacts[0], "ball_contacts_per_minute": contacts[0] / (seconds / 60.0),
            "score": [t["goals_for"] for t in summary["teams"]], "wall_s": wall_s, "rtf": seconds / wall_s}


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.0f}%"


def _s(x: float | None) -> str:
    return "-" if x is None else f"{x:.2f} s"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python bench/crowd.py", description=__doc__.splitlines()[0],
                                formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--seconds", type=float, default=300.0, help="simulated time [s]")
    p.add_argument("--seed", type=int, default=0, help="the match's seed")
    p.add_argument("--home", default="chaser", choices=list(SCRIPTED_TEAMS), help="blue team")
    p.add_argument("--away", default="chaser", choices=list(SCRIPTED_TEAMS), help="red team")
    p.add_argument("--no-avoidance", action="store_true",
                   help="robots do not walk round each other or keep off fallen ones")
    p.add_argument("--json", action="store_true", help="print the figures as JSON on the last line")
    a = p.parse_args(argv)
    if not a.seconds > 0:
        p.error(f"--seconds must be positive, got {a.seconds}")
    r = crowd(a.seconds, a.seed, a.home, a.away, not a.no_avoidance)
    print(f"{a.home} v {a.away}, {r['robots']} NAOs, {a.seconds:.0f} s, seed {a.seed}: "
          f"{r['falls']} falls ({r['falls_per_robot_minute']:.2f} per robot-minute), {r['getups']} get-ups ("
          f"{_pct(r['getup_success_rate'])} at the first try; median {_s(r['getup_time_front_s'])} from the front, "
          f"{_s(r['getup_time_back_s'])} from the back), {r['referee_placements']} referee placements (moved at "
          f"most {r['placement_max_shift_m']:.2f} m to a clear spot), {r['ball_contacts_per_minute']:.1f} ball "
          f"contacts a minute, score {r['score'][0]}-"
          f"{r['score'][1]}, {r['rtf']:.2f}x real time")
    if a.json:
        print(json.dumps(r))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
