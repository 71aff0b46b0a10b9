"""Soccer that is not physics: field, referee, observations, rewards, statistics, worlds."""

from __future__ import annotations

from .calibration import Calibration, load_calibration
from .field import check_team_size, field_for_team_size
from .match import SoccerMatch
from .referee import MATCH_LENGTH_S
from .rewards import reward_composite

WORLDS = ("tactical", "physics")


def make_match(world: str = "tactical", team_size: int = 4, num_matches: int = 1, seed: int | None = 0,
               reward: str = "shaped", match_length_s: float = MATCH_LENGTH_S,
               calibration: Calibration | str | None = None, first_match: int = 0) -> SoccerMatch:
    """B matches in the named world, checked: unknown names and bad sizes raise ValueError saying what is allowed.
    Batch match b is match first_match + b of the seed, and plays as it would in any other batch (`envs.seeding`)."""
    if world not in WORLDS:
        raise ValueError(f"unknown world {world!r}; allowed: {list(WORLDS)}")
    team_size = check_team_size(team_size)
    reward_composite(reward)
    if world == "physics":
        from .physics import PhysicsWorld  # MuJoCo and the controllers load only when asked for

        w = PhysicsWorld(num_matches, team_size, field_for_team_size(team_size), seed)
        return SoccerMatch(w, reward=reward, match_length_s=match_length_s, seed=seed, first_match=first_match)
    if not isinstance(calibration, Calibration):
        calibration = load_calibration(calibration)
    from .tactical import TacticalWorld

    w = TacticalWorld(num_matches, team_size, field_for_team_size(team_size), calibration, seed,
                      first_match=first_match)
    return SoccerMatch(w, reward=reward, match_length_s=match_length_s, seed=seed, first_match=first_match)


def make(world: str = "tactical", team_size: int = 4, opponent=None, seed: int | None = 0, reward: str = "shaped",
         match_length_s: float = MATCH_LENGTH_S, calibration: Calibration | str | None = None):
    """A PettingZoo ParallelEnv of one match: self-play (all 2N robots) without an opponent, else blue's N robots
    against the opponent policy (see `envs.pettingzoo_env.SoccerParallelEnv`)."""
    from .pettingzoo_env import SoccerParallelEnv, check_opponent

    check_opponent(opponent)
    match = make_match(world, team_size, 1, seed, reward, match_length_s, calibration)
    return SoccerParallelEnv(match, opponent=opponent, seed=seed)


__all__ = ["make", "make_match", "WORLDS"]
