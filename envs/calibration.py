"""Every dynamic parameter of the tactical world, loaded and range-checked from a calibration file."""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, fields
from pathlib import Path

from nao_wbc.approach import ApproachSettings
from nao_wbc.mujoco_model import BALL_RADIUS_M

DEFAULT_CALIBRATION_PATH = Path(__file__).with_name("calibration.json")
# 2: the walk-up kick (SHOOT, PASS); 3: get-up tries in place of a fixed recovery; 4: a pass's own timing (the kick
# from a walk); 5: falls alone and in contact, by the contact's closing speed, and the walk round robots ahead
CALIBRATION_SCHEMA_VERSION = 5

_APPROACH = ApproachSettings()
ROBOT_RADIUS_M = 0.275 / 2  # a NAO's footprint on the pitch: half its 0.275 m width (Aldebaran datasheet)
# Two robots whose centres are this close are in contact for the fall model, in both worlds: arms and feet reach
# past the footprint (a NAO walking head-on into a standing one stops with their centres 0.39-0.41 m apart).
CONTACT_RANGE_M = 0.45


@dataclass(frozen=True)
class Calibration:
    """What each action does at the tactical level. Units in the names; sources in calibration.json.

    SHOOT and PASS are the walk-up kick: the robot walks to the kick pose behind the ball (approach_*), is
    busy from lined up to the kick's end, and the foot meets the ball some time after lining up: for SHOOT (the
    strongest kick, which stops and kicks standing) kick_duration_s and kick_contact_s, for PASS (at a pass's
    strength the body mostly kicks from the walk, without a stop) pass_duration_s and pass_contact_s. The ball
    then rolls kick_roll_ratio (drawn per kick) of the asked strength, up to the strongest kick's roll-out.
    """

    walk_speed_mps: float = 0.31  # WALK, forward along the heading
    turn_rate_radps: float = 1.8  # TURN_LEFT / TURN_RIGHT, in place
    # a WALK / TURN_* / STAY reaches the walk this long after it is given, and the walk's forward speed and turn
    # rate then change by at most these toward the command's (`envs.locomotion`)
    walk_delay_s: float = 0.2
    walk_accel_mps2: float = 0.5
    turn_accel_radps2: float = 2.5
    approach_speed_mps: float = 0.2  # walking up to the ball: speed toward the kick pose
    approach_turn_radps: float = 1.2  # ... and turning onto the kick line
    walk_up_reach_m: float = _APPROACH.reach_m  # a ball farther than this is not walked up to
    kick_duration_s: float = 1.5  # SHOOT: busy this long from lined up to the kick's end
    kick_contact_s: float = 1.0  # ... and the foot meets the ball this long after lining up
    pass_duration_s: float = 0.5  # PASS: the same two
    pass_contact_s: float = 0.2
    kick_reach_m: float = 0.12  # ball's edge at most this far beyond the footprint at contact, to be kicked
    kick_cone_rad: float = 0.6  # ball at most this far off the heading at contact, to be kicked
    strongest_kick_m: float = 4.4  # how far the strongest kick (SHOOT) is asked to roll the ball [m]
    softest_pass_m: float = 1.4  # PASS asks the ball to roll at least this far [m] (envs.actions)
    kick_roll_ratio: float = 1.0  # mean of roll-out / asked strength
    kick_roll_ratio_std: float = 0.1
    kick_direction_std_rad: float = math.radians(5.0)  # launch direction about the kick line
    ball_rolling_decel_mps2: float = 0.3  # the rolling ball slows by this much
    ball_restitution: float = 0.3  # normal speed kept when the ball bounces off a robot (0..1)
    # a ball at rest that a walking robot walks into leaves at this many times the walk speed: the swing foot, not
    # the body, meets it (a footprint moving at the walk speed alone pushes it at (1 + restitution) times it)
    walk_push_ratio: float = 2.0
    robot_radius_m: float = ROBOT_RADIUS_M  # footprint: no two overlap; the ball bounces off it
    # The body's walk round a robot in its way (`nao_wbc.avoidance`, its body points seen from the other's
    # centre): a robot walking into a standing one stops with the other's centre this far ahead, and side-steps
    # this fast while stopped
    avoid_gap_m: float = 0.40
    avoid_side_mps: float = 0.15
    # A standing robot falls in a decision tick with chance fall_chance_per_tick, plus, with another robot within
    # CONTACT_RANGE_M, fall_chance_per_contact_tick + fall_chance_per_closing_mps x the speed at which the two
    # closed in over the last tick [m/s] (0 when they part)
    fall_chance_per_tick: float = 0.0002
    fall_chance_per_contact_tick: float = 0.002
    fall_chance_per_closing_mps: float = 0.0
    # A fallen robot gets up by itself (nao_wbc.getup): each try takes getup_try_s (drawn, from the fall or the
    # failed try before to the try's end) and fails with getup_failure_chance; after getup_tries failed tries the
    # referee stands it up. It is out of play until then.
    getup_try_s: float = 4.0
    getup_try_std_s: float = 1.0
    getup_failure_chance: float = 0.2
    getup_tries: int = 3
    ball_radius_m: float = BALL_RADIUS_M


# allowed range [low, high] of each field; loading outside them is an error naming field and range
CALIBRATION_RANGES: dict[str, tuple[float, float]] = {
    "walk_speed_mps": (0.01, 1.0),
    "turn_rate_radps": (0.05, 4.0),
    "walk_delay_s": (0.0, 2.0),
    "walk_accel_mps2": (0.01, 100.0),
    "turn_accel_radps2": (0.01, 1000.0),
    "approach_speed_mps": (0.01, 1.0),
    "approach_turn_radps": (0.05, 4.0),
    "walk_up_reach_m": (0.1, 5.0),
    "kick_duration_s": (0.1, 5.0),
    "kick_contact_s": (0.0, 5.0),
    "pass_duration_s": (0.1, 5.0),
    "pass_contact_s": (0.0, 5.0),
    "kick_reach_m": (0.0, 0.5),
    "kick_cone_rad": (0.05, math.pi),
    "strongest_kick_m": (0.2, 20.0),
    "softest_pass_m": (0.0, 20.0),
    "kick_roll_ratio": (0.1, 3.0),
    "kick_roll_ratio_std": (0.0, 1.0),
    "kick_direction_std_rad": (0.0, 1.0),
    "ball_rolling_decel_mps2": (0.01, 10.0),
    "ball_restitution": (0.0, 1.0),
    "walk_push_ratio": (0.0, 10.0),
    "robot_radius_m": (0.05, 0.5),
    "avoid_gap_m": (0.1, 1.5),
    "avoid_side_mps": (0.0, 1.0),
    "fall_chance_per_tick": (0.0, 1.0),
    "fall_chance_per_contact_tick": (0.0, 1.0),
    "fall_chance_per_closing_mps": (0.0, 10.0),
    "getup_try_s": (0.2, 30.0),
    "getup_try_std_s": (0.0, 30.0),
    "getup_failure_chance": (0.0, 1.0),
    "getup_tries": (1, 10),
    "ball_radius_m": (0.01, 0.2),
}


class CalibrationError(ValueError):
    """A calibration file that is missing a field, has an unknown one, or one out of range."""


def validate_calibration(calibration: Calibration) -> Calibration:
    """The calibration itself, or CalibrationError naming the first bad field and its allowed range."""
    for f in fields(Calibration):
        low, high = CALIBRATION_RANGES[f.name]
        value = getattr(calibration, f.name)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise CalibrationError(f"calibration field {f.name!r} must be a finite number in [{low}, {high}], "
                                   f"got {value!r}")
        if not low <= value <= high:
            raise CalibrationError(f"calibration field {f.name!r} = {value} is out of range; allowed [{low}, {high}]")
    if calibration.getup_tries != int(calibration.getup_tries):
        raise CalibrationError(f"calibration field 'getup_tries' must be a whole number in [1, 10], "
                               f"got {calibration.getup_tries!r}")
    for kind in ("kick", "pass"):
        contact, duration = getattr(calibration, f"{kind}_contact_s"), getattr(calibration, f"{kind}_duration_s")
        if contact > duration:
            raise CalibrationError(f"calibration field '{kind}_contact_s' = {contact} must not exceed "
                                   f"'{kind}_duration_s' = {duration}; allowed [0, {kind}_duration_s]")
    return calibration


def calibration_from_dict(data: dict) -> Calibration:
    """A validated Calibration from a file's "parameters" mapping; every field is required."""
    names = [f.name for f in fields(Calibration)]
    missing = [n for n in names if n not in data]
    if missing:
        raise CalibrationError(f"calibration is missing field(s) {missing}; required: {names}")
    unknown = sorted(set(data) - set(names))
    if unknown:
        raise CalibrationError(f"calibration has unknown field(s) {unknown}; allowed: {names}")
    return validate_calibration(Calibration(**{n: data[n] for n in names}))


def load_calibration(path: str | Path | None = None) -> Calibration:
    """Read and validate a calibration file (JSON: schema_version, source, parameters); the shipped one by default."""
    path = Path(path) if path is not None else DEFAULT_CALIBRATION_PATH
    try:
        doc = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise CalibrationError(f"calibration file {path} is not valid JSON: {err}") from err
    for key in ("schema_version", "source", "parameters"):
        if key not in doc:
            raise CalibrationError(f"calibration file {path} is missing {key!r}; "
                                   "required: schema_version, source, parameters")
    if doc["schema_version"] != CALIBRATION_SCHEMA_VERSION:
        raise CalibrationError(f"calibration field 'schema_version' = {doc['schema_version']!r}; "
                               f"allowed: {CALIBRATION_SCHEMA_VERSION}")
    return calibration_from_dict(doc["parameters"])


def calibration_document(calibration: Calibration, source: str, notes: dict[str, str] | None = None) -> dict:
    """The JSON document for a calibration: what `python -m envs.calibrate` writes (source says how it was made)."""
    validate_calibration(calibration)
    return {"schema_version": CALIBRATION_SCHEMA_VERSION, "source": source, "notes": notes or {},
            "parameters": asdict(calibration)}


def write_calibration(path: str | Path, calibration: Calibration, source: str,
                      notes: dict[str, str] | None = None) -> None:
    """Write a validated calibration file."""
    Path(path).write_text(json.dumps(calibration_document(calibration, source, notes), indent=2) + "\n")
