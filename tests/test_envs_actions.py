"""The shared action space: where SHOOT and PASS send the ball, by one rule for every robot, in both worlds."""

import math

import numpy as np
import pytest

from envs.actions import (
    ACTION_NAMES,
    MIN_PASS_M,
    PASS_LINE_POINTS,
    PASS_OVERRUN_M,
    Action,
    KickRule,
    _pass_margin,
    kick_targets,
    within_kick_cone,
)
from envs.field import field_for_team_size
from envs.possession import CONTROL_RADIUS_M

FIELD = field_for_team_size(2)
STRONGEST_M = 4.4
SOFTEST_M = 1.4
# the ball slows at 0.22 m/s^2, the foot meets it 0.2 s after lining up, opponents walk at 0.32 m/s
RULE = KickRule(STRONGEST_M, SOFTEST_M, 0.22, 0.2, 0.32)


def both(robots, kicker, ball, field=FIELD):
    """(shot_xy (K, 2), pass_xy (K, 2), pass strength (K,)) of K kickers: the rule run as SHOOT and as PASS."""
    robots, ball = np.asarray(robots, float), np.asarray(ball, float)
    shot, full = kick_targets(robots, kicker, ball, field, RULE, np.zeros(len(kicker), bool))
    assert (full == STRONGEST_M).all()  # a shot is always at full strength
    pass_xy, strength = kick_targets(robots, kicker, ball, field, RULE, np.ones(len(kicker), bool))
    return shot, pass_xy, strength


def targets(robots, kicker, ball):
    shot, pass_xy, strength = both([robots], np.array([kicker]), [ball])
    return shot[0], pass_xy[0], strength[0]


def test_the_paper_primitives_keep_their_indices_and_pass_is_added():
    assert ACTION_NAMES == ("walk", "turn_left", "turn_right", "shoot", "stay", "pass")
    assert int(Action.SHOOT) == 3 and int(Action.PASS) == 5


def test_a_shot_aims_at_the_open_side_of_the_goal():
    hx = FIELD.half_length_m
    # blue 0 on the ball; red's keeper stands on the goal line, left of centre
    robots = [(0.0, 0.0), (-2.0, 0.0), (hx - 0.2, 0.3), (-hx, 0.0)]
    shot, _, _ = targets(robots, 0, (hx - 2.0, 0.0))
    assert shot[0] == pytest.approx(hx)
    assert -FIELD.goal_half_width_m < shot[1] < -0.2  # away from the keeper, inside the post
    # nobody in the way: the centre
    shot, _, _ = targets([(0.0, 0.0), (-2.0, 0.0), (-hx, 2.0), (-hx, -2.0)], 0, (1.0, 0.0))
    assert shot == pytest.approx((hx, 0.0))


def test_a_pass_goes_to_the_open_teammate_at_a_strength_that_reaches_it():
    ball = (0.0, 0.0)
    _, pass_xy, strength = targets([(-0.3, 0.0), (2.0, 1.0), (-3.0, 2.0), (-3.0, -2.0)], 0, ball)
    assert pass_xy == pytest.approx((2.0, 1.0))
    assert strength == pytest.approx(math.hypot(2.0, 1.0) + PASS_OVERRUN_M)
    # a near teammate gets a firm pass: the softest kick from the walk, not a slower standing one
    _, pass_xy, strength = targets([(-0.3, 0.0), (0.7, 0.2), (-3.0, 2.0), (-3.0, -2.0)], 0, ball)
    assert pass_xy == pytest.approx((0.7, 0.2))
    assert strength == pytest.approx(SOFTEST_M)
    # 3 v 3: the teammate further up is marked (an opponent on the line to it), the other one is open
    robots = np.array([[(-0.3, 0.0), (2.5, 0.0), (1.0, -1.5), (1.2, 0.05), (-3.0, 2.0), (-3.0, -2.0)]])
    _, pass_xy, _ = both(robots, np.array([0]), [ball], field_for_team_size(3))
    assert pass_xy[0] == pytest.approx((1.0, -1.5))


def test_a_pass_goes_where_the_ball_arrives_before_any_opponent():
    """An opponent 0.95 m off the line to the teammate up the field walks into its path before the slow ball gets
    there (a line-clearance rule would pass there: 0.95 m clear and 3 m of progress); the teammate to the side has
    time to spare, so the pass goes to it."""
    ball = (0.0, 0.0)
    # blue 0 at the ball, blue 1 up the field, blue 2 to the side; red 4 near the line to blue 1, the rest far off
    rows = np.array([[(-0.3, 0.0), (3.0, 0.0), (1.0, -1.5), (-3.0, 2.0), (1.5, 0.95), (-3.0, 2.5), (-3.0, -2.5),
                      (-3.0, -2.0)]])
    _, pass_xy, _ = both(rows, np.array([0]), [ball], field_for_team_size(4))
    assert pass_xy[0] == pytest.approx((1.0, -1.5))
    # the same opponent twice as far off the line: now the ball is there first, and the pass goes up the field
    rows[0, 4] = (1.5, 1.9)
    _, pass_xy, _ = both(rows, np.array([0]), [ball], field_for_team_size(4))
    assert pass_xy[0] == pytest.approx((3.0, 0.0))


def test_a_batch_mixing_shots_and_passes_gives_each_row_its_own_rule():
    rng = np.random.default_rng(5)
    robots, ball, kicker = rng.uniform(-3, 3, (12, 8, 2)), rng.uniform(-3, 3, (12, 2)), rng.integers(0, 8, 12)
    passing = rng.random(12) < 0.5
    shot, pass_xy, strength = both(robots, kicker, ball, field_for_team_size(4))
    mixed, mixed_m = kick_targets(robots, kicker, ball, field_for_team_size(4), RULE, passing)
    np.testing.assert_array_equal(mixed, np.where(passing[:, None], pass_xy, shot))
    np.testing.assert_array_equal(mixed_m, np.where(passing, strength, STRONGEST_M))


def test_with_no_receiver_a_pass_is_the_shot():
    ball = (0.0, 0.0)
    robots = [(-0.3, 0.0), (0.1, 0.1), (3.0, 2.0), (3.0, -2.0)]  # the only teammate stands at the ball
    assert math.dist(robots[1], ball) < MIN_PASS_M
    shot, pass_xy, strength = targets(robots, 0, ball)
    assert pass_xy == pytest.approx(shot) and strength == STRONGEST_M
    shot, pass_xy, strength = both([[(-0.3, 0.0), (3.0, 0.0)]], np.array([0]), [ball], field_for_team_size(1))
    assert pass_xy == pytest.approx(shot) and strength[0] == STRONGEST_M  # team size 1: PASS is SHOOT


def test_the_rule_is_the_same_for_both_teams():
    """The mirrored state (half turn, teams swapped) gives the mirrored targets, to the bit."""
    rng = np.random.default_rng(4)
    robots = rng.uniform(-3, 3, (20, 8, 2))
    ball = rng.uniform(-3, 3, (20, 2))
    kicker = rng.integers(0, 8, 20)
    mirrored = -np.concatenate([robots[:, 4:], robots[:, :4]], axis=1)
    field = field_for_team_size(4)
    a = both(robots, kicker, ball, field)
    b = both(mirrored, (kicker + 4) % 8, -ball, field)
    np.testing.assert_array_equal(b[0], -a[0])
    np.testing.assert_array_equal(b[1], -a[1])
    np.testing.assert_array_equal(b[2], a[2])


def test_a_target_behind_the_robot_is_turned_to_its_side():
    facing = np.array([[1.0, 0.0], [1.0, 0.0]])
    ball = np.zeros((2, 2))
    target = np.array([[-2.0, 0.5], [2.0, -0.5]])  # behind and to the left; ahead
    turned = within_kick_cone(ball, target, facing)
    assert turned[0] == pytest.approx((0.0, math.hypot(2.0, 0.5)))  # 90 degrees left, as far
    assert turned[1] == pytest.approx(target[1])


def reference_margin(ball, mate, foes, rule=RULE):
    """The pass margin as the module docstring states it, one point and one opponent at a time."""
    dist = math.dist(ball, mate)
    v0 = math.sqrt(2.0 * rule.ball_decel_mps2 * min(max(dist + PASS_OVERRUN_M, rule.softest_pass_m),
                                                    rule.strongest_m))
    spare = math.inf
    for k in range(1, PASS_LINE_POINTS + 1):
        s = dist * k / PASS_LINE_POINTS
        point = [ball[d] + (mate[d] - ball[d]) * s / max(dist, 1e-9) for d in range(2)]
        ball_s = rule.contact_s + (v0 - math.sqrt(max(v0 * v0 - 2.0 * rule.ball_decel_mps2 * s, 0.0))) \
            / rule.ball_decel_mps2
        foe_s = min(max(math.dist(f, point) - CONTROL_RADIUS_M, 0.0) / rule.robot_speed_mps for f in foes)
        spare = min(spare, foe_s - ball_s)
    return spare


def test_the_pass_margin_is_the_ball_against_every_opponent_at_every_point_of_the_line():
    """The batched margin (opponents looped, points leading) against the plain definition, in random states."""
    rng = np.random.default_rng(7)
    ball, own, foes = rng.uniform(-3, 3, (40, 2)), rng.uniform(-3, 3, (40, 4, 2)), rng.uniform(-3, 3, (40, 4, 2))
    margin = _pass_margin(ball, own, foes, RULE)
    expected = [[reference_margin(ball[k], own[k, n], foes[k]) for n in range(4)] for k in range(40)]
    np.testing.assert_allclose(margin, expected, rtol=1e-9, atol=1e-9)
