"""The verdicts of the studies beyond the paper, from hand-built result sets whose answer is known."""

import json
from pathlib import Path

import pytest

from rtw.report.beyond import Comparison, Side, beyond_display, beyond_table, verdict


def _runs(root: Path, profile: str, task: str, method: str, successes: list[float]) -> None:
    for seed, s in enumerate(successes):
        folder = root / profile / task / method / f"seed{seed}"
        folder.mkdir(parents=True)
        (folder / "eval.json").write_text(json.dumps({"summary": {"success_rate": s}, "episodes": []}))


def _compare(method_a: str, method_b: str = "er", profile: str = "set") -> Comparison:
    return Comparison("study", "nav", Side(profile, method_a, method_a), Side("set", method_b, method_b))


@pytest.mark.parametrize(
    ("diff", "low", "high", "expected"),
    [(0.1, 0.02, 0.2, "better"), (-0.1, -0.2, -0.01, "worse"), (0.0, -0.1, 0.1, "no difference detected")],
)
def test_verdict_follows_the_sign_of_the_whole_interval(diff: float, low: float, high: float, expected: str) -> None:
    assert verdict(diff, low, high) == expected


def test_each_verdict_from_result_sets(tmp_path: Path) -> None:
    _runs(tmp_path, "set", "nav", "er", [0.50, 0.52, 0.48, 0.51, 0.49])
    _runs(tmp_path, "set", "nav", "up", [0.70, 0.72, 0.68, 0.71, 0.69])
    _runs(tmp_path, "set", "nav", "down", [0.30, 0.32, 0.28])
    _runs(tmp_path, "set", "nav", "same", [0.40, 0.60, 0.50, 0.55, 0.45])
    _runs(tmp_path, "set", "nav", "lone", [0.90, 0.95])
    _runs(tmp_path, "set", "offroad", "up", [0.9, 0.9, 0.9])  # another task: not counted
    comparisons = (
        _compare("up"),
        _compare("down"),
        _compare("same"),
        _compare("lone"),
        _compare("rtw", profile="missing_set"),
    )
    table = beyond_table(tmp_path, comparisons)
    assert list(table["verdict"]) == ["better", "worse", "no difference detected", "too few seeds", "not run yet"]
    assert table["diff"].iloc[0] == pytest.approx(0.20)
    assert list(table["a_seeds"]) == [5, 3, 5, 2, 0] and table["b_seeds"].eq(5).all()
    shown = beyond_display(table)
    assert shown["A − B, points [95 % CI]"].iloc[0].startswith("+20.0 [")
    assert shown["A − B, points [95 % CI]"].iloc[3] == "+42.5"  # no CI shown with too few seeds
    assert shown["A − B, points [95 % CI]"].iloc[4] == "–" and "no runs" in shown["A"].iloc[4]
