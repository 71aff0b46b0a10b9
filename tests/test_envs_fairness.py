"""Mirror symmetry: the mirrored state (half turn about the centre spot, teams swapped) plays the mirrored match.

No rule of the match may look at a robot's index or team. The tactical world is exactly symmetric once each
team's random stream goes with it (`TacticalWorld.team_rng`), so the tests compare two worlds step by step:
one from a state, the other from its mirror image with the streams swapped.
"""

import math
from dataclasses import replace

import numpy as np
import pytest

from envs import make_match
from envs.actions import ACTION_COUNT, Action
from envs.calibration import load_calibration
from envs.possession import NO_ROBOT, ball_controller
from envs.referee import NO_TEAM
from envs.tactical import TacticalWorld, facing_of
from nao_wbc.planar import wrap_rad
from tactics import scripted_team

SHOOT = int(Action.SHOOT)

N = 4
# The shipped chances are about 0.001 a contact tick: these tests need many falls to check that they are fair.
FALLING = replace(load_calibration(), fall_chance_per_contact_tick=0.17)
ATOL = 1e-12  # headings in radians go through atan2, whose h and h + pi round differently [rad]


def swap_teams(a: np.ndarray, n: int = N) -> np.ndarray:
    """Robot arrays (B, 2N, ...): team 0's block and team 1's block exchanged."""
    return np.concatenate([a[:, n:], a[:, :n]], axis=1)


def mirror_robot(index: np.ndarray, n: int = N) -> np.ndarray:
    """Robot i of one team is robot i of the other in the mirrored state; NO_ROBOT stays."""
    return np.where(index == NO_ROBOT, NO_ROBOT, (index + n) % (2 * n))


def mirror_team(team: np.ndarray) -> np.ndarray:
    return np.where(team == NO_TEAM, NO_TEAM, 1 - team)


def set_state(w: TacticalWorld, xy, facing, kick_left, down_left, ball_xy, ball_v) -> None:
    """Bodies, kick and fall timers, ball; facing (B, R, 2) unit vectors of the headings."""
    w._xy[:], w._kick_left[:], w._down_left[:] = xy, kick_left, down_left
    w._facing[:] = facing
    w._kick_line[:], w._kick_strength_m[:] = facing, w.calibration.strongest_kick_m  # kicks under way: straight on
    w._contact_left[:] = w._kick_timing[SHOOT][1]  # ... shots, each meeting the ball when a shot's foot does
    w._ball_xy[:], w._ball_v[:] = ball_xy, ball_v


def mirrored_state(xy, facing, kick_left, down_left, ball_xy, ball_v):
    n = xy.shape[1] // 2
    return (swap_teams(-xy, n), swap_teams(-facing, n), swap_teams(kick_left, n), swap_teams(down_left, n), -ball_xy,
            -ball_v)



def random_midplay_state(w: TacticalWorld, rng: np.random.Generator):
    """Robots crowded round a ball that rolls among them, some mid-kick, some lying."""
    b, r = w.num_matches, 2 * w.team_size
    centre = rng.uniform([-2.0, -1.5], [2.0, 1.5], (b, 1, 2))
    xy = centre + rng.normal(0.0, 0.35, (b, r, 2))
    heading = facing_of(rng.uniform(-math.pi, math.pi, (b, r)))
    kick_left = np.where(rng.random((b, r)) < 0.2, rng.integers(1, w._kick_timing[SHOOT][0] + 1, (b, r)), 0)
    down_left = np.where(rng.random((b, r)) < 0.05, rng.integers(1, 40, (b, r)), 0)
    ball_xy = centre[:, 0] + rng.normal(0.0, 0.2, (b, 2))
    ball_v = rng.normal(0.0, 0.8, (b, 2))
    return xy, heading, kick_left, down_left, ball_xy, ball_v


def mirror_pair(state, seed: int, b: int):
    n = state[0].shape[1] // 2
    w, m = TacticalWorld(b, n, seed=seed, calibration=FALLING), TacticalWorld(b, n, seed=seed, calibration=FALLING)
    m.team_rng = [streams[::-1] for streams in m.team_rng]  # each team keeps its own stream
    set_state(w, *state)
    set_state(m, *mirrored_state(*state))
    return w, m


def assert_mirrored_bodies(w: TacticalWorld, m: TacticalWorld) -> None:
    n = w.team_size
    np.testing.assert_array_equal(m.robot_xy_m, swap_teams(-w.robot_xy_m, n))  # to the bit
    turned = m.robot_heading_rad - swap_teams(w.robot_heading_rad, n) - math.pi
    np.testing.assert_allclose(wrap_rad(turned), 0, atol=ATOL)
    np.testing.assert_array_equal(m.robot_busy, swap_teams(w.robot_busy, n))
    np.testing.assert_array_equal(m.robot_fallen, swap_teams(w.robot_fallen, n))
    np.testing.assert_array_equal(m.ball_xy_m, -w.ball_xy_m)
    np.testing.assert_array_equal(m.ball_velocity_mps, -w.ball_velocity_mps)


def test_a_ball_squeezed_between_two_teams_is_nobodys():
    """The review's case: blue 0 and red 0 face each other 0.3 m apart, the ball between them rolling sideways.
    Blue used to get the touch (argmin of two zero contact times picks index 0) in the state and its mirror."""
    w = TacticalWorld(1, 1, seed=0)
    state = (np.array([[[-0.15, 0.0], [0.15, 0.0]]]), facing_of(np.array([[0.0, math.pi]])), np.zeros((1, 2), int),
             np.zeros((1, 2), int), np.zeros((1, 2)), np.array([[0.0, 0.3]]))
    set_state(w, *state)
    assert w._bounce_gap_m > 0.15  # the ball overlaps both footprints
    m = TacticalWorld(1, 1, seed=0)
    set_state(m, *mirrored_state(*state))
    stay = np.full((1, 2), int(Action.STAY))
    touch, touch_m = w.step(stay).toucher[0], m.step(stay).toucher[0]
    assert touch_m == mirror_robot(np.array(touch), 1)
    assert touch == NO_ROBOT  # contested: neither team gets the touch, the restart or the credit
    np.testing.assert_array_equal(m.ball_velocity_mps, -w.ball_velocity_mps)


def test_equidistant_ball_is_controlled_by_nobody_but_teammates_resolve():
    dist = np.array([[0.2, 0.25, 0.2, 0.4], [0.2, 0.2, 0.3, 0.3], [0.5, 0.1, 0.1, 0.5]])
    standing = np.ones_like(dist, dtype=bool)
    np.testing.assert_array_equal(ball_controller(dist, standing), [NO_ROBOT, 0, NO_ROBOT])
    np.testing.assert_array_equal(ball_controller(dist[:, [2, 3, 0, 1]], standing), [NO_ROBOT, 2, NO_ROBOT])


def kicks_at_a_ball_between_them(blue_kicks: bool, red_kicks: bool):
    """Blue 0 and red 0 face each other, the ball midway and within both kicks' reach: (kickers, launched) of
    every tick of the kick, and the ball's speed after it [m/s]."""
    w = TacticalWorld(1, 1, seed=0)
    gap = w._bounce_gap_m + 0.5 * w.calibration.kick_reach_m
    set_state(w, np.array([[[-gap, 0.5], [gap, 0.5]]]), facing_of(np.array([[0.0, math.pi]])), np.zeros((1, 2), int),
              np.zeros((1, 2), int), np.array([[0.0, 0.5]]), np.zeros((1, 2)))
    ticks = w._kick_timing[SHOOT][0]
    w._kick_left[0] = [ticks if k else 0 for k in (blue_kicks, red_kicks)]  # both lined up, kicking
    events = [w.step(np.array([[int(Action.STAY)] * 2])) for _ in range(ticks)]
    return [e.kicker[0] for e in events], [e.launched[0] for e in events], np.linalg.norm(w.ball_velocity_mps[0])


def test_two_kicks_from_both_sides_block_each_other_and_are_nobodys():
    cal = TacticalWorld(1, 1).calibration
    launch_speed = math.sqrt(2 * cal.ball_rolling_decel_mps2 * cal.strongest_kick_m * cal.kick_roll_ratio)
    for blue_kicks, kicker in ((True, 0), (False, 1)):  # either kick alone reaches the ball and launches it
        kickers, launched, speed = kicks_at_a_ball_between_them(blue_kicks, not blue_kicks)
        assert kickers.count(kicker) == 1 and sum(launched) == 1
        assert speed > 0.5 * launch_speed
    kickers, launched, speed = kicks_at_a_ball_between_them(True, True)
    assert kickers == [NO_ROBOT] * len(kickers) and sum(launched) == 1  # both met it, on the same tick
    assert speed < 0.5 * launch_speed  # the two launches met head-on


@pytest.mark.parametrize("red", [False, True])
def test_two_robots_on_one_spot_facing_alike_part(red):
    """Teammates (or, with red, opponents) clipped into the same corner spot, facing the same way, come apart,
    and the mirrored pair comes apart in the mirrored way."""
    limits = TacticalWorld(1, 2)
    corner = [limits._x_limit_m, limits._y_limit_m]
    xy = np.array([[corner, [-1.0, 0.0], [1.0, 0.0], [-1.0, 1.0]]])
    pair = [0, 2 if red else 1]
    xy[0, pair[1]] = corner
    state = (xy, facing_of(np.zeros((1, 4))), np.zeros((1, 4), int), np.zeros((1, 4), int), np.zeros((1, 2)),
             np.zeros((1, 2)))
    w, m = mirror_pair(state, 0, 1)
    stay = np.full((1, 4), int(Action.STAY))
    for _ in range(5):
        w.step(stay)
        m.step(stay)
    assert np.linalg.norm(w.robot_xy_m[0, pair[0]] - w.robot_xy_m[0, pair[1]]) > 0.05
    assert_mirrored_bodies(w, m)


@pytest.mark.parametrize("seed", [0, 1])
def test_mirrored_states_play_mirrored_ticks(seed):
    """64 random mid-play states (crowds round a rolling ball, kicks and falls under way) and 300 ticks of random
    primitives: every body, event and random draw of the mirrored world is the mirror image."""
    rng = np.random.default_rng(100 + seed)
    b = 64
    w, m = mirror_pair(random_midplay_state(TacticalWorld(b, N, calibration=FALLING), rng), seed, b)
    kicks = touches = falls = 0
    for _ in range(300):
        a = rng.integers(0, ACTION_COUNT, (b, 2 * N))
        a[:, :] = np.where(rng.random((b, 2 * N)) < 0.3, int(Action.SHOOT), a)  # plenty of kicks
        ev, ev_m = w.step(a), m.step(swap_teams(a))
        np.testing.assert_array_equal(ev_m.kicker, mirror_robot(ev.kicker))
        np.testing.assert_array_equal(ev_m.toucher, mirror_robot(ev.toucher))
        np.testing.assert_array_equal(ev_m.fell, swap_teams(ev.fell))
        assert_mirrored_bodies(w, m)
        kicks += (ev.kicker >= 0).sum()
        touches += (ev.toucher >= 0).sum()
        falls += ev.fell.sum()
    assert kicks > 10 and touches > 100 and falls > 10  # the rules under test were exercised


def test_mirrored_matches_score_observe_and_reward_alike():
    """The whole rule layer (referee, possession, observations, rewards, statistics) through SoccerMatch: blue i's
    observation and reward in one match are red i's in the mirrored one, and the score is swapped."""
    rng = np.random.default_rng(7)
    b = 32
    match, mirror = (make_match("tactical", N, b, seed=3, calibration=FALLING),
                     make_match("tactical", N, b, seed=3, calibration=FALLING))
    match.reset()
    mirror.reset()
    mirror.world.team_rng = [streams[::-1] for streams in mirror.world.team_rng]
    state = random_midplay_state(match.world, rng)
    set_state(match.world, *state)
    set_state(mirror.world, *mirrored_state(*state))
    chaser = scripted_team("chaser")  # plays both teams of the first match; the mirror gets the same choices
    obs, goals = match.observe()[0], 0
    for _ in range(400):
        a = chaser.act(obs.reshape(b * 2 * N, -1)).reshape(b, 2 * N)
        a = np.where(rng.random((b, 2 * N)) < 0.2, rng.integers(0, ACTION_COUNT, (b, 2 * N)), a)
        t, t_m = match.step(a), mirror.step(swap_teams(a))
        obs = t.observation
        np.testing.assert_allclose(t_m.observation, swap_teams(t.observation), atol=1e-5)
        np.testing.assert_allclose(t_m.reward, swap_teams(t.reward), atol=1e-9)
        np.testing.assert_array_equal(t_m.scorer, mirror_team(t.scorer))
        np.testing.assert_array_equal(t_m.out_of_play, t.out_of_play)
        goals += (t.scorer != NO_TEAM).sum()
    np.testing.assert_array_equal(mirror.referee.score, match.referee.score[:, ::-1])
    for name in ("goals", "control_ticks", "passes_attempted", "passes_completed", "shots"):
        np.testing.assert_array_equal(getattr(mirror.stats, name), getattr(match.stats, name)[:, ::-1], err_msg=name)
    np.testing.assert_array_equal(mirror.stats.falls, swap_teams(match.stats.falls))
    assert goals > 0 and match.stats.shots.sum() > 0 and match.stats.falls.sum() > 0
