"""The PettingZoo and VecEnv APIs of the tactical match, and the errors bad arguments raise."""

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

import envs
from envs.field import MAX_TEAM_SIZE, MIN_TEAM_SIZE
from envs.rewards import REWARD_COMPOSITES
from envs.vec_env import make_vec_env
from nao_wbc.primitives import Primitive
from tactics import scripted_team


@pytest.mark.parametrize("team_size", [1, 4])
def test_parallel_api_self_play(team_size):
    env = envs.make("tactical", team_size=team_size, seed=0)
    parallel_api_test(env, num_cycles=300)
    assert len(env.possible_agents) == 2 * team_size


@pytest.mark.parametrize("opponent", ["static", "formation"])
def test_parallel_api_with_opponent(opponent):
    env = envs.make("tactical", team_size=4, opponent=scripted_team(opponent), seed=1)
    parallel_api_test(env, num_cycles=300)
    assert env.possible_agents == ["blue_0", "blue_1", "blue_2", "blue_3"]


def test_episode_ends_at_full_time_with_terms_and_statistics():
    env = envs.make("tactical", team_size=2, match_length_s=4.0, seed=0)
    obs, _ = env.reset()
    steps = 0
    while env.agents:
        obs, rew, term, trunc, infos = env.step({a: int(Primitive.WALK) for a in env.agents})
        steps += 1
    assert steps == round(4.0 / env.match.world.tick_s)
    info = infos["blue_0"]
    assert {"r_goal", "r_close", "r_control", "reward_parts", "score", "statistics"} <= set(info)
    assert all(trunc.values()) and not any(term.values())


@pytest.mark.parametrize("bad", [0, MAX_TEAM_SIZE + 1, 2.5, "4"])
def test_invalid_team_size_names_field_and_range(bad):
    with pytest.raises(ValueError, match=rf"team_size.*{MIN_TEAM_SIZE}\.\.{MAX_TEAM_SIZE}"):
        envs.make("tactical", team_size=bad)


def test_unknown_reward_names_the_allowed():
    with pytest.raises(ValueError, match="unknown reward 'nope'.*" + ".*".join(sorted(REWARD_COMPOSITES))):
        envs.make("tactical", reward="nope")


def test_unknown_world_and_bad_opponent():
    with pytest.raises(ValueError, match="unknown world 'webots'.*tactical"):
        envs.make("webots")
    with pytest.raises(TypeError, match="scripted_team"):
        envs.make("tactical", opponent="chaser")


def test_vec_env_slots_seeding_and_auto_reset():
    def rollout(seed):
        vec = make_vec_env(3, team_size=2, opponent=scripted_team("chaser"), seed=seed, match_length_s=6.0)
        assert vec.num_envs == 3 * 2
        vec.seed(seed)
        obs = [vec.reset()]
        rng = np.random.default_rng(0)
        dones = []
        for _ in range(40):
            o, r, d, info = vec.step(rng.integers(0, 5, vec.num_envs))
            obs.append(o)
            dones.append(d)
            if d.any():
                done_info = info
        return np.array(obs), np.array(dones), done_info

    a, da, info = rollout(5)
    b, _, _ = rollout(5)
    c, _, _ = rollout(6)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert da.sum(axis=0).tolist() == [1] * 6  # 30 ticks per match: one end each, all slots together
    assert info[0]["TimeLimit.truncated"] and "terminal_observation" in info[0]
    assert info[0]["episode"]["l"] == 30


def test_vec_env_self_play_has_all_robots():
    vec = make_vec_env(2, team_size=3, seed=0)
    assert vec.num_envs == 2 * 6
    assert vec.reset().shape == (12, 6 * 3 + 7)
