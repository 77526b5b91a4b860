"""The verdicts of the studies beyond the paper, from hand-built result sets whose answer is known."""

import json
from pathlib import Path

import pytest

from rtw.report.beyond import Comparison, Side, beyond_display, beyond_table, source_folders, verdict


def _runs(root: Path, profile: str, task: str, method: str, scores: list[float], metric: str = "success_rate") -> None:
    for seed, s in enumerate(scores):
        folder = root / profile / task / method / f"seed{seed}"
        folder.mkdir(parents=True)
        summary = {"success_rate": 1.0, metric: s}  # a walker's success (did not fall) is not its measure
        (folder / "eval.json").write_text(json.dumps({"summary": summary, "episodes": []}))


def _compare(method_a: str, method_b: str = "er", profile: str = "set", **kw: str) -> Comparison:
    return Comparison(
        "study", kw.pop("task", "nav"), Side(profile, method_a, method_a), Side("set", method_b, method_b), **kw
    )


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
    assert list(table["n_seeds"]) == [5, 3, 5, 2, 0]
    # the common seeds only: "down" has seeds 0-2, so ER's mean is over 0.50, 0.52, 0.48
    assert table["b_mean"].iloc[1] == pytest.approx(0.50) and table["seeds"].iloc[1] == "0 1 2"
    shown = beyond_display(table)
    assert shown["A − B [95 % CI]"].iloc[0].startswith("+20.0 [")
    assert shown["A − B [95 % CI]"].iloc[3] == "+41.5"  # no CI shown with too few seeds: 0.925 - 0.51
    assert shown["A − B [95 % CI]"].iloc[4] == "–" and shown["Verdict"].iloc[4] == "not run yet"
    assert len(source_folders(tmp_path, table)) == 2 * (5 + 3 + 5 + 2)


def test_a_walker_is_compared_by_its_forward_return_not_by_not_falling(tmp_path: Path) -> None:
    _runs(tmp_path, "set", "walker", "er", [3000.0, 3100.0, 2900.0], metric="primary_return")
    _runs(tmp_path, "set", "walker", "rtw", [2000.0, 2100.0, 1900.0], metric="primary_return")
    table = beyond_table(tmp_path, (_compare("rtw", task="walker", metric="primary_return"),))
    assert table["diff"].iloc[0] == pytest.approx(-1000.0) and table["verdict"].iloc[0] == "worse"
    shown = beyond_display(table)
    assert shown["Measure"].iloc[0] == "forward return per episode" and shown["A, B"].iloc[0] == "2000, 3000"


def test_both_sides_at_zero_say_there_is_nothing_to_compare(tmp_path: Path) -> None:
    _runs(tmp_path, "set", "nav", "er", [0.0, 0.0, 0.0])
    _runs(tmp_path, "set", "nav", "rtw", [0.0, 0.0, 0.0])
    table = beyond_table(tmp_path, (_compare("rtw", note="wrong expert"),))
    assert table["note"].iloc[0] == "wrong expert; both 0 on every seed: nothing to compare"


def test_a_side_without_common_seeds_is_not_called_unrun(tmp_path: Path) -> None:
    _runs(tmp_path, "set", "nav", "er", [0.5])
    (tmp_path / "set" / "nav" / "rtw" / "seed3").mkdir(parents=True)
    (tmp_path / "set" / "nav" / "rtw" / "seed3" / "eval.json").write_text(
        json.dumps({"summary": {"success_rate": 0.4}, "episodes": []})
    )
    assert beyond_table(tmp_path, (_compare("rtw"),))["verdict"].iloc[0] == "no common seeds yet"
