"""Made-up motion of a scene (robots drifting and flexing every joint, the ball rolling) to size and test
recordings without controllers or physics: every body moves in every frame, the worst case for file size."""

from __future__ import annotations

from collections.abc import Iterator

import mujoco
import numpy as np

DRIFT_AMPLITUDE_M = 0.5  # how far each robot wanders about its start [m]
DRIFT_PERIOD_S = 8.0
JOINT_AMPLITUDE_RAD = 0.3
JOINT_PERIOD_S = 0.6  # about a walking step
BALL_SPEED_MPS = 0.4


def _free_joints(model: mujoco.MjModel) -> list[tuple[int, bool]]:
    """(qpos address, is it a ball) of each free joint."""
    return [(model.jnt_qposadr[j], (mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or "").startswith("ball"))
            for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE]


def _free_pose(q0: np.ndarray, t: float, phase: float, is_ball: bool) -> np.ndarray:
    """Position and (w, x, y, z) heading of a free body at time t: circling its start, a ball also rolling along x."""
    w = 2 * np.pi * t / DRIFT_PERIOD_S + phase
    pos = q0[:3] + DRIFT_AMPLITUDE_M * np.array([np.sin(w), np.cos(w), 0.0])
    if is_ball:
        pos[0] += BALL_SPEED_MPS * t
    return np.concatenate([pos, [np.cos(w / 2), 0.0, 0.0, np.sin(w / 2)]])


def synthetic_match(model: mujoco.MjModel, seconds: float, rate_hz: float = 100.0,
                    seed: int = 0) -> Iterator[tuple[float, mujoco.MjData, str]]:
    """(time [s], data with body poses for that time, caption) at `rate_hz`, for `seconds` of match."""
    data = mujoco.MjData(model)
    phase = np.random.default_rng(seed).uniform(0, 2 * np.pi, model.nq)
    free = _free_joints(model)
    hinge = np.ones(model.nq, dtype=bool)
    for adr, _ in free:
        hinge[adr:adr + 7] = False
    for k in range(int(round(seconds * rate_hz))):
        t = k / rate_hz
        data.qpos[:] = model.qpos0
        data.qpos[hinge] += JOINT_AMPLITUDE_RAD * np.sin(2 * np.pi * t / JOINT_PERIOD_S + phase[hinge])
        for adr, is_ball in free:
            data.qpos[adr:adr + 7] = _free_pose(model.qpos0[adr:adr + 7], t, phase[adr], is_ball)
        mujoco.mj_kinematics(model, data)
        yield t, data, f"home {int(t // 30)} - 0 away   {int(t) // 60:02d}:{int(t) % 60:02d}"
