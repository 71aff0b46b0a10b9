"""Team size (`tactics.scaling`, `tactics.evaluate --team-size`): a 4 v 4 model plays other sizes zero-shot, the
table and plot are written, and team sizes the field cannot hold are refused before any work."""

from __future__ import annotations

import json

import pytest

from tactics.evaluate import EvaluateArgs
from tactics.evaluate import main as evaluate
from tactics.scaling import ScalingArgs, scaling_main
from tactics.scaling import main as scaling


def test_a_4v4_model_plays_other_sizes_and_the_table_and_plot_are_written(tmp_path):
    page = tmp_path / "RESULTS.md"
    page.write_text("<!-- scaling:begin -->\n<!-- scaling:end -->\n")
    stats = scaling_main(ScalingArgs(out=str(tmp_path), team_sizes="2,5", algo="mfac", matches=2, results=str(page)))
    for n in (2, 5):
        cell = stats["mfac"][n]
        assert cell["per_match"]["n"] == 2 and cell["per_robot"]["mean"] == pytest.approx(cell["per_match"]["mean"] / n)
    assert "| MF-AC |" in (tmp_path / "scaling.md").read_text() and "2 v 2" in (tmp_path / "scaling.md").read_text()
    assert set(json.loads((tmp_path / "scaling.json").read_text())["mfac"]) == {"2", "5"}
    assert (tmp_path / "scaling.png").stat().st_size > 10_000
    assert (tmp_path / "scaling.md").read_text() in page.read_text()


def test_team_sizes_the_field_cannot_hold_are_usage_errors(capsys, tmp_path):
    for sizes in ("0", "40", "5-2"):
        with pytest.raises(SystemExit) as exit_info:
            scaling(["--out", str(tmp_path), "--team-sizes", sizes])
        assert exit_info.value.code == 2 and "--team-sizes" in capsys.readouterr().err
    for size in ("0", "40"):
        with pytest.raises(SystemExit) as exit_info:
            evaluate(["--algo", "mfac", "--team-size", size])
        says = "--team-size must be a whole number from 1 to 11"
        assert exit_info.value.code == 2 and says in capsys.readouterr().err
    assert EvaluateArgs(team_size=11).team_size == 11
