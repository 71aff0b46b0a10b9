"""A full match in the physics world: two named teams decide through the policy server, the body plays it.

`play_match` is what `examples/match.py` runs. Everything that can be wrong with the request (a team name,
a model file, the port, the HTML path, the length) is checked before the first physics step. Each robot is
a `PolicyClient` of one in-process `PolicyServer` that holds both teams' policies (the paper's client-server
loop); in sync mode (the default) the match is lock-step and the same seed replays the same match.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

import envs
from envs.field import check_team_size
from envs.pettingzoo_env import TEAM_NAMES
from envs.viewer import LiveViewer, MatchRecorder, check_writable, team_colour_map
from nao_wbc.mujoco_model import robot_prefix
from nao_wbc.squad import getup_figures

from .client import PolicyClient, act_all
from .serve import MODES, PolicyServer, resolve_policy

MAX_MINUTES = 60.0  # a longer request is almost certainly a typo (an hour of physics is ~30 min here)
RECORD_FPS = 25  # frames per simulated second in the HTML
# The body's figures a physics match adds to each team's statistics (`nao_wbc.squad.getup_figures`)
BODY_FIGURES = ("getups", "getup_success_rate", "getup_time_front_s", "getup_time_back_s", "referee_placements")


@dataclass
class MatchRequest:
    home: str = "mfac"  # blue, attacks +x: a method in models/ or a scripted team
    away: str = "formation"  # red
    minutes: float = 2.0  # simulated match length [min]
    seed: int = 0
    html: Path | None = Path("match.html")  # None: no recording
    live: bool = False  # also show the match in a live meshcat viewer
    mode: str = "sync"  # "sync" (lock-step, deterministic) or "realtime" (deadline per tick)
    port: int = 0  # 0: any free loopback port
    team_size: int = 4
    progress: bool = True


def check_request(req: MatchRequest) -> dict:
    """Resolve both teams and check every argument; raises ValueError saying what is wrong, before any physics."""
    if not (isinstance(req.minutes, (int, float)) and math.isfinite(req.minutes) and 0 < req.minutes <= MAX_MINUTES):
        raise ValueError(f"minutes must be in (0, {MAX_MINUTES:g}], got {req.minutes!r}")
    if req.mode not in MODES:
        raise ValueError(f"mode must be one of {list(MODES)}, got {req.mode!r}")
    check_team_size(req.team_size)
    policies = {TEAM_NAMES[0]: resolve_policy(req.home), TEAM_NAMES[1]: resolve_policy(req.away)}
    if req.html is not None:
        check_writable(req.html)
    return policies


def clock_text(time_s: float) -> str:
    """A match clock [s] as mm:ss."""
    minutes, seconds = divmod(int(time_s), 60)
    return f"{minutes:02d}:{seconds:02d}"


def _caption(req: MatchRequest, score, time_s: float) -> str:
    return f"{req.home} (blue) {score[0]} - {score[1]} {req.away} (red)   {clock_text(time_s)}"


def progress_text(req: MatchRequest, score, falls, time_s: float, length_s: float) -> str:
    """The progress line's news: simulated clock of the match length, the score, each team's falls (home first)."""
    return (f"sim {clock_text(time_s)} / {clock_text(length_s)} | {req.home} {score[0]}-{score[1]} {req.away} | "
            f"falls {falls[0]}-{falls[1]}")


def _match_progress(req: MatchRequest, match) -> str:
    n, tick_s, falls = req.team_size, match.world.tick_s, match.stats.falls[0]
    return progress_text(req, match.referee.score[0], (int(falls[:n].sum()), int(falls[n:].sum())),
                         match.referee.ticks[0] * tick_s, match.referee.match_ticks * tick_s)


def _progress_bar(req: MatchRequest, match) -> tqdm:
    """One line on stderr that updates in place (at most once a wall second): progress_text, a bar, wall times."""
    return tqdm(total=match.referee.match_ticks, desc=_match_progress(req, match), disable=not req.progress,
                file=sys.stderr, mininterval=1.0, dynamic_ncols=True,
                bar_format="{desc} |{bar:12}| wall {elapsed}<{remaining}")


def play_match(req: MatchRequest) -> dict:
    """Play the match; the statistics summary (envs.stats) with the score, and the HTML path if recorded."""
    policies = check_request(req)
    server = PolicyServer(policies, port=req.port, mode=req.mode, team_size=req.team_size)
    server.start()  # binds now: a port in use fails here, before the physics is built
    try:
        return _play(req, server)
    finally:
        server.stop()


def _play(req: MatchRequest, server: PolicyServer) -> dict:
    n = req.team_size
    match = envs.make_match("physics", team_size=n, seed=req.seed, match_length_s=60.0 * req.minutes)
    world = match.world
    colours = team_colour_map([robot_prefix(i) for i in range(n)], [robot_prefix(i) for i in range(n, 2 * n)])
    recorder = MatchRecorder(world.model, colours, fps=RECORD_FPS) if req.html is not None else None
    live = LiveViewer(world.model, colours) if req.live else None
    clients = [PolicyClient("127.0.0.1", server.port, robot_id=i % n, team=TEAM_NAMES[i // n]) for i in range(2 * n)]
    for policy in server.policies.values():
        if callable(getattr(policy, "reset", None)):
            policy.reset(req.seed)

    def record(data, time_s: float) -> None:
        caption = _caption(req, match.referee.score[0], time_s)
        if recorder is not None:
            recorder.add_frame(data, time_s, caption=caption)
        if live is not None:
            live.update(data, time_s, caption=caption)

    world.control_tick_listeners.append(record)
    try:
        observation = match.reset(seed=req.seed)
        with _progress_bar(req, match) as bar:
            for _ in range(match.referee.match_ticks):
                primitives = act_all(clients, observation[0])
                observation = match.step(primitives[None]).observation
                bar.set_description_str(_match_progress(req, match), refresh=False)
                bar.update()
    finally:
        for c in clients:
            c.close()
        if live is not None:
            live.close()
    summary = match.stats.summary(0)
    for t, team in enumerate(summary["teams"]):  # the body's: get-ups, and times the referee stood a robot up
        body = getup_figures(world.squad.records[t * n:(t + 1) * n])
        team.update({k: body[k] for k in BODY_FIGURES})
    summary["score"] = match.referee.score[0].tolist()
    summary["teams_named"] = [req.home, req.away]
    summary["default_commands"] = int(sum(c.defaults for c in clients))  # STAY for a late or missing command
    if recorder is not None:
        summary["html"] = str(recorder.save_html(req.html))
    return summary


def statistics_table(summary: dict) -> str:
    """The match statistics as a markdown table (teams) and the robots' mean distance to the ball."""
    home, away = summary["teams_named"]
    rows = [("goals", "goals_for", "{}"), ("ball control %", "ball_control_pct", "{:.1f}"),
            ("passes (completed / attempted)", None, None), ("passing accuracy %", "passing_accuracy_pct", "{:.1f}"),
            ("shots", "shots", "{}"), ("falls", "falls", "{}"), ("get-ups", "getups", "{}"),
            ("get-up time from the front / back (median) [s]", "getup_times", None),
            ("referee placements", "referee_placements", "{}")]
    out = [f"| | {home} (blue) | {away} (red) |", "|---|---|---|"]
    for label, key, fmt in rows:
        cells = []
        for team in summary["teams"]:
            if key is None:
                cells.append(f"{team['passes_completed']} / {team['passes_attempted']}")
            elif key == "getup_times":
                cells.append(" / ".join("-" if team.get(k) is None else f"{team[k]:.1f}"
                                        for k in ("getup_time_front_s", "getup_time_back_s")))
            else:
                v = team.get(key) if key in BODY_FIGURES else team[key]  # the physics world's only
                cells.append("-" if v is None else fmt.format(v))
        out.append(f"| {label} | {cells[0]} | {cells[1]} |")
    d = np.asarray(summary["mean_ball_distance_m"])
    n = len(d) // 2
    out.append("")
    out.append("mean distance to the ball [m], robots 0..{}: blue {} | red {}".format(
        n - 1, " ".join(f"{x:.2f}" for x in d[:n]), " ".join(f"{x:.2f}" for x in d[n:])))
    return "\n".join(out)
