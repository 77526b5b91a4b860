"""The chosen wrong expert's study profile held to the declaration made before any of its runs
(:mod:`rtw.analysis.wrong_expert`, docs/decisions.md, "A wrong expert that leaves the student something to
learn"): a sweep refuses a study profile that breaks it."""

from __future__ import annotations

from pathlib import Path

from rtw.analysis.wrong_expert import STUDIES, STUDY_METHODS, STUDY_SEEDS, WrongExpertStudy, chosen_candidate
from rtw.sweep.profiles import Profile, load_profile


def check_study_profile(
    data_dir: str | Path, study: WrongExpertStudy, profile: str | Path | Profile | None = None
) -> Profile:
    """The chosen expert's study profile (``profile``, default the built-in ``study.study``), checked against
    the declaration: the rule has chosen on the results in ``data_dir``, the profile's ``[<task>]`` tables
    are the chosen candidate's, it runs :data:`STUDY_METHODS`, on at least as many seeds as
    :data:`STUDY_SEEDS` and none the candidates ran. Each failure raises ``ValueError`` naming it."""
    given = study.study if profile is None else profile
    prof = given if isinstance(given, Profile) else load_profile(given)
    chosen = chosen_candidate(data_dir, study)
    if chosen is None:
        raise ValueError(
            f"profile {prof.name!r}: the rule has chosen no wrong expert for {study.task} yet "
            "(figures/wrong_expert_choice.md), so its study cannot run"
        )
    cand = load_profile(chosen.profile)
    problems = []
    if prof.tasks != [study.task]:
        problems.append(f"tasks {prof.tasks}, not [{study.task!r}]")
    if prof.data.get(study.task) != cand.data.get(study.task):
        problems.append(f"its [{study.task}] tables are not those of the chosen candidate {chosen.profile}")
    if missing := [m for m in STUDY_METHODS if m not in prof.methods]:
        problems.append(f"methods {prof.methods} lack {missing}")
    seeds = {*prof.seeds, *(k for ks in prof.extra_seeds.values() for k in ks)}
    if reused := sorted(seeds & set(study.seeds)):
        problems.append(f"seeds {reused} are the candidates' (they chose it): use fresh ones such as {STUDY_SEEDS}")
    if len(prof.seeds) < len(STUDY_SEEDS):
        problems.append(f"{len(prof.seeds)} seeds, fewer than {len(STUDY_SEEDS)}")
    if problems:
        raise ValueError(f"profile {prof.name!r} breaks the wrong-expert declaration: " + "; ".join(problems))
    return prof


def check_declared(data_dir: str | Path, profile: Profile) -> None:
    """Raise ``ValueError`` if ``profile`` is a wrong-expert study's (its result set is the study's) and
    breaks the declaration (:func:`check_study_profile`); other profiles pass."""
    for study in STUDIES.values():
        if study.study and profile.result_set == study.study:
            check_study_profile(data_dir, study, profile)
