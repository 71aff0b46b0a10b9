"""The interface every world offers the match: bodies to move and place; soccer rules live elsewhere."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np


@dataclass
class WorldEvents:
    """What happened to the bodies in one decision tick, batched over B matches (R = 2N robots)."""

    kicker: np.ndarray  # (B,) int: robot whose kick launched the ball this tick (a kick launches once), else -1
    toucher: np.ndarray  # (B,) int: last robot to touch the ball this tick (kick or bounce), -1 if none
    fell: np.ndarray  # (B, R) bool: robots that fell this tick
    launched: np.ndarray  # (B,) bool: a kick met the ball this tick (kicker is -1 when both teams' kicks did)
    passing: np.ndarray  # (B,) bool: the kicker's kick was a PASS (else a SHOOT, or no kick)


class World(Protocol):
    """A batch of B matches' bodies. Robots 0..N-1 are team 0 (attacks +x), N..2N-1 team 1.

    Both the TacticalWorld and the PhysicsWorld offer this: the referee, observations, rewards and
    statistics read these arrays and call `place_*`; they never touch physics.
    """

    num_matches: int
    team_size: int
    tick_s: float  # one decision tick [s]
    ball_radius_m: float  # the referee needs it: a goal is the whole ball over the line [m]

    @property
    def robot_xy_m(self) -> np.ndarray: ...  # (B, R, 2) [m]

    @property
    def robot_heading_rad(self) -> np.ndarray: ...  # (B, R) [rad], 0 along +x, counter-clockwise

    @property
    def robot_busy(self) -> np.ndarray: ...  # (B, R) bool: a walk-up kick in progress; commands ignored

    @property
    def robot_fallen(self) -> np.ndarray: ...  # (B, R) bool

    @property
    def ball_xy_m(self) -> np.ndarray: ...  # (B, 2) [m]

    @property
    def ball_velocity_mps(self) -> np.ndarray: ...  # (B, 2) [m/s]

    def seed(self, seed: int | None, first_match: int = 0) -> None: ...  # `envs.seeding`

    def step(self, primitives: np.ndarray) -> WorldEvents: ...  # (B, R) int `envs.actions.Action` values

    def place_robots(self, mask: np.ndarray, xy_m: np.ndarray, heading_rad: np.ndarray) -> None: ...

    def kick_off_spots(self, xy_m: np.ndarray, heading_rad: np.ndarray,
                       mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...
    # where robots of the masked (B,) matches sent to (B, R, 2) facing (B, R) stand for a kick-off, as the
    # world varies it (drawn in those matches only)

    def place_ball(self, mask: np.ndarray, xy_m: np.ndarray) -> None: ...  # (B,) mask, (B, 2) at rest
