"""Every table and figure of the paper, regenerated from the committed results in ``data/``.

``make_all(data_dir, figures_dir)`` (``make figures``, ``rtw figures``) reads one result set
``data/<profile>/`` (``quick`` if present, else ``smoke``, labelled as such) and writes, without any
training:

- Table I (``table1_hyperparameters``): the student/teacher settings of the ``paper`` profile next to
  the paper's Table I, plus the settings the shown data were produced with;
- Table II (``table2_results``): every method on every task, mean ± std over seeds, next to
  :data:`PAPER_TABLE2`;
- Table III proxy (``table3_proxy``): the simulated rock-garden proxy (``<profile>/offroad_proxy/``)
  next to :data:`PAPER_TABLE3`, the paper's physical results;
- ``steps_to_threshold``: the training steps each method needs to reach :data:`THRESHOLDS`;
- Fig. 3 (``fig3_learning_curves``): held-out success rate vs training steps, mean over seeds with a
  95 % bootstrap band, steps-to-threshold markers;
- Fig. 4 (``fig4_weight_evolution``): RTW's auxiliary weights vs training steps, mean ± std over seeds;
- ``claims.csv`` and ``README.md``: each claim of the paper, our number with its CI, and a verdict
  computed from the data.

Tables are written as Markdown, CSV and LaTeX; plots as PNG and PDF. Every artefact names the data it
shows (profile, seeds, commit, date). Missing tasks or methods are stated, never fatal.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure  # no pyplot: headless (Agg canvas), safe to import in notebooks

from rtw import results

PAPER = "Wang, Xu, Lu, Xiao: Reward Training Wheels: Adaptive Auxiliary Rewards for Robotics RL"

PAPER_TABLE1: dict[str, dict[str, Any]] = {
    # Table I of the paper ("Hyperparameters for RTW Implementation"): navigation, mobility (offroad).
    "nav": {
        "teacher.learning_rate": 3e-4,
        "teacher.n_epochs": 10,
        "teacher.state_size": 7,
        "teacher.action_size": 3,
        "teacher.n_steps": 10,
        "student.learning_rate": 3e-4,
        "student.n_epochs": 10,
        "student.batch_size": 64,
        "student.n_steps": 256,
        "student.net_arch (policy)": [512, 512],
        "student.net_arch (value)": [512, 512],
        "student.n_envs": 128,
    },
    "offroad": {
        "teacher.learning_rate": 3e-4,
        "teacher.n_epochs": 10,
        "teacher.state_size": 9,
        "teacher.action_size": 4,
        "teacher.n_steps": 2,
        "student.learning_rate": 5e-4,
        "student.n_epochs": 5,
        "student.batch_size": 1500,
        "student.n_steps": 3000,
        "student.net_arch (policy)": [64, 64],
        "student.net_arch (value)": [64, 64],
        "student.n_envs": 5,
    },
}
"""The paper's Table I. ``student.n_steps`` is Table I's "Timesteps/iter", read as SB3's rollout
length per env (see :class:`rtw.training.StudentConfig`)."""

TABLE1_LABELS = {
    "teacher.learning_rate": "Teacher learning rate",
    "teacher.n_epochs": "Teacher PPO epochs",
    "teacher.state_size": "Teacher state size (H(2K+1))",
    "teacher.action_size": "Teacher action size (K)",
    "teacher.n_steps": "Teacher episodes per update",
    "student.learning_rate": "Student learning rate",
    "student.n_epochs": "Student PPO epochs",
    "student.batch_size": "Student batch size",
    "student.n_steps": "Student timesteps/iter (per env)",
    "student.net_arch (policy)": "Policy network",
    "student.net_arch (value)": "Value network",
    "student.n_envs": "Number of environments",
}

PAPER_TABLE2: dict[tuple[str, str], dict[str, tuple[float, float]]] = {
    # Table II of the paper (mean ± std): success in %, times in s, distance in m, speed in m/s, angles in deg.
    ("nav", "er"): {
        "success_rate": (80.32, 1.98),
        "time_s": (6.23, 0.65),
        "dist_to_goal_m": (1.52, 0.19),
        "avg_speed_mps": (1.24, 0.43),
    },
    ("nav", "rr"): {
        "success_rate": (76.15, 2.74),
        "time_s": (6.89, 0.97),
        "dist_to_goal_m": (1.76, 0.37),
        "avg_speed_mps": (1.12, 0.31),
    },
    ("nav", "mppi"): {
        "success_rate": (71.01, 2.21),
        "time_s": (6.10, 1.02),
        "dist_to_goal_m": (1.89, 0.47),
        "avg_speed_mps": (0.91, 0.36),
    },
    ("nav", "rtw"): {
        "success_rate": (82.67, 1.95),
        "time_s": (6.02, 0.86),
        "dist_to_goal_m": (1.37, 0.17),
        "avg_speed_mps": (1.32, 0.28),
    },
    ("offroad", "er"): {
        "success_rate": (34.44, 9.56),
        "time_s": (31.68, 0.83),
        "abs_roll_deg": (5.47, 0.08),
        "abs_pitch_deg": (5.33, 0.06),
    },
    ("offroad", "rr"): {
        "success_rate": (12.22, 6.85),
        "time_s": (30.43, 1.25),
        "abs_roll_deg": (5.16, 0.35),
        "abs_pitch_deg": (5.12, 0.13),
    },
    ("offroad", "mppi"): {
        "success_rate": (53.33, 2.03),
        "time_s": (30.26, 1.54),
        "abs_roll_deg": (5.10, 16.00),
        "abs_pitch_deg": (6.51, 35.39),
    },
    ("offroad", "rtw"): {
        "success_rate": (76.67, 2.72),
        "time_s": (29.39, 0.56),
        "abs_roll_deg": (5.52, 0.17),
        "abs_pitch_deg": (6.06, 0.37),
    },
}
"""Table II of :data:`PAPER`, typed in once from the paper (mean ± std as printed)."""

PAPER_TABLE3: dict[str, dict[str, tuple[float, float]]] = {
    # Table III of the paper: 5 physical trials per policy on a rock testbed (Verti-4-Wheeler).
    "rtw": {"successes": (5, 5), "time_s": (6.05, 0.95), "abs_roll_deg": (4.8, 5.01), "abs_pitch_deg": (7.09, 3.71)},
    "er": {"successes": (2, 5), "time_s": (6.48, 0.58), "abs_roll_deg": (9.12, 7.35), "abs_pitch_deg": (7.33, 4.91)},
    "rr": {"successes": (1, 5), "time_s": (8.68, 2.88), "abs_roll_deg": (7.82, 9.61), "abs_pitch_deg": (8.99, 7.70)},
}
"""Table III of :data:`PAPER` (physical robot); ``successes`` is (successes, trials)."""

THRESHOLDS: dict[str, float] = {"nav": 0.8, "offroad": 0.2, "tiny": 0.5}
"""Success-rate thresholds of the steps-to-threshold claims (fraction of held-out instances).

nav: 80 %, the paper's. offroad: the paper says RTW reaches "the same performance threshold" ~3x
faster than ER but also that ER's success never exceeds ~20 % during training; 20 % is therefore the
highest threshold at which "faster than ER" is defined, and the one used here. tiny: 50 %, for the demo
task only (no paper claim)."""

PAPER_SPEEDUP = {"nav": ("fraction", 0.35), "offroad": ("ratio", 3.0)}
"""Fig. 3 claims: nav "35 % faster than ER" (1 - steps_RTW / steps_ER), offroad "3X faster" (steps_ER /
steps_RTW)."""

PAPER_FIG4 = {
    "progress": "stable (0.45) early, then decreases (to 0.32) in later stages",
    "tilt": "inverted U: increases (0.47 to 0.55), then decreases (to 0.42)",
    "speed": "increases (0.52 to 0.65) in the latter half of training",
    "stall": "increases (0.53 to 0.65) in the latter half of training",
}
"""The off-road weight pattern of the paper's Fig. 4 (section IV-A, "Auxiliary Weights Evolution")."""

METHOD_ORDER = ("er", "rr", "mppi", "rtw", "schedule", "half", "primary_only", "heuristic")
METHOD_LABELS = {
    "er": "ER",
    "rr": "RR",
    "mppi": "MPPI",
    "rtw": "RTW",
    "schedule": "Schedule",
    "half": "Half (w=0.5)",
    "primary_only": "Primary only (w=0)",
    "heuristic": "Straight at goal, 3 m/s (no learning)",
}
METHOD_COLORS = {
    "er": "tab:blue",
    "rr": "tab:orange",
    "mppi": "tab:gray",
    "rtw": "tab:red",
    "schedule": "tab:green",
    "half": "tab:purple",
    "primary_only": "tab:olive",
    "heuristic": "tab:brown",
}
PAPER_TASKS = ("nav", "offroad")
TASK_LABELS = {"nav": "Confined-space navigation", "offroad": "Off-road mobility", "tiny": "Tiny corridor (demo)"}
PREFERRED_PROFILES = ("quick", "smoke")
"""Result sets in the order :func:`select_profile` prefers them (then any other profile, by name)."""

# (metric, column header, factor applied for display, "up" if higher is better)
TABLE2_METRICS: dict[str, list[tuple[str, str, float, str]]] = {
    "nav": [
        ("success_rate", "Success (%)", 100.0, "up"),
        ("time_s", "Time (s)", 1.0, "down"),
        ("dist_to_goal_m", "Dist. to goal (m)", 1.0, "down"),
        ("avg_speed_mps", "Avg. speed (m/s)", 1.0, "up"),
    ],
    "offroad": [
        ("success_rate", "Success (%)", 100.0, "up"),
        ("time_s", "Time (s)", 1.0, "down"),
        ("abs_roll_deg", "Abs. roll (deg)", 1.0, "down"),
        ("abs_pitch_deg", "Abs. pitch (deg)", 1.0, "down"),
    ],
    "tiny": [
        ("success_rate", "Success (%)", 100.0, "up"),
        ("time_s", "Time (s)", 1.0, "down"),
        ("dist_to_goal_m", "Dist. to goal (m)", 1.0, "down"),
    ],
}
DEFAULT_METRICS = [("success_rate", "Success (%)", 100.0, "up"), ("time_s", "Time (s)", 1.0, "down")]

VERDICTS = ("confirmed", "not confirmed", "not testable with this data")
CI_RESAMPLES = 2000


# --- the result set ----------------------------------------------------------------------------
@dataclass
class ResultSet:
    """One profile's committed results: tidy tables and where they came from.

    :param root: the data folder (e.g. ``data``).
    :param profile: the profile folder shown (``quick``, ``smoke``, ...).
    :param final: one row per finished run (:func:`rtw.results.final_table`), proxy tasks excluded.
    :param progress: one row per run x iteration (:func:`rtw.results.progress_table`).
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


def profiles_in(data_dir: str | Path) -> list[str]:
    """Profile folders under ``data_dir`` that hold at least one run, in :data:`PREFERRED_PROFILES` order."""
    root = Path(data_dir)
    if not root.is_dir():
        return []
    found = [p.name for p in root.iterdir() if p.is_dir() and any(p.glob("*/*/seed*/*.json"))]
    return [p for p in PREFERRED_PROFILES if p in found] + sorted(set(found) - set(PREFERRED_PROFILES))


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
            p = json.loads(path.read_text())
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


# --- statistics helpers ----------------------------------------------------------------------
def mean_ci(x: Sequence[float]) -> tuple[float, float]:
    """95 % percentile-bootstrap CI of the mean of the finite values of ``x`` (NaN if < 2 values)."""
    return results.bootstrap_ci(x, np.mean, n_resamples=CI_RESAMPLES)


def wilson_ci(successes: float, n: float, z: float = 1.959964) -> tuple[float, float]:
    """95 % Wilson score interval of a success fraction (for single-seed runs: the episodes' spread)."""
    if n <= 0:
        return float("nan"), float("nan")
    p = successes / n
    d = 1 + z**2 / n
    c = (p + z**2 / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / d
    return max(0.0, c - h), min(1.0, c + h)


def ratio_ci(
    num: Sequence[float], den: Sequence[float], n_resamples: int = CI_RESAMPLES, seed: int = 0
) -> tuple[float, float, float]:
    """``mean(num) / mean(den)`` and its 95 % bootstrap CI, resampling both groups independently."""
    a, b = np.asarray(num, float), np.asarray(den, float)
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    if a.size == 0 or b.size == 0 or b.mean() == 0:
        return float("nan"), float("nan"), float("nan")
    point = float(a.mean() / b.mean())
    if a.size < 2 and b.size < 2:
        return point, float("nan"), float("nan")
    rng = np.random.default_rng(seed)
    ra = a[rng.integers(0, a.size, (n_resamples, a.size))].mean(axis=1)
    rb = b[rng.integers(0, b.size, (n_resamples, b.size))].mean(axis=1)
    r = ra / np.where(rb == 0, np.nan, rb)
    low, high = np.nanpercentile(r, [2.5, 97.5])
    return point, float(low), float(high)


def _fmt(x: float, digits: int = 2) -> str:
    return "–" if x is None or not np.isfinite(x) else f"{x:.{digits}f}"


def _pm(mean: float, std: float, n: int | None = None, digits: int = 2) -> str:
    if not np.isfinite(mean):
        return "–"
    txt = f"{mean:.{digits}f} ± {_fmt(std, digits)}"
    return f"{txt} (n={n})" if n is not None and n < 2 else txt


# --- writers ------------------------------------------------------------------------------------
def markdown_table(df: pd.DataFrame) -> str:
    """A GitHub-flavoured Markdown table of ``df`` (all cells as strings)."""
    cols = [str(c) for c in df.columns]
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    for row in df.itertuples(index=False):
        lines.append("| " + " | ".join(str(v).replace("|", "/") for v in row) + " |")
    return "\n".join(lines) + "\n"


def _tex_escape(s: Any) -> str:
    out = str(s)
    for a, b in (("\\", r"\textbackslash{}"), ("&", r"\&"), ("%", r"\%"), ("_", r"\_"), ("#", r"\#")):
        out = out.replace(a, b)
    return out.replace("±", r"$\pm$").replace("–", "--")


def latex_table(df: pd.DataFrame, caption: str) -> str:
    """A booktabs LaTeX ``table`` of ``df`` with ``caption``."""
    cols = "l" * len(df.columns)
    lines = [
        r"\begin{table}[tb]",
        r"\centering",
        rf"\caption{{{_tex_escape(caption)}}}",
        rf"\begin{{tabular}}{{{cols}}}",
        r"\toprule",
        " & ".join(_tex_escape(c) for c in df.columns) + r" \\",
        r"\midrule",
    ]
    lines += [" & ".join(_tex_escape(v) for v in row) + r" \\" for row in df.itertuples(index=False)]
    lines += [r"\bottomrule", r"\end{tabular}", r"\end{table}"]
    return "\n".join(lines) + "\n"


def _write_table(
    out: Path,
    stem: str,
    tidy: pd.DataFrame,
    display: pd.DataFrame | list[tuple[str, pd.DataFrame]],
    title: str,
    label: str,
    extra_md: str = "",
) -> list[Path]:
    """Write ``stem.csv`` (tidy numbers), ``stem.md`` and ``stem.tex`` (the display table(s), one per
    ``(subtitle, table)`` pair)."""
    parts = [("", display)] if isinstance(display, pd.DataFrame) else display
    paths = [out / f"{stem}.csv", out / f"{stem}.md", out / f"{stem}.tex"]
    tidy.to_csv(paths[0], index=False)
    md = "".join((f"## {sub}\n\n" if sub else "") + markdown_table(df) + "\n" for sub, df in parts)
    paths[1].write_text(f"# {title}\n\nData: {label}\n\n{extra_md}{md}")
    tex = "".join(latex_table(df, f"{title}{': ' + sub if sub else ''}. Data: {label}") for sub, df in parts)
    paths[2].write_text(tex)
    return paths


# --- Table I ------------------------------------------------------------------------------------
def _n_aux(task: str) -> int | None:
    try:
        from rtw import envs

        return envs.reward_spec(task).n_aux
    except Exception:  # an env module still being written must not break the tables
        return {"nav": 3, "offroad": 4}.get(task)


def config_values(cfg: Any) -> dict[str, Any]:
    """The Table I fields of a :class:`rtw.training.RunConfig`."""
    k = _n_aux(cfg.task)
    s, t = cfg.student, cfg.teacher
    return {
        "teacher.learning_rate": t.learning_rate,
        "teacher.n_epochs": t.n_epochs,
        "teacher.state_size": None if k is None else t.history * (2 * k + 1),
        "teacher.action_size": k,
        "teacher.n_steps": t.n_steps,
        "student.learning_rate": s.learning_rate,
        "student.n_epochs": s.n_epochs,
        "student.batch_size": s.batch_size,
        "student.n_steps": s.n_steps,
        "student.net_arch (policy)": list(s.net_arch),
        "student.net_arch (value)": list(s.net_arch),
        "student.n_envs": s.n_envs,
    }


def _profile_values(profile: str | Path, task: str) -> tuple[dict[str, Any] | None, str]:
    from rtw import experiments

    try:
        cfg = experiments.load_profile(profile).run_config(task, "rtw", 0)
    except ValueError as exc:
        return None, f"profile {profile!r}: {exc}"
    return config_values(cfg), ""


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, list) or isinstance(b, list):
        return list(a or []) == list(b or [])
    try:
        return bool(np.isclose(float(a), float(b), rtol=1e-9))
    except (TypeError, ValueError):
        return a == b


def table1(data_profile: str | None = None, paper_profile: str | Path = "paper") -> tuple[pd.DataFrame, list[str]]:
    """Table I: ``task, field, parameter, paper, paper_profile, matches`` (+ ``<data_profile>_profile``).

    :param data_profile: also list the settings of this profile (the one the shown data came from).
    :param paper_profile: the profile meant to hold Table I (name or ``.toml`` path).
    :return: the tidy table and notes on what could not be read.
    """
    rows, notes = [], []
    for task in PAPER_TASKS:
        ours, note = _profile_values(paper_profile, task)
        if note:
            notes.append(f"{task}: {note}")
        data_vals, data_note = _profile_values(data_profile, task) if data_profile else (None, "")
        for key, paper_value in PAPER_TABLE1[task].items():
            row = {
                "task": task,
                "field": key,
                "parameter": TABLE1_LABELS[key],
                "paper": paper_value,
                "paper_profile": None if ours is None else ours[key],
                "matches": None if ours is None else _same(ours[key], paper_value),
            }
            if data_profile:
                row[f"{data_profile}_profile"] = None if data_vals is None else data_vals[key]
            rows.append(row)
    return pd.DataFrame(rows), notes


def table1_display(t1: pd.DataFrame, data_profile: str | None) -> pd.DataFrame:
    def cell(v: Any) -> str:
        if v is None or (isinstance(v, float) and not np.isfinite(v)):
            return "n/a"
        return str(list(v)) if isinstance(v, (list, tuple)) else f"{v:g}" if isinstance(v, float) else str(v)

    out = []
    for key in PAPER_TABLE1["nav"]:
        row = {"Parameter": TABLE1_LABELS[key]}
        for task, name in (("nav", "Navigation"), ("offroad", "Mobility")):
            r = t1[(t1["task"] == task) & (t1["field"] == key)].iloc[0]
            mark = "" if r["matches"] is None else " ✓" if r["matches"] else " ✗"
            row[f"{name}: paper"] = cell(r["paper"])
            row[f"{name}: paper profile"] = cell(r["paper_profile"]) + mark
            if data_profile:
                row[f"{name}: {data_profile}"] = cell(r[f"{data_profile}_profile"])
        out.append(row)
    return pd.DataFrame(out)


# --- Table II -----------------------------------------------------------------------------------
def task_metrics(task: str) -> list[tuple[str, str, float, str]]:
    return TABLE2_METRICS.get(task, DEFAULT_METRICS)


def table2(rs: ResultSet) -> pd.DataFrame:
    """Table II, tidy: one row per task x method x metric with seed statistics in display units.

    Columns: ``profile, task, method, metric, scale, n_seeds, mean, std, iqm, ci_low, ci_high`` (the
    IQM's 95 % bootstrap CI, :func:`rtw.results.aggregate`), ``mean_ci_low, mean_ci_high`` (CI of the
    mean) and ``paper_mean, paper_std``. ``mean``/``std`` etc. are the raw statistic times ``scale``.
    """
    rows = []
    for task in rs.tasks:
        metrics = task_metrics(task)
        fin = rs.final[rs.final["task"] == task]
        if fin.empty:
            continue
        agg = results.aggregate(fin, [m for m, *_ in metrics])
        for _, a in agg.iterrows():
            g = fin[fin["method"] == a["method"]]
            for metric, _, scale, _ in metrics:
                if f"{metric}_mean" not in a:
                    continue
                lo, hi = mean_ci(g[metric].to_numpy(float))
                paper = PAPER_TABLE2.get((task, a["method"]), {}).get(metric, (np.nan, np.nan))
                rows.append(
                    {
                        "profile": rs.profile,
                        "task": task,
                        "method": a["method"],
                        "metric": metric,
                        "scale": scale,
                        "n_seeds": int(a["n_seeds"]),
                        "mean": a[f"{metric}_mean"] * scale,
                        "std": a[f"{metric}_std"] * scale,
                        "iqm": a[f"{metric}_iqm"] * scale,
                        "ci_low": a[f"{metric}_ci_low"] * scale,
                        "ci_high": a[f"{metric}_ci_high"] * scale,
                        "mean_ci_low": lo * scale,
                        "mean_ci_high": hi * scale,
                        "paper_mean": paper[0],
                        "paper_std": paper[1],
                    }
                )
    cols = ["profile", "task", "method", "metric", "scale", "n_seeds", "mean", "std", "iqm", "ci_low", "ci_high"]
    return pd.DataFrame(rows, columns=[*cols, "mean_ci_low", "mean_ci_high", "paper_mean", "paper_std"])


def table2_display(t2: pd.DataFrame, rs: ResultSet) -> tuple[list[tuple[str, pd.DataFrame]], str]:
    """One display table per task (paper tasks always, with "no data" rows) and a note on what is missing."""
    tables, missing = [], []
    for task in (*PAPER_TASKS, *[t for t in rs.tasks if t not in PAPER_TASKS]):
        sub = t2[t2["task"] == task]
        methods = [m for m in METHOD_ORDER if m in set(sub["method"])]
        if task in PAPER_TASKS:
            methods = [m for m in METHOD_ORDER if m in methods or m in ("er", "rr", "mppi", "rtw")]
        if sub.empty:
            missing.append(f"no {task} results yet")
        rows = []
        for method in methods:
            row = {"Method": METHOD_LABELS.get(method, method), "Seeds": 0}
            for metric, header, _, better in task_metrics(task):
                arrow = "↑" if better == "up" else "↓"
                r = sub[(sub["method"] == method) & (sub["metric"] == metric)]
                paper = PAPER_TABLE2.get((task, method), {}).get(metric)
                if len(r):
                    row["Seeds"] = int(r.iloc[0]["n_seeds"])
                    row[f"{header} {arrow} ours"] = _pm(r.iloc[0]["mean"], r.iloc[0]["std"])
                else:
                    row[f"{header} {arrow} ours"] = "no data"
                if task in PAPER_TASKS:
                    row[f"{header} {arrow} paper"] = "–" if paper is None else _pm(*paper)
            rows.append(row)
        tables.append((TASK_LABELS.get(task, task), pd.DataFrame(rows)))
    return tables, "".join(f"- **{m}**\n" for m in missing)


# --- Table III proxy ----------------------------------------------------------------------------
def table3(rs: ResultSet) -> pd.DataFrame:
    """Table III: the off-road proxy trials pooled over seeds per method, next to the paper's robot."""
    from rtw.episodes import summarize

    eps = results.episode_table(rs.root, rs.profile) if len(rs.proxy) else pd.DataFrame(columns=["task", "method"])
    eps = eps[eps["task"] == "offroad_proxy"]
    rows = []
    for method in ("rtw", "er", "rr", *sorted(set(eps["method"]) - {"rtw", "er", "rr"})):
        g = eps[eps["method"] == method]
        paper = PAPER_TABLE3.get(method, {})
        row: dict[str, Any] = {"profile": rs.profile, "method": method, "n_trials": len(g)}
        if len(g):
            s = summarize("offroad", g.to_dict("records"))
            ok = g["success"].to_numpy(float) > 0.5
            t_ok = g.loc[ok, "time_s"].to_numpy(float) if "time_s" in g else np.array([])
            row.update(
                successes=int(ok.sum()),
                time_s_mean=s["time_s"],
                time_s_std=float(np.std(t_ok, ddof=1)) if t_ok.size > 1 else float("nan"),
                abs_roll_deg_mean=s.get("abs_roll_deg", float("nan")),
                abs_roll_deg_std=math.sqrt(s["abs_roll_deg_var"])
                if np.isfinite(s.get("abs_roll_deg_var", np.nan))
                else float("nan"),
                abs_pitch_deg_mean=s.get("abs_pitch_deg", float("nan")),
                abs_pitch_deg_std=math.sqrt(s["abs_pitch_deg_var"])
                if np.isfinite(s.get("abs_pitch_deg_var", np.nan))
                else float("nan"),
            )
        for key in ("successes", "time_s", "abs_roll_deg", "abs_pitch_deg"):
            v = paper.get(key, (np.nan, np.nan))
            row[f"paper_{key}"] = f"{v[0]:g}/{v[1]:g}" if key == "successes" and paper else v[0]
            if key != "successes":
                row[f"paper_{key}_std"] = v[1]
        rows.append(row)
    return pd.DataFrame(rows)


def table3_display(t3: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for _, r in t3.iterrows():
        has = r["n_trials"] > 0
        rows.append(
            {
                "Method": METHOD_LABELS.get(r["method"], r["method"]),
                "Success proxy (sim)": f"{int(r['successes'])}/{int(r['n_trials'])}" if has else "no data",
                "Success paper (robot)": r["paper_successes"] if isinstance(r["paper_successes"], str) else "–",
                "Time proxy (s)": _pm(r.get("time_s_mean", np.nan), r.get("time_s_std", np.nan)) if has else "–",
                "Time paper (s)": _pm(r["paper_time_s"], r["paper_time_s_std"]),
                "Roll proxy (deg)": _pm(r.get("abs_roll_deg_mean", np.nan), r.get("abs_roll_deg_std", np.nan))
                if has
                else "–",
                "Roll paper (deg)": _pm(r["paper_abs_roll_deg"], r["paper_abs_roll_deg_std"]),
                "Pitch proxy (deg)": _pm(r.get("abs_pitch_deg_mean", np.nan), r.get("abs_pitch_deg_std", np.nan))
                if has
                else "–",
                "Pitch paper (deg)": _pm(r["paper_abs_pitch_deg"], r["paper_abs_pitch_deg_std"]),
            }
        )
    return pd.DataFrame(rows)


# --- steps to threshold ------------------------------------------------------------------------
ABLATION_DIR = Path(__file__).parent / "profiles" / "ablations"


def ablation_table(data_dir: str | Path, base: str) -> pd.DataFrame:
    """Final success of every teacher ablation in ``data_dir`` (profiles of ``rtw/profiles/ablations``),
    beside the base profile's RTW, ER and w = 0.5 on the same seeds: one row per ablation and reference.

    Columns: ``variant``, ``profile``, ``change`` (the setting it changes), ``task``, ``method``,
    ``n_seeds``, ``seeds``, ``success_mean``, ``ci_low``, ``ci_high`` (fractions) and
    ``diff_vs_rtw`` with its 95 % bootstrap CI (this variant minus the base RTW on the same seeds).
    """
    from rtw.experiments import PROFILES, load_profile

    root = Path(data_dir)
    base_final = results.final_table(root, base) if (root / base).exists() else pd.DataFrame()
    ref = load_profile(base) if base in PROFILES else None

    def base_runs(task: str, method: str, seeds: Sequence[int]) -> pd.DataFrame:
        if base_final.empty:
            return pd.DataFrame(columns=["seed", "success_rate"])
        g = base_final[(base_final["task"] == task) & (base_final["method"] == method)]
        return g[g["seed"].isin(seeds)].sort_values("seed")

    def row(variant: str, profile: str, change: str, task: str, method: str, g: pd.DataFrame, diff=None) -> dict:
        x = g["success_rate"].to_numpy(float)
        lo, hi = mean_ci(x)
        d = diff if diff is not None else (float("nan"),) * 3
        return {
            "variant": variant,
            "profile": profile,
            "change": change,
            "task": task,
            "method": method,
            "n_seeds": len(x),
            "seeds": " ".join(map(str, g["seed"])),
            "success_mean": float(x.mean()) if len(x) else float("nan"),
            "ci_low": lo,
            "ci_high": hi,
            "diff_vs_rtw": d[0],
            "diff_ci_low": d[1],
            "diff_ci_high": d[2],
        }

    rows, seeds_of_task = [], {}
    for path in sorted(ABLATION_DIR.glob("*.toml")):
        final = results.final_table(root, path.stem) if (root / path.stem).exists() else pd.DataFrame()
        if final.empty:
            continue
        prof = load_profile(path)
        for (task, method), g in final.groupby(["task", "method"]):
            g = g.sort_values("seed")
            seeds = g["seed"].tolist()
            seeds_of_task.setdefault(task, set()).update(seeds)
            mine = vars(prof.run_config(task, method, 0).teacher)
            theirs = vars(ref.run_config(task, method, 0).teacher) if ref is not None else mine
            change = ", ".join(f"{k} = {v}" for k, v in mine.items() if v != theirs[k])
            b = base_runs(task, method, seeds)["success_rate"].to_numpy(float)
            diff = _diff_ci(g["success_rate"].to_numpy(float), b) if len(b) else None
            rows.append(row(path.stem, path.stem, change, task, method, g, diff))
    if not rows:
        return pd.DataFrame()
    refs = [
        row(f"{base}: {method}", base, "(reference)", task, method, g)
        for task, seeds in seeds_of_task.items()
        for method in ("rtw", "er", "half")
        if len(g := base_runs(task, method, sorted(seeds)))
    ]
    return pd.DataFrame(refs + rows)


def ablation_display(ab: pd.DataFrame) -> pd.DataFrame:
    pct = lambda v: _fmt(100 * v, 1)  # noqa: E731
    return pd.DataFrame(
        {
            "Variant": ab["variant"],
            "Change from the base profile": ab["change"],
            "Task": ab["task"],
            "Seeds": ab["seeds"],
            "Success % (mean [95 % CI])": [
                f"{pct(m)} [{pct(lo)}, {pct(hi)}]"
                for m, lo, hi in zip(ab["success_mean"], ab["ci_low"], ab["ci_high"], strict=True)
            ],
            "Minus base RTW, points [95 % CI]": [
                "" if not np.isfinite(d) else f"{pct(d)} [{pct(lo)}, {pct(hi)}]"
                for d, lo, hi in zip(ab["diff_vs_rtw"], ab["diff_ci_low"], ab["diff_ci_high"], strict=True)
            ],
        }
    )


def threshold_hits(rs: ResultSet) -> pd.DataFrame:
    """Per run: first training step at which held-out success reaches :data:`THRESHOLDS` of its task,
    and the run's last step (``max_steps``, the censoring point when it never does)."""
    frames = []
    prog = rs.progress
    if prog.empty or "eval_success_rate" not in prog:
        return pd.DataFrame(columns=["task", "method", "seed", "threshold", "steps", "max_steps"])
    for task in rs.tasks:
        p = prog[prog["task"] == task]
        if p.empty or p["eval_success_rate"].notna().sum() == 0:
            continue
        hits = results.steps_to_threshold(p, THRESHOLDS.get(task, 0.5))
        last = p.groupby(["task", "method", "seed"])["timesteps"].max().rename("max_steps").reset_index()
        frames.append(hits.merge(last, on=["task", "method", "seed"]))
    if not frames:
        return pd.DataFrame(columns=["task", "method", "seed", "threshold", "steps", "max_steps"])
    return pd.concat(frames, ignore_index=True)


def threshold_table(rs: ResultSet, hits: pd.DataFrame) -> pd.DataFrame:
    """:func:`rtw.results.threshold_summary` of ``hits`` with the profile."""
    if hits.empty:
        cols = ["task", "method", "threshold", "n_reached", "n_seeds", "steps_mean", "steps_ci_low", "steps_ci_high"]
        return pd.DataFrame(columns=["profile", *cols])
    t = results.threshold_summary(hits)
    t.insert(0, "profile", rs.profile)
    return t


# --- curves -------------------------------------------------------------------------------------
def seed_curves(prog: pd.DataFrame, column: str) -> tuple[np.ndarray, np.ndarray]:
    """``(grid, values)``: each seed's ``column`` vs timesteps, linearly interpolated onto the union of
    their timesteps (NaN outside a seed's range); ``values`` has shape (n_seeds, len(grid))."""
    p = prog.dropna(subset=[column])
    if p.empty:
        return np.array([]), np.zeros((0, 0))
    grid = np.unique(p["timesteps"].to_numpy(float))
    rows = []
    for _, run in p.groupby("seed", sort=True):
        run = run.sort_values("timesteps")
        x, y = run["timesteps"].to_numpy(float), run[column].to_numpy(float)
        v = np.interp(grid, x, y)
        v[(grid < x[0]) | (grid > x[-1])] = np.nan
        rows.append(v)
    return grid, np.vstack(rows)


def bootstrap_band(values: np.ndarray, n_resamples: int = 1000, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Pointwise 95 % percentile-bootstrap band of the mean over seeds (rows); NaN with < 2 seeds."""
    n = values.shape[0]
    if n < 2:
        nan = np.full(values.shape[1], np.nan)
        return nan, nan
    idx = np.random.default_rng(seed).integers(0, n, (n_resamples, n))
    with np.errstate(all="ignore"), _quiet():
        means = np.nanmean(values[idx], axis=1)  # (n_resamples, n_points)
        lo, hi = np.nanpercentile(means, [2.5, 97.5], axis=0)
    return lo, hi


class _quiet:
    def __enter__(self) -> None:
        import warnings

        self._w = warnings.catch_warnings()
        self._w.__enter__()
        warnings.simplefilter("ignore", RuntimeWarning)

    def __exit__(self, *exc: object) -> None:
        self._w.__exit__(*exc)


def to_png(fig: Figure, dpi: int = 110) -> bytes:
    """The PNG bytes of ``fig`` (notebooks show them with ``IPython.display.Image``)."""
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def _panel_note(ax: Axes, text: str) -> None:
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, fontsize=10, color="0.35", wrap=True)
    ax.set_xticks([])
    ax.set_yticks([])


def _plot_tasks(rs: ResultSet) -> list[str]:
    return list(PAPER_TASKS) + [t for t in rs.tasks if t not in PAPER_TASKS]


def _save(fig: Figure, out: Path, stem: str, label: str) -> list[Path]:
    fig.text(0.005, 0.005, f"Data: {label}", fontsize=6.5, color="0.3", ha="left", va="bottom", wrap=True)
    paths = [out / f"{stem}.png", out / f"{stem}.pdf"]
    fig.savefig(paths[0], dpi=130)
    fig.savefig(paths[1], metadata={"CreationDate": None})
    return paths


def plot_learning_curves(rs: ResultSet, hits: pd.DataFrame) -> Figure:
    """Fig. 3: held-out success rate vs training steps per task; mean over seeds, bootstrap band,
    MPPI as a horizontal line, steps-to-threshold markers (mean and CI over the seeds that reached it)."""
    tasks = _plot_tasks(rs)
    fig = Figure(figsize=(4.6 * len(tasks), 3.8))
    axes = fig.subplots(1, len(tasks), squeeze=False)
    for ax, task in zip(axes[0], tasks, strict=True):
        ax.set_title(TASK_LABELS.get(task, task), fontsize=10)
        prog = rs.progress[rs.progress["task"] == task] if len(rs.progress) else rs.progress
        has_curve = len(prog) and "eval_success_rate" in prog and prog["eval_success_rate"].notna().any()
        fin = rs.final[rs.final["task"] == task] if len(rs.final) else rs.final
        if not has_curve and fin.empty:
            _panel_note(ax, f"no {task} results yet")
            continue
        thr = THRESHOLDS.get(task, 0.5)
        for method in rs.methods(task):
            color = METHOD_COLORS.get(method, None)
            name = METHOD_LABELS.get(method, method)
            if method in ("mppi", "heuristic"):  # no training: a level, not a curve
                s = fin.loc[fin["method"] == method, "success_rate"].to_numpy(float)
                if s.size:
                    label = f"{name} (planner)" if method == "mppi" else name
                    ax.axhline(100 * s.mean(), color=color, ls="--" if method == "mppi" else ":", lw=1.2, label=label)
                continue
            if not has_curve:
                continue
            grid, vals = seed_curves(prog[prog["method"] == method], "eval_success_rate")
            if grid.size == 0:
                continue
            with _quiet():
                mean = np.nanmean(vals, axis=0)
            lo, hi = bootstrap_band(vals)
            ax.plot(grid, 100 * mean, color=color, lw=1.6, label=f"{name} ({vals.shape[0]} seeds)")
            if np.isfinite(lo).any():
                ax.fill_between(grid, 100 * lo, 100 * hi, color=color, alpha=0.18, lw=0)
            h = hits[(hits["task"] == task) & (hits["method"] == method)] if len(hits) else hits
            s = h["steps"].to_numpy(float) if len(h) else np.array([])
            ok = s[np.isfinite(s)]
            if ok.size:
                lo_s, hi_s = mean_ci(ok)
                err = None if not np.isfinite(lo_s) else [[ok.mean() - lo_s], [hi_s - ok.mean()]]
                ax.errorbar([ok.mean()], [100 * thr], xerr=err, fmt="v", color=color, ms=7, capsize=3, zorder=5)
        ax.axhline(100 * thr, color="0.5", lw=0.8, ls=":", label=f"threshold {100 * thr:.0f} %")
        ax.set_xlabel("training steps")
        ax.set_ylabel("held-out success rate (%)")
        ax.set_ylim(-3, 103)
        ax.legend(fontsize=7, loc="best")
    fig.suptitle("Fig. 3: learning curves (mean over seeds, 95 % bootstrap band; ▼ steps to threshold)", fontsize=10)
    fig.tight_layout(rect=(0, 0.05, 1, 0.95))
    return fig


def weight_columns(prog: pd.DataFrame) -> list[str]:
    return [c for c in prog.columns if c.startswith("w_") and prog[c].notna().any()]


WEIGHT_SMOOTHING = 30
"""Fig. 4 smooths the weights with a centred running mean over 1/30 of the iterations."""


def plot_weight_evolution(rs: ResultSet) -> Figure:
    """Fig. 4: RTW's auxiliary weights vs training steps per task, mean ± std over seeds."""
    tasks = ["offroad", "nav"] + [t for t in rs.tasks if t not in PAPER_TASKS]
    fig = Figure(figsize=(4.6 * len(tasks), 3.8))
    axes = fig.subplots(1, len(tasks), squeeze=False)
    for ax, task in zip(axes[0], tasks, strict=True):
        ax.set_title(f"{TASK_LABELS.get(task, task)}: RTW weights", fontsize=10)
        prog = rs.progress
        prog = prog[(prog["task"] == task) & (prog["method"] == "rtw")] if len(prog) else prog
        if prog.empty:
            _panel_note(ax, f"no {task} RTW results yet")
            continue
        cols = [c for c in weight_columns(prog)]
        n_seeds = prog["seed"].nunique()
        for i, col in enumerate(cols):
            grid, vals = seed_curves(prog, col)
            with _quiet():
                mean, std = np.nanmean(vals, axis=0), np.nanstd(vals, axis=0, ddof=1 if n_seeds > 1 else 0)
            # the sampled weights jitter with the teacher's exploration: show a centred running mean
            window = max(1, len(grid) // WEIGHT_SMOOTHING)
            mean = pd.Series(mean).rolling(window, center=True, min_periods=1).mean().to_numpy()
            std = pd.Series(std).rolling(window, center=True, min_periods=1).mean().to_numpy()
            color = f"C{i}"
            ax.plot(grid, mean, color=color, lw=1.6, label=col.removeprefix("w_"))
            if n_seeds > 1:
                ax.fill_between(grid, mean - std, mean + std, color=color, alpha=0.18, lw=0)
        ax.set_xlabel("training steps")
        ax.set_ylabel("weight w")
        ax.set_ylim(-0.02, 1.02)
        ax.legend(fontsize=7, title=f"{n_seeds} seeds, ± std", title_fontsize=7)
    fig.suptitle(
        "Fig. 4: auxiliary reward weights chosen by the RTW teacher "
        f"(running mean over 1/{WEIGHT_SMOOTHING} of training)",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0.05, 1, 0.95))
    return fig


# --- claims -------------------------------------------------------------------------------------
def _claim(claim: str, paper: str, ours: str, verdict: str, rule: str) -> dict[str, str]:
    assert verdict in VERDICTS, verdict
    return {"claim": claim, "paper": paper, "ours": ours, "verdict": verdict, "rule": rule}


def _group(t2: pd.DataFrame, task: str, method: str, metric: str) -> pd.Series | None:
    r = t2[(t2["task"] == task) & (t2["method"] == method) & (t2["metric"] == metric)]
    return None if r.empty else r.iloc[0]


def _success_ci(rs: ResultSet, task: str, method: str) -> tuple[float, float, float, int]:
    """Mean success (%) over seeds and its 95 % CI (Wilson over episodes when there is one seed)."""
    g = rs.final[(rs.final["task"] == task) & (rs.final["method"] == method)]
    if g.empty:
        return float("nan"), float("nan"), float("nan"), 0
    v = g["success_rate"].to_numpy(float)
    if len(g) == 1:
        lo, hi = wilson_ci(v[0] * g["n_episodes"].iloc[0], g["n_episodes"].iloc[0])
    else:
        lo, hi = mean_ci(v)
    return 100 * v.mean(), 100 * lo, 100 * hi, len(g)


def _table2_claims(rs: ResultSet, t2: pd.DataFrame) -> list[dict[str, str]]:
    out = []
    ci_rule = "paper's mean lies inside our 95 % CI of the mean over seeds (Wilson interval over episodes for 1 seed)"
    for task in PAPER_TASKS:
        for method in ("er", "rr", "mppi", "rtw"):
            pm, ps = PAPER_TABLE2[(task, method)]["success_rate"]
            claim = f"Table II {task}: {METHOD_LABELS[method]} success rate"
            m, lo, hi, n = _success_ci(rs, task, method)
            if n == 0:
                out.append(
                    _claim(claim, f"{pm:.2f} ± {ps:.2f} %", f"no {task}/{method} results yet", VERDICTS[2], ci_rule)
                )
                continue
            ours = f"{m:.2f} % [{_fmt(lo)}, {_fmt(hi)}] ({n} seed{'s' if n > 1 else ''})"
            v = VERDICTS[2] if not np.isfinite(lo) else VERDICTS[0] if lo <= pm <= hi else VERDICTS[1]
            out.append(_claim(claim, f"{pm:.2f} ± {ps:.2f} %", ours, v, ci_rule))
        # ranking: RTW best on every metric
        rule = "RTW's mean is the best of ER/RR/MPPI/RTW and its 95 % CI of the mean does not overlap the runner-up's"
        for metric, header, _, better in task_metrics(task):
            claim = f"Table II {task}: RTW best in {header}"
            paper_best = max if better == "up" else min
            pvals = {m: PAPER_TABLE2[(task, m)][metric][0] for m in ("er", "rr", "mppi", "rtw")}
            pb = paper_best(pvals, key=pvals.get)
            paper_txt = f"RTW {pvals['rtw']:g}; paper's best: {METHOD_LABELS[pb]} {pvals[pb]:g}"
            rows = {m: _group(t2, task, m, metric) for m in ("er", "rr", "mppi", "rtw")}
            rows = {m: r for m, r in rows.items() if r is not None and np.isfinite(r["mean"])}
            if "rtw" not in rows or len(rows) < 2:
                out.append(_claim(claim, paper_txt, f"no {task} results for RTW and a baseline yet", VERDICTS[2], rule))
                continue
            sign = 1 if better == "up" else -1
            ranked = sorted(rows, key=lambda m: -sign * rows[m]["mean"])
            best, runner = ranked[0], ranked[1] if ranked[0] == "rtw" else ranked[0]
            r, o = rows["rtw"], rows[runner]
            ours = (
                f"RTW {r['mean']:.2f} [{_fmt(r['mean_ci_low'])}, {_fmt(r['mean_ci_high'])}] vs "
                f"{METHOD_LABELS[runner]} {o['mean']:.2f} [{_fmt(o['mean_ci_low'])}, {_fmt(o['mean_ci_high'])}]"
            )
            if best != "rtw":
                v = VERDICTS[1]
            elif not (np.isfinite(r["mean_ci_low"]) and np.isfinite(o["mean_ci_low"])):
                # a single-seed runner-up (MPPI): compare with RTW's CI only
                lim = r["mean_ci_low"] if sign > 0 else r["mean_ci_high"]
                sep = np.isfinite(lim) and (lim > o["mean"] if sign > 0 else lim < o["mean"])
                v = VERDICTS[0] if sep else VERDICTS[1]
            else:
                sep = r["mean_ci_low"] > o["mean_ci_high"] if sign > 0 else r["mean_ci_high"] < o["mean_ci_low"]
                v = VERDICTS[0] if sep else VERDICTS[1]
            out.append(_claim(claim, paper_txt, ours, v, rule))
    # headline numbers of the abstract: +2.35 points nav, +122.62 % off-road, RTW vs ER
    for task, paper_txt, relative in (
        ("nav", "RTW +2.35 points of success over ER", False),
        ("offroad", "RTW +122.62 % success over ER (relative)", True),
    ):
        claim = f"Abstract: RTW improves {task} success over ER"
        rule = "RTW - ER success (or RTW/ER - 1) with a 95 % bootstrap CI over seeds; confirmed if the CI is > 0"
        a = rs.final[(rs.final["task"] == task) & (rs.final["method"] == "rtw")]["success_rate"].to_numpy(float)
        b = rs.final[(rs.final["task"] == task) & (rs.final["method"] == "er")]["success_rate"].to_numpy(float)
        if a.size == 0 or b.size == 0:
            out.append(_claim(claim, paper_txt, f"no {task} RTW and ER results yet", VERDICTS[2], rule))
            continue
        if relative:
            point, lo, hi = ratio_ci(a, b)
            point, lo, hi = point - 1, lo - 1, hi - 1
            ours = f"{100 * point:+.1f} % [{100 * lo:+.1f}, {100 * hi:+.1f}]"
        else:
            point, lo, hi = _diff_ci(a, b)
            ours = f"{100 * point:+.2f} points [{100 * lo:+.2f}, {100 * hi:+.2f}]"
        v = VERDICTS[2] if not np.isfinite(lo) else VERDICTS[0] if lo > 0 else VERDICTS[1]
        out.append(_claim(claim, paper_txt, ours, v, rule))
    return out


def _diff_ci(a: np.ndarray, b: np.ndarray, n_resamples: int = CI_RESAMPLES) -> tuple[float, float, float]:
    """``mean(a) - mean(b)`` and its 95 % bootstrap CI (independent resampling)."""
    point = float(a.mean() - b.mean())
    if a.size < 2 and b.size < 2:
        return point, float("nan"), float("nan")
    rng = np.random.default_rng(0)
    d = a[rng.integers(0, a.size, (n_resamples, a.size))].mean(1) - b[
        rng.integers(0, b.size, (n_resamples, b.size))
    ].mean(1)
    lo, hi = np.percentile(d, [2.5, 97.5])
    return point, float(lo), float(hi)


def _speed_claims(hits: pd.DataFrame) -> list[dict[str, str]]:
    out = []
    for task, (kind, paper_value) in PAPER_SPEEDUP.items():
        thr = THRESHOLDS[task]
        if kind == "fraction":
            claim = f"Fig. 3 {task}: RTW reaches {100 * thr:.0f} % success {100 * paper_value:.0f} % faster than ER"
            paper_txt = f"{100 * paper_value:.0f} % fewer steps than ER"
        else:
            claim = f"Fig. 3 {task}: RTW reaches the threshold ({100 * thr:.0f} %) {paper_value:g}x faster than ER"
            paper_txt = f"{paper_value:g}x fewer steps than ER"
        rule = (
            "steps to threshold over the seeds that reached it, ER/RTW ratio with a 95 % bootstrap CI; confirmed if "
            "RTW is faster with the CI excluding 'no difference' (the paper's magnitude is shown beside, not tested)"
        )
        h = hits[hits["task"] == task] if len(hits) else hits
        r = h[h["method"] == "rtw"] if len(h) else h
        e = h[h["method"] == "er"] if len(h) else h
        if r.empty or e.empty:
            out.append(_claim(claim, paper_txt, f"no {task} learning curves for RTW and ER yet", VERDICTS[2], rule))
            continue
        rs_, es_ = r["steps"].to_numpy(float), e["steps"].to_numpy(float)
        rok, eok = rs_[np.isfinite(rs_)], es_[np.isfinite(es_)]
        reach = f"RTW {rok.size}/{rs_.size}, ER {eok.size}/{es_.size} seeds reached"
        if rok.size == 0:
            out.append(_claim(claim, paper_txt, f"RTW never reached the threshold ({reach})", VERDICTS[1], rule))
            continue
        if eok.size == 0:
            bound = e["max_steps"].max() / rok.mean()
            txt = f"ER never reached it within {e['max_steps'].max():.0f} steps: ratio >= {bound:.2f} ({reach})"
            v = VERDICTS[0] if rok.size * 2 >= rs_.size else VERDICTS[1]
            out.append(_claim(claim, paper_txt, txt, v, rule))
            continue
        ratio, lo, hi = ratio_ci(eok, rok)  # ER steps / RTW steps: > 1 means RTW is faster
        if kind == "fraction":
            ours = f"{100 * (1 - 1 / ratio):.0f} % fewer steps [{_pct_faster(lo)}, {_pct_faster(hi)}] ({reach})"
        else:
            ours = f"{ratio:.2f}x [{_fmt(lo)}, {_fmt(hi)}] ({reach})"
        v = VERDICTS[2] if not np.isfinite(lo) else VERDICTS[0] if lo > 1 else VERDICTS[1]
        out.append(_claim(claim, paper_txt, ours, v, rule))
    # "RR fails to reach this threshold" (nav)
    claim = "Fig. 3 nav: RR fails to reach 80 % success"
    rule = "no RR seed reaches the threshold on the held-out curve"
    h = hits[(hits["task"] == "nav") & (hits["method"] == "rr")] if len(hits) else hits
    if h.empty:
        out.append(_claim(claim, "RR never reaches 80 %", "no nav learning curves for RR yet", VERDICTS[2], rule))
    else:
        n_ok = int(np.isfinite(h["steps"].to_numpy(float)).sum())
        v = VERDICTS[0] if n_ok == 0 else VERDICTS[1]
        out.append(_claim(claim, "RR never reaches 80 %", f"{n_ok}/{len(h)} RR seeds reached it", v, rule))
    return out


def _pct_faster(ratio: float) -> str:
    return "–" if not np.isfinite(ratio) else f"{100 * (1 - 1 / ratio):.0f} %"


def weight_phases(prog: pd.DataFrame, column: str) -> pd.DataFrame:
    """Per seed: mean of ``column`` in the early (first 25 % of steps), middle and late (last 25 %)
    phases of its run, and the late-minus-early and middle-minus-ends changes."""
    rows = []
    for seed, run in prog.dropna(subset=[column]).groupby("seed"):
        frac = run["timesteps"].to_numpy(float) / run["timesteps"].max()
        w = run[column].to_numpy(float)
        early, mid, late = w[frac <= 0.25], w[(frac > 0.25) & (frac <= 0.75)], w[frac > 0.75]
        if min(early.size, mid.size, late.size) == 0:
            continue
        e, m, lt = early.mean(), mid.mean(), late.mean()
        rows.append(
            {"seed": seed, "early": e, "middle": m, "late": lt, "late_minus_early": lt - e, "hump": min(m - e, m - lt)}
        )
    return pd.DataFrame(rows, columns=["seed", "early", "middle", "late", "late_minus_early", "hump"])


def _weight_claims(rs: ResultSet) -> list[dict[str, str]]:
    out = []
    prog = rs.progress
    prog = prog[(prog["task"] == "offroad") & (prog["method"] == "rtw")] if len(prog) else prog
    specs: list[tuple[str, str, str, Callable[[float], bool]]] = [
        ("progress", "late_minus_early", "late-phase mean minus early-phase mean < 0", lambda hi: hi < 0),
        ("tilt", "hump", "middle phase above both early and late (min of the two gaps) > 0", lambda lo: lo > 0),
        ("speed", "late_minus_early", "late-phase mean minus early-phase mean > 0", lambda lo: lo > 0),
        ("stall", "late_minus_early", "late-phase mean minus early-phase mean > 0", lambda lo: lo > 0),
    ]
    for name, stat, rule_txt, test in specs:
        claim = f"Fig. 4 offroad: {name} weight pattern"
        rule = f"per seed, phases = first 25 % / middle / last 25 % of steps; {rule_txt} with its 95 % CI over seeds"
        col = f"w_{name}"
        if prog.empty or col not in prog:
            out.append(_claim(claim, PAPER_FIG4[name], "no offroad RTW results yet", VERDICTS[2], rule))
            continue
        ph = weight_phases(prog, col)
        if len(ph) < 2:
            out.append(_claim(claim, PAPER_FIG4[name], f"{len(ph)} usable seed(s); need 2", VERDICTS[2], rule))
            continue
        vals = ph[stat].to_numpy(float)
        lo, hi = mean_ci(vals)
        ours = (
            f"{ph['early'].mean():.2f} -> {ph['middle'].mean():.2f} -> {ph['late'].mean():.2f} (early/middle/late); "
            f"{stat} {vals.mean():+.3f} [{lo:+.3f}, {hi:+.3f}]"
        )
        ok = test(hi) if name == "progress" else test(lo)
        out.append(_claim(claim, PAPER_FIG4[name], ours, VERDICTS[0] if ok else VERDICTS[1], rule))
    claim = "Fig. 4 offroad: speed and stall weights move together"
    rule = "Pearson correlation of w_speed and w_stall over iterations, per seed; confirmed if its 95 % CI is > 0"
    if prog.empty or not {"w_speed", "w_stall"} <= set(prog.columns):
        out.append(_claim(claim, "remarkably similar trajectories", "no offroad RTW results yet", VERDICTS[2], rule))
    else:
        cors = [
            float(np.corrcoef(g["w_speed"], g["w_stall"])[0, 1])
            for _, g in prog.dropna(subset=["w_speed", "w_stall"]).groupby("seed")
            if len(g) > 2
        ]
        cors = [c for c in cors if np.isfinite(c)]
        if len(cors) < 2:
            out.append(
                _claim(claim, "remarkably similar trajectories", f"{len(cors)} usable seed(s)", VERDICTS[2], rule)
            )
        else:
            lo, hi = mean_ci(cors)
            ours = f"r = {np.mean(cors):+.2f} [{lo:+.2f}, {hi:+.2f}] ({len(cors)} seeds)"
            out.append(
                _claim(claim, "remarkably similar trajectories", ours, VERDICTS[0] if lo > 0 else VERDICTS[1], rule)
            )
    return out


def claims(rs: ResultSet, t2: pd.DataFrame, hits: pd.DataFrame) -> pd.DataFrame:
    """Every checked claim of the paper: ``claim, paper, ours, verdict, rule`` (verdicts from the data)."""
    return _smoke_verdicts(rs, pd.DataFrame(_table2_claims(rs, t2) + _speed_claims(hits) + _weight_claims(rs)))


def _smoke_verdicts(rs: ResultSet, df: pd.DataFrame) -> pd.DataFrame:
    if rs.is_smoke and len(df):
        # smoke runs last seconds: a verdict from them would be noise dressed as a finding
        df["verdict"] = VERDICTS[2]
        df["rule"] = "smoke data: seconds-long runs test the pipeline, not the method (rule not applied)"
    if "profile" not in df:
        df.insert(0, "profile", rs.profile)
    return df


def _proxy_claims(t3: pd.DataFrame) -> list[dict[str, str]]:
    rule = "RTW has more successes than ER and RR on the proxy trials (a simulation proxy, not the robot)"
    got = t3.set_index("method")
    if not {"rtw", "er", "rr"} <= set(got.index) or (got.loc[["rtw", "er", "rr"], "n_trials"] == 0).any():
        return [
            _claim(
                "Table III: RTW succeeds most often (physical)",
                "RTW 5/5, ER 2/5, RR 1/5",
                "no proxy results yet",
                VERDICTS[2],
                rule,
            )
        ]
    s = {m: int(got.loc[m, "successes"]) for m in ("rtw", "er", "rr")}
    n = {m: int(got.loc[m, "n_trials"]) for m in ("rtw", "er", "rr")}
    ours = ", ".join(f"{METHOD_LABELS[m]} {s[m]}/{n[m]}" for m in s)
    ok = s["rtw"] / n["rtw"] > max(s["er"] / n["er"], s["rr"] / n["rr"])
    return [
        _claim(
            "Table III: RTW succeeds most often (proxy)",
            "RTW 5/5, ER 2/5, RR 1/5",
            ours,
            VERDICTS[0] if ok else VERDICTS[1],
            rule,
        )
    ]


# --- data README --------------------------------------------------------------------------------
def describe_data(data_dir: str | Path = "data") -> pd.DataFrame:
    """One row per result set of ``data_dir``: profile, tasks, methods, seeds, runs, commit(s), dates."""
    rows = []
    for name in profiles_in(data_dir):
        rs = load(data_dir, name)
        methods = sorted({m for t in rs.tasks for m in rs.methods(t)}, key=lambda m: (METHOD_ORDER + (m,)).index(m))
        rows.append(
            {
                "profile": name + (" (smoke: not meaningful)" if name == "smoke" else ""),
                "tasks": ", ".join(rs.tasks + sorted(set(rs.proxy.get("task", [])))),
                "methods": ", ".join(methods),
                "seeds": ", ".join(str(s) for s in rs.seeds()),
                "runs": len(rs.provenance),
                "provenance": provenance_text(rs.provenance),
            }
        )
    return pd.DataFrame(rows, columns=["profile", "tasks", "methods", "seeds", "runs", "provenance"])


def compute_table(data_dir: str | Path = "data") -> pd.DataFrame:
    """Measured cost of the training runs of every result set in ``data_dir``: per profile and task, the
    number of runs, the median and range of wall-clock minutes per run (from the last ``progress.csv``
    row; training plus periodic evaluation, two runs at a time on this machine), the median CPU minutes
    where recorded, and the sum of wall-clock hours."""
    prog = results.progress_table(data_dir)
    if prog.empty or "wall_s" not in prog:
        return pd.DataFrame()
    last = prog.groupby(["profile", "task", "method", "seed"], sort=False).tail(1)
    rows = []
    for (profile, task), g in last.groupby(["profile", "task"], sort=True):
        wall = g["wall_s"].to_numpy(float) / 60
        cpu = g["cpu_s"].dropna().to_numpy(float) / 60 if "cpu_s" in g else np.array([])
        rows.append(
            {
                "profile": profile,
                "task": task,
                "runs": len(g),
                "steps_per_run": int(g["timesteps"].median()),
                "wall_min_median": float(np.median(wall)),
                "wall_min_low": float(wall.min()),
                "wall_min_high": float(wall.max()),
                "cpu_min_median": float(np.median(cpu)) if cpu.size else float("nan"),
                "wall_h_total": float(wall.sum() / 60),
            }
        )
    return pd.DataFrame(rows)


def compute_display(ct: pd.DataFrame) -> pd.DataFrame:
    return pd.DataFrame(
        {
            "Profile": ct["profile"],
            "Task": ct["task"],
            "Runs": ct["runs"],
            "Steps per run": [f"{s:,}" for s in ct["steps_per_run"]],
            "Wall min per run (median [min, max])": [
                f"{m:.1f} [{lo:.1f}, {hi:.1f}]"
                for m, lo, hi in zip(ct["wall_min_median"], ct["wall_min_low"], ct["wall_min_high"], strict=True)
            ],
            "CPU min per run (median)": [_fmt(c, 1) for c in ct["cpu_min_median"]],
            "Wall h, all runs": [f"{h:.1f}" for h in ct["wall_h_total"]],
        }
    )


# --- everything ---------------------------------------------------------------------------------
ARTEFACTS = {
    "table1_hyperparameters": "Table I: student and teacher hyperparameters of the `paper` profile vs the paper",
    "table2_results": "Table II: every method on every task, mean ± std over seeds, next to the paper",
    "table3_proxy": "Table III proxy: simulated rock-garden trials vs the paper's physical robot",
    "steps_to_threshold": "Training steps to reach the success threshold (Fig. 3 markers)",
    "fig3_learning_curves": "Fig. 3: held-out success rate vs training steps",
    "fig4_weight_evolution": "Fig. 4: RTW's auxiliary weights vs training steps (off-road, navigation)",
    "claims": "Every checked claim with our number and the computed verdict",
    "nav_success_by_difficulty": "Navigation success per map-difficulty band (clearance, tortuosity)",
    "ablations": "RTW teacher ablations (one teacher setting changed each) beside RTW and ER of the same seeds",
    "compute_cost": "Measured wall-clock and CPU time per training run, per result set and task",
}


def make_all(
    data_dir: str | Path = "data", figures_dir: str | Path = "figures", profile: str | None = None
) -> list[Path]:
    """Regenerate every table and figure from ``data_dir`` into ``figures_dir``; return the files written.

    :param profile: result set to show; default: ``quick`` if present, else ``smoke`` (see :func:`load`).
    """
    t0 = time.perf_counter()
    rs = load(data_dir, profile)
    out = Path(figures_dir)
    out.mkdir(parents=True, exist_ok=True)
    label = rs.label()
    written: list[Path] = []

    t1, t1_notes = table1(rs.profile if rs.profile != "paper" else None)
    note_md = "".join(f"- {n}\n" for n in t1_notes)
    note_md += "\n✓/✗: the `paper` profile matches / differs from the paper. "
    note_md += (
        "Timesteps/iter is read as SB3's `n_steps` per env. State size = H(2K+1), K from the task's RewardSpec.\n\n"
    )
    t1_label = f"paper profile (rtw/profiles/paper.toml); the data shown were produced with profile {rs.profile!r}"
    written += _write_table(
        out, "table1_hyperparameters", t1, table1_display(t1, rs.profile), "Table I: hyperparameters", t1_label, note_md
    )

    t2 = table2(rs)
    disp2, missing2 = table2_display(t2, rs)
    t2_note = missing2 + (
        "\nMPPI is a planner with privileged map/terrain and pose (the envs' planner view); it is not trained. "
        "Success in % of held-out instances; time of successful trials; roll/pitch pooled over every step.\n\n"
    )
    written += _write_table(
        out, "table2_results", t2, disp2, "Table II: results (mean ± std over seeds)", label, t2_note
    )

    t3 = table3(rs)
    t3_note = (
        "**Simulation proxy**, not the paper's physical experiment: a harder unseen rock-garden terrain with domain "
        "randomization. The paper's columns are the real robot (Verti-4-Wheeler, 5 trials per policy).\n\n"
    )
    if t3["n_trials"].sum() == 0:
        t3_note = f"- **no proxy results yet** (expected under data/{rs.profile}/offroad_proxy/)\n\n" + t3_note
    written += _write_table(out, "table3_proxy", t3, table3_display(t3), "Table III (simulation proxy)", label, t3_note)

    hits = threshold_hits(rs)
    tt = threshold_table(rs, hits)
    disp_t = pd.DataFrame(
        {
            "Task": tt["task"],
            "Method": [METHOD_LABELS.get(m, m) for m in tt["method"]],
            "Threshold": [f"{100 * x:.0f} %" for x in tt["threshold"]],
            "Seeds reached": [f"{a}/{b}" for a, b in zip(tt["n_reached"], tt["n_seeds"], strict=True)],
            "Steps (mean [95 % CI])": [
                f"{_fmt(m, 0)} [{_fmt(lo, 0)}, {_fmt(hi, 0)}]"
                for m, lo, hi in zip(tt["steps_mean"], tt["steps_ci_low"], tt["steps_ci_high"], strict=True)
            ],
        }
    )
    thr_note = "Thresholds: " + ", ".join(f"{t} {100 * v:.0f} %" for t, v in THRESHOLDS.items())
    thr_note += " (see `rtw.figures.THRESHOLDS` for why off-road uses 20 %).\n\n"
    written += _write_table(out, "steps_to_threshold", tt, disp_t, "Steps to the success threshold", label, thr_note)

    nav_eps = results.episode_table(rs.root, rs.profile)
    nav_eps = nav_eps[nav_eps["task"] == "nav"] if "task" in nav_eps else nav_eps
    bands = results.success_by_band(nav_eps) if len(nav_eps) else pd.DataFrame()
    band_note = (
        "Success on the held-out maps per difficulty band (pooled over seeds): narrowest passage of the map's "
        "start-goal path (`clearance_m`, m) and tortuosity of its shortest path.\n\n"
        if len(bands)
        else "- **no nav results yet**\n\n"
    )
    bands_disp = bands.assign(success_rate=(100 * bands["success_rate"]).round(1)) if len(bands) else bands
    written += _write_table(
        out, "nav_success_by_difficulty", bands, bands_disp, "Navigation success by map difficulty", label, band_note
    )

    ab = ablation_table(data_dir, rs.profile)
    ab_disp = ablation_display(ab) if len(ab) else pd.DataFrame()
    ab_note = (
        "Teacher ablations (`rtw/profiles/ablations/`, each the base profile with one teacher setting changed), "
        "final success on the held-out instances; the difference to RTW of the same seeds, independent bootstrap CI."
        "\n\n"
        if len(ab)
        else "- **no ablation results yet** (expected under data/<ablation profile>/)\n\n"
    )
    written += _write_table(out, "ablations", ab, ab_disp, "RTW teacher ablations", label, ab_note)

    ct = compute_table(data_dir)
    ct_disp = compute_display(ct) if len(ct) else pd.DataFrame()
    ct_note = (
        "Per training run, from the last row of its `progress.csv` (training and periodic evaluation; final "
        "evaluation not included). Wall time with two runs sharing the 2 cores, often a third process too. "
        "CPU time is recorded by runs made since it was added.\n\n"
    )
    written += _write_table(out, "compute_cost", ct, ct_disp, "Compute cost measured here", "data/", ct_note)

    written += _save(plot_learning_curves(rs, hits), out, "fig3_learning_curves", label)
    written += _save(plot_weight_evolution(rs), out, "fig4_weight_evolution", label)

    cl = claims(rs, t2, hits)
    cl = pd.concat([cl, _smoke_verdicts(rs, pd.DataFrame(_proxy_claims(t3)))], ignore_index=True)
    (out / "claims.csv").write_text(cl.to_csv(index=False))
    written.append(out / "claims.csv")

    readme = out / "README.md"
    readme.write_text(_readme(rs, cl, written, time.perf_counter() - t0, data_dir))
    written.append(readme)
    report = out.parent / "REPRODUCTION.md"
    if report.exists():
        t2_md = "\n".join(f"#### {sub}\n\n{markdown_table(df)}" for sub, df in disp2)
        extra = {"Teacher ablations": ab_disp, "Compute cost per training run (all result sets)": ct_disp}
        update_report(report, label, cl, t2_md, markdown_table(disp_t), extra)
        written.append(report)
    return written


REPORT_START, REPORT_END = "<!-- generated by make figures: start -->", "<!-- generated by make figures: end -->"


def update_report(
    path: Path,
    label: str,
    cl: pd.DataFrame,
    table2_md: str,
    threshold_md: str,
    extra: dict[str, pd.DataFrame] | None = None,
) -> None:
    """Rewrite the generated block of ``REPRODUCTION.md`` (between the two markers) from the data, so the
    report's numbers are always those of ``figures/``."""
    text = path.read_text()
    if REPORT_START not in text or REPORT_END not in text:
        raise ValueError(f"{path} lacks the markers {REPORT_START!r} ... {REPORT_END!r}")
    claims_md = markdown_table(cl[["claim", "paper", "ours", "verdict"]].rename(columns=str.capitalize))
    block = (
        f"{REPORT_START}\n\n**Data: {label}**\n\n### Claims, one by one\n\n{claims_md}\n\n"
        f"### Table II (mean ± std over seeds, next to the paper)\n\n{table2_md}\n\n"
        f"### Steps to the success threshold (Fig. 3)\n\n{threshold_md}\n\n"
        + "".join(f"### {title}\n\n{markdown_table(df)}\n\n" for title, df in (extra or {}).items() if len(df))
        + f"{REPORT_END}"
    )
    head, rest = text.split(REPORT_START, 1)
    tail = rest.split(REPORT_END, 1)[1]
    path.write_text(head + block + tail)


def _readme(rs: ResultSet, cl: pd.DataFrame, written: list[Path], seconds: float, data_dir: str | Path) -> str:
    smoke = (
        "\n> **These figures show the SMOKE profile**: runs of a few seconds, made to test the pipeline. "
        "Their numbers say nothing about the method. Verdicts below are computed from them all the same.\n"
        if rs.is_smoke
        else ""
    )
    names = sorted({p.name for p in written} | {"README.md"})
    files = "\n".join(
        f"- {desc}: " + ", ".join(f"`{n}`" for n in names if n.split(".")[0] == stem)
        for stem, desc in ARTEFACTS.items()
    )
    counts = cl["verdict"].value_counts()
    tally = ", ".join(f"{counts.get(v, 0)} {v}" for v in VERDICTS)
    claims_md = markdown_table(cl[["claim", "paper", "ours", "verdict"]].rename(columns=str.capitalize))
    rules = "\n".join(f"- *{c}*: {r}" for c, r in zip(cl["claim"], cl["rule"], strict=True))
    data_md = markdown_table(describe_data(data_dir))
    return f"""# Figures and tables: reproduction of "Reward Training Wheels"

Generated by `make figures` (`rtw.figures.make_all`) from the committed results in `data/`, without training,
in {seconds:.1f} s. Do not edit: rerun `make figures`.

**Data shown: {rs.label()}**
{smoke}
## Artefacts

{files}
- This summary: `README.md`

## Claims of the paper, checked against this data

{tally}. The verdict of each row is computed by `rtw.figures.claims` from the data; the rule used is listed
below the table. Our numbers are mean [95 % bootstrap CI] over seeds unless stated.

{claims_md}
Rules:

{rules}

## Result sets in `data/`

{data_md}
"""


DATA_README_HEAD = """# `data/`: the committed results that `make figures` reads

Small files only (no checkpoints): one folder per run,

    data/<profile>/<task>/<method>/seed<k>/{config.json, progress.csv, eval.json, provenance.json}

- `config.json`: the resolved run config (`rtw.training.RunConfig`); `provenance.json`: git commit (and whether
  the tree had uncommitted changes), package versions, machine, command line, start time.
- `progress.csv`: one row per student iteration (timesteps, wall time, weights `w_<term>`, raw auxiliary means
  `aux_<term>`, training success, `teacher_*` for RTW, `eval_*` every few iterations on held-out instances).
- `eval.json`: the final evaluation on the full held-out set (summary and every episode). MPPI runs hold only
  this file. `offroad_proxy/` holds the Table III simulation proxy.

`make figures` shows `data/quick` when it exists, else `data/smoke` (labelled as smoke: those runs take seconds
and their numbers mean nothing). Two more kinds of result set sit beside them, each named after its profile
file: `nav_rtw_*`, the teacher ablations (`rtw/profiles/ablations/`, shown in `figures/ablations.md`), and
`offroad_hard*`, the off-road calibration probes at the env's default difficulty
(`rtw/profiles/calibration/`).

## Refresh from `runs/`

    rtw sweep --profile quick --out runs      # train (resumes; `make sweep`)
    rtw collect --profile quick --out runs --data data   # copy the small files here (`make collect`)
    rtw sweep --profile rtw/profiles/ablations/nav_rtw_updates5.toml --out runs   # an ablation, likewise
    rtw collect --profile nav_rtw_updates5 --out runs --data data
    python -c "import rtw.figures as f; f.write_data_readme('data')"   # rewrite this file's table
    make figures

## Result sets (generated by `rtw.figures.write_data_readme`)

"""


def write_data_readme(data_dir: str | Path = "data") -> Path:
    """(Re)write ``data_dir/README.md``: the layout, how to refresh it, and :func:`describe_data`'s table
    (profile, tasks, methods, seeds, commit and dates of each result set)."""
    path = Path(data_dir) / "README.md"
    table = describe_data(data_dir)
    body = markdown_table(table) if len(table) else "No result sets yet.\n"
    path.write_text(DATA_README_HEAD + body)
    return path
