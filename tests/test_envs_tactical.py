"""TacticalWorld kinematics: primitives move bodies as calibrated, footprints never overlap, the ball bounces."""

import math

import numpy as np
import pytest

from envs.actions import Action
from envs.calibration import CONTACT_RANGE_M, load_calibration
from envs.field import field_for_team_size
from envs.locomotion import replay
from envs.possession import CONTROL_RADIUS_M
from envs.referee import NO_TEAM, goal_scored
from envs.tactical import TacticalWorld

CAL = load_calibration()
WALK, LEFT, RIGHT, SHOOT, STAY, PASS = (int(a) for a in Action)


def world():
    """One robot a side on the 4v4 pitch, far apart, the ball between them."""
    w = TacticalWorld(1, 1, field=field_for_team_size(4), seed=0)
    w.place_robots(np.ones(1, bool), np.array([[[-2.0, -1.5], [2.0, 1.5]]]), np.zeros((1, 2)))
    w.place_ball(np.ones(1, bool), np.array([[0.0, 1.0]]))
    return w


def test_walk_and_turn_reach_the_calibrated_rates_through_the_bodys_delay_and_ramps():
    """Each tick goes and turns as `envs.locomotion` replays the commands, and after the ramps at the calibrated
    rates: robot 0 walks, robot 1 turns left."""
    w = world()
    ticks = 12

    def replayed(action):
        return replay(np.full(ticks, action), CAL.walk_speed_mps, CAL.turn_rate_radps, CAL.walk_accel_mps2,
                      CAL.turn_accel_radps2, round(CAL.walk_delay_s / w.tick_s), w.tick_s)

    (went, _), (_, turned) = replayed(WALK), replayed(LEFT)
    x, heading = [], []
    for _ in range(ticks):
        w.step(np.array([[WALK, LEFT]]))
        x.append(w.robot_xy_m[0, 0, 0])
        heading.append(w.robot_heading_rad[0, 1])
    np.testing.assert_allclose(np.diff(x, prepend=-2.0), went, atol=1e-12)
    np.testing.assert_allclose(np.diff(np.unwrap(heading), prepend=0.0), turned, atol=1e-12)
    assert went[0] == 0.0 < went[2] < went[-1] == pytest.approx(CAL.walk_speed_mps * w.tick_s)  # delayed, ramped
    assert turned[-1] == pytest.approx(CAL.turn_rate_radps * w.tick_s)


def test_a_turn_carries_on_after_the_robot_is_told_to_walk_and_a_stay_ends_the_stride_at_once():
    w = world()
    for _ in range(10):
        w.step(np.array([[LEFT, WALK]]))
    heading, x = [w.robot_heading_rad[0, 0]], [w.robot_xy_m[0, 1, 0]]
    for _ in range(3):
        w.step(np.array([[WALK, STAY]]))
        heading.append(w.robot_heading_rad[0, 0])
        x.append(w.robot_xy_m[0, 1, 0])
    delay, heading = round(CAL.walk_delay_s / w.tick_s), np.unwrap(heading)
    # the turn goes on at full rate until the WALK reaches the walk, then slows down without stopping at once
    assert np.diff(heading)[:delay] == pytest.approx(CAL.turn_rate_radps * w.tick_s)
    assert 0.0 < np.diff(heading)[delay] < CAL.turn_rate_radps * w.tick_s
    # the walking robot 1 goes on for the delay, then stops within a tick
    assert np.diff(x)[:delay] == pytest.approx(CAL.walk_speed_mps * w.tick_s)
    assert np.diff(x)[delay + 1:] == pytest.approx(0.0)


def test_one_shoot_is_the_whole_walk_up_kick_toward_the_goal():
    w = world()
    w.place_robots(np.array([True]), np.array([[[-0.8, 0.6], [2.0, 1.5]]]), np.zeros((1, 2)))
    events = [w.step(np.array([[SHOOT, STAY]]))]  # one choice; from here on its commands are ignored
    track = [(-0.8, 0.6), tuple(w.robot_xy_m[0, 0])]
    while w.robot_busy[0, 0]:
        events.append(w.step(np.array([[WALK, STAY]])))
        track.append(tuple(w.robot_xy_m[0, 0]))
        assert len(events) < 100
    walk_up = next(k for k in range(1, len(track)) if track[k] == track[k - 1]) - 1  # it stands to kick
    walked = math.dist(track[walk_up], track[0])
    assert walked / (walk_up * w.tick_s) == pytest.approx(CAL.approach_speed_mps, rel=0.15)
    assert len(events) - walk_up + 1 == math.ceil(CAL.kick_duration_s / w.tick_s - 1e-9)  # lining up counts
    assert len(set(track[walk_up:])) == 1  # it kicked where it lined up, not walking on as told
    assert [e.kicker[0] for e in events].count(0) == 1
    assert not any(e.passing[0] for e in events)  # a SHOOT's kick is no pass (envs.stats)
    for _ in range(80):
        w.step(np.array([[STAY, STAY]]))
    roll = math.dist(w.ball_xy_m[0], (0.0, 1.0))
    assert roll == pytest.approx(CAL.strongest_kick_m * CAL.kick_roll_ratio, rel=3 * CAL.kick_roll_ratio_std + 0.05)
    heading = math.atan2(w.ball_xy_m[0, 1] - 1.0, w.ball_xy_m[0, 0])
    f = w.field
    assert math.atan2(-f.goal_half_width_m - 1.0, f.half_length_m) - 0.15 < heading < math.atan2(
        f.goal_half_width_m - 1.0, f.half_length_m) + 0.15  # at the goal mouth, within the direction spread


def test_a_pass_kicks_with_its_own_timing():
    """PASS is the walk-up kick at a pass's strength, which the body mostly kicks from the walk: busy
    pass_duration_s from lined up and meeting the ball pass_contact_s after it (SHOOT: kick_duration_s and
    kick_contact_s, the standing kick)."""
    w = TacticalWorld(1, 2, field=field_for_team_size(4), seed=0)
    w.place_robots(np.ones(1, bool), np.array([[[-0.8, 0.6], [1.5, 1.5], [3.0, -2.0], [3.0, 2.0]]]), np.zeros((1, 4)))
    w.place_ball(np.ones(1, bool), np.array([[0.0, 1.0]]))
    events, track = [w.step(np.array([[PASS, STAY, STAY, STAY]]))], [(-0.8, 0.6), tuple(w.robot_xy_m[0, 0])]
    while w.robot_busy[0, 0]:
        events.append(w.step(np.array([[WALK, STAY, STAY, STAY]])))
        track.append(tuple(w.robot_xy_m[0, 0]))
        assert len(events) < 100
    lined_up = next(k for k in range(1, len(track)) if track[k] == track[k - 1]) - 2  # the tick it lined up in
    ticks = math.ceil(CAL.pass_duration_s / w.tick_s - 1e-9)
    assert len(events) - lined_up == ticks  # lining up counts
    kicked = [e.kicker[0] for e in events].index(0)
    assert [bool(e.passing[0]) for e in events] == [k == kicked for k in range(len(events))]  # reported as a PASS
    assert kicked - lined_up == min(ticks - 1, round(CAL.pass_contact_s / w.tick_s))
    assert CAL.pass_duration_s < CAL.kick_duration_s  # the kick from a walk: no stop before it


def test_a_ball_out_of_reach_is_not_walked_up_to():
    w = world()
    before = w.robot_xy_m.copy()
    for _ in range(5):
        w.step(np.array([[SHOOT, PASS]]))
    assert w.robot_xy_m == pytest.approx(before) and not w.robot_busy.any()


def test_a_walk_up_gives_up_when_the_ball_is_moved_away():
    w = world()
    w.place_robots(np.array([True]), np.array([[[-0.8, 0.6], [2.0, 1.5]]]), np.zeros((1, 2)))
    for _ in range(3):
        w.step(np.array([[SHOOT, STAY]]))
        assert w.robot_busy[0, 0]
    w.place_ball(np.ones(1, bool), np.array([[-0.5, 1.2]]))  # still within reach, but 0.5 m from where it was
    xy = w.robot_xy_m[0, 0].copy()
    events = w.step(np.array([[WALK, STAY]]))
    assert not w.robot_busy[0, 0] and w.robot_xy_m[0, 0] == pytest.approx(xy)  # it stood, and is free again
    for _ in range(1 + round(CAL.walk_delay_s / w.tick_s)):  # its WALK reaches the walk after the body's delay
        w.step(np.array([[WALK, STAY]]))
    assert w.robot_xy_m[0, 0, 0] > xy[0] and events.kicker[0] != 0


def test_a_walk_up_not_lined_up_in_time_gives_up():
    w = world()
    w.place_robots(np.array([True]), np.array([[[-0.8, 0.6], [2.0, 1.5]]]), np.zeros((1, 2)))
    w.step(np.array([[SHOOT, STAY]]))
    assert w.robot_busy[0, 0]
    w._walk_up_ticks[0, 0] = w._walk_up_timeout_ticks  # as if it had walked up for the body's 10 s
    xy = w.robot_xy_m[0, 0].copy()
    w.step(np.array([[WALK, STAY]]))
    assert not w.robot_busy[0, 0] and w.robot_xy_m[0, 0] == pytest.approx(xy)


def test_pass_rolls_to_the_receiver():
    w = TacticalWorld(1, 2, field=field_for_team_size(4), seed=0)
    w.place_robots(np.ones(1, bool), np.array([[[-0.5, 0.0], [1.5, 1.5], [3.0, -2.0], [3.0, 2.0]]]),
                   np.zeros((1, 4)))
    w.place_ball(np.ones(1, bool), np.array([[-0.2, 0.0]]))
    kicked, closest = False, math.inf
    for _ in range(200):
        kicked |= bool(w.step(np.array([[PASS, STAY, STAY, STAY]])).kicker[0] == 0)
        closest = min(closest, math.dist(w.ball_xy_m[0], (1.5, 1.5)))
        if kicked and np.hypot(*w.ball_velocity_mps[0]) < 0.01:
            break
    assert kicked
    # It reaches the receiver (within its control, within the launch's direction spread), rolling.
    assert closest < CONTROL_RADIUS_M


def test_footprints_never_overlap():
    w = TacticalWorld(16, 4, seed=1)
    rng = np.random.default_rng(0)
    w.place_robots(np.ones(16, bool), rng.uniform(-0.4, 0.4, (16, 8, 2)), rng.uniform(-3, 3, (16, 8)))
    for _ in range(20):
        w.step(np.full((16, 8), WALK))
    d = w.robot_xy_m[:, :, None] - w.robot_xy_m[:, None]
    dist = np.hypot(d[..., 0], d[..., 1]) + np.eye(8) * 10
    assert dist.min() > 2 * CAL.robot_radius_m - 0.05  # residual of one push per tick in a crowd


def test_ball_bounces_off_a_robot_and_walking_pushes_it():
    w = world()
    w.place_robots(np.array([True]), np.array([[[1.0, 1.0], [2.0, -1.5]]]), np.array([[math.pi, 0.0]]))
    w.place_ball(np.array([True]), np.array([[0.0, 1.0]]))
    w._ball_v[0] = (1.5, 0.0)
    touched = [w.step(np.array([[STAY, STAY]])).toucher[0] for _ in range(6)]
    assert 0 in touched and w.ball_velocity_mps[0, 0] < 0  # bounced back
    assert w.ball_xy_m[0, 0] < 1.0 - CAL.robot_radius_m
    w = world()
    w.place_robots(np.array([True]), np.array([[[-0.5, 1.0], [2.0, -1.5]]]), np.zeros((1, 2)))
    for _ in range(40):
        w.step(np.array([[WALK, STAY]]))
    assert w.ball_xy_m[0, 0] > w.robot_xy_m[0, 0, 0] > 0.5  # dribbled ahead of the robot


def test_a_ball_walked_into_leaves_at_the_calibrated_push_speed():
    """The body's swing foot meets a ball it walks into faster than its torso moves: the ball leaves at
    walk_push_ratio times the walk speed (the body: about 3x), whatever the restitution."""
    from dataclasses import replace

    for restitution in (1.0, 0.5):
        cal = replace(CAL, ball_restitution=restitution)
        w = TacticalWorld(1, 1, calibration=cal, seed=0)
        w.place_robots(np.array([True]), np.array([[[-1.0, 1.0], [2.0, -1.5]]]), np.zeros((1, 2)))
        w.place_ball(np.array([True]), np.array([[0.0, 1.0]]))
        top = 0.0
        for _ in range(25):  # from standing: the body's delay and ramp, then 0.6 m at the walk speed
            w.step(np.array([[WALK, STAY]]))
            top = max(top, float(np.hypot(*w.ball_velocity_mps[0])))
        # the push, less the roll's deceleration within the tick it came in
        assert top == pytest.approx(cal.walk_push_ratio * cal.walk_speed_mps, abs=cal.ball_rolling_decel_mps2 * 0.2)


def test_a_robot_walking_into_a_standing_one_stops_short_and_side_steps_round_it():
    """The body's walk round a robot in its way: the walker stops with the other's centre `avoid_gap_m` ahead
    (never pushing it), side-steps away from the side it stands on, and walks on past it."""
    w = TacticalWorld(1, 1, seed=0)
    w.place_robots(np.ones(1, bool), np.array([[[-0.8, 0.0], [0.0, 0.05]]]), np.array([[0.0, math.pi]]))
    w.place_ball(np.ones(1, bool), np.array([[3.0, 2.0]]))
    ahead = []
    for _ in range(40):
        w.step(np.array([[WALK, STAY]]))
        ahead.append(-w.robot_xy_m[0, 0, 0] if abs(w.robot_xy_m[0, 0, 1] - 0.05) < 0.3 else np.inf)
    np.testing.assert_allclose(w.robot_xy_m[0, 1], [0.0, 0.05])  # not pushed
    assert min(ahead) == pytest.approx(CAL.avoid_gap_m, abs=0.05)
    assert w.robot_xy_m[0, 0, 1] < -0.2 and w.robot_xy_m[0, 0, 0] > 0.3  # round it on the right, and past


def test_a_robot_beyond_the_ball_is_contested_not_walked_round():
    """With the ball in the corridor ahead, an opponent on its far side does not slow the walk: the walker
    reaches the ball (it controls it) where, with no ball, it would stop short of the opponent."""
    w = TacticalWorld(1, 1, seed=0)
    w.place_robots(np.ones(1, bool), np.array([[[-0.6, 0.0], [0.2, 0.0]]]), np.array([[0.0, math.pi]]))
    w.place_ball(np.ones(1, bool), np.array([[-0.1, 0.0]]))
    for _ in range(8):
        w.step(np.array([[WALK, STAY]]))
    assert np.hypot(*(w.robot_xy_m[0, 0] - w.ball_xy_m[0])) < CONTROL_RADIUS_M


def walk_into_until_a_fall(w, ticks=10):
    """Robot 0 walks into robot 1 (standing) until one falls: that tick's events."""
    for _ in range(ticks):
        events = w.step(np.array([[WALK, STAY]]))
        if events.fell[0].any():
            return events
    raise AssertionError(f"no fall in {ticks} ticks of walking into a robot")


def test_robots_in_contact_fall_with_the_contact_chance_and_lie_still():
    """Chance one in contact: both robots within CONTACT_RANGE_M fall, the pusher and the pushed; a pair
    farther apart with no chance alone never does; a robot lying does not move."""
    from dataclasses import replace

    cal = replace(CAL, fall_chance_per_tick=0.0, fall_chance_per_contact_tick=1.0, fall_chance_per_closing_mps=0.0)
    w = TacticalWorld(2, 1, calibration=cal, seed=0)
    apart = CONTACT_RANGE_M - 0.1, CONTACT_RANGE_M + 0.4
    w.place_robots(np.ones(2, bool), np.array([[[0.0, 0.0], [d, 0.0]] for d in apart]), np.zeros((2, 2)))
    events = w.step(np.full((2, 2), STAY))
    assert events.fell.tolist() == [[True, True], [False, False]]
    for _ in range(10):
        assert not w.step(np.full((2, 2), STAY)).fell[1].any()
    xy = w.robot_xy_m[0, 0].copy()
    w.step(np.array([[WALK, STAY], [STAY, STAY]]))
    np.testing.assert_allclose(w.robot_xy_m[0, 0], xy)  # lies still


def fall_share(cal, xy, actions, ticks=30, matches=400):
    """Falls per standing robot-tick of `matches` matches of two robots placed at xy (2, 2) facing +x and -x."""
    w = TacticalWorld(matches, 1, calibration=cal, seed=3)
    w.place_robots(np.ones(matches, bool), np.broadcast_to(xy, (matches, 2, 2)), np.array([[0.0, math.pi]]))
    falls = standing = 0
    for _ in range(ticks):
        standing += int((~w.robot_fallen).sum())
        falls += int(w.step(np.broadcast_to(actions, (matches, 2))).fell.sum())
    return falls / standing


def test_falls_come_at_the_calibrated_rate_alone_and_with_the_closing_speed_in_contact():
    """Alone: the chance a tick. In contact: robots standing together fall at the contact's chance, robots
    walking into each other more, by the speed at which they close in."""
    from dataclasses import replace

    alone = replace(CAL, fall_chance_per_tick=0.02, fall_chance_per_contact_tick=0.0, fall_chance_per_closing_mps=0.0)
    assert fall_share(alone, [[-2.0, 0.0], [2.0, 0.0]], [STAY, STAY]) == pytest.approx(0.02, rel=0.15)
    closing = replace(CAL, fall_chance_per_tick=0.0, fall_chance_per_contact_tick=0.01, fall_chance_per_closing_mps=0.2)
    together = [[-0.2, 0.0], [0.2, 0.0]]
    assert fall_share(closing, together, [STAY, STAY]) == pytest.approx(0.01, rel=0.2)
    w = TacticalWorld(1, 2, calibration=closing, seed=0)  # robots 0 and 1 in contact; 2, 3 far off
    w.place_robots(np.ones(1, bool), np.array([[[0.0, 0.0], [0.3, 0.0], [3.0, 2.0], [-3.0, -2.0]]]), np.zeros((1, 4)))
    v = np.zeros((1, 4, 2))
    v[0, 0] = [0.3, 0.0]  # robot 0 walks into robot 1 at 0.3 m/s: both see the contact close in at 0.3 m/s
    np.testing.assert_allclose(w._fall_chances(v)[0], [0.01 + 0.2 * 0.3] * 2 + [0.0, 0.0])
    np.testing.assert_allclose(w._fall_chances(-v)[0], [0.01, 0.01, 0.0, 0.0])  # parting: the contact's alone


@pytest.mark.parametrize("failure, ticks", [(0.0, 20), (1.0, 3 * 20)])
def test_a_fallen_robot_lies_for_its_get_up_tries(failure, ticks):
    from dataclasses import replace

    # every try 4 s (20 ticks); a try that always fails: the referee stands it up after getup_tries of them
    cal = replace(CAL, fall_chance_per_contact_tick=1.0, getup_try_s=4.0, getup_try_std_s=0.0,
                  getup_failure_chance=failure, getup_tries=3)
    w = TacticalWorld(1, 1, calibration=cal, seed=0)
    w.place_robots(np.array([True]), np.array([[[0.0, 0.0], [0.27, 0.0]]]), np.zeros((1, 2)))
    assert walk_into_until_a_fall(w).fell[0, 0]
    down = 1
    while w.robot_fallen[0, 0]:
        w.step(np.array([[WALK, STAY]]))
        down += 1
    assert down == ticks  # from the tick it fell on to the end of its last try


def test_get_up_times_are_drawn_with_their_spread():
    from dataclasses import replace

    cal = replace(CAL, getup_try_s=4.0, getup_try_std_s=1.0, getup_failure_chance=0.5, getup_tries=3)
    w = TacticalWorld(400, 1, calibration=cal, seed=0)
    ticks = w._getup_ticks(np.arange(400)) * w.tick_s
    assert len(np.unique(ticks)) > 10  # drawn, not one figure
    # expected tries 1 + 0.5 + 0.25 = 1.75 of 4 s each
    assert ticks.mean() == pytest.approx(1.75 * 4.0, rel=0.1)


def test_num_matches_checked():
    with pytest.raises(ValueError, match="num_matches"):
        TacticalWorld(0, 4)


# Ball, and the robot's offset from it toward the attacked goal. Before the point beside the ball lay farther back
# than "behind", rounding held the robot at that point until the walk-up timed out in 3 of these 6 (and in 22
# of 60 such tries at random).
GOAL_SIDE = [((0.94, 0.99), (0.52, 0.16)), ((1.09, 0.1), (0.31, -0.05)), ((-1.09, 0.53), (0.47, -0.13)),
             ((-0.33, 0.94), (0.26, 0.09)), ((-0.15, 0.71), (0.26, -0.31)), ((-0.7, 0.09), (0.41, 0.3))]


@pytest.mark.parametrize("ball, offset", GOAL_SIDE)
def test_a_robot_on_the_goal_side_walks_round_the_ball_and_kicks(ball, offset):
    w = TacticalWorld(1, 1, field=field_for_team_size(4), seed=0)
    robot = np.add(ball, offset)
    w.place_robots(np.ones(1, bool), np.array([[robot, [-2.5, -1.5]]]), np.full((1, 2), math.pi))
    w.place_ball(np.ones(1, bool), np.array([ball]))
    kicked = [w.step(np.array([[SHOOT, STAY]])).kicker[0] == 0]
    while w.robot_busy[0, 0]:
        kicked.append(w.step(np.array([[STAY, STAY]])).kicker[0] == 0)
        assert len(kicked) < 100
    assert any(kicked)
    assert w.ball_velocity_mps[0, 0] > 0.5  # toward the attacked goal


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_a_ball_rolled_into_a_goal_stops_in_its_net(side):
    """No referee here: a ball shot into either goal lies at the net's back wall, inside the posts, at rest (the
    physics goal's walls stop it); one rolled past the goal line beside the posts rolls on."""
    f = field_for_team_size(4)
    w = world()
    w.place_robots(np.array([True]), np.array([[[0.0, -1.5], [0.0, 1.5]]]), np.zeros((1, 2)))
    w.place_ball(np.array([True]), np.array([[side * (f.half_length_m - 0.5), 0.3]]))
    w._ball_v[0] = (side * 4.0, 0.6)
    for _ in range(15):
        w.step(np.array([[STAY, STAY]]))
    x, y = w.ball_xy_m[0]
    assert side * x == pytest.approx(f.half_length_m + f.goal_depth_m - w.ball_radius_m)
    assert abs(y) < f.goal_half_width_m and np.all(w.ball_velocity_mps[0] == 0.0)
    w.place_ball(np.array([True]), np.array([[side * (f.half_length_m - 0.5), f.goal_half_width_m + 0.3]]))
    w._ball_v[0] = (side * 4.0, 0.0)
    for _ in range(15):
        w.step(np.array([[STAY, STAY]]))
    assert side * w.ball_xy_m[0, 0] > f.half_length_m + f.goal_depth_m


@pytest.mark.parametrize("side", [1.0, -1.0])
@pytest.mark.parametrize("vy", [-1.2, -1.8, -2.4])
def test_the_net_keeps_the_referees_call(side, vy):
    """A fast ball that crosses the goal line just outside a post, on a path into the net's box, is no goal:
    the net's walls must not move the point where the referee sees the ball cross the line."""
    f = field_for_team_size(4)
    w = world()
    w.place_robots(np.array([True]), np.array([[[0.0, -1.5], [0.0, 1.5]]]), np.zeros((1, 2)))
    start = np.array([side * (f.half_length_m - 0.3), f.goal_half_width_m + 0.2])
    w.place_ball(np.array([True]), start[None])
    w._ball_v[0] = (side * 4.5, vy)
    before = w.ball_xy_m.copy()
    w.step(np.array([[STAY, STAY]]))
    free = np.array([[side * (f.half_length_m + 1.0), before[0, 1] + vy / 4.5 * (1.0 + 0.3)]])
    assert goal_scored(before, free, f, w.ball_radius_m)[0] == NO_TEAM  # the ball's own line misses the goal
    assert goal_scored(before, w.ball_xy_m, f, w.ball_radius_m)[0] == NO_TEAM
