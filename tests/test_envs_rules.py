"""Referee rules in isolation: goals between the posts, kick-offs after a goal, out-of-play placement."""

import math

import numpy as np
import pytest

from envs import make_match
from envs.field import KICKOFF_BALL_GAP_M, field_for_team_size, kickoff_positions
from envs.referee import INSET_M, NO_TEAM, goal_scored, out_of_play_spot
from envs.variation import KICK_OFF_JITTER_M
from nao_wbc.mujoco_model import BALL_RADIUS_M
from nao_wbc.primitives import Primitive

FIELD = field_for_team_size(4)
HL, HW, GW = FIELD.half_length_m, FIELD.half_width_m, FIELD.goal_half_width_m


def crossing(y0, y1, x0=HL - 0.1, x1=HL + BALL_RADIUS_M + 0.05):
    return np.array([[x0, y0]]), np.array([[x1, y1]])


def test_whole_ball_over_line_between_posts_is_a_goal_for_the_attacking_team():
    assert goal_scored(*crossing(0.0, 0.0), FIELD, BALL_RADIUS_M)[0] == 0
    prev, now = crossing(0.3, 0.3)
    assert goal_scored(-prev, -now, FIELD, BALL_RADIUS_M)[0] == 1  # into the -x goal: team 1 scores


def test_ball_on_the_line_or_outside_the_posts_is_no_goal():
    on_line = np.array([[HL + 0.5 * BALL_RADIUS_M, 0.0]])
    assert goal_scored(np.array([[HL - 0.2, 0.0]]), on_line, FIELD, BALL_RADIUS_M)[0] == NO_TEAM
    assert goal_scored(*crossing(GW + 0.05, GW + 0.05), FIELD, BALL_RADIUS_M)[0] == NO_TEAM
    assert goal_scored(*crossing(-GW - 0.05, -GW - 0.05), FIELD, BALL_RADIUS_M)[0] == NO_TEAM


def test_crossing_point_decides_not_the_final_spot():
    # crossed the line inside the posts, then rolled on to beside the goal: still a goal
    prev, now = np.array([[HL - 0.1, GW - 0.3]]), np.array([[HL + 0.3, GW + 0.3]])
    assert goal_scored(prev, now, FIELD, BALL_RADIUS_M)[0] == 0


def test_out_of_play_spots():
    far = HL + BALL_RADIUS_M + 0.1
    balls = np.array([[1.0, HW + 0.2], [far, 1.5], [far, -1.5], [-far, 1.5], [1.0, 0.5]])
    last_touch = np.array([1, 0, 1, 0, 0])
    out, spot = out_of_play_spot(balls, last_touch, FIELD, BALL_RADIUS_M)
    assert out.tolist() == [True, True, True, True, False]
    np.testing.assert_allclose(spot[0], [1.0, HW - INSET_M])  # kick-in where it crossed
    gk_x, gk_y = FIELD.goal_kick_spot_m()
    np.testing.assert_allclose(spot[1], [gk_x, gk_y])  # attackers put it out: goal kick
    np.testing.assert_allclose(spot[2], [HL - INSET_M, -(HW - INSET_M)])  # defenders: corner kick
    np.testing.assert_allclose(spot[3], [-HL + INSET_M, HW - INSET_M])  # team 0 defends -x: corner


def test_goal_restarts_from_kickoff_by_the_conceding_team():
    match = make_match(team_size=4, num_matches=2, seed=0)
    match.reset()
    w = match.world
    w.place_ball(np.array([True, False]), np.array([[HL - 0.05, 0.0]]))
    w._ball_v[0] = (1.0, 0.0)
    tick = match.step(np.full((2, 8), int(Primitive.STAY)))
    assert tick.scorer.tolist() == [0, NO_TEAM]
    assert match.referee.score[0].tolist() == [1, 0]
    np.testing.assert_allclose(w.ball_xy_m[0], [0.0, 0.0])
    red_xy, _ = kickoff_positions(4, match.field, kicking_off=True)
    jitter = KICK_OFF_JITTER_M + 1e-12  # set down by hand, within the jitter of each spot
    np.testing.assert_allclose(w.robot_xy_m[0, 4:], -red_xy, atol=jitter)  # red conceded, red kicks off
    assert abs(w.robot_xy_m[0, 7, 0] - KICKOFF_BALL_GAP_M) <= jitter
    blue_xy, _ = kickoff_positions(4, match.field, kicking_off=False)
    np.testing.assert_allclose(w.robot_xy_m[0, :4], blue_xy, atol=jitter)
    assert np.allclose(w.robot_heading_rad[0, 4:] % (2 * math.pi), math.pi)
    assert tick.terms["goal"][0].tolist() == [1.0] * 4 + [-1.0] * 4
    assert tick.terms["goal"][1].tolist() == [0.0] * 8


@pytest.mark.parametrize("kicking", [True, False])
def test_kickoff_positions_in_own_half_outside_centre_circle(kicking):
    for n in (1, 2, 4, 6, 11):
        f = field_for_team_size(n)
        xy, heading = kickoff_positions(n, f, kicking_off=kicking)
        assert xy.shape == (n, 2) and (xy[:, 0] < 0).all()
        assert (np.abs(xy[:, 1]) < f.half_width_m).all()
        others = xy[:-1] if kicking else xy
        assert (np.hypot(others[:, 0], others[:, 1]) > f.centre_circle_radius_m).all()
        if kicking:
            np.testing.assert_allclose(xy[-1], [-KICKOFF_BALL_GAP_M, 0.0])


def test_touch_line_restart_in_a_match():
    match = make_match(team_size=2, num_matches=1, seed=0)
    match.reset()
    hw = match.field.half_width_m
    match.world.place_ball(np.array([True]), np.array([[0.5, hw + BALL_RADIUS_M - 0.01]]))
    match.world._ball_v[0] = (0.0, 1.0)
    tick = match.step(np.full((1, 4), int(Primitive.STAY)))
    assert tick.out_of_play[0]
    assert match.world.ball_xy_m[0].tolist() == pytest.approx([0.5, hw - INSET_M])
    assert np.all(match.world.ball_velocity_mps[0] == 0.0)


def test_field_scaling_keeps_area_per_robot():
    base = field_for_team_size(4)
    for n in (2, 8):
        f = field_for_team_size(n)
        assert f.length_m * f.width_m / (2 * n) == pytest.approx(base.length_m * base.width_m / 8)
    assert (base.length_m, base.width_m) == (6.0, 4.5)


def kicking_off_team(match) -> np.ndarray:
    """(B,) team of the robot standing at the ball at a kick-off."""
    d = np.linalg.norm(match.world.robot_xy_m - match.world.ball_xy_m[:, None], axis=2)
    return np.argmin(d, axis=1) // match.team_size


def test_a_seeded_coin_toss_decides_who_kicks_off_the_match():
    match = make_match(team_size=4, num_matches=400, seed=0)
    match.reset()
    first = kicking_off_team(match)
    assert 0.4 < first.mean() < 0.6  # either team, about half the time (was always blue)
    match.reset(seed=0)
    np.testing.assert_array_equal(kicking_off_team(match), first)  # same seed, same tosses
    match.reset(seed=1)
    assert not np.array_equal(kicking_off_team(match), first)
