"""What a learned policy sees: the team-frame observation turned into robot-centred features, same size for any N.

Every learned method (DQN, PPO, HRL, AC, MF-AC) reads these, computed from the env's observation
(`envs.observation`) in numpy, so the comparison between methods is about the learning, not the inputs.
"Body frame" is the robot's own: x forward along its heading, y to its left. Lengths are divided by the
field's half length, so the numbers stay near [-1, 1] on any scaled field.

| slice | size | what |
|---|---|---|
| ball | 3 | ball (x, y) in the body frame, its distance |
| attack goal | 3 | centre of the goal the team attacks, in the body frame, its distance |
| own goal | 3 | centre of the team's own goal, in the body frame, its distance |
| shot line | 2 | unit vector from the ball to the attack goal, in the body frame (aligned with x: a kick scores) |
| place | 4 | own (x, y) and ball (x, y) in the team frame |
| heading | 2 | cos, sin of the heading in the team frame |
| busy | 1 | walking up to kick, kicking, or fallen |
| control | 3 | this robot / a teammate / an opponent controls the ball |
| ball rank | 1 | share of teammates nearer the ball than this robot (0: it is the nearest) |
| odometry | 2 | forward speed over ODOMETRY_SCALE[0], turn rate over ODOMETRY_SCALE[1], over the last tick |
| teammates | 3K | the K nearest teammates: body-frame (x, y) and distance, nearest first (see below) |
| opponents | 3K | the K nearest opponents, likewise |

K = NEIGHBOURS = 3, so the size (FEATURE_SIZE = 42) does not depend on the team size. A team of fewer than K + 1
(2 v 2, 3 v 3) fills the missing neighbours with its farthest one, so a policy trained at 4 v 4 sees neighbours
where neighbours can stand. A ghost straight behind, as before, put every method trained at 4 v 4 off its
training distribution, and they lost small matches they now win (RESULTS.md, "Team size").
"""

from __future__ import annotations

import numpy as np

from envs.field import field_for_team_size
from envs.observation import ObservationLayout, team_size_of

NEIGHBOURS = 3  # nearest teammates and nearest opponents a robot sees, each
PAD_DISTANCE = 2.0  # with no neighbour at all (a team of one), each sits this far, in half lengths, straight behind
ODOMETRY_SCALE = (0.3, 2.0)  # about the walk's speed [m/s] and the turn's rate [rad/s]
FEATURE_SIZE = 3 + 3 + 3 + 2 + 4 + 2 + 1 + 3 + 1 + 2 + 6 * NEIGHBOURS
BUSY_FEATURE = 17  # index of the busy flag


def _body_frame(rel_xy: np.ndarray, cos_h: np.ndarray, sin_h: np.ndarray) -> np.ndarray:
    """(M, ..., 2) team-frame offsets turned into the body frame (cos_h, sin_h: (M,))."""
    c = cos_h.reshape(-1, *([1] * (rel_xy.ndim - 2)))
    s = sin_h.reshape(-1, *([1] * (rel_xy.ndim - 2)))
    x, y = rel_xy[..., 0], rel_xy[..., 1]
    return np.stack([x * c + y * s, -x * s + y * c], axis=-1)


def _with_distance(body_xy: np.ndarray) -> np.ndarray:
    return np.concatenate([body_xy, np.hypot(body_xy[..., :1], body_xy[..., 1:])], axis=-1)


def _nearest(body_xy: np.ndarray, k: int) -> np.ndarray:
    """(M, J, 2) body-frame positions -> (M, 3k): the k nearest as (x, y, distance), nearest first; fewer than k
    repeat the farthest (none: PAD_DISTANCE straight behind)."""
    m, j = body_xy.shape[:2]
    if not j:
        return np.tile(np.array([-PAD_DISTANCE, 0.0, PAD_DISTANCE], dtype=np.float32), (m, k))
    full = _with_distance(body_xy)
    order = np.argsort(full[..., 2], axis=1, kind="stable")[:, :k]
    order = np.concatenate([order, np.repeat(order[:, -1:], k - order.shape[1], axis=1)], axis=1)
    return np.take_along_axis(full, order[..., None], axis=1).astype(np.float32).reshape(m, 3 * k)


def robot_features(observations: np.ndarray) -> np.ndarray:
    """(M, 6N + 7) team-frame observations -> (M, FEATURE_SIZE) float32 features (module docstring)."""
    obs = np.asarray(observations, dtype=np.float32)
    n = team_size_of(obs)
    lay = ObservationLayout(n)
    scale = 1.0 / field_for_team_size(n).half_length_m
    me = obs[:, 0:2]
    cos_h, sin_h = obs[:, lay.heading.start], obs[:, lay.heading.start + 1]
    ball = obs[:, lay.ball]
    attack = np.array([1.0 / scale, 0.0], dtype=np.float32)

    def body(xy: np.ndarray) -> np.ndarray:
        return _body_frame((xy - me[:, None, :]) * scale, cos_h, sin_h)

    ball_b = body(ball[:, None])[:, 0]
    shot = attack[None] - ball
    shot = _body_frame(shot / np.maximum(np.hypot(shot[:, :1], shot[:, 1:]), 1e-6), cos_h, sin_h)
    mates = obs[:, lay.own].reshape(-1, n, 2)[:, 1:]
    foes = obs[:, lay.opponents].reshape(-1, n, 2)
    control = obs[:, lay.control]
    ball_d = np.hypot(*(obs[:, lay.own].reshape(-1, n, 2) - ball[:, None]).transpose(2, 0, 1))
    rank = (ball_d[:, 1:] < ball_d[:, :1]).sum(axis=1, keepdims=True) / max(1, n - 1)
    parts = [
        _with_distance(ball_b), _with_distance(body(attack[None, None])[:, 0]),
        _with_distance(body(-attack[None, None])[:, 0]), shot,
        me * scale, ball * scale, obs[:, lay.heading], obs[:, lay.busy: lay.busy + 1],
        control[:, :1], control[:, 1:n].max(axis=1, keepdims=True, initial=0.0),
        control[:, n:].max(axis=1, keepdims=True), rank,
        obs[:, lay.odometry] / np.array(ODOMETRY_SCALE, dtype=np.float32),
        _nearest(body(mates), NEIGHBOURS), _nearest(body(foes), NEIGHBOURS),
    ]
    return np.concatenate(parts, axis=1).astype(np.float32)
