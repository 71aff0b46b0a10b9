"""How WALK, TURN_LEFT, TURN_RIGHT and STAY move a robot from one decision tick to the next, as the body's walk does.

The body's footstep planner changes each step by at most a ramp toward the commanded one
(`nao_wbc.controller.WalkSettings.ramp_*`: reversing or stopping a turn in one step tipped the robot over). So a
turn carries on while it slows down (reversing one at full rate takes about 1.5 s), a walk takes a few steps to
reach its speed, and a stop ends the stride at once but slows a turn first. A world that turned and walked at
full rate from the tick they were asked lets a robot that alternates turns and steps, as a policy or a
scripted steer does near the ball, home in at once, where the body overshoots and circles: a steer that turns
until the target is within 0.3 rad of its heading, then walks, never reached a point 2 m away and 50-150
degrees off its heading in 20 s on the body (80% of its ticks turning, 11 reversals), and reached it in 7-8 s
in a world without ramps.

Both worlds mean the same by the four primitives; the tactical world models the body as a command that
reaches the walk `walk_delay_s` after it is given (the footsteps already planned), and a forward speed and a
turn rate per robot that then move toward the command's by at most `walk_accel_mps2` and `turn_accel_radps2`
per second (all three fitted by `envs.calibrate` to the body's response to random commands); a tick moves the
robot by the mean of its rates at the tick's start and end. STAY ends the forward walk at once (the body closes a stride
of any length in one step); a turn asked of a walking robot slows the walk down as it turns.
"""

from __future__ import annotations

import numpy as np

from .actions import Action

_WALK, _LEFT, _RIGHT, _STAY = (int(a) for a in (Action.WALK, Action.TURN_LEFT, Action.TURN_RIGHT, Action.STAY))


def commanded_rates(action: np.ndarray, walk_speed_mps: float, turn_rate_radps: float
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(forward speed [m/s], turn rate [rad/s, left positive], stop) an action asks for, each shaped like
    `action`; stop: STAY, which ends the stride at once."""
    a = np.asarray(action)
    speed = np.where(a == _WALK, walk_speed_mps, 0.0)
    turn = np.where(a == _LEFT, turn_rate_radps, np.where(a == _RIGHT, -turn_rate_radps, 0.0))
    return speed, turn, a == _STAY


def ramp_rates(speed: np.ndarray, turn: np.ndarray, want_speed: np.ndarray, want_turn: np.ndarray,
               stop: np.ndarray, walk_accel_mps2: float, turn_accel_radps2: float, dt_s: float
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One tick of the ramps: the new (speed, turn rate) and how far the robot went and turned in the tick
    ([m], [rad]: the mean of the rates at the tick's start and end, times the tick); where `stop`, the forward
    speed drops to zero at once."""
    dv, dw = walk_accel_mps2 * dt_s, turn_accel_radps2 * dt_s
    new_speed = np.where(stop, 0.0, speed + np.clip(want_speed - speed, -dv, dv))
    new_turn = turn + np.clip(want_turn - turn, -dw, dw)
    return new_speed, new_turn, 0.5 * (speed + new_speed) * dt_s, 0.5 * (turn + new_turn) * dt_s


def replay(actions: np.ndarray, walk_speed_mps: float, turn_rate_radps: float, walk_accel_mps2: float,
           turn_accel_radps2: float, delay_ticks: int, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(T,) distance [m] and turn [rad] in each tick of a robot given `actions` (T,) from standing, each
    reaching the walk `delay_ticks` ticks later (STAY before the first)."""
    delayed = np.concatenate([np.full(delay_ticks, _STAY), np.asarray(actions)])[:len(actions)]
    want_speed, want_turn, stop = commanded_rates(delayed, walk_speed_mps, turn_rate_radps)
    speed = turn = 0.0
    went, turned = np.zeros(len(actions)), np.zeros(len(actions))
    for k in range(len(actions)):
        speed, turn, went[k], turned[k] = ramp_rates(speed, turn, want_speed[k], want_turn[k], stop[k],
                                                     walk_accel_mps2, turn_accel_radps2, dt_s)
    return went, turned


def odometry(xy_before: np.ndarray, heading_before: np.ndarray, xy_after: np.ndarray, heading_after: np.ndarray,
             dt_s: float) -> np.ndarray:
    """(..., 2) what each robot's odometry says of a tick: forward speed along its heading at the tick's start
    [m/s] and turn rate [rad/s, left positive], from its poses (..., 2) [m] and headings (...) [rad] before and
    after. The same in both worlds, and the same in the mirror (a half turn changes neither)."""
    moved = xy_after - xy_before
    forward = moved[..., 0] * np.cos(heading_before) + moved[..., 1] * np.sin(heading_before)
    turned = (heading_after - heading_before + np.pi) % (2.0 * np.pi) - np.pi
    return np.stack([forward, turned], axis=-1) / dt_s
