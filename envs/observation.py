"""Each robot's observation in its own team's frame, so one policy plays either side.

The paper's s_t = [P, P_ball, if_c, P_oppo] plus the robot's heading and busy flag, for robot i of a team
of N (team frame: the team attacks +x; team 1's frame is the world turned half a turn about the centre spot):

| slice | size | what |
|---|---|---|
| P | 2N | own team's (x, y) [m]: this robot first, then its teammates in index order |
| P_ball | 2 | the ball's (x, y) [m] |
| if_c | 2N | 1 for the robot controlling the ball (`envs.possession`), in P's then P_oppo's order |
| P_oppo | 2N | opponents' (x, y) [m] in index order |
| heading | 2 | cos, sin of this robot's heading in the team frame |
| busy | 1 | 1 while a walk-up kick is in progress, from the tick it is told (commands are ignored), also while fallen |
| odometry | 2 | this robot's forward speed [m/s] and turn rate [rad/s, left +] over the last tick (`envs.locomotion`) |

The odometry is what the robot's own legs tell it (a NAO's walk reports it): a turn still running after the
robot was told to walk is in it, which the positions alone do not show.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .field import MAX_TEAM_SIZE, MIN_TEAM_SIZE, Field

# the odometry's bounds: forward speed [m/s], turn rate [rad/s] (a robot pushed apart or bounced may exceed the
# walk's own rates; the observation is not clipped to them)
ODOMETRY_BOUNDS = np.array([5.0, 20.0], dtype=np.float32)


@dataclass(frozen=True)
class ObservationLayout:
    """Where each part of s_t sits in a robot's observation vector (length 6N + 7)."""

    team_size: int

    @property
    def own(self) -> slice:
        return slice(0, 2 * self.team_size)

    @property
    def ball(self) -> slice:
        return slice(2 * self.team_size, 2 * self.team_size + 2)

    @property
    def control(self) -> slice:
        s = 2 * self.team_size + 2
        return slice(s, s + 2 * self.team_size)

    @property
    def opponents(self) -> slice:
        s = 4 * self.team_size + 2
        return slice(s, s + 2 * self.team_size)

    @property
    def heading(self) -> slice:
        s = 6 * self.team_size + 2
        return slice(s, s + 2)

    @property
    def busy(self) -> int:
        return 6 * self.team_size + 4

    @property
    def odometry(self) -> slice:
        s = 6 * self.team_size + 5
        return slice(s, s + 2)

    @property
    def size(self) -> int:
        return 6 * self.team_size + 7

    def bounds(self, field: Field) -> tuple[np.ndarray, np.ndarray]:
        """Low and high of every entry: positions within the field and its border strip [m]."""
        x = field.half_length_m + field.border_strip_m
        y = field.half_width_m + field.border_strip_m
        high = np.ones(self.size, dtype=np.float32)
        for part in (self.own, self.ball, self.opponents):
            high[part] = np.tile(np.array([x, y], dtype=np.float32), (part.stop - part.start) // 2)
        low = -high
        low[self.control] = 0.0
        low[self.busy] = 0.0
        high[self.odometry] = ODOMETRY_BOUNDS
        low[self.odometry] = -ODOMETRY_BOUNDS
        return low, high


_TEAM_SIZE_OF_LENGTH = {ObservationLayout(n).size: n for n in range(MIN_TEAM_SIZE, MAX_TEAM_SIZE + 1)}


def team_size_of(observations: np.ndarray) -> int:
    """N from the length of observation rows (..., 6N + 7), the inverse of `ObservationLayout.size`, or a
    ValueError."""
    d = observations.shape[-1]
    if d not in _TEAM_SIZE_OF_LENGTH:
        raise ValueError(f"observation length {d} is not 6N + 7 for a team size N in {MIN_TEAM_SIZE}..{MAX_TEAM_SIZE}")
    return _TEAM_SIZE_OF_LENGTH[d]


def viewing_order(team_size: int) -> np.ndarray:
    """(2N, 2N) robot indices in the order robot i sees them: itself, teammates, then opponents."""
    n = team_size
    order = np.empty((2 * n, 2 * n), dtype=np.int64)
    for i in range(2 * n):
        team = i // n
        mates = [team * n + k for k in range(n) if team * n + k != i]
        foes = [(1 - team) * n + k for k in range(n)]
        order[i] = [i, *mates, *foes]
    return order


class ObservationBuilder:
    """Builds (B, 2N, 6N + 7) float32 observations for every robot of B matches with one gather.

    Per match, a source row holds every number any robot sees, in both teams' frames; a fixed (2N, D)
    index table says which source entry fills each robot's each observation entry.
    """

    def __init__(self, team_size: int, num_matches: int):
        self.layout = ObservationLayout(team_size)
        r = 2 * team_size
        self._team = np.repeat(np.arange(2), team_size)
        self._heading_offset = np.where(self._team == 1, math.pi, 0.0)
        # source row: xy world (2R) | xy team 1 (2R) | ball world (2) | ball team 1 (2) | control (R)
        #             | cos, sin in own frame (2R) | busy (R) | odometry (2R)
        self._src = np.zeros((num_matches, 10 * r + 4), dtype=np.float32)
        self._index = self._index_table(team_size)

    def _index_table(self, team_size: int) -> np.ndarray:
        lay, r = self.layout, 2 * team_size
        xy0, xy1, ball0, ctrl, head, busy, odo = 0, 2 * r, 4 * r, 4 * r + 4, 5 * r + 4, 7 * r + 4, 8 * r + 4
        order = viewing_order(team_size)
        table = np.zeros((r, lay.size), dtype=np.int64)
        for i in range(r):
            frame = xy1 if self._team[i] == 1 else xy0
            seen = frame + np.stack([2 * order[i], 2 * order[i] + 1], axis=1).ravel()
            table[i, lay.own] = seen[: 2 * team_size]
            table[i, lay.opponents] = seen[2 * team_size:]
            table[i, lay.ball] = ball0 + 2 * self._team[i] + np.arange(2)
            table[i, lay.control] = ctrl + order[i]
            table[i, lay.heading] = head + 2 * i + np.arange(2)
            table[i, lay.busy] = busy + i
            table[i, lay.odometry] = odo + 2 * i + np.arange(2)
        return table

    def build(self, robot_xy_m: np.ndarray, heading_rad: np.ndarray, ball_xy_m: np.ndarray,
              controller: np.ndarray, busy: np.ndarray, odometry: np.ndarray) -> np.ndarray:
        """A fresh (B, 2N, D) array. controller (B,) index or -1; busy (B, 2N) bool; odometry (B, 2N, 2)."""
        src, b, r = self._src, robot_xy_m.shape[0], robot_xy_m.shape[1]
        xy = robot_xy_m.reshape(b, 2 * r)
        src[:, : 2 * r] = xy
        np.negative(xy, out=src[:, 2 * r: 4 * r])
        src[:, 4 * r: 4 * r + 2] = ball_xy_m
        np.negative(ball_xy_m, out=src[:, 4 * r + 2: 4 * r + 4])
        src[:, 4 * r + 4: 5 * r + 4] = np.arange(r)[None] == controller[:, None]
        h = heading_rad + self._heading_offset
        head = src[:, 5 * r + 4: 7 * r + 4].reshape(b, r, 2)
        np.cos(h, out=head[..., 0])
        np.sin(h, out=head[..., 1])
        src[:, 7 * r + 4: 8 * r + 4] = busy
        src[:, 8 * r + 4: 10 * r + 4] = odometry.reshape(b, 2 * r)
        return np.take(src, self._index, axis=1)
