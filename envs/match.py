"""One batched match loop shared by every API: world moves, referee judges, then observations, rewards, stats."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .field import Field
from .locomotion import odometry
from .observation import ObservationBuilder
from .possession import ball_controller, ball_distances_m
from .referee import MATCH_LENGTH_S, Referee
from .rewards import reward_composite, reward_terms
from .stats import MatchStatistics, is_shot


@dataclass
class MatchTick:
    """What one tick of B matches returns (R = 2N robots, D = observation size)."""

    observation: np.ndarray  # (B, R, D) float32, each robot in its team's frame
    reward: np.ndarray  # (B, R) the chosen composite
    terms: dict[str, np.ndarray]  # (B, R) r_goal, r_close, r_control
    composite_parts: dict[str, np.ndarray]  # (B, R) what the composite reports of itself
    scorer: np.ndarray  # (B,) team that scored, -1 if none
    out_of_play: np.ndarray  # (B,) bool
    full_time: np.ndarray  # (B,) bool: the clock ran out (the episode is truncated)
    pass_completed_by: np.ndarray  # (B,) team whose pass a teammate received this tick (envs.stats), -1 if none
    pass_intercepted_from: np.ndarray  # (B,) team whose pass an opponent took this tick, -1 if none


class SoccerMatch:
    """B matches of team_size vs team_size played in any World (see `envs.world`)."""

    def __init__(self, world, reward: str = "shaped", match_length_s: float = MATCH_LENGTH_S,
                 field: Field | None = None, seed: int | None = 0, first_match: int = 0):
        self.world, self.first_match = world, first_match
        self.team_size, self.num_matches = world.team_size, world.num_matches
        self.field = field or world.field
        self.reward_name = reward
        self._composite = reward_composite(reward)
        self.referee = Referee(self.num_matches, self.team_size, self.field, world.ball_radius_m, world.tick_s,
                               match_length_s, seed, first_match)
        self.stats = MatchStatistics(self.num_matches, self.team_size)
        self.observer = ObservationBuilder(self.team_size, self.num_matches)
        self.layout = self.observer.layout
        n = self.team_size
        goals = np.array([[self.field.half_length_m, 0.0], [-self.field.half_length_m, 0.0]])
        self._target_goal = np.repeat(goals, n, axis=0)  # (R, 2) the goal each robot attacks
        self._rows = np.arange(self.num_matches)
        self._odometry = np.zeros((self.num_matches, 2 * n, 2))  # each robot's, over the last tick (`observe`)

    def reset(self, mask: np.ndarray | None = None, seed: int | None = None) -> np.ndarray:
        """Start the masked matches (all by default) from kick-off; seed reseeds the world and the referee first
        (the batch's matches keep their numbers, from first_match: `envs.seeding`)."""
        if seed is not None:
            self.world.seed(seed, self.first_match)
            self.referee.seed(seed, self.first_match)
        mask = np.ones(self.num_matches, dtype=bool) if mask is None else np.asarray(mask, dtype=bool)
        self.referee.start_match(self.world, mask)
        self.stats.reset(mask)
        self._odometry[mask] = 0.0
        return self.observe()[0]

    def observe(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(observations (B, R, D), ball distances (B, R) [m], controller (B,))."""
        w = self.world
        dist = ball_distances_m(w.robot_xy_m, w.ball_xy_m)
        standing = ~w.robot_fallen
        controller = ball_controller(dist, standing)
        obs = self.observer.build(w.robot_xy_m, w.robot_heading_rad, w.ball_xy_m, controller,
                                  w.robot_busy | ~standing, self._odometry)
        return obs, dist, controller

    def step(self, primitives: np.ndarray) -> MatchTick:
        """One decision tick: actions (B, R) `envs.actions.Action` values for every robot."""
        w = self.world
        prev_ball = w.ball_xy_m.copy()
        xy, heading = w.robot_xy_m.copy(), w.robot_heading_rad
        events = w.step(primitives)
        xy_after, heading_after = w.robot_xy_m.copy(), w.robot_heading_rad
        shot = self._shots(events.kicker)
        scorer, out = self.referee.officiate(w, prev_ball, events.toucher)
        self._odometry = odometry(xy, heading, xy_after, heading_after, w.tick_s)
        # a robot the referee set down (kick-off, a fallen one placed) starts from standing
        placed = (w.robot_xy_m != xy_after).any(axis=-1) | (w.robot_heading_rad != heading_after)
        self._odometry[placed] = 0.0
        obs, dist, controller = self.observe()
        to_goal = w.robot_xy_m - self._target_goal
        goal_dist = np.sqrt(to_goal[..., 0] ** 2 + to_goal[..., 1] ** 2)
        terms = reward_terms(self.team_size, dist, goal_dist, controller, scorer)
        reward, parts = self._composite(terms, self.team_size)
        self.stats.record(dist, controller, events.kicker, shot, scorer, out, events.fell, reward, events.launched,
                          events.passing)
        return MatchTick(obs, reward, terms, parts, scorer, out, self.referee.full_time.copy(),
                         self.stats.pass_completed_by.copy(), self.stats.pass_intercepted_from.copy())

    def _shots(self, kicker: np.ndarray) -> np.ndarray:
        kicked = kicker >= 0
        if not kicked.any():
            return np.zeros(self.num_matches, dtype=bool)
        k = np.maximum(kicker, 0)
        kick_xy = self.world.robot_xy_m[self._rows, k]
        team = np.where(kicked, kicker // self.team_size, -1)
        return is_shot(kick_xy, self.world.ball_velocity_mps, team, self.field.half_length_m,
                       self.field.goal_half_width_m)
