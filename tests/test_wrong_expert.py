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


def _study(*names: str) -> WrongExpertStudy:
    return WrongExpertStudy("nav", "success_rate", "correct", tuple((n, f"change {n}") for n in names), seeds=(0, 1))


def test_the_lowest_ratio_that_still_learns_is_chosen(tmp_path: Path) -> None:
    _er(tmp_path, "correct", {0: 0.80, 1: 0.80, 2: 0.10})  # seed 2 is not declared: not compared
    _er(tmp_path, "mild", {0: 0.70, 1: 0.70})  # ratio 0.875: does not hurt
    _er(tmp_path, "half", {0: 0.40, 1: 0.40})  # 0.5: hurts, learns
    _er(tmp_path, "harsh", {0: 0.30, 1: 0.30})  # 0.375: hurts, learns, the lowest such: chosen
    _er(tmp_path, "dead", {0: 0.10, 1: 0.10})  # 0.125: no longer learns
    _er(tmp_path, "alike", {0: 0.30, 1: 0.30})  # ties with harsh, listed later: not chosen
    table = choose_wrong_expert(tmp_path, _study("mild", "half", "harsh", "dead", "alike")).set_index("profile")
    assert table["status"].eq("ok").all()
    assert table.loc["mild", "ratio"] == pytest.approx(0.875) and not table.loc["mild", "hurts"]
    assert table.loc["harsh", "correct_er"] == pytest.approx(0.80) and table.loc["harsh", "seeds"] == "0 1"
    assert bool(table.loc["dead", "hurts"]) and not table.loc["dead", "learns"]
    assert list(table.index[table["chosen"]]) == ["harsh"]


def test_the_thresholds_hold_at_their_exact_values(tmp_path: Path) -> None:
    _er(tmp_path, "correct", {0: 0.80, 1: 0.80})
    _er(tmp_path, "edge_hurt", {0: 0.52, 1: 0.68})  # mean 0.60: ratio 0.75 (0.7500000000000001 in floats)
    _er(tmp_path, "edge_learn", {0: 0.19, 1: 0.21})  # mean 0.20: ratio 0.25
    table = choose_wrong_expert(tmp_path, _study("edge_hurt", "edge_learn")).set_index("profile")
    assert bool(table.loc["edge_hurt", "hurts"]) and bool(table.loc["edge_learn", "learns"])
    assert list(table.index[table["chosen"]]) == ["edge_learn"]


def test_nothing_is_chosen_from_a_partial_or_failed_probe(tmp_path: Path) -> None:
    _er(tmp_path, "correct", {0: 0.8, 1: 0.8})
    _er(tmp_path, "partial", {0: 0.5})  # one of its two seeds
    table = choose_wrong_expert(tmp_path, _study("partial", "unrun")).set_index("profile")
    assert table.loc["partial", "status"] == "seeds missing: 1" and table.loc["unrun", "status"] == "not run yet"
    assert not table["chosen"].any() and table["ratio"].isna().all()
    _er(tmp_path, "partial", {1: 0.5})
    _er(tmp_path, "unrun", {0: 0.79, 1: 0.79})  # now complete: partial (0.625) qualifies, unrun does not hurt
    assert list(choose_wrong_expert(tmp_path, _study("partial", "unrun")).query("chosen")["profile"]) == ["partial"]
    _er(tmp_path / "other", "correct", {0: 0.8})
    _er(tmp_path / "other", "mild", {0: 0.79, 1: 0.79})
    _er(tmp_path / "other", "dead", {0: 0.0, 1: 0.0})
    table = choose_wrong_expert(tmp_path / "other", _study("mild", "dead"))
    assert set(table["status"]) == {"correct expert's ER missing seeds: 1"} and not table["chosen"].any()


@pytest.mark.parametrize("task", sorted(STUDIES))
def test_every_declared_candidate_changes_its_one_term_by_its_multiple(task: str) -> None:
    """Each candidate profile is the correct expert's profile with one reward term changed, by the multiple
    its label states, ER only, on the study's seeds."""
    study = STUDIES[task]
    base = load_profile(study.correct).run_config(task, "er", 0)
    if task == "walker":
        from rtw.envs.gym_tasks import GYM_TASKS

        defaults = GYM_TASKS["walker"].defaults()
    for profile, change in study.candidates:
        prof = load_profile(profile)
        assert prof.methods == ["er"] and tuple(prof.seeds) == study.seeds and prof.tasks == [task]
        cfg = prof.run_config(task, "er", 0)
        changed = {k: v for k, v in cfg.env.items() if base.env.get(k) != v}
        multiple = float(change.rsplit("x", 1)[1])
        if task == "nav":
            assert changed == {"safety_mode": "time", "safety_coef": multiple}
        else:
            ((key, value),) = changed.items()
            term = "ctrl_cost_weight" if "control" in change else "healthy_reward"
            assert key == term and value == pytest.approx(multiple * defaults[term])
        assert cfg.total_timesteps == base.total_timesteps and cfg.student == base.student
