"""The policy API and what policies see: features by hand, options held for Delta ticks, mixed opponents."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

import tactics
from envs import make_match
from envs.field import field_for_team_size
from envs.observation import ObservationLayout
from envs.scripted import FormationTeam
from tactics.features import FEATURE_SIZE, robot_features
from tactics.methods import build_learner, learner_state
from tactics.options import OPTION_ANGLES_RAD, option_encoding, option_following
from tactics.policy import HierarchicalPolicy, load_policy, policy_from_checkpoint
from tactics.team_env import (
    MixedOpponents,
    TrainingReward,
    goal_bonus_terms,
    pass_terms,
    possession_terms,
    shaping_terms,
    turnover_terms,
)


def _one_robot_obs(me_xy, heading_rad, ball_xy, team_size: int = 4) -> np.ndarray:
    lay = ObservationLayout(team_size)
    obs = np.zeros((1, lay.size), dtype=np.float32)
    obs[0, 0:2] = me_xy
    obs[0, 2: 2 * team_size] = np.tile([-2.0, 0.0], team_size - 1)
    obs[0, lay.opponents] = np.tile([2.0, 1.0], team_size)
    obs[0, lay.ball] = ball_xy
    obs[0, lay.heading] = [math.cos(heading_rad), math.sin(heading_rad)]
    return obs


def test_ball_in_the_body_frame_by_hand():
    # facing +y (left in the team frame), the ball 1 m to the team's left is 1 m straight ahead
    f = robot_features(_one_robot_obs([0.0, 0.0], math.pi / 2, [0.0, 1.0]))
    half_length = field_for_team_size(4).half_length_m
    assert f[0, :3] == pytest.approx([1.0 / half_length, 0.0, 1.0 / half_length], abs=1e-6)
    # the attacked goal (+x) is then to the robot's right
    assert f[0, 3] == pytest.approx(0.0, abs=1e-6) and f[0, 4] == pytest.approx(-1.0, abs=1e-6)


@pytest.mark.parametrize("team_size", [1, 2, 4, 7])
def test_feature_size_does_not_depend_on_team_size(team_size):
    obs = make_match("tactical", team_size=team_size, num_matches=2, seed=0).reset()
    f = robot_features(obs.reshape(4 * team_size, -1))
    assert f.shape == (4 * team_size, FEATURE_SIZE) and np.isfinite(f).all()


def test_a_small_team_repeats_its_farthest_neighbour():
    # 2 v 2: one teammate 1 m ahead, opponents 1 m and 2 m to the left; the missing neighbours are the farthest
    obs = _one_robot_obs([0.0, 0.0], 0.0, [3.0, 0.0], team_size=2)
    lay = ObservationLayout(2)
    obs[0, 2:4] = [1.0, 0.0]
    obs[0, lay.opponents] = [0.0, 2.0, 0.0, 1.0]
    f = robot_features(obs)
    h = field_for_team_size(2).half_length_m
    mates, foes = f[0, -18:-9].reshape(3, 3), f[0, -9:].reshape(3, 3)
    assert mates == pytest.approx(np.tile([1.0 / h, 0.0, 1.0 / h], (3, 1)), abs=1e-6)
    assert foes == pytest.approx(np.array([[0.0, 1.0, 1.0], [0.0, 2.0, 2.0], [0.0, 2.0, 2.0]]) / h, abs=1e-6)


def test_option_encoding_and_following_by_hand():
    obs = _one_robot_obs([0.0, 0.0], math.pi / 2, [1.0, 0.0])
    enc = option_encoding(np.array([2]), obs)  # option 2 = +y, the way the robot faces
    assert enc[0, 2] == 1.0 and enc[0, :8].sum() == 1.0
    assert enc[0, 8:] == pytest.approx([1.0, 0.0], abs=1e-6)
    moved = obs.copy()
    moved[0, 1] += 0.05  # a 5 cm step along +y
    assert OPTION_ANGLES_RAD[2] == pytest.approx(math.pi / 2)
    assert option_following(obs, moved, np.array([2]), 0.05)[0] == pytest.approx(1.0)
    assert option_following(obs, moved, np.array([6]), 0.05)[0] == pytest.approx(-1.0)
    assert option_following(obs, moved, np.array([0]), 0.05)[0] == pytest.approx(0.0, abs=1e-6)


def test_ball_reach_counts_the_robots_own_motion_only():
    before = _one_robot_obs([0.0, 0.0], 0.0, [1.0, 0.0])
    walked = _one_robot_obs([0.1, 0.0], 0.0, [1.0, 0.0])
    kicked = _one_robot_obs([0.0, 0.0], 0.0, [2.0, 0.0])  # the ball went 1 m toward the goal
    w = TrainingReward()
    none = np.zeros(1, dtype=bool)
    assert shaping_terms(before, walked, none, w)["ball_reach"][0] == pytest.approx(0.1 * w.ball_reach_per_m)
    kick = shaping_terms(before, kicked, none, w)
    assert kick["ball_reach"][0] == 0.0 and kick["ball_progress"][0] == pytest.approx(w.ball_progress_per_m)
    assert shaping_terms(before, kicked, np.ones(1, dtype=bool), w)["ball_progress"][0] == 0.0


def test_ball_reach_for_the_nearest_only_leaves_teammates_free_to_get_open():
    near = TrainingReward(reach_nearest_only=True)
    none = np.zeros(1, dtype=bool)
    before = _one_robot_obs([0.0, 0.0], 0.0, [1.0, 0.0])  # teammates at (-2, 0): 3 m from the ball
    walked = _one_robot_obs([0.1, 0.0], 0.0, [1.0, 0.0])
    assert shaping_terms(before, walked, none, near)["ball_reach"][0] == pytest.approx(0.1)  # the nearest
    behind = _one_robot_obs([-2.5, 0.0], 0.0, [1.0, 0.0])  # now a teammate is nearer than this robot
    stepped = _one_robot_obs([-2.4, 0.0], 0.0, [1.0, 0.0])
    assert shaping_terms(behind, stepped, none, TrainingReward())["ball_reach"][0] == pytest.approx(0.1)
    terms = shaping_terms(behind, stepped, none, near)
    assert terms["ball_reach"][0] == 0.0 and terms["ball_progress"][0] == 0.0


def test_pass_reward_goes_to_the_passing_team_and_the_penalty_to_the_intercepted_one():
    tick = SimpleNamespace(pass_completed_by=np.array([0, 1, -1]), pass_intercepted_from=np.array([-1, -1, 1]))
    w = TrainingReward(pass_completed=0.5, pass_intercepted=0.25)
    terms = pass_terms(tick, np.array([0, 0, 1, 1]), w)  # self-play: 2 blue, then 2 red slots per match
    assert terms["pass_completed"].tolist() == [0.5, 0.5, 0, 0, 0, 0, 0.5, 0.5, 0, 0, 0, 0]
    assert terms["pass_intercepted"].tolist() == [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, -0.25, -0.25]


def test_possession_reward_goes_to_the_team_on_the_ball_and_the_penalty_to_the_other():
    # r_control of 2 v 2 matches: blue holds the ball, red holds it, nobody does
    control = np.array([[0.5, 0.5, 0.0, 0.0], [0.0, 0.0, 0.45, 0.45], [0.0, 0.0, 0.0, 0.0]])
    tick = SimpleNamespace(terms={"control": control})
    w = TrainingReward(possession_per_tick=0.01)
    terms = possession_terms(tick, np.array([0, 0, 1, 1]), 2, w)  # self-play: 2 blue, then 2 red slots per match
    assert terms["possession"].tolist() == [0.01, 0.01, -0.01, -0.01, -0.01, -0.01, 0.01, 0.01, 0, 0, 0, 0]
    assert possession_terms(tick, np.array([0, 0]), 2, w)["possession"].tolist() == [0.01, 0.01, -0.01, -0.01, 0, 0]


def test_a_turnover_pays_the_team_that_wins_the_ball_and_charges_the_one_that_loses_it():
    def tick(holder_team, scorer=-1):  # 2 v 2, one match
        control = np.zeros((1, 4))
        if holder_team >= 0:
            control[0, 2 * holder_team: 2 * holder_team + 2] = 0.45
        return SimpleNamespace(terms={"control": control}, scorer=np.array([scorer]), full_time=np.array([False]))

    w, slots = TrainingReward(turnover=0.5), np.array([0, 0])  # two blue slots
    last = np.array([-1])
    paid = []
    for holder, scorer in [(0, -1), (-1, -1), (1, -1), (1, -1), (0, -1), (0, 0), (1, -1)]:
        terms, last = turnover_terms(last, tick(holder, scorer), slots, 2, w)
        paid.append(terms["turnover"][0])
    # blue holds, loose ball, red wins it (-0.5), red keeps it, blue wins it (+0.5), blue scores, red has the
    # kick-off: a goal is not a loss of the ball
    assert paid == [0.0, 0.0, -0.5, 0.0, 0.5, 0.0, 0.0]
    red_view, _ = turnover_terms(np.array([0]), tick(1), np.array([1, 1]), 2, w)
    assert red_view["turnover"].tolist() == [0.5, 0.5]


def test_the_goal_bonus_goes_to_the_scorers_and_is_charged_to_the_conceding_team():
    tick = SimpleNamespace(scorer=np.array([0, 1, -1]))
    terms = goal_bonus_terms(tick, np.array([0, 1]), TrainingReward(goal_bonus=4.0))  # a blue and a red slot
    assert terms["goal_bonus"].tolist() == [4.0, -4.0, -4.0, 4.0, 0.0, 0.0]


def test_hierarchical_policy_holds_options_for_delta_ticks_and_resets():
    learner = build_learner("mfac", "static", seed=0, num_matches=1)
    meta = {"algo": "mfac", "hidden": learner.hidden, "delta_ticks": 5}
    policy = policy_from_checkpoint(learner_state(learner), meta, deterministic=False)
    assert isinstance(policy, HierarchicalPolicy)
    obs = make_match("tactical", team_size=4, num_matches=1, seed=0).reset()[0, :4]
    held = []
    for _ in range(10):
        policy.act(obs)
        held.append(policy.options.copy())
    assert all(np.array_equal(held[0], h) for h in held[:5])
    assert all(np.array_equal(held[5], h) for h in held[5:])
    policy.reset(1)
    assert policy.options is None and policy.ticks == 0


def test_scripted_names_and_the_package_api():
    assert isinstance(load_policy("formation"), FormationTeam)
    assert tactics.load_policy is load_policy
    with pytest.raises(AttributeError):
        tactics.no_such_thing  # noqa: B018


def test_mixed_opponents_take_turns_over_the_matches():
    obs = make_match("tactical", team_size=4, num_matches=3, seed=0).reset()[:, 4:].reshape(12, -1)
    mixed = MixedOpponents(("static", "chaser", "formation"))
    actions = mixed.act(obs).reshape(3, 4)
    assert (actions[0] == 4).all()  # match 0 plays static: everyone stays
    assert np.array_equal(actions[1], tactics.scripted_team("chaser").act(obs[4:8]))
    assert np.array_equal(actions[2], tactics.scripted_team("formation").act(obs[8:12]))
