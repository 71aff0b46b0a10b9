"""The tactics command lines: usage names the module, --help shows every default, bad budgets are usage errors."""

from __future__ import annotations

import pytest

from envs.scripted import SCRIPTED_TEAMS
from tactics import evaluate, plots, ship, train
from tactics.train import OPPONENTS


@pytest.mark.parametrize("module", [train, evaluate, ship, plots])
def test_help_names_the_module_and_shows_the_defaults(module, capsys):
    with pytest.raises(SystemExit) as stop:
        module.main(["--help"])
    assert stop.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith(f"usage: python -m {module.__name__} ")
    assert "(default: None)" not in out
    assert "(default: " in out


@pytest.mark.parametrize("module, opponents", [(evaluate, SCRIPTED_TEAMS), (train, OPPONENTS)])
def test_help_lists_the_opponents(module, opponents, capsys):
    with pytest.raises(SystemExit):
        module.main(["--help"])
    assert f"--opponent {{{','.join(opponents)}}}" in capsys.readouterr().out


@pytest.mark.parametrize("argv, message", [
    (["--algo", "ppo", "--steps", "-5"], "--steps must be a positive integer, got -5"),
    (["--algo", "ppo", "--steps", "0"], "--steps must be a positive integer, got 0"),
    (["--algo", "ppo", "--matches", "0"], "--matches must be a positive integer"),
    (["--algo", "ppo", "--eval-every", "-1"], "--eval-every must be >= 0"),
    (["--algo", "ppo", "--warmup-fraction", "1.5"], "--warmup-fraction must be in [0, 1)"),
])
def test_train_refuses_budgets_that_are_not_positive(argv, message, capsys, tmp_path):
    with pytest.raises(SystemExit) as stop:
        train.main([*argv, "--out", str(tmp_path / "run")])
    assert stop.value.code == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "run").exists()  # refused before anything was written


@pytest.mark.parametrize("argv, message", [
    (["--matches", "0"], "--matches must be a positive integer, got 0"),
    (["--match-length-s", "-60"], "--match-length-s must be a positive number of seconds"),
    (["--opponent", "nobody"], "invalid choice: 'nobody' (choose from 'static', 'chaser', 'formation')"),
    (["--world", "mars"], "invalid choice: 'mars'"),
])
def test_evaluate_refuses_bad_arguments(argv, message, capsys):
    with pytest.raises(SystemExit) as stop:
        evaluate.main(argv)
    assert stop.value.code == 2
    assert message in capsys.readouterr().err


def test_serve_help_shows_its_defaults_but_never_the_token(capsys, monkeypatch):
    from tactics import serve

    monkeypatch.setenv(serve.TOKEN_ENV, "s3cret-token")
    monkeypatch.setenv("COLUMNS", "200")  # one line per option
    with pytest.raises(SystemExit):
        serve.parse_args(["--help"])
    out = capsys.readouterr().out
    assert out.startswith("usage: python -m tactics.serve ")
    assert "(default: sync)" in out and "(default: 50.0)" in out and "(default: INFO)" in out
    assert "s3cret-token" not in out
    assert serve.parse_args(["--policy", "formation"]).token == "s3cret-token"  # the environment still counts
    assert serve.parse_args(["--policy", "formation", "--token", "given"]).token == "given"
