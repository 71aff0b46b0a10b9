"""The fidelity report: bad input is named before any simulation; figures pair the worlds; a tiny real run."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.stats import binom

from envs.fidelity import (
    KINDS,
    KickTrace,
    PlayTrace,
    Report,
    _layout_rng,
    figures,
    main,
    markdown,
    parse_kinds,
    pass_layout,
    rate_ratio_interval,
    shot_layout,
)
from envs.field import field_for_team_size


@pytest.mark.parametrize("argv, message", [
    (["--scenarios", "0"], "--scenarios must be a positive count"),
    (["--kinds", "shots,penalties"], "unknown scenario kind(s) ['penalties']"),
    (["--match-s", "nan"], "--match-s must be a positive number"),
    (["--matches", "0"], "--matches must be a positive count"),
    (["--out", "/no/such/folder/f.md"], "does not exist"),
])
def test_bad_input_is_named_before_any_simulation(argv, message, capsys):
    with pytest.raises(SystemExit):
        main(argv)
    assert message in capsys.readouterr().err


def test_kinds_parse_in_order_and_need_one():
    assert parse_kinds("duels, shots") == ("duels", "shots")
    with pytest.raises(ValueError, match="choose from"):
        parse_kinds(" , ")
    assert set(KINDS) == {"shots", "passes", "duels", "matches"}


def test_a_scenario_is_the_same_for_a_seed_and_differs_between_seeds():
    f = field_for_team_size(4)
    a, b, c = (shot_layout(_layout_rng(s, "shots", 3), f) for s in (0, 0, 1))
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    assert not np.array_equal(a[2], c[2])
    xy, heading, ball = pass_layout(_layout_rng(0, "passes", 0), field_for_team_size(4))
    assert 1.0 - 0.5 <= math.dist(xy[1], ball) <= 4.0 + 0.5  # the receiver 1-4 m out (clipped to the pitch)


def test_figures_pair_the_worlds_with_their_ratio():
    plays = {"tactical": [PlayTrace(seconds=60, robots=8, goals=2, falls=0, possession_changes=10)],
             "physics": [PlayTrace(seconds=120, robots=8, goals=1, falls=4, possession_changes=30)]}
    kicks = {"tactical": [KickTrace(kicked=True, touch_s=2.0, goal=True, ball_after_kick=[[0, 0], [1, 0], [2, 0]])],
             "physics": [KickTrace(kicked=True, touch_s=3.0, goal=False, ball_after_kick=[[0, 0.3], [1, 0], [3, 0]])]}
    figs = figures(Report(kicks={"shots": kicks}, plays={"matches": plays}))
    goals = figs["goals per minute"]
    assert {k: goals[k] for k in ("tactical", "physics", "ratio")} == {"tactical": 2.0, "physics": 0.5, "ratio": 0.25}
    assert goals["counts"] == {"tactical": 2, "physics": 1}
    low, high = goals["ratio_95"]
    assert 0.0 < low < 0.25 < high  # three events: the interval is wide, and holds the ratio
    assert figs["possession changes per minute"]["ratio"] == pytest.approx(1.5)
    assert figs["falls per robot-minute"]["physics"] == pytest.approx(4 / 16)
    assert math.isnan(figs["falls per robot-minute"]["ratio"])  # no falls in the tactical world: no ratio
    assert figs["shots: time to first touch [s]"]["ratio"] == pytest.approx(1.5)
    assert figs["ball position error 1 s after a kick [m] (median)"]["physics"] == pytest.approx(0.3)
    assert figs["ball position error 5 s after a kick [m] (median)"]["physics"] == pytest.approx(1.0)
    matches_only = figures(Report(plays={"matches": plays}))
    assert not [name for name in matches_only if "after a kick" in name]  # no kicks played: no kick figures


def test_the_rate_ratio_interval_is_exact_and_narrows_with_more_events():
    # equal minutes, 6 tactical and 19 physics events: the physics share p of the 25 is binomial, and at each bound
    # of the ratio p / (1 - p) the chance of a count at least (at most) as far out is 2.5% (Clopper-Pearson)
    low, high = rate_ratio_interval(6, 20.0, 19, 20.0)
    p_low, p_high = low / (1 + low), high / (1 + high)
    assert binom.sf(18, 25, p_low) == pytest.approx(0.025, rel=1e-6)
    assert binom.cdf(19, 25, p_high) == pytest.approx(0.025, rel=1e-6)
    assert low < 19 / 6 < high
    wide, narrow = rate_ratio_interval(3, 10.0, 3, 10.0), rate_ratio_interval(300, 10.0, 300, 10.0)
    assert wide[0] < narrow[0] < 1.0 < narrow[1] < wide[1]
    assert rate_ratio_interval(10, 5.0, 10, 10.0) == pytest.approx(tuple(0.5 * x for x in rate_ratio_interval(
        10, 10.0, 10, 10.0)))  # twice the physics minutes for the same events: half the rate
    assert rate_ratio_interval(0, 10.0, 4, 10.0)[1] == math.inf  # no tactical events: no upper bound
    assert rate_ratio_interval(4, 10.0, 0, 10.0)[0] == 0.0


def test_the_report_names_only_the_kinds_it_played():
    text = markdown({}, "python -m envs.fidelity --kinds matches", 50, 0, 600.0, ("matches",))
    assert "of 600 s" in text and "scenarios" not in text and "of each" not in text
    assert ", 3 of each, of 600 s" in markdown({}, "", 50, 0, 600.0, ("matches",), matches=3)
    text = markdown({}, "python -m envs.fidelity --kinds shots,duels", 50, 0, 600.0, ("shots", "duels"))
    assert "50 seeded scenarios of each kind (shots, duels)" in text and "4 v 4 matches" not in text


def test_a_tiny_run_writes_the_report_and_one_json_object_per_figure(tmp_path, capsys):
    out = tmp_path / "fidelity.md"
    assert main(["--scenarios", "1", "--kinds", "shots", "--out", str(out), "--json", "--no-progress"]) == 0
    figs = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert set(figs["shots: kicked [share]"]) == {"tactical", "physics", "ratio"}
    assert figs["shots: kicked [share]"]["tactical"] == 1.0  # a lone shooter behind the ball kicks it
    assert "| shots: scored [share] |" in out.read_text()
