"""The runner (`tactics.runner`) on a local Ray of 2 CPUs: the same results as one worker, to the bit, however the
matches are split; a worker killed mid-job is replaced and its batch replayed with the same seed; bad input
is refused before any work."""

from __future__ import annotations

import os
import signal
import sys
from functools import partial

import pytest
import ray

from tactics.evaluate import EvaluateArgs, Evaluation, batches, evaluate_all, main, play_batch
from tactics.policy import load_policy
from tactics.runner import check_ray_address, check_workers, run_jobs


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the workers cannot import this module
    yield
    ray.shutdown()


def against_formation(algo: str, matches: int, seed: int, **kwargs) -> Evaluation:
    return Evaluation(partial(load_policy, algo), partial(load_policy, "formation"), matches, seed, **kwargs)


def test_batches_cover_every_match_once():
    assert batches(7, 3) == [(0, 2), (2, 3), (5, 2)]
    assert batches(2, 5) == [(0, 1), (1, 1)] and batches(0, 2) == [] and batches(5, 1) == [(0, 5)]


def test_tactical_evaluation_on_ray_equals_one_worker(local_ray):
    evaluations = {a: against_formation(a, 6, 3, match_length_s=60.0) for a in ("mfac", "dqn")}
    assert len(evaluations["mfac"].jobs(3)) == 6  # 8 workers cut each side into 3 batches, not 1 as here
    serial = evaluate_all(evaluations, workers=1)
    assert evaluate_all(evaluations, workers=8) == serial
    assert sum(r["goals_for"] + r["goals_against"] for r in serial["mfac"]) > 0  # matches that had goals


def test_physics_evaluation_on_ray_equals_one_worker(local_ray):
    evaluations = {"chaser": Evaluation(partial(load_policy, "chaser"), partial(load_policy, "static"), 2, 0,
                                        team_size=2, match_length_s=4.0, world="physics")}
    assert evaluate_all(evaluations, workers=2) == evaluate_all(evaluations, workers=1)


def die_once_then_play(marker: str, *args) -> list[dict]:
    """A job whose first try kills its own worker process (as the OOM killer or a lost node would)."""
    if not os.path.exists(marker):
        open(marker, "w").close()
        os.kill(os.getpid(), signal.SIGKILL)
    return play_batch(*args)


def test_a_killed_worker_is_replaced_and_its_batch_replayed(local_ray, tmp_path):
    jobs = [args for args, _ in against_formation("ppo", 4, 1, match_length_s=30.0).jobs(2)]
    marker = str(tmp_path / "died")
    replayed = run_jobs(die_once_then_play, [(marker, *args) for args in jobs], workers=2, progress=False)
    assert os.path.exists(marker)  # a worker did die
    assert replayed == [play_batch(*args) for args in jobs]


def refuse(_):
    raise ValueError("a bad job")


def test_a_job_that_raises_is_not_retried_and_raises_here(local_ray):
    with pytest.raises(ValueError, match="a bad job"):
        run_jobs(refuse, [(1,)], workers=2, progress=False)


def test_bad_runner_input_is_refused_before_any_work(capsys):
    with pytest.raises(ValueError, match="--workers must be a positive integer, got 0"):
        check_workers(0)
    with pytest.raises(ValueError, match="no Ray head answers there"):
        check_ray_address("127.0.0.1:9")  # the discard port: nothing listens
    with pytest.raises(ValueError, match="must be host:port"):
        check_ray_address("my-cluster")
    with pytest.raises(ValueError, match="--workers"):
        EvaluateArgs(workers=0)
    with pytest.raises(SystemExit) as exit_info:
        main(["--algo", "mfac", "--ray-address", "127.0.0.1:9"])
    assert exit_info.value.code == 2 and "--ray-address 127.0.0.1:9: no Ray head answers" in capsys.readouterr().err
