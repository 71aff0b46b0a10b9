"""Team size: python -m tactics.scaling --team-sizes 2-11 [--algo all] [--extra NAME=PATH,...] --out DIR.

The paper's scale claim, tested: every method against `formation` of the same size at every N, side-balanced
matches of 600 s in the tactical world (the field scales with sqrt(N / 4); the features have one size at every
N, so a method trained at 4 v 4 plays any N zero-shot). --extra adds checkpoints under a name of their own
(a model trained at 8 v 8, say). Writes DIR/scaling.md (goal difference per robot, and per match, mean ± 95%
CI, one row per method), DIR/scaling.json and DIR/scaling.png (goal difference per robot against N, one line
per method, the intervals as bars); --results FILE also puts the tables into FILE between the markers
`<!-- scaling:begin -->` and `<!-- scaling:end -->` (RESULTS.md). The matches run through the runner
(`tactics.runner`: --workers, --ray-address).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from envs.field import MAX_TEAM_SIZE, MIN_TEAM_SIZE  # noqa: E402
from tactics.checkpoint import ALGOS  # noqa: E402
from tactics.cli import parse_into, parse_named_paths, parse_numbers, require  # noqa: E402
from tactics.evaluate import Evaluation, evaluate_all, mean_ci95, signed_cell  # noqa: E402
from tactics.plots import LABELS  # noqa: E402
from tactics.report import replace_section  # noqa: E402
from tactics.runner import check_ray_address  # noqa: E402


@dataclass
class ScalingArgs:
    """What to scale."""

    out: str
    """directory for scaling.md, scaling.json and scaling.png"""
    team_sizes: str = "2-11"
    """robots a side: a range 2-11 or a list 2,3,5,7,11"""
    algo: str = "all"
    """shipped methods, separated by commas, or all"""
    extra: str = ""
    """more teams: NAME=PATH of a checkpoint, separated by commas"""
    opponent: str = "formation"
    """scripted team of the same size to play"""
    matches: int = 50
    """matches per method and size, half on each side"""
    seed: int = 0
    """seeds the matches"""
    workers: int = 1
    """matches played at once (tactics.runner)"""
    ray_address: str = ""
    """host:port of a Ray cluster's head (or auto)"""
    results: str = ""
    """a markdown file to put the tables into, between its scaling markers (e.g. RESULTS.md)"""

    def __post_init__(self):
        if self.results:
            require(Path(self.results).is_file(), "results", "an existing markdown file", self.results)
        self.sizes = parse_numbers(self.team_sizes, "team-sizes")
        for n in self.sizes:
            require(MIN_TEAM_SIZE <= n <= MAX_TEAM_SIZE, "team_sizes",
                    f"team sizes from {MIN_TEAM_SIZE} to {MAX_TEAM_SIZE}", n)
        self.algos = list(ALGOS) if self.algo == "all" else [a.strip() for a in self.algo.split(",")]
        for a in self.algos:
            require(a in ALGOS, "algo", f"methods from {list(ALGOS)} or all", a)
        self.extras = parse_named_paths(self.extra, "extra")
        require(self.matches > 0, "matches", "a positive integer", self.matches)
        require(self.workers > 0, "workers", "a positive integer", self.workers)
        check_ray_address(self.ray_address or None)


def scaling_table(stats: dict[str, dict[int, dict]], sizes: list[int], opponent: str, matches: int,
                  seed: int) -> str:
    """Markdown: goal difference per robot, then per match, per team (rows) and size (columns)."""
    head = "| Team | " + " | ".join(f"{n} v {n}" for n in sizes) + " |"
    rule = "|---|" + "---|" * len(sizes)
    lines = [f"Against `{opponent}` of the same size, {matches} side-balanced matches of 600 s per cell, match seed "
             f"{seed}, tactical world; mean ± 95% CI.", "", "Goal difference per robot (a match's goal difference over "
             "N):", "", head, rule]
    for key in ("per_robot", "per_match"):
        if key == "per_match":
            lines += ["", "Goal difference per match:", "", head, rule]
        for team, by_size in stats.items():
            cells = [signed_cell(by_size[n][key]) for n in sizes]
            lines.append(f"| {LABELS.get(team, team)} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def scaling_plot(stats: dict[str, dict[int, dict]], sizes: list[int], path: Path) -> None:
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for k, (team, by_size) in enumerate(stats.items()):
        mean = [by_size[n]["per_robot"]["mean"] for n in sizes]
        ci = [by_size[n]["per_robot"]["ci95"] or 0.0 for n in sizes]
        shift = (k - (len(stats) - 1) / 2) * 0.06  # keep the bars of one N apart
        ax.errorbar([n + shift for n in sizes], mean, yerr=ci, marker="o", capsize=3, label=LABELS.get(team, team))
    ax.axhline(0.0, color="grey", lw=0.8)
    ax.set_xlabel("robots a side (N)")
    ax.set_ylabel("goal difference per robot per match")
    ax.set_xticks(sizes)
    ax.set_title("Against formation at N v N (the shipped methods were trained at 4 v 4)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def scaling_main(a: ScalingArgs) -> dict:
    from tactics.policy import load_policy

    teams = {**{algo: partial(load_policy, algo) for algo in a.algos},
             **{name: partial(load_policy, path) for name, path in a.extras.items()}}
    evaluations = {(team, n): Evaluation(make, partial(load_policy, a.opponent), a.matches, a.seed, team_size=n)
                   for team, make in teams.items() for n in a.sizes}
    rows = evaluate_all(evaluations, a.workers, a.ray_address or None, progress=True)
    stats = {team: {n: {"per_match": mean_ci95([r["goal_difference"] for r in rows[(team, n)]]),
                        "per_robot": mean_ci95([r["goal_difference"] / n for r in rows[(team, n)]])}
                    for n in a.sizes} for team in teams}
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    text = scaling_table(stats, a.sizes, a.opponent, a.matches, a.seed)
    (out / "scaling.md").write_text(text + "\n")
    (out / "scaling.json").write_text(json.dumps({t: {str(n): s for n, s in by.items()} for t, by in stats.items()},
                                                 indent=2))
    scaling_plot(stats, a.sizes, out / "scaling.png")
    if a.results:
        replace_section(Path(a.results), "scaling", text)
    print(text)
    return stats


def main(argv: list[str] | None = None) -> None:
    from envs.scripted import SCRIPTED_TEAMS

    scaling_main(parse_into(ScalingArgs, __doc__.splitlines()[0], argv, {"opponent": tuple(SCRIPTED_TEAMS)},
                            prog="python -m tactics.scaling"))


if __name__ == "__main__":
    main()
