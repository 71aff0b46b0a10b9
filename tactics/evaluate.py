"""Evaluate: python -m tactics.evaluate --algo A|all --opponent O --matches 50 --seed K [--json] [--crossplay].

Prints the paper's table (goals for and against, ball control %, passes completed, passing accuracy) plus
each robot's mean distance to the ball, every number a mean over matches with its 95% confidence interval
(Student t), as markdown; with --json the last line is one JSON object keyed by algorithm. Matches are
played side-balanced: half with the evaluated team as blue, half as red (a seeded coin toss decides each
match's opening kick-off, `envs.referee`). Each match lasts the env's default 600 s (3,000 decision ticks).
--crossplay adds a matrix: every method and scripted team against every other, goal difference of the row team.
--workers N plays N batches of matches at once on a local Ray, --ray-address on a cluster (`tactics.runner`);
the tables are the same to the bit as one worker's, because each match draws only from its own seeded streams.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np
from scipy import stats as scipy_stats

from envs import WORLDS, make_match
from envs.field import MAX_TEAM_SIZE, MIN_TEAM_SIZE
from envs.referee import MATCH_LENGTH_S
from envs.scripted import SCRIPTED_TEAMS
from tactics.checkpoint import ALGOS
from tactics.cli import parse_into, require
from tactics.match_loop import play_out
from tactics.runner import check_ray_address, run_jobs
from tactics.transfer import play_physics_matches

METRICS = ("goals_for", "goals_against", "goal_difference", "ball_control", "passes", "passes_attempted",
           "passing_accuracy")
JSON_METRICS = ("goals_for", "goals_against", "ball_control", "passes", "passing_accuracy")
PAPER_TABLE = {"dqn": (2.96, 74.3, 22.34, None), "ppo": (4.32, 82.9, 47.26, None),
               "hrl": (5.26, 88.2, 52.18, 84.6), "mfac": (5.93, 89.1, 60.72, 92.3)}


def play_batch(make_blue, make_red, seed: int, first_match: int, count: int, team_size: int = 4,
               match_length_s: float = MATCH_LENGTH_S, world: str = "tactical") -> list[dict]:
    """Matches first_match .. first_match + count - 1 of seed, blue vs red (makers of policies with act/reset);
    each match's statistics. A tactical match plays as it would in any batch (`envs.seeding`); physics match k
    is played alone, seeded seed + k (`tactics.transfer`). One job of the runner."""
    blue, red = make_blue(), make_red()
    if world == "physics":
        return play_physics_matches(blue, red, count, seed + first_match, team_size, match_length_s, progress=False)
    match = make_match("tactical", team_size=team_size, num_matches=count, seed=seed, match_length_s=match_length_s,
                       first_match=first_match)
    return play_out(match, match.reset(), blue, red, seed)


def match_row(summary: dict, side: int, team_size: int = 4) -> dict:
    """One match from one team's side: the table's numbers, and each of its robots' mean ball distance [m]."""
    team = summary["teams"][side]
    row = {"goals_for": team["goals_for"], "goals_against": team["goals_against"],
           "goal_difference": team["goals_for"] - team["goals_against"], "ball_control": team["ball_control_pct"],
           "passes": team["passes_completed"], "passes_attempted": team["passes_attempted"],
           "passing_accuracy": team["passing_accuracy_pct"]}
    distances = summary["mean_ball_distance_m"][side * team_size:(side + 1) * team_size]
    row.update({f"distance_R{k}": d for k, d in enumerate(distances)})
    return row


@dataclass(frozen=True)
class Evaluation:
    """A side-balanced evaluation: the team made by make_team() against make_opponent()'s, ceil(matches / 2)
    as blue, the rest as red. Both halves play the same match seeds, so each match's coin toss (and every other
    draw of the world) falls alike on both sides: over an even number of matches the team takes exactly half
    the opening kick-offs."""

    make_team: Callable
    make_opponent: Callable
    matches: int
    seed: int
    team_size: int = 4
    match_length_s: float = MATCH_LENGTH_S
    world: str = "tactical"

    def jobs(self, split: int) -> list[tuple[tuple, int]]:
        """(`play_batch` arguments, the side the team plays) for each batch: each side's matches in `split`
        batches of consecutive matches (physics: one match a batch)."""
        as_blue = math.ceil(self.matches / 2)
        jobs = []
        for side, count in ((0, as_blue), (1, self.matches - as_blue)):
            blue, red = (self.make_team, self.make_opponent) if side == 0 else (self.make_opponent, self.make_team)
            for first, size in batches(count, count if self.world == "physics" else split):
                jobs.append(((blue, red, self.seed, first, size, self.team_size, self.match_length_s, self.world),
                             side))
        return jobs

    def match_order(self) -> list[tuple[int, int]]:
        """(match index, the team's side) of each of `evaluate_all`'s rows for this evaluation, in their order."""
        as_blue = math.ceil(self.matches / 2)
        return [(k, 0) for k in range(as_blue)] + [(k, 1) for k in range(self.matches - as_blue)]


def side_pairs(rows: list[dict], key: str) -> list[float]:
    """Per match seed played from both sides, the mean of `key` over its two matches (the unpaired last one of
    an odd count is left out). The two halves replay the same seeds, so a seed's two matches share its kick-off
    toss and every draw of the world: the pairs, not the matches, are the independent samples."""
    half = len(rows) // 2
    first = math.ceil(len(rows) / 2)
    return [0.5 * (rows[k][key] + rows[first + k][key]) for k in range(half)]


def batches(count: int, split: int) -> list[tuple[int, int]]:
    """(first match, matches) of count consecutive matches cut into at most split near-equal batches."""
    pieces = max(1, min(split, count))
    edges = [round(k * count / pieces) for k in range(pieces + 1)]
    return [(a, b - a) for a, b in zip(edges, edges[1:], strict=False) if b > a]


def evaluate_all(evaluations: dict, workers: int = 1, address: str | None = None,
                 progress: bool = False) -> dict[str, list[dict]]:
    """{key: rows of `match_row` from the team's side} for {key: Evaluation}, every batch one job of the runner
    (`tactics.runner`): here with one worker, else on Ray, each side cut into enough batches to keep the workers
    busy. The rows, and so every table, are the same to the bit however the matches are split or run."""
    split = 1 if workers == 1 and address is None else math.ceil(workers / (2 * len(evaluations)))
    jobs = [(key, job) for key, e in evaluations.items() for job in e.jobs(split)]
    matches = sum(e.matches for e in evaluations.values())
    summaries = run_jobs(play_batch, [args for _, (args, _) in jobs], workers, address,
                         desc=f"{matches} matches", unit="batch", progress=progress)
    rows: dict[str, list[dict]] = {key: [] for key in evaluations}
    for (key, (_, side)), batch in zip(jobs, summaries, strict=True):
        rows[key] += [match_row(s, side, evaluations[key].team_size) for s in batch]
    return rows


def evaluate_against(make_team, make_opponent, matches: int, seed: int, team_size: int = 4,
                     match_length_s: float = MATCH_LENGTH_S, world: str = "tactical", workers: int = 1,
                     address: str | None = None) -> list[dict]:
    """Rows of `match_row` for the team made by make_team(), side-balanced (`Evaluation`)."""
    e = Evaluation(make_team, make_opponent, matches, seed, team_size, match_length_s, world)
    return evaluate_all({"team": e}, workers, address)["team"]


def mean_ci95(values) -> dict:
    """{mean, ci95 (half width, Student t), n} of the values that are not None."""
    x = np.array([v for v in values if v is not None], dtype=float)
    if x.size == 0:
        return {"mean": None, "ci95": None, "n": 0}
    half = float(scipy_stats.t.ppf(0.975, x.size - 1) * x.std(ddof=1) / math.sqrt(x.size)) if x.size > 1 else None
    return {"mean": float(x.mean()), "ci95": half, "n": int(x.size)}


def summarise(rows: list[dict]) -> dict:
    """{metric: mean_ci95} over the rows' every metric."""
    return {key: mean_ci95([r[key] for r in rows]) for key in rows[0]}


def signed_cell(stat: dict, digits: int = 2) -> str:
    """A goal difference's cell: "+1.23 ± 0.45" (no interval from a single value)."""
    return f"{stat['mean']:+.{digits}f}" + (f" ± {stat['ci95']:.{digits}f}" if stat["ci95"] is not None else "")


def cell(stat: dict, digits: int = 2, unit: str = "") -> str:
    if stat["mean"] is None:
        return "-"
    ci = f" ± {stat['ci95']:.{digits}f}" if stat["ci95"] is not None else ""
    return f"{stat['mean']:.{digits}f}{unit}{ci}"


def results_table(tables: dict[str, dict], opponent: str, matches: int, seed: int,
                  match_length_s: float = MATCH_LENGTH_S) -> str:
    """The paper's table as markdown, one row per algorithm, and the per-robot distance table."""
    lines = [f"Against `{opponent}`, {matches} matches of {match_length_s:.0f} s each (side-balanced), seed {seed}; "
             "mean ± 95% CI.", "",
             "| Method | Goals for | Goals against | Goal difference | Ball control | Passes | Passing accuracy |",
             "|---|---|---|---|---|---|---|"]
    for algo, t in tables.items():
        lines.append(f"| {algo} | {cell(t['goals_for'])} | {cell(t['goals_against'])} | "
                     f"{cell(t['goal_difference'])} | {cell(t['ball_control'], 1, '%')} | {cell(t['passes'])} | "
                     f"{cell(t['passing_accuracy'], 1, '%')} |")
    robots = sorted(k for k in next(iter(tables.values())) if k.startswith("distance_R"))
    lines += ["", "Mean distance to the ball [m]:", "",
              "| Method | " + " | ".join(r.replace("distance_", "") for r in robots) + " |",
              "|---|" + "---|" * len(robots)]
    for algo, t in tables.items():
        lines.append(f"| {algo} | " + " | ".join(cell(t[r], 3) for r in robots) + " |")
    return "\n".join(lines)


def crossplay_matrix(teams: dict, matches: int, seed: int, match_length_s: float = MATCH_LENGTH_S,
                     workers: int = 1, address: str | None = None, progress: bool = False,
                     team_size: int = 4) -> tuple[str, dict]:
    """Every team against every other (side-balanced); markdown and {row: {column: goal difference stat}}."""
    names = list(teams)
    pairs = {(a, b): Evaluation(teams[a], teams[b], matches, seed, team_size, match_length_s)
             for i, a in enumerate(names) for b in names[i:]}
    rows = evaluate_all(pairs, workers, address, progress)
    grid: dict[str, dict] = {a: {} for a in names}
    for (a, b), pair_rows in rows.items():
        stat = mean_ci95([r["goal_difference"] for r in pair_rows])
        grid[a][b] = stat
        if b != a:
            grid[b][a] = {**stat, "mean": -stat["mean"]}
    lines = [f"Goal difference of the row team, {matches} side-balanced matches per pair, seed {seed}:", "",
             "| | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    for a in names:
        lines.append(f"| {a} | " + " | ".join(cell(grid[a][b], 1) for b in names) + " |")
    return "\n".join(lines), grid


@dataclass
class EvaluateArgs:
    """What to evaluate."""

    algo: str = "all"
    """method to evaluate (its shipped model, models/<algo>/), a checkpoint path, or all"""
    opponent: str = "formation"
    """scripted team to play"""
    matches: int = 50
    """matches per method, half on each side"""
    seed: int = 0
    """seeds the matches"""
    json: bool = False
    """print one JSON object keyed by algorithm on the last line"""
    crossplay: bool = False
    """also play every method and scripted team against every other"""
    crossplay_matches: int = 10
    """matches per cross-play pair"""
    stochastic: bool = False
    """sample primitives and options instead of taking the most likely"""
    match_length_s: float = MATCH_LENGTH_S
    """length of each match [s] (the default is the env's; shorter only for quick checks)"""
    world: str = "tactical"
    """tactical (batched, fast) or physics (MuJoCo, 8 NAOs: about 21 s per simulated minute; use fewer, shorter
    matches, e.g. --matches 4 --match-length-s 60)"""
    team_size: int = 4
    """robots a side, for both teams (the field scales with sqrt(N / 4)); every method plays any N zero-shot"""
    workers: int = 1
    """matches played at once: 1 plays them here; more start a local Ray with that many CPUs (tactics.runner);
    the results are the same to the bit"""
    ray_address: str = ""
    """host:port of a Ray cluster's head (or auto) to play the matches on; --workers then says how many ways to
    split them"""
    rows_out: str = ""
    """write every match's numbers, one JSON line a match (method, match, side), to this file"""

    def __post_init__(self):
        for name in ("matches", "crossplay_matches", "workers"):
            require(getattr(self, name) > 0, name, "a positive integer", getattr(self, name))
        require(self.match_length_s > 0, "match_length_s", "a positive number of seconds", self.match_length_s)
        require(MIN_TEAM_SIZE <= self.team_size <= MAX_TEAM_SIZE, "team_size",
                f"a whole number from {MIN_TEAM_SIZE} to {MAX_TEAM_SIZE}", self.team_size)
        check_ray_address(self.ray_address or None)
        if self.rows_out:  # before the matches, not after them
            require(Path(self.rows_out).resolve().parent.is_dir(), "rows_out", "a file in an existing folder",
                    self.rows_out)


def evaluate_main(args: EvaluateArgs) -> dict:
    from tactics.policy import load_policy

    if args.opponent not in SCRIPTED_TEAMS:
        raise SystemExit(f"unknown opponent {args.opponent!r}; choose one of {list(SCRIPTED_TEAMS)}")
    if args.world not in WORLDS:
        raise SystemExit(f"unknown world {args.world!r}; choose one of {list(WORLDS)}")
    algos = list(ALGOS) if args.algo == "all" else [args.algo]
    try:
        makers = {a: partial(load_policy, a, deterministic=not args.stochastic) for a in algos}
        for make in makers.values():
            make()
    except (ValueError, OSError) as err:
        raise SystemExit(f"cannot load {args.algo!r}: {err}") from err
    address = args.ray_address or None
    evaluations = {a: Evaluation(make, partial(load_policy, args.opponent), args.matches, args.seed, args.team_size,
                                 args.match_length_s, args.world) for a, make in makers.items()}
    rows = evaluate_all(evaluations, args.workers, address, True)
    tables = {a: summarise(r) for a, r in rows.items()}
    if args.rows_out:
        write_rows(args.rows_out, rows, evaluations, args)
    print(f"World: {args.world}, {args.team_size} v {args.team_size}.")
    if args.world == "physics":
        print("Physics match k is seeded seed + k and varies with it (`envs.variation`); the two halves of a "
              "side-balanced evaluation replay the same seeds with the sides swapped, so the matches come in pairs "
              "and the intervals below, which treat them as independent, overstate what they show; the goal "
              "difference over the pairs follows the table.")
    print(results_table(tables, args.opponent, args.matches, args.seed, args.match_length_s))
    if args.world == "physics" and args.matches >= 4:
        print()
        print(f"Goal difference a match over the {args.matches // 2} seeds played from both sides (each seed's two "
              "matches averaged; mean ± 95% CI):")
        print()
        for a, r in rows.items():
            print(f"- {a}: {signed_cell(mean_ci95(side_pairs(r, 'goal_difference')))}")
    if args.crossplay:
        teams = {**makers, **{name: partial(load_policy, name) for name in SCRIPTED_TEAMS}}
        print()
        print(crossplay_matrix(teams, args.crossplay_matches, args.seed, args.match_length_s, args.workers, address,
                               True, args.team_size)[0])
    result = {a: {k: {"mean": t[k]["mean"], "ci95": t[k]["ci95"]} for k in t} for a, t in tables.items()}
    if args.json:
        print(json.dumps(result))
    return tables


def write_rows(path: str, rows: dict[str, list[dict]], evaluations: dict, args: EvaluateArgs) -> None:
    """Every match's row as one JSON line: the method, the world, the opponent, the match's index and seed
    offset, the side the method played, and the table's numbers (for paired or per-match analyses)."""
    with open(path, "w") as out:
        for algo, algo_rows in rows.items():
            for (match, side), row in zip(evaluations[algo].match_order(), algo_rows, strict=True):
                out.write(json.dumps({"algo": algo, "world": args.world, "opponent": args.opponent,
                                      "seed": args.seed, "match": match, "side": side,
                                      "match_length_s": args.match_length_s, **row}) + "\n")


def main(argv: list[str] | None = None) -> None:
    choices = {"opponent": tuple(SCRIPTED_TEAMS), "world": WORLDS}
    evaluate_main(parse_into(EvaluateArgs, __doc__.splitlines()[0], argv, choices, prog="python -m tactics.evaluate"))


if __name__ == "__main__":
    main()
