"""Checkpoints: save/load give identical actions; other methods' files, truncated files and bad names fail clearly."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
import torch as th

from envs import make_match
from envs.actions import ACTION_COUNT
from tactics.checkpoint import ALGOS, CheckpointError, load_checkpoint, save_checkpoint
from tactics.features import FEATURE_SIZE
from tactics.methods import build_learner, learner_state, restore_learner, save_learner
from tactics.policy import load_policy, policy_from_checkpoint


def _observations(seed: int = 0, ticks: int = 30, matches: int = 8) -> list[np.ndarray]:
    """Blue's (4 x matches, D) observations over some ticks of matches with random primitives (several matches:
    either team may kick off, so the states are not all alike)."""
    match = make_match("tactical", team_size=4, num_matches=matches, seed=seed)
    obs = match.reset()
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(ticks):
        out.append(obs[:, :4].reshape(4 * matches, -1).copy())
        obs = match.step(rng.integers(0, ACTION_COUNT, size=(matches, 8))).observation
    return out


@pytest.mark.parametrize("algo", ALGOS)
def test_save_then_load_gives_identical_actions(algo, tmp_path):
    learner = build_learner(algo, "static", seed=1, num_matches=1)
    # perturb the weights so the check is not about the initialisation
    with th.no_grad():
        for p in learner.model.policy.parameters():
            p.add_(0.1 * th.randn_like(p) * (10.0 if p.shape[0] == ACTION_COUNT else 1.0))
    live = policy_from_checkpoint(learner_state(learner), learner.policy_metadata())
    path = tmp_path / f"{algo}.pt"
    save_learner(path, learner, {})
    loaded = load_policy(path)
    actions_live = [live.act(o) for o in _observations()]
    actions_loaded = [loaded.act(o) for o in _observations()]
    assert np.array_equal(np.array(actions_live), np.array(actions_loaded))
    net = loaded.low if algo in ("hrl", "ac", "mfac") else loaded.network
    for key, value in net.state_dict().items():  # every weight came back exactly
        source = learner.model.policy.state_dict()
        assert th.equal(value, source[key] if key in source else source["q_net." + key])
    if algo != "dqn":  # a randomly perturbed Q-network's argmax is often one action everywhere
        assert len({int(a) for acts in actions_loaded for a in acts}) > 1


def test_checkpoint_of_another_method_lists_the_choices(tmp_path):
    path = save_checkpoint(tmp_path / "ppo.pt", "ppo", {"policy": {}}, {"algo": "ppo"})
    with pytest.raises(CheckpointError, match=r"'ppo' checkpoint, not 'mfac'.*'dqn', 'ppo', 'hrl', 'ac', 'mfac'"):
        load_checkpoint(path, "mfac")
    with pytest.raises(CheckpointError, match="'ppo' checkpoint, not 'hrl'"):
        load_policy(path, algo="hrl")


def test_truncated_file_is_refused(tmp_path):
    learner = build_learner("ppo", "static", seed=0, num_matches=1)
    path = tmp_path / "model.pt"
    save_learner(path, learner, {})
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(CheckpointError, match="truncated, corrupted"):
        load_checkpoint(path)


def test_pickled_objects_are_never_unpickled(tmp_path):
    class Payload:
        def __reduce__(self):
            return (print, ("unpickled!",))

    path = tmp_path / "evil.pt"
    path.write_bytes(pickle.dumps({"format": "nao-soccer-tactics", "payload": Payload()}))
    with pytest.raises(CheckpointError, match="weights_only"):
        load_checkpoint(path)
    th.save({"format": "something-else"}, tmp_path / "other.pt")
    with pytest.raises(CheckpointError, match="not a nao-soccer-tactics checkpoint"):
        load_checkpoint(tmp_path / "other.pt")


def test_unknown_names_list_the_choices(tmp_path):
    with pytest.raises(ValueError, match=r"scripted team \['static', 'chaser', 'formation'\].*method"):
        load_policy("tiki-taka")
    with pytest.raises(CheckpointError, match="no checkpoint file"):
        load_checkpoint(tmp_path / "missing.pt")
    with pytest.raises(ValueError, match=r"unknown algorithm 'sac'; choose one of \['dqn'"):
        save_checkpoint(tmp_path / "x.pt", "sac", {}, {})


@pytest.mark.parametrize("argv, message", [
    (["--algo", "sac"], "invalid choice: 'sac'"),
    (["--algo", "ppo", "--opponent", "barcelona"], "invalid choice: 'barcelona'"),
])
def test_train_cli_rejects_unknown_algo_and_opponent(argv, message, capsys):
    from tactics.train import main

    with pytest.raises(SystemExit):
        main(argv)
    err = capsys.readouterr().err
    assert message in err and "choose from" in err


@pytest.mark.parametrize("actions", [None, ["walk", "turn_left", "turn_right", "shoot", "stay"]])
def test_a_checkpoint_of_another_action_space_names_both(actions, tmp_path):
    """A model trained before PASS (no "actions" entry: the paper's five) or on any other action list is refused
    with both lists named, at loading and at resuming."""
    learner = build_learner("ppo", "static", seed=1, num_matches=1)
    path = tmp_path / "old.pt"
    save_learner(path, learner, {})
    state, meta = load_checkpoint(path)
    if actions is None:
        meta.pop("actions")
    else:
        meta["actions"] = actions
    save_checkpoint(path, "ppo", state, meta)
    old = "'kick'" if actions is None else "'shoot', 'stay']"
    with pytest.raises(CheckpointError, match=rf"action space \[.*{old}.*this code's is \[.*'pass'\] \(6\)"):
        load_policy(path)
    with pytest.raises(CheckpointError, match="action space"):
        restore_learner(build_learner("ppo", "static", seed=1, num_matches=1), path)


def test_a_checkpoint_from_before_the_odometry_names_both_feature_sizes(tmp_path):
    """A model that read the 40 features before the odometry (no "features" entry) is refused by name, not by a
    shape error from torch, at loading and at resuming."""
    learner = build_learner("mfac", "static", seed=1, num_matches=1)
    path = tmp_path / "old.pt"
    save_learner(path, learner, {})
    state, meta = load_checkpoint(path)
    assert meta["features"] == FEATURE_SIZE
    meta.pop("features")
    save_checkpoint(path, "mfac", state, meta)
    with pytest.raises(CheckpointError, match=rf"trained on 40 observation features; this code's policies read "
                                              rf"{FEATURE_SIZE}"):
        load_policy(path)
    with pytest.raises(CheckpointError, match="observation features"):
        restore_learner(build_learner("mfac", "static", seed=1, num_matches=1), path)
