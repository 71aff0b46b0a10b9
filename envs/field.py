"""The pitch: field, goal and area sizes, the scaling rule for N vs N, and kick-off positions."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# The paper's 4v4 pitch (section IV: "a 6 x 4.5 m soccer field with standard-sized goals").
PAPER_TEAM_SIZE = 4
PAPER_FIELD_LENGTH_M = 6.0  # goal line to goal line [m]
PAPER_FIELD_WIDTH_M = 4.5  # touch line to touch line [m]

# "Standard-sized goals": the RoboCup SPL goal (SPL rules 2020, section 1.3), which fits the NAO's 0.1 m ball.
SPL_GOAL_WIDTH_M = 1.5  # between the posts' inner faces [m]
SPL_GOAL_DEPTH_M = 0.5  # behind the goal line [m]

# The rest of the markings: the SPL's (9 x 6 m field) scaled to the paper's length, 6/9 (SPL rules 2020, 1.2).
SPL_FIELD_LENGTH_M = 9.0
SPL_CENTRE_CIRCLE_DIAMETER_M = 1.5
SPL_PENALTY_AREA_LENGTH_M = 1.65
SPL_PENALTY_AREA_WIDTH_M = 4.0
SPL_GOAL_AREA_LENGTH_M = 0.6
SPL_GOAL_AREA_WIDTH_M = 2.2
SPL_BORDER_STRIP_M = 0.7  # carpet outside the lines where robots may stand [m]

MIN_TEAM_SIZE = 1
MAX_TEAM_SIZE = 11


def check_team_size(team_size: int) -> int:
    """team_size as an int, or a ValueError naming the field and its allowed range."""
    if isinstance(team_size, bool) or not isinstance(team_size, (int, np.integer)):
        raise ValueError(f"team_size must be an integer in {MIN_TEAM_SIZE}..{MAX_TEAM_SIZE}, got {team_size!r}")
    if not MIN_TEAM_SIZE <= team_size <= MAX_TEAM_SIZE:
        raise ValueError(f"team_size must be in {MIN_TEAM_SIZE}..{MAX_TEAM_SIZE}, got {team_size}")
    return int(team_size)


@dataclass(frozen=True)
class Field:
    """One pitch, centred on the centre spot: x along the field (team 0 attacks +x), y to the left [m]."""

    length_m: float
    width_m: float
    goal_width_m: float
    goal_depth_m: float
    centre_circle_radius_m: float
    penalty_area_length_m: float
    penalty_area_width_m: float
    goal_area_length_m: float
    goal_area_width_m: float
    border_strip_m: float

    @property
    def half_length_m(self) -> float:
        return 0.5 * self.length_m

    @property
    def half_width_m(self) -> float:
        return 0.5 * self.width_m

    @property
    def goal_half_width_m(self) -> float:
        return 0.5 * self.goal_width_m

    def opponent_goal_xy_m(self) -> np.ndarray:
        """The centre of the goal a team attacks, in that team's own frame (it attacks +x) [m]."""
        return np.array([self.half_length_m, 0.0])

    def goal_kick_spot_m(self) -> tuple[float, float]:
        """|x|, |y| of the goal-kick spot: the goal area's front corner on the side the ball left [m]."""
        return self.half_length_m - self.goal_area_length_m, 0.5 * self.goal_area_width_m


def field_scale(team_size: int) -> float:
    """The rule for N vs N: every planar length scales by sqrt(N / 4), so each robot keeps the paper's
    area (6 x 4.5 / 8 = 3.375 m^2 per robot). Goal depth and the border strip do not scale."""
    return math.sqrt(check_team_size(team_size) / PAPER_TEAM_SIZE)


def field_for_team_size(team_size: int) -> Field:
    """The paper's pitch for 4v4, scaled by `field_scale` for other team sizes."""
    s = field_scale(team_size)
    marking = PAPER_FIELD_LENGTH_M / SPL_FIELD_LENGTH_M * s
    return Field(
        length_m=PAPER_FIELD_LENGTH_M * s,
        width_m=PAPER_FIELD_WIDTH_M * s,
        goal_width_m=SPL_GOAL_WIDTH_M * s,
        goal_depth_m=SPL_GOAL_DEPTH_M,
        centre_circle_radius_m=0.5 * SPL_CENTRE_CIRCLE_DIAMETER_M * marking,
        penalty_area_length_m=SPL_PENALTY_AREA_LENGTH_M * marking,
        penalty_area_width_m=SPL_PENALTY_AREA_WIDTH_M * marking,
        goal_area_length_m=SPL_GOAL_AREA_LENGTH_M * marking,
        goal_area_width_m=SPL_GOAL_AREA_WIDTH_M * marking,
        border_strip_m=SPL_BORDER_STRIP_M * PAPER_FIELD_LENGTH_M / SPL_FIELD_LENGTH_M,
    )


KICKOFF_BALL_GAP_M = 0.35  # the kicking-off robot's centre stands this far behind the ball [m]
GOALKEEPER_X_FRACTION = -0.9  # of the half length, in front of its own goal


def _field_player_slots(count: int) -> list[tuple[float, float]]:
    """Field players' (x, y) as fractions of the half length and half width: columns of up to 3,
    defenders first, each column spread evenly across the width."""
    slots: list[tuple[float, float]] = []
    if count <= 0:
        return slots
    columns = max(1, math.ceil(count / 3))
    left = count
    for c in range(columns):
        in_column = math.ceil(left / (columns - c))
        x = -0.6 + 0.4 * (c / max(1, columns - 1)) if columns > 1 else -0.45
        ys = np.linspace(-0.5, 0.5, in_column) if in_column > 1 else np.array([0.0])
        slots.extend((x, float(y)) for y in ys)
        left -= in_column
    return slots


def kickoff_positions(team_size: int, field: Field, kicking_off: bool) -> tuple[np.ndarray, np.ndarray]:
    """Kick-off (xy (N, 2) [m], heading (N,) [rad]) of one team in its own frame (attacking +x).

    Robot 0 keeps goal; field players stand in columns in their own half, outside the centre circle.
    The kicking-off team's last robot stands on the centre line behind the ball, facing the opponent goal.
    """
    n = check_team_size(team_size)
    xy = np.zeros((n, 2))
    xy[0] = (GOALKEEPER_X_FRACTION * field.half_length_m, 0.0)
    striker = n - 1 if kicking_off else None
    for i, (fx, fy) in enumerate(_field_player_slots(n - 1 - (kicking_off and n > 1)), start=1):
        xy[i] = (fx * field.half_length_m, fy * field.half_width_m)
    inside = np.hypot(xy[:, 0], xy[:, 1]) < field.centre_circle_radius_m + 0.2
    xy[inside, 0] = -(field.centre_circle_radius_m + 0.2)
    if striker is not None:
        xy[striker] = (-KICKOFF_BALL_GAP_M, 0.0)
    return xy, np.zeros(n)
