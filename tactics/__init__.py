"""Tactics: learned and scripted policies that pick a primitive per robot."""

from .scripted import SCRIPTED_TEAMS, ChaserTeam, FormationTeam, StaticTeam, scripted_team

__all__ = ["SCRIPTED_TEAMS", "ChaserTeam", "FormationTeam", "StaticTeam", "scripted_team"]
