"""Seeing a match: the meshcat scene of any MuJoCo model, recorded to one offline HTML page or shown live."""

from __future__ import annotations

from .live import LiveViewer
from .recorder import MatchRecorder, UnwritablePathError, check_writable
from .scene import AWAY_RED, BALL_ORANGE, FIELD_GREEN, HOME_BLUE, MatchScene, team_colour_map

__all__ = ["AWAY_RED", "BALL_ORANGE", "FIELD_GREEN", "HOME_BLUE", "LiveViewer", "MatchRecorder", "MatchScene",
           "UnwritablePathError", "check_writable", "team_colour_map"]
