"""The transfer ratio: a method's goal difference a minute in physics over the same in the tactical world.

    python -m tactics.transfer_ratio --physics results/transfer_mfac_physics_300s_kick_fixes.jsonl \
        --tactical results/evaluate_formation_300s.jsonl [--algo mfac] [--before OLD.jsonl] [--json]

Both files are `tactics.evaluate --rows-out` rows of side-balanced evaluations. A seed's two matches (one from
each side) share every draw of the world, so each world's samples are its seed pairs (`side_pairs`), and the
interval is a bootstrap over the pairs of both worlds. Where the tactical margin is zero or below in more than
2.5% of the resamples the ratio has no bounds, and the output says so. `--before` pairs the physics rows
seed by seed with an earlier physics run of the same seeds (after - before).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from tactics.evaluate import mean_ci95, side_pairs, signed_cell

RESAMPLES = 20_000
ROW_KEYS = {"algo", "goal_difference", "match_length_s"}  # what the ratio reads of a row


def read_rows(path: Path, algo: str | None = None) -> dict[str, list[dict]]:
    """{algo: rows in file order} from a rows file; a missing file or a line that is not a row is an error."""
    if not path.is_file():
        raise ValueError(f"{path}: no such rows file")
    rows: dict[str, list[dict]] = {}
    for n, line in enumerate(path.read_text().splitlines(), 1):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except json.JSONDecodeError as err:
            raise ValueError(f"{path}:{n}: not an evaluation row ({err})") from err
        missing = ROW_KEYS - set(row) if isinstance(row, dict) else ROW_KEYS
        if missing:
            raise ValueError(f"{path}:{n}: not an evaluation row (no {', '.join(sorted(missing))})")
        if algo is None or row["algo"] == algo:
            rows.setdefault(row["algo"], []).append(row)
    if algo is not None and algo not in rows:
        raise ValueError(f"{path}: no rows for {algo!r}")
    return rows


def per_minute_pairs(rows: list[dict]) -> np.ndarray:
    """Goal difference a minute of each seed pair (the rows of one side-balanced evaluation)."""
    lengths = {r["match_length_s"] for r in rows}
    if len(lengths) != 1:
        raise ValueError(f"rows of one evaluation have one match length, got {sorted(lengths)}")
    pairs = np.array(side_pairs(rows, "goal_difference"), dtype=float)
    if pairs.size < 2:
        raise ValueError(f"{len(rows)} rows make {pairs.size} seed pair(s); an interval needs two or more")
    return pairs * (60.0 / lengths.pop())


def transfer_ratio(physics_rows: list[dict], tactical_rows: list[dict], resamples: int = RESAMPLES,
                   seed: int = 0) -> dict:
    """{physics, tactical: mean_ci95 of the goal difference a minute over seed pairs; ratio (None where the
    tactical margin is <= 0); ratio_95: [low, high] (both None: unbounded, where the tactical margin is <= 0 in more
    than 2.5% of the resamples); tactical_at_or_below_zero: that share}."""
    phys, tac = per_minute_pairs(physics_rows), per_minute_pairs(tactical_rows)
    rng = np.random.default_rng(seed)
    p = phys[rng.integers(0, phys.size, (resamples, phys.size))].mean(axis=1)
    t = tac[rng.integers(0, tac.size, (resamples, tac.size))].mean(axis=1)
    positive = t > 0
    at_or_below = float(1.0 - positive.mean())
    ratios = np.where(positive, p / np.where(positive, t, 1.0), np.nan)
    # a tactical margin that reaches zero sends the ratio to either infinity: no interval then
    bounded = at_or_below <= 0.025
    low = float(np.nanpercentile(ratios, 2.5)) if bounded else None
    high = float(np.nanpercentile(ratios, 97.5)) if bounded else None
    return {"physics": mean_ci95(phys), "tactical": mean_ci95(tac),
            "ratio": float(phys.mean() / tac.mean()) if tac.mean() > 0 else None,
            "ratio_95": [low, high], "tactical_at_or_below_zero": at_or_below}


def seed_by_seed(after_rows: list[dict], before_rows: list[dict]) -> dict:
    """mean_ci95 of after - before goal difference a match over the seed pairs both runs played."""
    after, before = side_pairs(after_rows, "goal_difference"), side_pairs(before_rows, "goal_difference")
    if len(after) != len(before):
        raise ValueError(f"the two runs played {len(after)} and {len(before)} seed pairs; pair the same seeds")
    return mean_ci95([a - b for a, b in zip(after, before, strict=True)])


def describe(algo: str, r: dict, change: dict | None = None) -> str:
    low, high = r["ratio_95"]
    interval = "unbounded" if low is None else f"{low:.2f} to {high:.2f}"
    ratio = "-" if r["ratio"] is None else f"{r['ratio']:.2f}"
    line = (f"{algo}: physics {signed_cell(r['physics'], 3)} a minute ({r['physics']['n']} seed pairs), tactical "
            f"{signed_cell(r['tactical'], 3)} ({r['tactical']['n']}); transfer ratio {ratio}, bootstrap 95% {interval} "
            f"(tactical margin <= 0 in {100 * r['tactical_at_or_below_zero']:.0f}% of resamples)")
    if change is not None:
        line += f"; physics after - before {signed_cell(change)} a match by seed"
    return line


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tactics.transfer_ratio", description=__doc__.splitlines()[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--physics", type=Path, required=True, help="rows of the physics evaluation")
    parser.add_argument("--tactical", type=Path, required=True, help="rows of the tactical evaluation")
    parser.add_argument("--algo", default=None, help="one method (default: every method in the physics rows)")
    parser.add_argument("--before", type=Path, default=None, help="an earlier physics run of the same seeds")
    parser.add_argument("--resamples", type=int, default=RESAMPLES)
    parser.add_argument("--json", action="store_true", help="print one JSON object keyed by method last")
    args = parser.parse_args(argv)
    if args.resamples < 100:
        parser.error(f"--resamples must be at least 100, got {args.resamples}")
    try:
        physics = read_rows(args.physics, args.algo)
        tactical = read_rows(args.tactical, args.algo)
        before = read_rows(args.before, args.algo) if args.before else {}
        missing = sorted(set(physics) - set(tactical))
        if missing:
            raise ValueError(f"{args.tactical}: no rows for {', '.join(missing)}")
        out = {}
        for algo, rows in physics.items():
            out[algo] = transfer_ratio(rows, tactical[algo], args.resamples)
            change = seed_by_seed(rows, before[algo]) if algo in before else None
            if change is not None:
                out[algo]["after_minus_before"] = change
            print(describe(algo, out[algo], change))
    except ValueError as err:
        parser.error(str(err))
    if args.json:
        print(json.dumps(out, default=lambda x: None if isinstance(x, float) and not math.isfinite(x) else x))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
