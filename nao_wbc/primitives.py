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


@dataclass(frozen=True)
class Command:
    """One primitive for one robot.

    speed_mps: WALK only, forward speed [m/s]; None means the controller's default speed.
    ball_xy_m: KICK only, the ball in the robot's frame (x forward, y left) [m]; it picks the kicking
        foot (the ball's side) and the foot's lateral aim. None kicks with the left foot, straight.
    """

    primitive: Primitive
    speed_mps: float | None = None
    ball_xy_m: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "primitive", Primitive.parse(self.primitive))
        if self.speed_mps is not None:
            if self.primitive is not Primitive.WALK:
                raise ValueError(f"speed_mps is for WALK only, not {self.primitive.name}")
            if not math.isfinite(self.speed_mps):
                raise ValueError(f"speed_mps must be a finite number, got {self.speed_mps}")
        if self.ball_xy_m is not None:
            if self.primitive is not Primitive.KICK:
                raise ValueError(f"ball_xy_m is for KICK only, not {self.primitive.name}")
            if len(self.ball_xy_m) != 2 or not all(math.isfinite(v) for v in self.ball_xy_m):
                raise ValueError(f"ball_xy_m must be two finite numbers (x, y) [m], got {self.ball_xy_m}")
