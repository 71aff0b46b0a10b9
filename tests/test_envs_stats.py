"""Match statistics on scripted event sequences with known answers."""

import numpy as np
import pytest

from envs.possession import NO_ROBOT
from envs.stats import MatchStatistics, is_shot

N = 2  # robots 0, 1 blue; 2, 3 red


def tick(stats, controller, kicker=NO_ROBOT, shot=False, scorer=-1, out=False, dist=None, reward=None,
         launched=None, passing=None):
    stats.record(np.full((1, 2 * N), 1.0) if dist is None else np.array([dist], dtype=float),
                 np.array([controller]), np.array([kicker]), np.array([shot]), np.array([scorer]),
                 np.array([out]), np.zeros((1, 2 * N), dtype=bool),
                 np.zeros((1, 2 * N)) if reward is None else np.array([reward], dtype=float),
                 None if launched is None else np.array([launched]), None if passing is None else np.array([passing]))


def blue_pass(stats, passer, receiver):
    tick(stats, passer)
    tick(stats, passer, kicker=passer)
    tick(stats, passer)  # the ball is still near the kicker: no decision yet
    tick(stats, NO_ROBOT)
    tick(stats, receiver)


def test_three_completed_passes_and_one_interception_give_75_percent():
    s = MatchStatistics(1, N)
    blue_pass(s, 0, 1)
    blue_pass(s, 1, 0)
    blue_pass(s, 0, 1)
    blue_pass(s, 1, 2)  # red robot 2 intercepts
    blue = s.summary(0)["teams"][0]
    assert (blue["passes_attempted"], blue["passes_completed"]) == (4, 3)
    assert blue["passing_accuracy_pct"] == pytest.approx(75.0)
    assert s.summary(0)["teams"][1]["interceptions"] == 1


def test_shots_are_not_passes_and_dribbles_are_withdrawn():
    s = MatchStatistics(1, N)
    tick(s, 0, kicker=0, shot=True)
    tick(s, 1)
    tick(s, 1, kicker=1)
    tick(s, NO_ROBOT)
    tick(s, 1)  # the kicker got there first: a dribble, not a pass
    tick(s, 0)
    tick(s, 0, kicker=0)
    tick(s, NO_ROBOT, out=True)  # out of play before anyone controls: a failed pass
    blue = s.summary(0)["teams"][0]
    assert blue["shots"] == 1
    assert (blue["passes_attempted"], blue["passes_completed"]) == (1, 0)


def test_a_shoot_that_misses_or_is_blocked_is_no_pass():
    """With the kick's kind known (both worlds report it), only a PASS opens a pass attempt: a SHOOT blocked by the
    opponent at the ball, or one that a teammate collects, is neither a pass nor a shot."""
    s = MatchStatistics(1, N)
    tick(s, 0, kicker=0, passing=False)  # a SHOOT into the red robot at the ball
    tick(s, 2)
    tick(s, 2, kicker=2, passing=False)  # red's SHOOT off target, collected by red 3
    tick(s, NO_ROBOT)
    tick(s, 3)
    tick(s, 3, kicker=3, passing=True)  # red's PASS, intercepted by blue 1
    tick(s, NO_ROBOT)
    tick(s, 1)
    blue, red = s.summary(0)["teams"]
    assert (blue["passes_attempted"], red["passes_attempted"], red["passes_completed"]) == (0, 1, 0)
    assert blue["interceptions"] == 1 and red["interceptions"] == 0 and blue["shots"] == red["shots"] == 0


def test_control_share_goals_distance_and_rewards():
    s = MatchStatistics(1, N)
    for controller in (0, 0, 1, 2, NO_ROBOT, NO_ROBOT):
        tick(s, controller, dist=[0.5, 1.0, 2.0, 4.0], reward=[1.0, 0.0, 0.0, -1.0])
    tick(s, NO_ROBOT, scorer=1, dist=[0.5, 1.0, 2.0, 4.0])
    summary = s.summary(0)
    blue, red = summary["teams"]
    assert blue["ball_control_pct"] == pytest.approx(75.0) and red["ball_control_pct"] == pytest.approx(25.0)
    assert (blue["goals_for"], blue["goals_against"], red["goals_for"]) == (0, 1, 1)
    assert summary["mean_ball_distance_m"] == pytest.approx([0.5, 1.0, 2.0, 4.0])
    assert summary["reward_total"] == pytest.approx([6.0, 0.0, 0.0, -6.0])


def test_reset_clears_only_the_masked_match():
    s = MatchStatistics(2, N)
    s.record(np.ones((2, 4)), np.array([0, 2]), np.array([-1, -1]), np.zeros(2, bool), np.array([0, 1]),
             np.zeros(2, bool), np.zeros((2, 4), bool), np.zeros((2, 4)))
    s.reset(np.array([True, False]))
    assert s.summary(0)["teams"][0]["goals_for"] == 0 and s.summary(1)["teams"][1]["goals_for"] == 1


def test_shot_is_a_kick_aimed_between_the_posts():
    xy = np.array([[2.0, 0.0], [2.0, 0.0], [-2.0, 0.3], [0.0, 0.0]])
    v = np.array([[1.0, 0.0], [1.0, 1.0], [-1.0, 0.0], [1.0, 0.0]])
    team = np.array([0, 0, 1, -1])
    assert is_shot(xy, v, team, 3.0, 0.75).tolist() == [True, False, True, False]


def test_pass_events_name_the_team_on_the_tick_the_pass_is_resolved():
    s = MatchStatistics(1, N)
    completed, intercepted = [], []
    for controller, kicker in ((0, NO_ROBOT), (0, 0), (NO_ROBOT, NO_ROBOT), (1, NO_ROBOT),  # 0 to 1
                               (1, 1), (NO_ROBOT, NO_ROBOT), (3, NO_ROBOT)):  # 1's pass, red 3 takes it
        tick(s, controller, kicker=kicker)
        completed.append(int(s.pass_completed_by[0]))
        intercepted.append(int(s.pass_intercepted_from[0]))
    assert completed == [-1, -1, -1, 0, -1, -1, -1]
    assert intercepted == [-1, -1, -1, -1, -1, -1, 0]


def test_a_kick_contested_by_both_teams_ends_the_pending_pass():
    s = MatchStatistics(1, N)
    tick(s, 0)
    tick(s, 0, kicker=0)  # blue 0 passes
    tick(s, NO_ROBOT)
    tick(s, NO_ROBOT, kicker=NO_ROBOT, launched=True)  # blue 1 and red 0 kick it at once: nobody's kick
    tick(s, NO_ROBOT)
    tick(s, 1)  # blue 1 gets it, but not from blue 0's pass
    blue = s.summary(0)["teams"][0]
    assert (blue["passes_attempted"], blue["passes_completed"]) == (1, 0)
