"""One result set of ``data/`` (a profile's committed runs) as tidy tables, and which one to show."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path

import pandas as pd

from rtw.analysis import results
from rtw.report.paper import METHOD_ORDER, PAPER_TASKS
from rtw.runs.files import read_json

PREFERRED_PROFILES = ("quick", "smoke")
"""Result sets in the order :func:`select_profile` prefers them (then any other profile, by name)."""


@dataclass
class ResultSet:
    """One profile's committed results: tidy tables and where they came from.

    :param root: the data folder (e.g. ``data``).
    :param profile: the profile folder shown (``quick``, ``smoke``, ...).
    :param final: one row per finished run (:func:`rtw.analysis.results.final_table`), proxy tasks excluded.
    :param progress: one row per run x iteration (:func:`rtw.analysis.results.progress_table`).
    :param proxy: the ``offroad_proxy`` runs (may be empty).
    :param provenance: one row per run with ``git_commit``, ``git_dirty`` and ``started``.
    """

    root: Path
    profile: str
    final: pd.DataFrame
    progress: pd.DataFrame
    proxy: pd.DataFrame
    provenance: pd.DataFrame
    notes: list[str] = field(default_factory=list)

    @property
    def is_smoke(self) -> bool:
        return self.profile == "smoke"

    @property
    def tasks(self) -> list[str]:
        """Tasks with any result, paper tasks first."""
        present = set(self.final.get("task", [])) | set(self.progress.get("task", []))
        return [t for t in (*PAPER_TASKS, *sorted(present - set(PAPER_TASKS))) if t in present]

    def methods(self, task: str) -> list[str]:
        present = set(self.final.loc[self.final["task"] == task, "method"]) if len(self.final) else set()
        if len(self.progress):
            present |= set(self.progress.loc[self.progress["task"] == task, "method"])
        return [m for m in (*METHOD_ORDER, *sorted(present - set(METHOD_ORDER))) if m in present]

    def seeds(self) -> list[int]:
        seeds = set(self.final.get("seed", [])) | set(self.progress.get("seed", []))
        return sorted(int(s) for s in seeds)

    def label(self) -> str:
        """One line naming the data shown: folder, profile, seeds, commit(s), dates."""
        kind = "SMOKE profile: seconds-long runs, numbers NOT meaningful" if self.is_smoke else "profile"
        kind = kind if self.is_smoke else f"profile {self.profile!r}"
        seeds = ", ".join(str(s) for s in self.seeds()) or "none"
        return f"data/{self.profile} ({kind}); seeds {seeds}; {provenance_text(self.provenance)}"


def provenance_text(prov: pd.DataFrame) -> str:
    """``commit abc1234 (uncommitted changes), 2026-12-13`` from a provenance table."""
    if prov.empty:
        return "no provenance.json"
    commits = sorted({str(c)[:7] for c in prov["git_commit"] if c})
    dirty = bool(prov["git_dirty"].fillna(False).astype(bool).any())
    days = sorted({str(s)[:10] for s in prov["started"] if s})
    day_txt = days[0] if len(days) == 1 else f"{days[0]} to {days[-1]}" if days else "date unknown"
    return f"commit {', '.join(commits) or 'unknown'}{' (+ uncommitted changes)' if dirty else ''}; {day_txt}"


def folders_label(root: str | Path, folders: list[Path]) -> str:
    """One line naming the run folders a table or figure was drawn from, as :meth:`ResultSet.label` does
    for a whole result set: each result set with the task and methods used, the seeds, commit(s), dates
    (from the folders' ``provenance.json``). ``folders`` are ``<root>/<result set>/<task>/<method>/seed<k>``, the
    result set a profile's folder, inside its group's for a grouped profile (``landscape/nav_landscape_c0_p0_s1``)."""
    root = Path(root)
    used: dict[str, dict[str, set[str]]] = {}
    seeds: set[int] = set()
    prov_rows = []
    for folder in folders:
        *where, task, method, seed = Path(folder).relative_to(root).parts
        profile = "/".join(where)
        used.setdefault(profile, {}).setdefault(task, set()).add(method)
        seeds.add(int(seed.removeprefix("seed")))
        path = Path(folder) / "provenance.json"
        if path.exists():
            p = read_json(path)
            prov_rows.append(
                {
                    "git_commit": p.get("git_commit", ""),
                    "git_dirty": p.get("git_dirty", False),
                    "started": p.get("started", ""),
                }
            )
    if not used:
        return "no runs"
    sets = ", ".join(
        f"data/{profile} (" + "; ".join(f"{task} {', '.join(sorted(m))}" for task, m in sorted(tasks.items())) + ")"
        for profile, tasks in sorted(used.items())
    )
    prov = pd.DataFrame(prov_rows, columns=["git_commit", "git_dirty", "started"])
    return f"{sets}; seeds {', '.join(map(str, sorted(seeds)))}; {provenance_text(prov)}"


BOOTSTRAP_FIX = "2026-12-18T12:42:46+0000"
"""When the teacher's bootstrap was fixed (commit 9aeb9a9, ``docs/decisions.md``, "Teacher"): an RTW run
that started before it used the old bootstrap of the last stored transition. Read from the run's start
time (``provenance.json`` holds no rtw version that would say): a run started later from an older
checkout would not be caught."""


def _started_before(started: str, when: str = BOOTSTRAP_FIX) -> bool:
    """Whether a ``provenance.json`` start time is before ``when`` (an unknown start counts as before)."""
    fmt = "%Y-%m-%dT%H:%M:%S%z"
    try:
        return datetime.strptime(started, fmt) < datetime.strptime(when, fmt)
    except (TypeError, ValueError):
        return True


def predates_fix(folder: str | Path) -> bool:
    """Whether the run in ``folder`` started before the teacher's bootstrap fix (its ``provenance.json``)."""
    path = Path(folder) / "provenance.json"
    return _started_before(read_json(path).get("started", "") if path.exists() else "")


def bootstrap_footer(root: str | Path, folders: Iterable[Path]) -> str:
    """The label of tables that show RTW runs trained before the teacher's bootstrap fix, or ``""``.

    ``folders``: the run folders a table draws from (``<root>/<result set>/<task>/<method>/seed<k>``); its
    RTW runs are those with method ``rtw`` (Table III's proxy rows are students of the off-road ones)."""
    root = Path(root)
    rtw_runs = sorted(
        {Path(f) for f in folders if Path(f).parent.name == "rtw" and not Path(f).parent.parent.name.endswith("_proxy")}
    )
    if not rtw_runs:
        return ""
    before = [predates_fix(f) for f in rtw_runs]
    n_before = sum(before)
    if n_before == 0:
        return ""
    sets = ", ".join(
        sorted({f"data/{'/'.join(f.relative_to(root).parts[:-3])}" for f, b in zip(rtw_runs, before, strict=True) if b})
    )
    count = f"all {len(rtw_runs)}" if n_before == len(rtw_runs) else f"{n_before} of {len(rtw_runs)}"
    return (
        f"RTW runs predate the teacher's bootstrap fix of 2026-12-18 ({count} RTW runs shown, {sets}; "
        '`docs/decisions.md`, "Teacher"); their verdicts stand as measured.'
    )


def proxy_friction_note(data_dir: str | Path, profile: str) -> str:
    """The label of Table III when some of its proxy runs predate the friction fix of 2026-12-22, or ``""``."""
    from rtw.evaluation.proxy import friction_fixed

    runs = [f for f in results.run_folders(data_dir, profile) if f.parts[-3] == "offroad_proxy"]
    old = [f for f in runs if (f / "eval.json").exists() and not friction_fixed(read_json(f / "eval.json"))]
    if not old:
        return ""
    count = f"all {len(runs)}" if len(old) == len(runs) else f"{len(old)} of {len(runs)}"
    return (
        f"Measured before the proxy's friction fix of 2026-12-22 ({count} proxy runs): the terrain kept the "
        "first trial's friction draw, so trials 2-5 met the tyre-terrain friction scaled by both draws "
        '(`docs/decisions.md`, "Table III proxy: the friction draw"). Kept as measured.\n\n'
    )


def profiles_in(data_dir: str | Path) -> list[str]:
    """Result sets under ``data_dir`` that hold at least one run, in :data:`PREFERRED_PROFILES` order, then by
    profile name: a profile's folder (``quick``), or one inside a group folder as ``rtw/profiles/`` groups
    them (``ablations/nav_rtw_lag0``)."""
    root = Path(data_dir)
    if not root.is_dir():
        return []

    def holds_runs(p: Path) -> bool:
        return any(p.glob("*/*/seed*/*.json"))

    found = []
    for p in sorted(root.iterdir()):
        if not p.is_dir() or p.name.startswith("_"):  # "_inflight": runs parked between machines, not results
            continue
        if holds_runs(p):
            found.append(p.name)
        else:
            found += [f"{p.name}/{q.name}" for q in sorted(p.iterdir()) if q.is_dir() and holds_runs(q)]
    rest = sorted(set(found) - set(PREFERRED_PROFILES), key=lambda n: (n.rsplit("/", 1)[-1], n))
    return [p for p in PREFERRED_PROFILES if p in found] + rest


def select_profile(data_dir: str | Path, profile: str | None = None) -> str:
    """The result set to show: ``profile`` if given, else ``quick`` if present, else ``smoke``, else any."""
    found = profiles_in(data_dir)
    if profile is not None:
        if profile not in found:
            raise FileNotFoundError(
                f"no results for profile {profile!r} in {data_dir}/ (found: {found or 'none'}); "
                f"refresh with `rtw collect --profile {profile} --out runs --data {data_dir}`"
            )
        return profile
    if not found:
        raise FileNotFoundError(
            f"no result sets in {data_dir}/; train with `rtw sweep` and copy them with `rtw collect`"
        )
    return found[0]


def load(data_dir: str | Path = "data", profile: str | None = None) -> ResultSet:
    """Read one result set of ``data_dir`` (see :func:`select_profile`)."""
    root = Path(data_dir)
    name = select_profile(root, profile)
    final = results.final_table(root, name)
    progress = results.progress_table(root, name)
    is_proxy = final["task"].astype(str).str.endswith("_proxy") if len(final) else pd.Series(dtype=bool)
    proxy = final[is_proxy].reset_index(drop=True) if len(final) else final
    final = final[~is_proxy].reset_index(drop=True) if len(final) else final
    if len(progress):
        progress = progress[~progress["task"].astype(str).str.endswith("_proxy")].reset_index(drop=True)
    prov_rows = []
    for folder in results.run_folders(root, name):
        path = folder / "provenance.json"
        if path.exists():
            p = read_json(path)
            prov_rows.append(
                {
                    "folder": str(folder.relative_to(root)),
                    "git_commit": p.get("git_commit", ""),
                    "git_dirty": bool(p.get("git_dirty", False)),
                    "started": p.get("started", ""),
                }
            )
    prov = pd.DataFrame(prov_rows, columns=["folder", "git_commit", "git_dirty", "started"])
    return ResultSet(root, name, final, progress, proxy, prov)
