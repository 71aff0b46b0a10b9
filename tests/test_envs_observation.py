"""Team-frame observations: the two teams see mirror images when the positions mirror; the layout is s_t."""

import math

import numpy as np

from envs import make_match
from envs.actions import Action
from envs.observation import ObservationLayout
from envs.referee import mirror_xy


def test_observations_mirror_between_teams():
    n = 4
    match = make_match(team_size=n, num_matches=1, seed=0)
    match.reset()
    w = match.world
    rng = np.random.default_rng(0)
    blue = rng.uniform([-2.5, -2.0], [2.5, 2.0], size=(n, 2))
    heading = rng.uniform(-math.pi, math.pi, n)
    xy = np.concatenate([blue, mirror_xy(blue)])[None]
    w.place_robots(np.array([True]), xy, np.concatenate([heading, heading + math.pi])[None])
    w.place_ball(np.array([True]), np.array([[0.0, 0.0]]))
    w._kick_left[0, 1] = w._kick_left[0, 5] = 3  # busy robots mirror too
    obs = match.observe()[0][0]
    np.testing.assert_allclose(obs[:n], obs[n:], atol=1e-6)
    lay = ObservationLayout(n)
    assert obs[1, lay.busy] == 1.0 and obs[0, lay.busy] == 0.0


def test_layout_holds_positions_ball_control_and_heading():
    n = 2
    match = make_match(team_size=n, num_matches=1, seed=0)
    match.reset()
    w = match.world
    xy = np.array([[[-1.0, 0.5], [0.2, 0.0], [1.0, -0.5], [2.0, 1.0]]])
    w.place_robots(np.array([True]), xy, np.array([[0.0, math.pi / 2, math.pi, 0.0]]))
    w.place_ball(np.array([True]), np.array([[0.3, 0.0]]))  # robot 1 controls it
    obs = match.observe()[0][0]
    lay = ObservationLayout(n)
    assert obs.shape == (2 * n, lay.size) and obs.dtype == np.float32
    np.testing.assert_allclose(obs[1, lay.own], [0.2, 0.0, -1.0, 0.5])  # self first
    np.testing.assert_allclose(obs[1, lay.opponents], [1.0, -0.5, 2.0, 1.0])
    np.testing.assert_allclose(obs[1, lay.control], [1, 0, 0, 0])
    np.testing.assert_allclose(obs[0, lay.control], [0, 1, 0, 0])
    np.testing.assert_allclose(obs[2, lay.control], [0, 0, 0, 1])  # red 2 sees: self, red 3, blue 0, blue 1
    np.testing.assert_allclose(obs[2, lay.own], [-1.0, 0.5, -2.0, -1.0])  # in red's frame
    np.testing.assert_allclose(obs[2, lay.ball], [-0.3, 0.0], atol=1e-7)
    np.testing.assert_allclose(obs[1, lay.heading], [0.0, 1.0], atol=1e-7)
    np.testing.assert_allclose(obs[2, lay.heading], [1.0, 0.0], atol=1e-7)  # red faces -x: +x in its frame


def test_odometry_says_how_fast_each_robot_walked_and_turned_in_the_last_tick():
    """A robot walking reports its speed along its heading, one turning its turn rate (left +, in both teams'
    frames alike), each as the world moved it; a kick-off sets them down at rest."""
    n = 2
    match = make_match(team_size=n, num_matches=1, seed=0)
    obs = match.reset()
    lay = ObservationLayout(n)
    assert not obs[0][:, lay.odometry].any()
    w, dt = match.world, match.world.tick_s
    walk, left, right, stay = (int(a) for a in (Action.WALK, Action.TURN_LEFT, Action.TURN_RIGHT, Action.STAY))
    for _ in range(8):
        xy, heading = w.robot_xy_m[0].copy(), w.robot_heading_rad[0].copy()
        obs = match.step(np.array([[walk, left, stay, right]])).observation[0]
        went = np.einsum("rd,rd->r", w.robot_xy_m[0] - xy, np.stack([np.cos(heading), np.sin(heading)], axis=1))
        turned = (w.robot_heading_rad[0] - heading + math.pi) % (2 * math.pi) - math.pi
        np.testing.assert_allclose(obs[:, lay.odometry], np.stack([went, turned], axis=1) / dt, atol=1e-5)
    assert obs[0, lay.odometry][0] > 0.1 and obs[1, lay.odometry][1] > 1.0 and obs[3, lay.odometry][1] < -1.0
    assert not obs[2, lay.odometry].any()
    match.reset()
    assert not match.observe()[0][0][:, lay.odometry].any()
