"""NAO's motors as torque limits: a DC motor's torque-speed line and a heat (I2t) budget, per joint.

MuJoCo's position servos stand for NAO's joint controllers; this module decides, every control tick, how much
torque each may give. A brushed DC motor gives its stall torque at rest, and less the faster it turns in the
direction it drives, down to none at its no-load speed; braking it may give the stall torque at any speed
(`TORQUE_SPEED_LINE`, off for now: see there).
Above its nominal torque it heats (power goes with torque squared): a two-node thermal model (winding on the
motor's body, `nao_v5`'s constants) tracks the rise, in units of the rated rise, and once the winding reaches
it the joint is held to its nominal torque until it cools. So a kick may use the stall torque for a few
tenths of a second, and a walk that runs above nominal for minutes slows to what the motors sustain.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .nao_v5 import BODY_TIME_CONSTANT_S, WINDING_SHARE_OF_RISE, WINDING_TIME_CONSTANT_S, Joint

# The torque-speed line is off by default: with it, the walk as tuned today (PlaCo's plan, the ankle feedback)
# rolls the centre of pressure onto the sole's edge at the start of a walk (margin 0 against the 5 mm that
# tests/test_balance.py holds) and the kick loses power; the controller has to be retuned for it. Without it
# the no-load speed caps every servo target (the URDF's velocity limits, which PlaCo obeys), and the joints'
# drag (mujoco_model.ActuatorSettings.joint_drag, which the line is to replace) holds them under 5.3 rad/s.
TORQUE_SPEED_LINE = False


class MotorLimits:
    """Torque limits of a robot's motors (one per joint in `joints`), updated once per control tick."""

    def __init__(self, joints: Sequence[Joint], torque_speed_line: bool = TORQUE_SPEED_LINE) -> None:
        self.torque_speed_line = torque_speed_line
        self.stall_nm = np.array([j.drive.stall_nm for j in joints])
        self.nominal_nm = np.array([j.drive.nominal_nm for j in joints])
        self.no_load_radps = np.array([j.drive.no_load_radps for j in joints])
        self.reset()

    def reset(self) -> None:
        """Motors at room temperature."""
        self.winding_rise = np.zeros_like(self.stall_nm)  # above the body, in units of the rated rise
        self.body_rise = np.zeros_like(self.stall_nm)  # above ambient, same units

    @property
    def temperature_rise(self) -> np.ndarray:
        """Each winding's rise over ambient as a fraction of its rated rise (1.0: held to nominal torque)."""
        return self.winding_rise + self.body_rise

    @property
    def hot(self) -> np.ndarray:
        return self.temperature_rise >= 1.0

    def heat(self, torque_nm: np.ndarray, dt_s: float) -> bool:
        """Integrate the heating of `dt_s` seconds at these joint torques (losses go with torque squared).
        True if a joint turned hot or cooled down, i.e. its force range changed."""
        was_hot = self.hot
        load = np.square(torque_nm / self.nominal_nm)  # 1.0 at nominal torque
        self.winding_rise += dt_s / WINDING_TIME_CONSTANT_S * (WINDING_SHARE_OF_RISE * load - self.winding_rise)
        self.body_rise += dt_s / BODY_TIME_CONSTANT_S * ((1.0 - WINDING_SHARE_OF_RISE) * load - self.body_rise)
        return bool((self.hot != was_hot).any())

    def force_range(self, velocity_radps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lowest, highest) torque [N m] each joint may give now, moving at these speeds."""
        cap = np.where(self.hot, self.nominal_nm, self.stall_nm)
        if not self.torque_speed_line:
            return -cap, cap
        drive_limit = self.stall_nm * np.clip(1.0 - np.abs(velocity_radps) / self.no_load_radps, 0.0, 1.0)
        driving_up = velocity_radps > 0.0
        hi = np.where(driving_up, drive_limit, self.stall_nm)
        lo = -np.where(driving_up, self.stall_nm, drive_limit)
        return np.maximum(lo, -cap), np.minimum(hi, cap)
