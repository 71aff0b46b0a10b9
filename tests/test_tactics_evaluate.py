"""Evaluation: confidence intervals, side-balanced rows, the table and JSON of the shipped models, cross-play."""

from __future__ import annotations

import json

import numpy as np
import pytest

from envs.actions import Action
from envs.field import KICKOFF_BALL_GAP_M
from envs.observation import ObservationLayout, team_size_of
from envs.scripted import scripted_team
from envs.variation import KICK_OFF_JITTER_M
from nao_wbc.primitives import Primitive
from tactics.checkpoint import ALGOS
from tactics.evaluate import (
    JSON_METRICS,
    EvaluateArgs,
    crossplay_matrix,
    evaluate_against,
    evaluate_main,
    match_row,
    mean_ci95,
    side_pairs,
)
from tactics.policy import load_policy, shipped_policy_path


def test_confidence_interval_by_hand():
    # mean 2, sample std 1, n = 4: half width t(0.975, 3) * 1 / 2 = 3.182 / 2
    stat = mean_ci95([1.0, 2.0, 3.0, 2.0 + 0.0] + [None])
    assert stat["n"] == 4 and stat["mean"] == pytest.approx(2.0)
    assert stat["ci95"] == pytest.approx(3.1824463 * np.std([1, 2, 3, 2], ddof=1) / 2, rel=1e-6)
    assert mean_ci95([None])["mean"] is None


def test_match_row_reads_the_team_it_is_asked_for():
    summary = {"teams": [{"goals_for": 3, "goals_against": 1, "ball_control_pct": 60.0, "passes_completed": 4,
                          "passes_attempted": 5, "passing_accuracy_pct": 80.0},
                         {"goals_for": 1, "goals_against": 3, "ball_control_pct": 40.0, "passes_completed": 0,
                          "passes_attempted": 0, "passing_accuracy_pct": None}],
               "mean_ball_distance_m": [1.0, 2.0, 3.0, 4.0]}
    blue, red = match_row(summary, 0, team_size=2), match_row(summary, 1, team_size=2)
    assert blue["goal_difference"] == 2 and red["goal_difference"] == -2
    assert red["passing_accuracy"] is None and blue["passes"] == 4
    assert (blue["distance_R0"], red["distance_R1"]) == (1.0, 4.0)


def test_side_balanced_rows_are_always_the_evaluated_teams():
    rows = evaluate_against(lambda: scripted_team("static"), lambda: scripted_team("chaser"), 4, seed=0,
                            match_length_s=120.0)
    gd = np.array([r["goal_difference"] for r in rows])
    # 2 matches as blue, 2 as red: a team that stands still loses on both sides, seen from its own side (a
    # 2-minute match may end 0-0: 3 of 20 did with the calibration of the kick from a walk)
    assert len(rows) == 4 and (gd <= 0).all() and gd[:2].sum() < 0 and gd[2:].sum() < 0
    # and it has the ball less, on the whole (in a match it kicks off after every goal it stands at the ball)
    assert np.mean([r["ball_control"] for r in rows]) < 50.0


def test_crossplay_matrix_is_antisymmetric():
    teams = {name: (lambda name=name: scripted_team(name)) for name in ("static", "chaser")}
    text, grid = crossplay_matrix(teams, 2, seed=0, match_length_s=60.0)
    assert grid["chaser"]["static"]["mean"] == -grid["static"]["chaser"]["mean"] > 0
    assert "| chaser |" in text
    _, again = crossplay_matrix({"chaser": teams["chaser"]}, 2, seed=0, match_length_s=120.0)
    same = evaluate_against(teams["chaser"], teams["chaser"], 2, seed=0, match_length_s=120.0)
    measured = np.mean([r["goal_difference"] for r in same])
    # a team against itself, both sides on the same match seeds: the same matches seen from either side, level
    assert measured == 0.0 and again["chaser"]["chaser"]["mean"] == measured
    assert sorted(r["goal_difference"] for r in same) == sorted(-r["goal_difference"] for r in same)


@pytest.mark.skipif(not all(shipped_policy_path(a).is_file() for a in ALGOS), reason="models not trained yet")
def test_shipped_models_produce_the_table(capsys):
    evaluate_main(EvaluateArgs(algo="all", opponent="chaser", matches=2, seed=0, json=True, match_length_s=20.0))
    out = capsys.readouterr().out
    assert "| Method | Goals for |" in out and "Mean distance to the ball" in out
    result = json.loads(out.strip().splitlines()[-1])
    assert set(result) == set(ALGOS)
    for algo in ALGOS:
        assert all(set(result[algo][k]) == {"mean", "ci95"} for k in JSON_METRICS)
        assert result[algo]["goals_for"]["mean"] >= 0


@pytest.mark.parametrize("algo", ALGOS)
def test_shipped_policy_acts_for_any_batch(algo):
    if not shipped_policy_path(algo).is_file():
        pytest.skip("models not trained yet")
    from envs import make_match

    policy = load_policy(algo)
    obs = make_match("tactical", team_size=4, num_matches=3, seed=0).reset()
    actions = policy.act(obs[:, :4].reshape(12, -1))
    assert actions.shape == (12,) and actions.dtype == np.int64 and set(actions) <= set(range(len(Action)))


def test_evaluate_rejects_unknown_opponent_and_algo():
    with pytest.raises(SystemExit, match=r"unknown opponent 'barcelona'; choose one of \['static'"):
        evaluate_main(EvaluateArgs(algo="ppo", opponent="barcelona"))
    with pytest.raises(SystemExit, match="neither a scripted team"):
        evaluate_main(EvaluateArgs(algo="sac", opponent="static"))


def test_the_physics_world_evaluates_side_balanced_with_the_same_rows():
    """Two short physics matches (one per side): the same table rows as the tactical world, from MuJoCo."""
    rows = evaluate_against(lambda: scripted_team("chaser"), lambda: scripted_team("static"), 2, 0,
                            match_length_s=4.0, world="physics")
    tactical = evaluate_against(lambda: scripted_team("chaser"), lambda: scripted_team("static"), 2, 0,
                                match_length_s=4.0)
    assert len(rows) == 2 and set(rows[0]) == set(tactical[0])
    assert all(0.0 <= r["ball_control"] <= 100.0 for r in rows if r["ball_control"] is not None)


def test_evaluate_rejects_an_unknown_world():
    with pytest.raises(SystemExit, match="unknown world"):
        evaluate_main(EvaluateArgs(algo="ppo", world="webots"))


class KickOffCounter:
    """The static team, counting the matches in which it takes the opening kick-off (one of its robots stands
    at the ball in its first observation)."""

    def __init__(self):
        self.kick_offs = self.matches = 0
        self.fresh = False

    def reset(self, seed=None):
        self.fresh = True

    def act(self, obs):
        if self.fresh:
            lay = ObservationLayout(team_size_of(obs))
            gap = np.linalg.norm(obs[:, 0:2] - obs[:, lay.ball], axis=1)
            at_ball = gap <= KICKOFF_BALL_GAP_M + 2 * KICK_OFF_JITTER_M
            per_match = at_ball.reshape(-1, lay.team_size).any(axis=1)
            self.kick_offs += int(per_match.sum())
            self.matches += per_match.size
            self.fresh = False
        return np.full(len(obs), int(Primitive.STAY))


def test_side_balanced_evaluation_gives_the_team_half_the_opening_kick_offs():
    team = KickOffCounter()
    evaluate_against(lambda: team, lambda: scripted_team("static"), 16, seed=3, match_length_s=1.0)
    assert team.matches == 16
    assert team.kick_offs == 8  # the coin tosses of the blue half fall the other way in the red half


def test_rows_out_writes_every_match_with_its_seed_and_side_and_pairs_the_sides(tmp_path, capsys):
    """--rows-out: one JSON line a match, in the order the table averages them; a seed's two sides pair up."""
    path = tmp_path / "rows.jsonl"
    tables = evaluate_main(EvaluateArgs(algo="ppo", opponent="chaser", matches=4, seed=0, match_length_s=20.0,
                                        rows_out=str(path)))
    lines = [json.loads(line) for line in path.read_text().splitlines()]
    assert [(r["match"], r["side"]) for r in lines] == [(0, 0), (1, 0), (0, 1), (1, 1)]
    assert {r["algo"] for r in lines} == {"ppo"} and {r["opponent"] for r in lines} == {"chaser"}
    gd = [r["goal_difference"] for r in lines]
    assert np.mean(gd) == pytest.approx(tables["ppo"]["goal_difference"]["mean"])
    pairs = side_pairs(lines, "goal_difference")
    assert pairs == [0.5 * (gd[0] + gd[2]), 0.5 * (gd[1] + gd[3])]
    assert side_pairs(lines[:3], "goal_difference") == [0.5 * (gd[0] + gd[2])]  # an odd count: the last is left out


def test_rows_out_in_a_missing_folder_is_refused_before_any_match(tmp_path):
    with pytest.raises(ValueError, match="--rows-out"):
        EvaluateArgs(algo="ppo", rows_out=str(tmp_path / "no" / "rows.jsonl"))
