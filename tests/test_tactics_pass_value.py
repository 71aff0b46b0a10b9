"""tactics.pass_value: the forks replay the game, and a forced PASS is a pass."""

import copy

import numpy as np
import pytest

from envs import make_match
from envs.actions import Action
from envs.scripted import scripted_team
from tactics import pass_value
from tactics.match_loop import team_primitives


def _placed_match():
    """Blue robot 0 at the ball facing +x, teammate 1 open 1.8 m ahead to the left (off the goal line: a kick
    into the goal is a shot), the rest and red far away; 2 matches."""
    match = make_match("tactical", team_size=4, num_matches=2, seed=3, match_length_s=60.0)
    match.reset()
    xy = np.array([[-0.17, 0.0], [1.0, 1.5], [-2.5, 1.8], [-2.5, -1.8],
                   [2.7, -1.0], [2.7, -1.9], [-2.0, 2.0], [-2.0, -2.0]])
    both = np.ones(2, dtype=bool)
    match.world.place_robots(both, np.broadcast_to(xy, (2, 8, 2)), np.zeros((2, 8)))
    match.world.place_ball(both, np.array([[0.0, 0.0]]))
    return match, match.observe()[0]


def test_a_forced_pass_reaches_the_open_teammate_and_the_own_branch_does_not_pass():
    match, obs = _placed_match()
    holder = pass_value.holders(match)
    assert holder.tolist() == [0, 0]
    static = scripted_team("static")
    own = pass_value.play_branch(copy.deepcopy(match), obs, static, static, 25, holder, None)
    passed = pass_value.play_branch(copy.deepcopy(match), obs, static, static, 25, holder, int(Action.PASS))
    assert own["passes_completed"].tolist() == [0.0, 0.0]
    assert passed["passes_completed"].tolist() == [1.0, 1.0]
    assert (passed["ball_advance_m"] > 0.25).all() and (np.abs(own["ball_advance_m"]) < 0.05).all()
    assert (passed["possession"] > 0.0).all()


def test_the_own_branch_is_the_match_played_on():
    blue, red = scripted_team("formation"), scripted_team("chaser")
    match = make_match("tactical", team_size=4, num_matches=2, seed=1, match_length_s=60.0)
    obs = match.reset()
    for _ in range(30):
        obs = match.step(team_primitives(obs, blue, red, 4)).observation
    fork = copy.deepcopy(match)
    pass_value.play_branch(fork, obs.copy(), blue, red, 20, np.full(2, -1), None)
    for _ in range(20):
        obs = match.step(team_primitives(obs, blue, red, 4)).observation
    assert np.array_equal(fork.world.ball_xy_m, match.world.ball_xy_m)
    assert np.array_equal(fork.world.robot_xy_m, match.world.robot_xy_m)


def test_differences_and_the_table_from_forks():
    forks = {"own": {f: [0.0, 1.0, 0.0] for f in pass_value.FIGURES},
             "pass": {f: [1.0, 1.0, 1.0] for f in pass_value.FIGURES},
             "shoot": {f: [0.0, 1.0, 0.0] for f in pass_value.FIGURES}}
    result = pass_value.differences(forks)
    row = result["possession"]
    assert row["own"] == pytest.approx(1 / 3) and row["pass"] == 1.0
    assert row["pass - own"]["mean"] == pytest.approx(2 / 3) and row["pass - own"]["ci95"] > 0
    assert row["shoot - own"] == {"mean": 0.0, "ci95": 0.0}
    assert "| possession | +0.333 | +1.000 | +0.333 | +0.667 ±" in pass_value.table(result, 3)


@pytest.mark.parametrize("argv, name", [(["--matches", "0"], "matches"), (["--every", "-1"], "every"),
                                        (["--horizon-s", "0"], "horizon_s"), (["--opponent", "nobody"], "opponent")])
def test_bad_input_is_refused_before_any_match(argv, name, capsys):
    with pytest.raises(SystemExit):
        pass_value.main(argv)
    assert name.replace("_", "-") in capsys.readouterr().err.replace("_", "-")
