"""PhysicsWorld: the same interface and spaces as the tactical world, goals that stop the ball, kicks and
determinism and seeded kick-offs in full physics (small teams so each test takes seconds)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import envs
from envs.actions import ACTION_COUNT, Action, kick_targets
from envs.physics import (
    AIM_FROM_BALL_M,
    POST_RADIUS_M,
    SEEDED,
    WALK_UP_REACH_M,
    PhysicsWorld,
    ball_contact_depths,
)
from envs.possession import NO_ROBOT, uncontested_robot
from nao_wbc.mujoco_model import BALL_RADIUS_M
from nao_wbc.planar import from_frame
from nao_wbc.primitives import Primitive


@pytest.fixture(scope="module")
def world() -> PhysicsWorld:
    return PhysicsWorld(team_size=1)


def _roll_ball(w: PhysicsWorld, xy, v_xy) -> None:
    w.place_ball(np.ones(1, bool), np.array([xy]))
    dof = w.squad.ball_dof[0]
    w.data.qvel[dof:dof + 2] = v_xy


def _stand_apart(w: PhysicsWorld) -> None:
    """Both robots near the halfway line, far from the goals."""
    w.place_robots(np.ones(1, bool), np.array([[[-0.5, 1.5], [0.5, 1.5]]]), np.array([[0.0, math.pi]]))


def test_spaces_are_those_of_the_tactical_world():
    physics = envs.make("physics", team_size=1, seed=0, match_length_s=1.0)
    tactical = envs.make("tactical", team_size=1, seed=0, match_length_s=1.0)
    for a in tactical.possible_agents:
        assert physics.observation_space(a) == tactical.observation_space(a)
        assert physics.action_space(a) == tactical.action_space(a)
    obs, _ = physics.reset(seed=0)
    assert all(physics.observation_space(a).contains(o) for a, o in obs.items())


def test_the_net_stops_a_shot_inside_the_goal(world):
    _stand_apart(world)
    hx, depth = world.field.half_length_m, world.field.goal_depth_m
    _roll_ball(world, (hx - 0.4, 0.0), (3.0, 0.0))
    for _ in range(10):
        world.step(np.full((1, 2), int(Primitive.STAY)))
    x = world.ball_xy_m[0, 0]
    assert hx + BALL_RADIUS_M < x < hx + depth, f"ball at x={x:.2f} m: not stopped in the goal"


def test_a_shot_at_the_post_comes_back(world):
    _stand_apart(world)
    hx = world.field.half_length_m
    y_post = world.field.goal_half_width_m + POST_RADIUS_M
    _roll_ball(world, (hx - 0.6, y_post), (2.0, 0.0))
    for _ in range(8):
        world.step(np.full((1, 2), int(Primitive.STAY)))
    assert world.ball_xy_m[0, 0] < hx, "the post let the ball through"


def test_a_kick_is_reported_and_moves_the_ball_forward(world):
    _stand_apart(world)
    world.place_robots(np.ones(1, bool), np.array([[[0.0, 0.0], [0.5, 1.5]]]), np.array([[0.0, math.pi]]))
    foot = world.data.site_xpos[world.model.site("r0/left_foot").id]
    world.place_ball(np.ones(1, bool), np.array([[foot[0] + 0.14, foot[1]]]))
    kickers, touchers, passing = set(), set(), False
    for _ in range(30):  # SHOOT: the walk-up kick toward the goal, from a ball just ahead of the foot
        events = world.step(np.array([[int(Action.SHOOT), int(Action.STAY)]]))
        kickers.add(int(events.kicker[0]))
        touchers.add(int(events.toucher[0]))
        passing |= bool(events.passing[0])
    assert 0 in kickers and 0 in touchers
    assert not passing  # a SHOOT's kick is no pass (envs.stats)
    assert 1 not in kickers
    assert world.ball_xy_m[0, 0] > 1.0, "the kick did not send the ball forward"
    assert not world.robot_fallen.any()


def test_shoot_and_pass_are_walk_up_kicks_at_the_rules_targets():
    w = PhysicsWorld(team_size=2, variation=None)
    xy = np.array([[[0.0, 0.0], [2.0, 1.0], [-2.0, 2.0], [-2.0, -2.0]]])
    w.place_robots(np.ones(1, bool), xy, np.zeros((1, 4)))
    w.place_ball(np.ones(1, bool), np.array([[0.5, 0.1]]))
    shot, _ = kick_targets(w.robot_xy_m, np.array([0]), w.ball_xy_m, w.field, w.kick_rule, np.array([False]))
    pass_xy, strength = kick_targets(w.robot_xy_m, np.array([0]), w.ball_xy_m, w.field, w.kick_rule,
                                     np.array([True]))
    pose = np.array([*w.squad.robots[0].position_xy(), w.squad.robots[0].yaw_rad()])
    for action, target, asked in ((Action.SHOOT, shot[0], None), (Action.PASS, pass_xy[0], strength[0])):
        kick = w._walk_up_kick(0, action)
        assert kick.primitive is Primitive.KICK
        np.testing.assert_allclose(from_frame(pose, kick.ball_xy_m), w.ball_xy_m[0], atol=1e-9)
        np.testing.assert_allclose(from_frame(pose, kick.target_xy_m), target, atol=1e-9)
        assert kick.strength_m == (None if asked is None else pytest.approx(asked))  # SHOOT: the strongest
    assert pass_xy[0] == pytest.approx(w.robot_xy_m[0, 1], abs=0.02)  # to the teammate
    w.step(np.array([[int(Action.PASS), int(Action.STAY), int(Action.STAY), int(Action.STAY)]]))
    assert w.squad.controllers[0].command.primitive is Primitive.KICK and w.robot_busy[0, 0]  # walking up
    w.step(np.array([[int(Action.WALK), int(Action.STAY), int(Action.STAY), int(Action.STAY)]]))
    assert w.squad.controllers[0].command.primitive is Primitive.KICK  # committed: the WALK is ignored
    far = w.robot_xy_m[0, 3] + [WALK_UP_REACH_M + 0.1, 0.0]
    w.place_ball(np.ones(1, bool), far[None])
    assert w._walk_up_kick(3, Action.SHOOT) is None  # out of reach: the robot stands, as in the tactical world


@pytest.mark.parametrize("gap_m", [0.10, 0.14, 0.20])
def test_one_kick_is_one_launch(world, gap_m):
    # a swing's foot can stay on the ball into the next decision tick: that is still the one kick (a ball 10 cm
    # off the toe was reported kicked on two ticks running, and a shot so counted twice)
    world.place_robots(np.ones(1, bool), np.array([[[0.0, 0.0], [0.5, 1.5]]]), np.array([[0.0, math.pi]]))
    foot = world.data.site_xpos[world.model.site("r0/left_foot").id]
    world.place_ball(np.ones(1, bool), np.array([[foot[0] + gap_m, foot[1]]]))
    kick_ticks = []
    for t in range(40):
        events = world.step(np.array([[int(Action.SHOOT), int(Action.STAY)]]))
        if events.kicker[0] == 0:
            kick_ticks.append(t)
        elif kick_ticks:
            break  # the kick is over once the ball has left the foot; a new SHOOT would walk up again
    assert len(kick_ticks) == 1, f"kick events on ticks {kick_ticks}"


def test_a_pass_kicked_after_the_robot_commits_is_reported_as_a_pass():
    # the walk-up lines up, commits and kicks over several decision ticks; the kick must still count as a PASS
    # (it was reported as none, so physics matches counted almost no passes: 1 of 69 PASS walk-ups in 20 minutes)
    w = PhysicsWorld(team_size=2, variation=None)
    xy = np.array([[[0.0, 0.0], [2.0, 0.3], [-2.0, 2.0], [-2.0, -2.0]]])
    w.place_robots(np.ones(1, bool), xy, np.array([[0.0, math.pi, 0.0, 0.0]]))
    w.place_ball(np.ones(1, bool), np.array([[0.35, 0.0]]))
    committed_before_contact = False
    for _ in range(40):
        events = w.step(np.array([[int(Action.PASS), int(Action.STAY), int(Action.STAY), int(Action.STAY)]]))
        if events.kicker[0] == 0:
            break
        committed_before_contact |= w.squad.controllers[0].busy
    assert events.kicker[0] == 0, "no kick in 8 s"
    assert committed_before_contact  # the case this test is about: a kick from a committed robot
    assert events.passing[0]


def test_a_walk_up_that_steps_up_again_stays_committed(world):
    # the body calls a kick off when its stop carried the feet off the line, and walks up again; the world had
    # dropped the robot's command while it was committed, so the next command of any kind replaced the walk-up
    world.place_robots(np.ones(1, bool), np.array([[[0.0, 0.0], [-1.0, 1.5]]]), np.array([[0.0, 0.0]]))
    world.place_ball(np.ones(1, bool), np.array([[0.6, 0.0]]))
    world.step(np.array([[int(Action.SHOOT), int(Action.STAY)]]))
    ctrl = world.squad.controllers[0]
    assert ctrl.walking_up
    world._commands[0] = None  # as a commit leaves it, when the body then steps up again
    world.step(np.array([[int(Action.WALK), int(Action.STAY)]]))
    assert ctrl.command.primitive is Primitive.KICK and ctrl.walking_up  # the WALK is ignored


def test_a_ball_on_its_aim_point_is_still_kicked_toward_it(world):
    # the ball 4 cm before the goal line at the goal's centre: the shot's aim point lies 4 cm from it (a
    # match once ended here with the body's 'target on the ball' error)
    f = world.field
    world.place_robots(np.ones(1, bool), np.array([[[f.half_length_m - 0.5, 0.0], [-1.0, 1.5]]]),
                       np.array([[0.0, math.pi]]))
    world.place_ball(np.ones(1, bool), np.array([[f.half_length_m - 0.04, 0.0]]))
    target, _ = kick_targets(world.robot_xy_m, np.array([0]), world.ball_xy_m, f, world.kick_rule,
                             np.array([False]))
    assert math.dist(target[0], world.ball_xy_m[0]) < 0.05  # what the rule gives: on the ball for the body
    kick = world._walk_up_kick(0, Action.SHOOT)
    ball, aim = np.array(kick.ball_xy_m), np.array(kick.target_xy_m)
    assert np.linalg.norm(aim - ball) >= AIM_FROM_BALL_M - 1e-9
    assert (aim - ball)[0] > 0.99 * np.linalg.norm(aim - ball)  # still toward the goal, ahead of the robot


def test_same_commands_same_match():
    rng = np.random.default_rng(3)
    plan = rng.integers(0, ACTION_COUNT, size=(15, 1, 2))
    runs = []
    for _ in range(2):
        w = PhysicsWorld(team_size=1)
        _stand_apart(w)
        w.place_ball(np.ones(1, bool), np.array([[0.0, 1.5]]))
        for a in plan:
            w.step(a)
        runs.append((w.robot_xy_m.copy(), w.robot_heading_rad.copy(), w.ball_xy_m.copy()))
    for first, second in zip(*runs, strict=True):
        np.testing.assert_array_equal(first, second)


def test_one_match_at_a_time():
    with pytest.raises(ValueError, match="one match at a time"):
        PhysicsWorld(num_matches=2, team_size=1)


def test_events_name_no_robot_when_nobody_touches_the_ball(world):
    _stand_apart(world)
    world.place_ball(np.ones(1, bool), np.array([[0.0, -1.5]]))
    events = world.step(np.full((1, 2), int(Primitive.STAY)))
    assert events.kicker[0] == NO_ROBOT and events.toucher[0] == NO_ROBOT


def test_the_ball_toucher_is_the_deepest_contact_not_the_first_listed():
    """Contacts (geom1, geom2, dist) as MuJoCo lists them: robot 1's shallow touch comes before robot 6's deep
    one; geom 0 is the floor (no robot), geom 9 the ball."""
    robot_of_geom = np.array([NO_ROBOT, 0, 1, 1, 4, 5, 6, 7, 7, NO_ROBOT])
    ball = 9
    geom1, geom2 = np.array([0, 2, 9, 3]), np.array([9, 9, 6, 9])
    depth = ball_contact_depths(geom1, geom2, np.array([-1e-3, -1e-4, -2e-3, -5e-4]), ball, robot_of_geom, 8)
    np.testing.assert_array_equal(depth, [np.inf, -5e-4, np.inf, np.inf, np.inf, np.inf, -2e-3, np.inf])
    assert uncontested_robot(depth[None], 4)[0] == 6
    level = ball_contact_depths(geom1, geom2, np.array([0.0, -2e-3, -2e-3, 0.0]), ball, robot_of_geom, 8)
    assert uncontested_robot(level[None], 4)[0] == NO_ROBOT  # blue 1 and red 2 equally deep: nobody's touch


def _kick_off_and_play(seed: int, seconds: float = 4.0) -> tuple[np.ndarray, np.ndarray]:
    match = envs.make_match("physics", team_size=2, seed=seed, match_length_s=60.0)
    match.reset(seed=seed)
    start = match.world.robot_xy_m.copy()
    for _ in range(round(seconds / match.world.tick_s)):
        match.world.step(np.full((1, 4), int(Primitive.WALK)))
    return start, np.concatenate([match.world.robot_xy_m.ravel(), match.world.robot_heading_rad.ravel()])


def test_a_seed_places_the_kick_off_within_its_jitter_and_two_seeds_play_two_matches():
    start, played = _kick_off_and_play(0)
    again_start, again_played = _kick_off_and_play(0)
    np.testing.assert_array_equal(played, again_played)  # same seed, same match, to the bit
    np.testing.assert_array_equal(start, again_start)
    other_start, other_played = _kick_off_and_play(1)
    assert not np.array_equal(start, other_start) and not np.array_equal(played, other_played)
    world = envs.make_match("physics", team_size=2, seed=0).world
    xy, heading = world.kick_off_spots(np.zeros((1, 4, 2)), np.zeros((1, 4)), np.ones(1, bool))
    assert 0.0 < np.abs(xy).max() <= SEEDED.kick_off_jitter_m
    assert 0.0 < np.abs(heading).max() <= SEEDED.kick_off_jitter_rad


def _drawn(world: PhysicsWorld) -> tuple[np.ndarray, float, float]:
    ball = world.model.body("ball0").id
    return (world.model.actuator_gainprm[:, 0].copy(), float(world.model.body_mass[ball]),
            float(world.model.geom_friction[world.model.geom("ball0").id, 2]))


def test_each_seed_draws_servos_and_ball_within_their_spread_and_reseeding_does_not_compound():
    exact = PhysicsWorld(team_size=1, variation=None)
    gain0, mass0, rolling0 = _drawn(exact)
    assert exact.squad.robots[0].sensors is None
    world = PhysicsWorld(team_size=1, seed=0)
    gain, mass, rolling = _drawn(world)
    assert 0.0 < np.abs(gain / gain0 - 1.0).max() <= SEEDED.servo_gain_spread
    assert 0.0 < abs(mass / mass0 - 1.0) <= SEEDED.ball_mass_spread
    assert 0.0 < abs(rolling / rolling0 - 1.0) <= SEEDED.ball_rolling_friction_spread
    world.seed(1)
    assert not np.array_equal(_drawn(world)[0], gain)
    world.seed(0)  # drawn from the values as built, not from the last draw
    np.testing.assert_array_equal(_drawn(world)[0], gain)
    assert _drawn(world)[1:] == (mass, rolling)


def test_the_sensors_read_within_their_noise():
    world = PhysicsWorld(team_size=1, seed=0)
    nao = world.squad.robots[0]
    reads = [nao.read_sensors() for _ in range(400)]
    nao.sensors, truth = None, nao.read_sensors()
    gyro = np.array([r.gyro_radps for r in reads])
    noise = SEEDED.sensors
    assert np.allclose(gyro.std(axis=0), noise.gyro_sd_radps, rtol=0.2)  # the robot stands still
    tilt = [math.acos(min(1.0, abs(float(np.dot(r.imu_quat, truth.imu_quat))))) * 2 for r in reads]
    assert 0.0 < np.mean(tilt) < 4 * noise.attitude_bias_sd_rad  # a fixed tilt per robot, and white noise
    encoders = PhysicsWorld(team_size=1, seed=0).squad.robots[0].joint_positions()
    np.testing.assert_allclose(encoders / noise.encoder_step_rad, np.round(encoders / noise.encoder_step_rad),
                               atol=1e-9)
