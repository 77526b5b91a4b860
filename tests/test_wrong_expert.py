"""The wrong expert's choice: the declared rule on hand-built ER results whose answer is known."""

import json
from pathlib import Path

import pytest

from rtw.analysis.wrong_expert import STUDIES, WrongExpertStudy, choose_wrong_expert
from rtw.sweep.profiles import load_profile


def _er(root: Path, profile: str, scores: dict[int, float], metric: str = "success_rate") -> None:
    for seed, score in scores.items():
        folder = root / profile / "nav" / "er" / f"seed{seed}"
        folder.mkdir(parents=True)
        (folder / "eval.json").write_text(json.dumps({"summary": {metric: score}, "episodes": []}))


STUDY = WrongExpertStudy(
    "nav",
    "success_rate",
    "correct",
    (("mild", "x1"), ("half", "x2"), ("harsh", "x4"), ("dead", "x10"), ("alike", "x3"), ("unrun", "x5")),
)


def test_the_lowest_ratio_that_still_learns_is_chosen(tmp_path: Path) -> None:
    _er(tmp_path, "correct", {0: 0.80, 1: 0.80, 2: 0.10})  # seed 2 has no candidate run: not compared
    _er(tmp_path, "mild", {0: 0.70, 1: 0.70})  # ratio 0.875: does not hurt
    _er(tmp_path, "half", {0: 0.40, 1: 0.40})  # 0.5: hurts, learns
    _er(tmp_path, "harsh", {0: 0.30, 1: 0.30})  # 0.375: hurts, learns, the lowest such: chosen
    _er(tmp_path, "dead", {0: 0.10, 1: 0.10})  # 0.125: no longer learns
    _er(tmp_path, "alike", {0: 0.30, 1: 0.30})  # ties with harsh, listed later: not chosen
    table = choose_wrong_expert(tmp_path, STUDY).set_index("profile")
    assert table.loc["mild", "ratio"] == pytest.approx(0.875) and not table.loc["mild", "hurts"]
    assert table.loc["harsh", "correct_er"] == pytest.approx(0.80) and table.loc["harsh", "seeds"] == "0 1"
    assert bool(table.loc["dead", "hurts"]) and not table.loc["dead", "learns"]
    assert list(table.index[table["chosen"]]) == ["harsh"]
    assert table.loc["unrun", "seeds"] == "" and not table.loc["unrun", "hurts"]


def test_nothing_qualifying_chooses_nothing(tmp_path: Path) -> None:
    _er(tmp_path, "correct", {0: 0.8})
    _er(tmp_path, "mild", {0: 0.79})
    _er(tmp_path, "dead", {0: 0.0})
    assert not choose_wrong_expert(tmp_path, STUDY)["chosen"].any()


def test_every_declared_candidate_is_a_profile_that_changes_one_term() -> None:
    for study in STUDIES.values():
        base = load_profile(study.correct).run_config(study.task, "er", 0)
        for profile, _ in study.candidates:
            cfg = load_profile(profile).run_config(study.task, "er", 0)
            changed = {k for k in set(cfg.env) | set(base.env) if cfg.env.get(k) != base.env.get(k)}
            assert 1 <= len(changed) <= 2, (profile, changed)  # nav: mode and coefficient; walker: one coefficient
            assert cfg.total_timesteps == base.total_timesteps and cfg.student == base.student
