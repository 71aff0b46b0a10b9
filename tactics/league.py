"""League: python -m tactics.league [--teams all] [--checkpoints NAME=PATH,...] [--matches 20] --out DIR.

A round robin in the tactical world: every pair of teams (the shipped methods, the scripted teams and any
chosen checkpoints) plays --matches side-balanced matches of 600 s, through the runner (`tactics.runner`:
--workers, --ray-address). Ratings are fitted with openskill's Plackett-Luce model (Weng and Lin's Bayesian
approximation, the maintained successor of TrueSkill: a mean and an uncertainty per team, draws allowed),
one update per match, the matches taken round by round (match k of every pair, then match k + 1) so that no
pair's matches all come first. The order and the matches are fixed by --seed, so a seed gives the same table.
Each rating is shown with its 95% interval (mu ± 1.96 sigma); teams are ranked by mu - 3 sigma, openskill's
conservative ordinal. Writes DIR/league.md and DIR/league.json; --results FILE also puts the table into FILE
between the markers `<!-- league:begin -->` and `<!-- league:end -->` (RESULTS.md).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import partial
from pathlib import Path

from openskill.models import PlackettLuce

from envs.scripted import SCRIPTED_TEAMS
from tactics.checkpoint import ALGOS
from tactics.cli import parse_into, parse_named_paths, require
from tactics.evaluate import Evaluation, evaluate_all
from tactics.report import replace_section
from tactics.runner import check_ray_address

MIN_MATCHES_PER_TEAM = 20  # every rating is backed by at least this many matches
Z95 = 1.959964


@dataclass
class LeagueArgs:
    """Who plays in the league."""

    out: str
    """directory for league.md and league.json"""
    teams: str = "all"
    """shipped methods and scripted teams, separated by commas, or all (every one of both)"""
    checkpoints: str = ""
    """more teams: NAME=PATH of a checkpoint, separated by commas"""
    matches: int = 20
    """matches per pair, half on each side"""
    seed: int = 0
    """seeds the matches"""
    results: str = ""
    """a markdown file to put the ranked table into, between its league markers (e.g. RESULTS.md)"""
    workers: int = 1
    """matches played at once (tactics.runner)"""
    ray_address: str = ""
    """host:port of a Ray cluster's head (or auto)"""

    def __post_init__(self):
        known = (*ALGOS, *SCRIPTED_TEAMS)
        self.names = list(known) if self.teams == "all" else [t.strip() for t in self.teams.split(",")]
        for name in self.names:
            require(name in known, "teams", f"teams from {list(known)} or all", name)
        self.extras = parse_named_paths(self.checkpoints, "checkpoints")
        clash = set(self.extras) & set(self.names)
        require(not clash, "checkpoints", "names no shipped or scripted team already has", sorted(clash))
        entrants = len(self.names) + len(self.extras)
        require(entrants >= 2, "teams", "at least two teams", entrants)
        require(self.matches > 0 and self.matches * (entrants - 1) >= MIN_MATCHES_PER_TEAM, "matches",
                f"enough that every team plays at least {MIN_MATCHES_PER_TEAM} matches "
                f"(>= {-(-MIN_MATCHES_PER_TEAM // (entrants - 1))} per pair with {entrants} teams)", self.matches)
        require(self.workers > 0, "workers", "a positive integer", self.workers)
        if self.results:
            require(Path(self.results).is_file(), "results", "an existing markdown file", self.results)
        check_ray_address(self.ray_address or None)


def match_outcomes(rows: dict[tuple[str, str], list[dict]], matches: int) -> list[tuple[str, str, int]]:
    """(team, opponent, goal difference) of every match, round by round: match k of every pair, then k + 1."""
    return [(a, b, pair_rows[k]["goal_difference"]) for k in range(matches) for (a, b), pair_rows in rows.items()]


def fit_ratings(teams: list[str], outcomes: list[tuple[str, str, int]]) -> dict[str, dict]:
    """{team: mu, sigma, 95% interval, ordinal, matches, wins, draws, losses, goal difference per match}."""
    model = PlackettLuce()
    rating = {t: model.rating(name=t) for t in teams}
    record = {t: {"matches": 0, "wins": 0, "draws": 0, "losses": 0, "goal_difference": 0} for t in teams}
    for a, b, gd in outcomes:
        ranks = [1, 1] if gd == 0 else ([1, 2] if gd > 0 else [2, 1])
        [[rating[a]], [rating[b]]] = model.rate([[rating[a]], [rating[b]]], ranks=ranks)
        for team, diff in ((a, gd), (b, -gd)):
            r = record[team]
            r["matches"] += 1
            r["goal_difference"] += diff
            r["wins" if diff > 0 else "losses" if diff < 0 else "draws"] += 1
    fitted = {}
    for t in teams:
        mu, sigma = rating[t].mu, rating[t].sigma
        fitted[t] = {"mu": mu, "sigma": sigma, "ci95": [mu - Z95 * sigma, mu + Z95 * sigma],
                     "ordinal": rating[t].ordinal(), **record[t],
                     "goal_difference_per_match": record[t]["goal_difference"] / max(record[t]["matches"], 1)}
    return dict(sorted(fitted.items(), key=lambda item: -item[1]["ordinal"]))


def league_table(fitted: dict[str, dict], matches: int, seed: int) -> str:
    lines = [f"Round robin, {matches} side-balanced matches of 600 s per pair (tactical world, match seed {seed}); "
             "openskill Plackett-Luce ratings (start 25 ± 8.3), 95% interval mu ± 1.96 sigma, ranked by mu - 3 sigma.",
             "", "| Rank | Team | Rating | 95% interval | Matches | W-D-L | Goal difference per match |",
             "|---|---|---|---|---|---|---|"]
    for rank, (team, f) in enumerate(fitted.items(), 1):
        lines.append(f"| {rank} | {team} | {f['mu']:.1f} | {f['ci95'][0]:.1f} to {f['ci95'][1]:.1f} | "
                     f"{f['matches']} | {f['wins']}-{f['draws']}-{f['losses']} | "
                     f"{f['goal_difference_per_match']:+.2f} |")
    return "\n".join(lines)


def league_main(a: LeagueArgs) -> dict:
    from tactics.policy import load_policy

    makers = {**{name: partial(load_policy, name) for name in a.names},
              **{name: partial(load_policy, path) for name, path in a.extras.items()}}
    teams = list(makers)
    pairs = {(x, y): Evaluation(makers[x], makers[y], a.matches, a.seed)
             for i, x in enumerate(teams) for y in teams[i + 1:]}
    print(f"League: {len(teams)} teams, {len(pairs)} pairs, {len(pairs) * a.matches} matches")
    rows = evaluate_all(pairs, a.workers, a.ray_address or None, progress=True)
    fitted = fit_ratings(teams, match_outcomes(rows, a.matches))
    text = league_table(fitted, a.matches, a.seed)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "league.md").write_text(text + "\n")
    (out / "league.json").write_text(json.dumps(fitted, indent=2))
    if a.results:
        replace_section(Path(a.results), "league", text)
    print(text)
    return fitted


def main(argv: list[str] | None = None) -> None:
    league_main(parse_into(LeagueArgs, __doc__.splitlines()[0], argv, prog="python -m tactics.league"))


if __name__ == "__main__":
    main()
