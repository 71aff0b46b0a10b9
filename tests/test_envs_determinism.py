"""Same seed, same match for 1,000 ticks (observations, rewards, statistics); other seeds differ."""

import numpy as np

import envs
from tactics import scripted_team


def play(seed: int, steps: int = 1000):
    env = envs.make("tactical", team_size=4, opponent=scripted_team("chaser"), seed=seed)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(123)
    obs_log, rew_log = [], []
    for _ in range(steps):
        obs, rew, *_ = env.step({a: int(rng.integers(0, 5)) for a in env.agents})
        obs_log.append(np.stack([obs[a] for a in env.possible_agents]))
        rew_log.append([rew[a] for a in env.possible_agents])
    return np.array(obs_log), np.array(rew_log), env.match.stats.summary(0)


def test_same_seed_same_match_for_1000_ticks():
    o1, r1, s1 = play(7)
    o2, r2, s2 = play(7)
    np.testing.assert_array_equal(o1, o2)
    np.testing.assert_array_equal(r1, r2)
    assert s1 == s2
    assert s1["teams"][0]["shots"] + s1["teams"][1]["shots"] > 0  # the match had kicks, so noise was drawn


def test_different_seeds_differ():
    o1, r1, _ = play(7, 300)
    o2, r2, _ = play(8, 300)
    assert not np.array_equal(o1, o2)


def test_reset_with_seed_replays_within_one_env():
    env = envs.make("tactical", team_size=2, seed=None)
    runs = []
    for _ in range(2):
        env.reset(seed=3)
        for _ in range(200):
            obs, *_ = env.step({a: 3 if i % 3 else 0 for i, a in enumerate(env.agents)})
        runs.append(np.stack(list(obs.values())))
    np.testing.assert_array_equal(runs[0], runs[1])


def test_a_match_plays_the_same_in_any_batch():
    """Match k of a seed draws from its own streams (`envs.seeding`): matches 2-4 of seed 5 played in a batch
    of 6 and as a batch of their own starting at match 2 are the same matches, tick by tick. This is what lets
    a runner split an evaluation into batches (`tactics.runner`)."""
    chaser = scripted_team("chaser")

    def observations(num_matches: int, first_match: int, ticks: int = 400):
        match = envs.make_match("tactical", num_matches=num_matches, seed=5, first_match=first_match)
        obs, log = match.reset(), []
        for _ in range(ticks):
            flat = obs.reshape(num_matches * 8, -1)
            primitives = chaser.act(flat).reshape(num_matches, 8)
            obs = match.step(primitives).observation
            log.append(obs.copy())
        return np.stack(log, axis=1), [match.stats.summary(m) for m in range(num_matches)]

    whole, whole_stats = observations(6, 0)
    part, part_stats = observations(3, 2)
    np.testing.assert_array_equal(part, whole[2:5])
    assert part_stats == whole_stats[2:5]
    assert sum(s["teams"][0]["shots"] + s["teams"][1]["shots"] for s in part_stats) > 0  # kicks drew noise
    assert not np.array_equal(whole[0], whole[1])  # and the matches of a batch differ


def test_tactical_kick_offs_vary_with_the_seed_even_when_nobody_kicks():
    """Robots are set down within the kick-off jitter of their spots, drawn per match: a match of walking and
    turning only (no kick spread, no falls) still differs from seed to seed, and replays for one seed."""
    from envs import make_match

    def positions(seed: int) -> np.ndarray:
        match = make_match("tactical", team_size=4, num_matches=2, seed=seed)
        match.reset()
        acts = np.random.default_rng(0).integers(0, 3, size=(50, 1, 8)).repeat(2, axis=1)  # walk and turn only
        for a in acts:
            match.step(a)
        return match.world.robot_xy_m.copy()

    a, b = positions(0), positions(1)
    np.testing.assert_array_equal(a, positions(0))
    assert not np.array_equal(a, b)
    assert not np.array_equal(a[0], a[1])  # the two matches of one batch differ too, on the same actions
