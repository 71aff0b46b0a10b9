"""The league (`tactics.league`): ratings that follow the results, a reproducible round robin of the scripted
teams written into a results page between its markers, and refusals of leagues that cannot back a rating."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tactics.league import LeagueArgs, fit_ratings, league_main, main
from tactics.report import replace_section


def test_ratings_follow_the_results_and_draws_keep_teams_level():
    outcomes = [("a", "b", 2), ("b", "c", 1), ("a", "c", 3)] * 10
    fitted = fit_ratings(["c", "b", "a"], outcomes)
    assert list(fitted) == ["a", "b", "c"]  # ranked, whatever order the teams came in
    assert fitted["a"]["wins"] == 20 and fitted["c"]["losses"] == 20 and fitted["b"]["matches"] == 20
    low, high = fitted["a"]["ci95"]
    assert low < fitted["a"]["mu"] < high and fitted["a"]["sigma"] < 8.34  # 30 matches made it surer than at start
    level = fit_ratings(["x", "y"], [("x", "y", 0)] * 20)
    assert level["x"]["mu"] == pytest.approx(level["y"]["mu"]) and level["x"]["draws"] == 20


def test_a_league_of_the_scripted_teams_is_reproducible_and_lands_in_the_page(tmp_path):
    page = tmp_path / "RESULTS.md"
    page.write_text("# Results\n\n<!-- league:begin -->\nold table\n<!-- league:end -->\n\nAfter.\n")
    args = dict(teams="static,chaser,formation", matches=10, seed=2, results=str(page))
    first = league_main(LeagueArgs(out=str(tmp_path / "a"), **args))
    again = league_main(LeagueArgs(out=str(tmp_path / "b"), **args))
    assert first == again  # the same seed, the same table
    assert list(first)[-1] == "static" and all(f["matches"] == 20 for f in first.values())
    text = page.read_text()
    assert "old table" not in text and "| 3 | static |" in text and text.endswith("<!-- league:end -->\n\nAfter.\n")
    assert json.loads((tmp_path / "a" / "league.json").read_text()) == json.loads(json.dumps(first))


def test_a_page_without_markers_is_left_as_it_was(tmp_path):
    page = tmp_path / "RESULTS.md"
    page.write_text("no markers here\n")
    with pytest.raises(ValueError, match="<!-- league:begin -->"):
        replace_section(page, "league", "table")
    assert page.read_text() == "no markers here\n"


def test_leagues_that_cannot_back_every_rating_are_refused(capsys, tmp_path):
    for argv, says in ((["--teams", "chaser,formation", "--matches", "10"], "at least 20 matches"),
                       (["--teams", "chaser,barcelona"], "teams from"),
                       (["--teams", "chaser"], "at least two teams"),
                       (["--checkpoints", "x=missing.pt"], "--checkpoints x: no checkpoint file at missing.pt")):
        with pytest.raises(SystemExit) as exit_info:
            main(["--out", str(tmp_path), *argv])
        assert exit_info.value.code == 2 and says in capsys.readouterr().err


def test_the_league_opponent_draws_a_member_per_match_reproducibly_and_takes_in_snapshots():
    from envs import make_match
    from envs.actions import ACTION_COUNT
    from tactics.policy import shipped_policy
    from tactics.team_env import LEAGUE_SNAPSHOTS, LeagueOpponents

    obs = make_match("tactical", num_matches=12, seed=0).reset()[:, 4:].reshape(48, -1)
    league, twin = LeagueOpponents(seed=5), LeagueOpponents(seed=5)
    primitives = league.act(obs)
    assert primitives.shape == (48,) and set(primitives) <= set(range(ACTION_COUNT))  # PASS included
    np.testing.assert_array_equal(twin.act(obs), primitives)
    np.testing.assert_array_equal(twin.member_of_match, league.member_of_match)
    assert len(league.members) == 8 and len(set(league.member_of_match)) > 3  # scripted and shipped, mixed
    for _ in range(LEAGUE_SNAPSHOTS + 2):
        league.add_snapshot(shipped_policy("ppo"))
    assert len(league.snapshots) == LEAGUE_SNAPSHOTS and league.member_of_match is None  # drawn afresh
    league.act(obs)
    assert league.member_of_match.max() < 8 + LEAGUE_SNAPSHOTS


def test_training_against_the_league_adds_the_runs_checkpoints_to_it(tmp_path):
    from tactics.train import TrainArgs, train

    learner = train(TrainArgs(algo="ppo", opponent="league", steps=8_192, seed=0, out=str(tmp_path / "run"),
                              matches=4, checkpoint_every=4_096, eval_every=0, progress=False))
    league = learner.env.soccer.opponent
    assert len(league.snapshots) == 2  # at 4096 and 8192 agent-steps, fewer than it keeps
    assert (tmp_path / "run" / "model.pt").is_file()
