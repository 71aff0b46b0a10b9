"""Tactics: learned policies that pick an action per robot, and (from `envs.scripted`) the scripted teams."""

from envs.scripted import SCRIPTED_TEAMS, ChaserTeam, FormationTeam, StaticTeam, scripted_team

_POLICY_API = ("load_policy", "shipped_policy", "shipped_policy_path")


def __getattr__(name: str):
    """tactics.load_policy and friends (`tactics.policy`), imported on first use so that `import tactics`
    stays free of torch for the scripted teams and the server."""
    if name in _POLICY_API:
        from . import policy

        return getattr(policy, name)
    raise AttributeError(f"module 'tactics' has no attribute {name!r}")


__all__ = ["SCRIPTED_TEAMS", "ChaserTeam", "FormationTeam", "StaticTeam", "scripted_team", *_POLICY_API]
