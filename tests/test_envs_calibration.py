"""The calibration file: the shipped one loads and says how it was made; bad files name the field and range."""

import json
from dataclasses import asdict, fields

import pytest

from envs.calibration import (
    CALIBRATION_RANGES,
    CALIBRATION_SCHEMA_VERSION,
    DEFAULT_CALIBRATION_PATH,
    Calibration,
    CalibrationError,
    load_calibration,
    write_calibration,
)
from nao_wbc.mujoco_model import BALL_RADIUS_M


def test_shipped_file_loads_and_says_how_it_was_made():
    doc = json.loads(DEFAULT_CALIBRATION_PATH.read_text())
    assert doc["source"] and set(doc["notes"]) == {f.name for f in fields(Calibration)}
    cal = load_calibration()
    assert cal.ball_radius_m == BALL_RADIUS_M
    assert set(CALIBRATION_RANGES) == {f.name for f in fields(Calibration)}


def write(tmp_path, params):
    path = tmp_path / "cal.json"
    path.write_text(json.dumps({"schema_version": CALIBRATION_SCHEMA_VERSION, "source": "test", "parameters": params}))
    return path


def test_missing_field_is_named(tmp_path):
    params = asdict(Calibration())
    del params["walk_speed_mps"]
    with pytest.raises(CalibrationError, match="missing field.*walk_speed_mps"):
        load_calibration(write(tmp_path, params))


@pytest.mark.parametrize("name", ["walk_speed_mps", "ball_restitution", "fall_chance_per_contact_tick"])
def test_out_of_range_field_is_named_with_its_range(tmp_path, name):
    params = asdict(Calibration())
    low, high = CALIBRATION_RANGES[name]
    params[name] = high + 1.0
    with pytest.raises(CalibrationError, match=rf"'{name}'.*allowed \[{low}, {high}\]"):
        load_calibration(write(tmp_path, params))


def test_unknown_field_and_wrong_type(tmp_path):
    params = asdict(Calibration()) | {"jump_height_m": 1.0}
    with pytest.raises(CalibrationError, match="unknown field.*jump_height_m"):
        load_calibration(write(tmp_path, params))
    params = asdict(Calibration()) | {"turn_rate_radps": "fast"}
    with pytest.raises(CalibrationError, match="'turn_rate_radps' must be a finite number"):
        load_calibration(write(tmp_path, params))
    params = asdict(Calibration()) | {"getup_tries": 2.5}
    with pytest.raises(CalibrationError, match="'getup_tries' must be a whole number"):
        load_calibration(write(tmp_path, params))


def test_round_trip(tmp_path):
    cal = Calibration(walk_speed_mps=0.3)
    write_calibration(tmp_path / "c.json", cal, source="unit test")
    assert load_calibration(tmp_path / "c.json") == cal
