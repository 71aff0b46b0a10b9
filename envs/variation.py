"""What varies from one physics match to the next, drawn from the match's seed, the way real matches vary.

A referee sets robots down for a kick-off by hand; every NAO's sensors read a little off, each in its own way
(`nao_wbc.body.SensorNoise`); its servos are a little stiffer or softer than the next one's; an SPL ball is
not the same ball every match. `PhysicsWorld.seed` draws all of it from the match's own stream
(`envs.seeding.PHYSICS_STREAM`), so the same seed plays the same match and two seeds two matches.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from nao_wbc.body import SensorNoise

KICK_OFF_JITTER_M = 0.03  # each robot stands at a kick-off within this of its spot (uniform; both worlds) [m]


def _sensor_noise():
    from nao_wbc.body import SensorNoise  # the body (PlaCo) loads only for physics; the tactical world needs none

    return SensorNoise()


@dataclass(frozen=True)
class PhysicsVariation:
    # each robot stands at a kick-off within this of its spot, and of its heading (uniform)
    kick_off_jitter_m: float = KICK_OFF_JITTER_M
    kick_off_jitter_rad: float = math.radians(3.0)
    sensors: SensorNoise = field(default_factory=_sensor_noise)
    # each servo's stiffness and damping x U(1 - spread, 1 + spread), per robot and joint: our choice (no
    # published spread); the heat model already varies what each motor can give in a match
    servo_gain_spread: float = 0.05
    # the ball's mass (44 g) and rolling friction x U(1 - spread, 1 + spread): our choice for a foam ball on
    # carpet; the rolling friction sets how far a kick rolls, so a kick's roll-out varies with it
    ball_mass_spread: float = 0.05
    ball_rolling_friction_spread: float = 0.2
