"""The wrong expert's choice: the declared rule on hand-built ER results whose answer is known."""

import json
from pathlib import Path

import pytest

from rtw.analysis.wrong_expert import STUDIES, Candidate, WrongExpertStudy, choose_wrong_expert, chosen_candidate
from rtw.envs import reward_spec
from rtw.report.misspecified import parked_er_seeds
from rtw.sweep.profiles import PROFILE_DIR, Profile, load_profile
from rtw.sweep.wrong_expert import check_declared, check_study_profile


def _er(root: Path, profile: str, scores: dict[int, float], metric: str = "success_rate", task: str = "nav") -> None:
    for seed, score in scores.items():
        folder = root / profile / task / "er" / f"seed{seed}"
        folder.mkdir(parents=True)
        (folder / "eval.json").write_text(json.dumps({"summary": {metric: score}, "episodes": []}))


def _study(*names: str) -> WrongExpertStudy:
    return WrongExpertStudy(
        "nav", "success_rate", "correct", tuple(Candidate(n, f"change {n}", "safety") for n in names), seeds=(0, 1)
    )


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
    for profile in ("unrun", "partial"):  # a run parked by rtw park: its checkpoint in data/_inflight
        (tmp_path / "_inflight" / profile / "nav" / "er" / "seed1").mkdir(parents=True)
        (tmp_path / "_inflight" / profile / "nav" / "er" / "seed1" / "checkpoint.pt").write_bytes(b"")
    study = _study("partial", "unrun")
    table = choose_wrong_expert(tmp_path, study, parked_er_seeds(tmp_path, study)).set_index("profile")
    assert table.loc["unrun", "status"] == "parked in training: seeds 1"
    assert table.loc["partial", "status"] == "seeds missing: 1; parked in training: seeds 1"
    assert not table["chosen"].any()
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
    if task != "nav":
        from rtw.envs.gym_tasks import GYM_TASKS

        defaults = GYM_TASKS[task].defaults()
    for profile, change, term in study.candidates:
        prof = load_profile(profile)
        assert prof.methods == ["er"] and tuple(prof.seeds) == study.seeds and prof.tasks == [task]
        cfg = prof.run_config(task, "er", 0)
        changed = {k: v for k, v in cfg.env.items() if base.env.get(k) != v}
        multiple = float(change.rsplit("x", 1)[1])
        if task == "nav":
            assert changed == {"safety_mode": "time", "safety_coef": multiple}
        else:
            ((key, value),) = changed.items()
            weight = {"ctrl": "ctrl_cost_weight", "survive": "healthy_reward"}[term]
            assert key == weight and value == pytest.approx(multiple * defaults[weight])
        assert term in reward_spec(task).auxiliary
        assert cfg.total_timesteps == base.total_timesteps and cfg.student == base.student


def _walker_choice(root: Path, returns: tuple[float, ...]) -> None:
    """Hand-built ER results on which the declared rule picks the control cost at 100x (ratio 0.5)."""
    study = STUDIES["walker"]
    _er(root, study.correct, {0: 1000.0, 1: 1000.0}, "primary_return", "walker")
    for (profile, _, _), score in zip(study.candidates, returns, strict=True):
        _er(root, profile, {0: score, 1: score}, "primary_return", "walker")


def _study_profile(tmp_path: Path, candidate: str, methods: str, seeds: str) -> Path:
    path = tmp_path / "walker_wrong.toml"
    path.write_text(f'extends = "{PROFILE_DIR / candidate}.toml"\n[sweep]\nmethods = [{methods}]\nseeds = [{seeds}]\n')
    return path


def test_the_chosen_experts_study_is_held_to_the_declaration(
    tmp_path: Path, walker_candidate_returns: tuple[float, ...]
) -> None:
    """Its study runs the chosen candidate's terms, ER, RTW and w = 0.5, on seeds the candidates did not
    (those chose it); before the rule has chosen it cannot run at all."""
    study, data = STUDIES["walker"], tmp_path / "data"
    good = ('"er", "rtw", "half"', "5, 6, 7, 8, 9")
    with pytest.raises(ValueError, match="has chosen no wrong expert for walker"):
        check_study_profile(data, study, _study_profile(tmp_path, "calibration/walker_wrong_ctrl100", *good))
    _walker_choice(data, walker_candidate_returns)
    assert chosen_candidate(data, study) == study.candidates[1]
    prof = check_study_profile(data, study, _study_profile(tmp_path, "calibration/walker_wrong_ctrl100", *good))
    assert prof.run_config("walker", "rtw", 5).env["ctrl_cost_weight"] == pytest.approx(0.1)
    for candidate, methods, seeds, problem in (
        ("calibration/walker_wrong_ctrl30", *good, "not those of the chosen candidate"),
        ("calibration/walker_wrong_ctrl100", '"er", "rtw"', good[1], r"lack \['half'\]"),
        ("calibration/walker_wrong_ctrl100", good[0], "0, 1, 2, 3, 4", r"seeds \[0, 1\] are the candidates'"),
        ("calibration/walker_wrong_ctrl100", good[0], "5, 6, 7", "3 seeds, fewer than 5"),
    ):
        with pytest.raises(ValueError, match=problem):
            check_study_profile(data, study, _study_profile(tmp_path, candidate, methods, seeds))


def test_a_sweep_refuses_a_study_profile_that_breaks_the_declaration(
    tmp_path: Path, walker_candidate_returns: tuple[float, ...]
) -> None:
    study = STUDIES["walker"]
    base = load_profile("calibration/walker_wrong_ctrl100")
    data = {**base.data, "sweep": {**base.data["sweep"], "methods": ["er", "rtw", "half"], "seeds": [0, 1, 2, 3, 4]}}
    as_study = Profile(data, "walker_wrong", study.study)
    check_declared(tmp_path, Profile(data, "walker_wrong", "my_own"))  # not the study's result set: not held
    with pytest.raises(ValueError, match="has chosen no wrong expert"):
        check_declared(tmp_path, as_study)
    _walker_choice(tmp_path, walker_candidate_returns)
    with pytest.raises(ValueError, match="are the candidates'"):
        check_declared(tmp_path, as_study)


@pytest.mark.parametrize("task", sorted(STUDIES))
def test_a_committed_study_profile_keeps_the_declaration(task: str) -> None:
    """Once written (after the rule has chosen), the built-in study profile passes on the committed results."""
    study = STUDIES[task]
    if not (PROFILE_DIR / f"{study.study}.toml").exists():
        pytest.skip(f"{study.study} is not written yet: the rule has not chosen, or its runs wait for cores")
    check_study_profile(Path(__file__).resolve().parent.parent / "data", study)


def test_every_study_has_its_verdicts_in_the_report() -> None:
    """The result set a study's runs go to is the one the verdicts beyond the paper read (wrong-RTW vs
    wrong-ER and vs w = 0.5, and w = 0.5 vs wrong-ER: what the teacher's starting point alone gains)."""
    from rtw.report.beyond import COMPARISONS

    for study in STUDIES.values():
        pairs = {(c.a.method, c.b.method) for c in COMPARISONS if c.a.profile == study.study}
        assert pairs == {("rtw", "er"), ("rtw", "half"), ("half", "er")}, study.study
