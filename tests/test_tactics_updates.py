"""Each method's update on cases worked by hand: Delta-step TD, mean action, PPO clipping, learning rates."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th

from envs import make_match
from envs.scripted import scripted_team
from envs.vec_env import SoccerVecEnv
from tactics.features import FEATURE_SIZE
from tactics.hierarchy import (
    HighLevelSettings,
    MeanFieldActorCritic,
    QActorCritic,
    SMDPActorCritic,
    delta_step_td_target,
    discounted_option_return,
    mean_option,
)
from tactics.methods import build_learner, learner_state
from tactics.options import OPTION_COUNT, OptionVecEnv, neighbour_mean_option, one_hot, uniform_mean_option
from tactics.sb3_baselines import (
    DQNSettings,
    PaperPPO,
    PPOSettings,
    ReturnNormaliser,
    advantage_learning_target,
    clipped_surrogate_loss,
    double_q_target,
    normalise_returns,
    q_loss,
)
from tactics.team_env import HeldActionVecEnv, TickRecorder, make_team_env


def test_delta_step_td_target_by_hand():
    # rewards 1, 0, 2 over a 3-tick option, gamma 0.5: R = 1 + 0 + 0.25 * 2 = 1.5; gamma^3 = 0.125; V' = 4
    assert discounted_option_return([1.0, 0.0, 2.0], 0.5) == pytest.approx(1.5)
    target = delta_step_td_target(th.tensor([1.5]), th.tensor([0.125]), th.tensor([4.0]))
    assert float(target) == pytest.approx(2.0)


def _constant_critic(module: th.nn.Sequential, value: float) -> None:
    head = module[-1]
    th.nn.init.zeros_(head.weight)
    th.nn.init.constant_(head.bias, value)


def test_smdp_td_error_uses_the_option_discount():
    high = SMDPActorCritic(seed=0)
    _constant_critic(high.critic, 3.0)  # V = 3 everywhere
    batch = {"state": th.zeros(2, FEATURE_SIZE), "next_state": th.zeros(2, FEATURE_SIZE),
             "option_return": th.tensor([1.0, -1.0]), "discount": th.tensor([0.5, 0.25])}
    delta = high.td_error(batch)
    # delta = R + gamma^k V' - V = 1 + 1.5 - 3 and -1 + 0.75 - 3
    assert delta.detach().numpy() == pytest.approx([-0.5, -3.25])


def test_q_critic_target_is_the_policy_weighted_q():
    high = QActorCritic(seed=0)
    _constant_critic(high.critic, 2.0)  # Q(s, o) = 2 for every option, so V(s') = 2 whatever pi
    batch = {"next_state": th.zeros(1, FEATURE_SIZE), "mean_now": th.zeros(1, OPTION_COUNT)}
    assert float(high.next_state_value(batch)) == pytest.approx(2.0)


def test_option_return_accumulated_by_the_env_is_the_discounted_sum():
    from tactics.methods import build_learner

    learner = build_learner("hrl", "static", seed=3, num_matches=2)
    env, gamma = learner.env, learner.env.gamma
    env.reset()
    team_rewards = []
    for _ in range(env.delta_ticks):
        _, rewards, _, _ = env.step(np.zeros(env.num_envs, dtype=np.int64))
        team_rewards.append(rewards - env.last_terms["option_following"])
    batch = env.take_batch()
    expected = [discounted_option_return(np.array(team_rewards)[:, s], gamma) for s in range(env.num_envs)]
    assert batch["option_return"] == pytest.approx(expected, abs=1e-6)
    assert batch["discount"] == pytest.approx(np.full(env.num_envs, gamma ** env.delta_ticks))


def test_mean_action_of_neighbours_by_hand():
    obs = make_match("tactical", team_size=4, num_matches=1, seed=0).reset()[0, :4]
    options = np.array([0, 0, 3, 7])
    mean = neighbour_mean_option(options, obs)
    third = 1.0 / 3.0
    expected0 = np.zeros(8)
    expected0[[0, 3, 7]] = third  # robot 0's neighbours hold options 0, 3, 7
    expected2 = np.zeros(8)
    expected2[0], expected2[7] = 2 * third, third  # robot 2's hold 0, 0, 7
    assert mean[0] == pytest.approx(expected0)
    assert mean[2] == pytest.approx(expected2)
    assert mean_option(np.array([0, 3, 7])) == pytest.approx(expected0)


@pytest.mark.parametrize("team_size", [2, 6])
def test_mean_action_size_does_not_depend_on_team_size(team_size):
    obs = make_match("tactical", team_size=team_size, num_matches=2, seed=0).reset()[:, :team_size]
    obs = obs.reshape(2 * team_size, -1)
    mean = neighbour_mean_option(np.arange(2 * team_size) % OPTION_COUNT, obs)
    assert mean.shape == (2 * team_size, OPTION_COUNT)
    assert mean.sum(axis=1) == pytest.approx(np.ones(2 * team_size))
    own = np.arange(2 * team_size) % OPTION_COUNT
    if team_size == 2:  # the one neighbour is the teammate: exactly its option, never the robot's own
        assert mean == pytest.approx(one_hot(own.reshape(-1, 2)[:, ::-1].ravel()))


def test_mean_field_actor_and_critic_read_the_mean_option():
    high = MeanFieldActorCritic(seed=0)
    state = th.zeros(1, FEATURE_SIZE)
    a, b = th.zeros(1, OPTION_COUNT), th.zeros(1, OPTION_COUNT)
    a[0, 0], b[0, 5] = 1.0, 1.0
    assert not th.allclose(high.logits(state, a), high.logits(state, b))
    assert not th.allclose(high.q_values(state, a), high.q_values(state, b))
    plain = QActorCritic(seed=0)
    assert th.allclose(plain.logits(state, a), plain.logits(state, b))  # AC ignores it


def test_clipped_surrogate_sign_and_clipping_by_hand():
    eps = 0.2
    adv = th.tensor([1.0, -1.0, 1.0, -1.0])
    ratio = th.tensor([1.5, 0.5, 0.5, 1.5])
    # min(r A, clip(r) A): 1.2 (clipped), -0.8 (clipped), 0.5, -1.5 -> loss = -mean
    per_sample = [clipped_surrogate_loss(adv[i:i + 1], ratio[i:i + 1], eps).item() for i in range(4)]
    assert per_sample == pytest.approx([-1.2, 0.8, -0.5, 1.5])
    r = th.tensor([1.1, 1.3], requires_grad=True)
    clipped_surrogate_loss(th.tensor([1.0, 1.0]), r, eps).backward()
    # inside the clip range a positive advantage pushes the ratio up (loss falls); beyond 1 + eps no gradient
    assert r.grad.numpy() == pytest.approx([-0.5, 0.0])


def test_busy_ticks_carry_no_policy_gradient():
    r = th.tensor([1.1, 1.1], requires_grad=True)
    clipped_surrogate_loss(th.tensor([1.0, -1.0]), r, 0.2, weight=th.tensor([1.0, 0.0])).backward()
    assert r.grad.numpy() == pytest.approx([-1.0, 0.0])


def test_returns_normalised_as_eq3():
    assert normalise_returns(np.array([1.0, 2.0, 3.0]), 2.0, 1.0) == pytest.approx([-1.0, 0.0, 1.0])
    rn = ReturnNormaliser(epsilon=1e-12)
    rn.update(np.array([1.0, 2.0]))
    rn.update(np.array([3.0, 4.0]))
    assert float(rn.mean) == pytest.approx(2.5)
    assert rn.std == pytest.approx(np.std([1.0, 2.0, 3.0, 4.0]))


def test_ppo_actor_and_critic_have_their_own_learning_rates():
    th.manual_seed(0)
    model = PaperPPO(make_team_env(2, "static", seed=0), PPOSettings(n_steps=32, batch_size=64, n_epochs=1), seed=0)
    groups = {g["name"]: g for g in model.policy.optimizer.param_groups}
    assert groups["actor"]["lr"] == pytest.approx(3e-4) and groups["critic"]["lr"] == pytest.approx(1e-3)
    actor0 = model.policy.action_net.weight.detach().clone()
    critic0 = model.policy.value_net.weight.detach().clone()
    model.learn(32 * model.env.num_envs)  # one rollout, one update of one minibatch step per batch
    groups = {g["name"]: g for g in model.policy.optimizer.param_groups}
    assert groups["actor"]["lr"] == pytest.approx(3e-4) and groups["critic"]["lr"] == pytest.approx(1e-3)
    # Adam's steps move each weight by at most about its rate; the critic's moved further than the actor can
    actor_step = (model.policy.action_net.weight - actor0).abs().max().item()
    critic_step = (model.policy.value_net.weight - critic0).abs().max().item()
    steps = model._n_updates * (32 * model.env.num_envs // 64)
    assert actor_step <= 3e-4 * steps * 1.01
    assert critic_step > 3e-4 * steps * 1.01


def test_full_time_hands_sb3_the_terminal_observation_with_the_option_held():
    from tactics.methods import build_learner
    from tactics.options import LOW_LEVEL_INPUT_SIZE

    learner = build_learner("mfac", "static", seed=0, num_matches=2, team_size=1)
    env = learner.env
    env.soccer.match.referee.match_ticks = 7  # full time after 7 ticks (a period and a bit)
    env.reset()
    for _ in range(6):
        env.step(np.zeros(env.num_envs, dtype=np.int64))
    held = env.options.copy()
    _, _, dones, infos = env.step(np.zeros(env.num_envs, dtype=np.int64))
    assert dones.all()
    terminal = np.stack([info["terminal_observation"] for info in infos])
    assert terminal.shape == (env.num_envs, LOW_LEVEL_INPUT_SIZE)
    assert np.array_equal(terminal[:, FEATURE_SIZE:FEATURE_SIZE + OPTION_COUNT].argmax(axis=1), held)
    assert len(env.take_batch()["option"]) == 2 * env.num_envs  # one full period, one cut short by full time


def test_double_q_target_values_the_online_choice_with_the_target_net():
    online = th.tensor([[1.0, 3.0, 2.0], [5.0, 0.0, 0.0]])
    target_net = th.tensor([[10.0, 4.0, 20.0], [1.0, 9.0, 9.0]])
    target = double_q_target(th.tensor([[0.5], [1.0]]), th.tensor([[0.0], [1.0]]), 0.9, online, target_net)
    # row 0: online picks action 1, valued 4 by the target net (plain DQN would take 20); row 1 is terminal
    assert target[:, 0].tolist() == pytest.approx([0.5 + 0.9 * 4.0, 1.0])


def test_busy_rows_train_every_action_free_rows_only_the_taken_one():
    q = th.zeros((2, 3), requires_grad=True)
    q_loss(q, th.tensor([[1], [1]]), th.tensor([[0.5], [0.5]]), th.tensor([False, True])).backward()
    grad = q.grad.numpy()
    assert grad[0].tolist() == pytest.approx([0.0, -0.25, 0.0])  # free: d/dq of mean Huber over 2 rows
    assert grad[1].tolist() == pytest.approx([-0.25 / 3] * 3)  # busy: all three actions, averaged


def test_advantage_learning_lowers_the_target_of_actions_below_the_best_by_alpha_times_the_gap():
    q_now = th.tensor([[2.0, 1.5, 1.0], [2.0, 1.5, 1.0]])  # the target net's Q at s
    target = advantage_learning_target(th.tensor([[3.0], [3.0]]), q_now, th.tensor([[0], [2]]), 0.9)
    assert target[:, 0].tolist() == pytest.approx([3.0, 3.0 - 0.9 * 1.0])  # the best action keeps its target


def _twin_envs(match_ticks: int):
    """Two identically seeded 1 v 1 training envs (2 matches against chaser) with full time after match_ticks."""
    envs = [make_team_env(2, "chaser", seed=3, team_size=1) for _ in range(2)]
    for env in envs:
        env.soccer.match.referee.match_ticks = match_ticks
        env.reset()
    return envs


def test_held_action_is_played_for_its_ticks_and_rewarded_their_discounted_sum():
    plain, twin = _twin_envs(match_ticks=100)
    held = HeldActionVecEnv(twin, ticks=3, gamma=0.9)
    actions = np.array([0, 1])  # walk in match 0, turn left in match 1
    obs, reward, dones, _ = held.step(actions)
    expected = np.zeros(2)
    for i in range(3):
        plain_obs, r, _, _ = plain.step(actions)
        expected += 0.9**i * r
    assert np.abs(expected).max() > 0  # walking toward the ball earns ball reach
    assert reward == pytest.approx(expected, abs=1e-6)
    assert np.array_equal(obs, plain_obs) and not dones.any()


def test_full_time_inside_a_hold_ends_the_transition_there():
    plain, twin = _twin_envs(match_ticks=5)
    held = HeldActionVecEnv(twin, ticks=3, gamma=0.9)
    actions = np.zeros(2, dtype=np.int64)
    held.step(actions)  # ticks 1-3
    obs, reward, dones, infos = held.step(actions)  # ticks 4, 5 (full time) and the next match's first
    for _ in range(3):
        plain.step(actions)
    _, r4, _, _ = plain.step(actions)
    _, r5, plain_dones, plain_infos = plain.step(actions)
    next_obs, _, _, _ = plain.step(actions)
    assert plain_dones.all() and dones.all()
    assert reward == pytest.approx(r4 + 0.9 * r5, abs=1e-6)  # nothing from the next match
    for info, plain_info in zip(infos, plain_infos, strict=True):
        assert np.array_equal(info["terminal_observation"], plain_info["terminal_observation"])
        assert info["statistics"] == plain_info["statistics"]
    assert np.array_equal(obs, next_obs)


def test_dqn_policy_holds_its_choice_for_the_ticks_it_was_trained_with():
    from tactics.policy import policy_from_checkpoint

    learner = build_learner("dqn", "static", seed=0, num_matches=2, team_size=1,
                            dqn=DQNSettings(decision_ticks=3, learning_starts=10))
    policy = policy_from_checkpoint(learner_state(learner), learner.policy_metadata())
    rng = np.random.default_rng(5)
    match = make_match("tactical", team_size=1, num_matches=1, seed=5)
    low, high = match.layout.bounds(match.field)
    # four sets of 64 states anywhere on the pitch, not busy, nobody on the ball: varied enough that an untrained
    # network's choices differ between them (states from a few ticks of play all get its favourite, KICK)
    observations = [rng.uniform(low, high, (64, low.size)).astype(np.float32) for _ in range(4)]
    for o in observations:
        o[:, match.layout.control] = 0.0
        o[:, match.layout.busy] = 0.0
    chosen = [policy.act(o) for o in observations]
    assert np.array_equal(chosen[0], chosen[1]) and np.array_equal(chosen[0], chosen[2])
    fresh = policy_from_checkpoint(learner_state(learner), {**learner.policy_metadata(), "decision_ticks": 1})
    assert np.array_equal(chosen[3], fresh.act(observations[3]))  # a new choice on the fourth tick
    assert any(not np.array_equal(fresh.act(o), chosen[0]) for o in observations[1:3])  # it was held


def test_dqn_steps_count_ticks_and_the_target_discounts_the_whole_hold():
    learner = build_learner("dqn", "static", seed=0, num_matches=2, team_size=1,
                            dqn=DQNSettings(decision_ticks=3, learning_starts=10))
    learner.model.learn(5)
    assert learner.steps == 3 * learner.model.num_timesteps
    assert learner.model.gamma == pytest.approx(0.99**3)


def test_mean_field_first_decision_after_an_automatic_restart_sees_the_uniform_mean():
    """As at reset and in play (`HierarchicalPolicy`): a new match has no earlier options, so the actor's mean
    input at its first decision is 1/8 each, not the mean the last match ended with."""
    match = TickRecorder(make_match("tactical", team_size=4, num_matches=2, seed=0, match_length_s=1.4))  # 7 ticks
    env = OptionVecEnv(SoccerVecEnv(match, scripted_team("static"), 0), MeanFieldActorCritic(HighLevelSettings()),
                       delta_ticks=5, seed=0)
    env.reset()
    np.testing.assert_array_equal(env._open["mean_before"], uniform_mean_option(env.num_envs))
    for tick in range(1, 8):
        env.step(np.zeros(env.num_envs, dtype=np.int64))
        if tick == 5:  # a decision inside the match takes the neighbours' options, thirds for 4v4
            assert not np.allclose(env._open["mean_before"], 1.0 / OPTION_COUNT)
    assert match.referee.ticks.tolist() == [0, 0]  # both matches just restarted from kick-off
    np.testing.assert_array_equal(env._open["mean_before"], uniform_mean_option(env.num_envs))
