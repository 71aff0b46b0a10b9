"""The primitive commands: the contract between the tactics and the body (see DESIGN.md)."""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass


class Primitive(enum.IntEnum):
    """The paper's five low-level actions; the integer is the action index a policy outputs."""

    WALK = 0
    TURN_LEFT = 1
    TURN_RIGHT = 2
    KICK = 3
    STAY = 4

    @classmethod
    def parse(cls, name: str | int | Primitive) -> Primitive:
        """A primitive from its name ('walk', 'turn_left', ...) or index; a clear error otherwise."""
        if isinstance(name, Primitive):
            return name
        if isinstance(name, int) and not isinstance(name, bool):
            if name in cls._value2member_map_:
                return cls(name)
            raise ValueError(f"unknown primitive index {name}; choose one of {cls.choices()} or 0..{len(cls) - 1}")
        key = str(name).strip().upper()
        if key in cls.__members__:
            return cls[key]
        raise ValueError(f"unknown primitive {name!r}; choose one of {', '.join(cls.choices())}")

    @classmethod
    def choices(cls) -> list[str]:
        return [p.name.lower() for p in cls]


MIN_KICK_DISTANCE_M = 0.05  # a target nearer the ball than this gives no direction
# A new walk-up kick goes at most this far off the robot's facing (90 degrees, and 1 for rounding); later
# sightings of the same kick may see it from any heading, as the robot walks round the ball.
MAX_KICK_OFF_FACING_RAD = math.radians(91.0)


@dataclass(frozen=True)
class Command:
    """One primitive for one robot.

    velocity: WALK only, (forward [m/s], leftward [m/s], turn rate [rad/s, + = left]) in the robot's frame;
        None walks straight ahead at the controller's default speed.
    speed_mps: WALK only, shorthand for velocity (speed_mps, 0, 0).
    ball_xy_m: KICK only, the ball in the robot's frame (x forward, y left) [m]. With it the robot walks up
        to the ball, lines a foot up behind it and kicks; None kicks where it stands, left foot, straight.
    target_xy_m: KICK only, where the ball should go, in the robot's frame [m]; None: straight ahead of the
        ball. A new kick goes at most 90 degrees off the robot's facing (the controller rejects a target behind
        it); the robot circles the ball to get there.
    strength_m: KICK only, how far the ball should roll [m]; None: the strongest kick.
    """

    primitive: Primitive
    speed_mps: float | None = None
    ball_xy_m: tuple[float, float] | None = None
    velocity: tuple[float, float, float] | None = None
    target_xy_m: tuple[float, float] | None = None
    strength_m: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "primitive", Primitive.parse(self.primitive))
        for name, owner in (("speed_mps", Primitive.WALK), ("velocity", Primitive.WALK), ("ball_xy_m", Primitive.KICK),
                            ("target_xy_m", Primitive.KICK), ("strength_m", Primitive.KICK)):
            if getattr(self, name) is not None and self.primitive is not owner:
                raise ValueError(f"{name} is for {owner.name} only, not {self.primitive.name}")
        if self.speed_mps is not None:
            if not math.isfinite(self.speed_mps):
                raise ValueError(f"speed_mps must be a finite number, got {self.speed_mps}")
            if self.velocity is not None:
                raise ValueError("give WALK either speed_mps or velocity, not both")
            object.__setattr__(self, "velocity", (float(self.speed_mps), 0.0, 0.0))
        _check_finite(self, "velocity", 3, "(forward [m/s], leftward [m/s], turn rate [rad/s])")
        _check_finite(self, "ball_xy_m", 2, "(x, y) [m]")
        _check_finite(self, "target_xy_m", 2, "(x, y) [m]")
        if self.strength_m is not None and not (math.isfinite(self.strength_m) and self.strength_m > 0):
            raise ValueError(f"strength_m must be a positive distance [m], got {self.strength_m}")
        if self.target_xy_m is not None:
            if self.ball_xy_m is None:
                raise ValueError("target_xy_m needs ball_xy_m: the kick aims from where the ball lies")
            dx, dy = self.target_xy_m[0] - self.ball_xy_m[0], self.target_xy_m[1] - self.ball_xy_m[1]
            if math.hypot(dx, dy) < MIN_KICK_DISTANCE_M:
                raise ValueError(f"target_xy_m {self.target_xy_m} is on the ball {self.ball_xy_m}: no direction")



def _check_finite(command: Command, name: str, n: int, what: str) -> None:
    value = getattr(command, name)
    if value is None:
        return
    try:
        numbers = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        numbers = ()
    if len(numbers) != n or not all(math.isfinite(v) for v in numbers):
        raise ValueError(f"{name} must be {n} finite numbers {what}, got {value}")
    object.__setattr__(command, name, numbers)
