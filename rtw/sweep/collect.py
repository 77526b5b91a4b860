"""Collect finished runs from a sweep's ``out`` folder into the committed ``data/`` (``rtw collect``):
the small result files, and the trained students of the shipped seeds as SB3 files."""

from __future__ import annotations

import shutil
from pathlib import Path

from rtw.analysis.results import RUN_FILES, run_folders
from rtw.runs.files import portable_argv, read_json, write_json

SHIPPED_SEEDS = (0,)
"""Seeds whose trained students :func:`collect` ships as SB3 files (:mod:`rtw.evaluation.policies`)."""


def collect(out: str | Path, profile: str, data: str | Path = "data") -> list[Path]:
    """Copy the small result files of every finished run of ``profile`` from ``out`` into ``data``
    (no checkpoints; unfinished runs are left out). The students of the :data:`SHIPPED_SEEDS` runs are
    exported beside them as ``policy.zip`` (+ ``vecnormalize.pkl``)."""
    written = []
    src_root = Path(out) / profile
    for folder in run_folders(out, profile):
        if not (folder / "eval.json").exists():
            continue  # unfinished runs stay in runs/ until they finish
        dest = Path(data) / profile / folder.relative_to(src_root)
        dest.mkdir(parents=True, exist_ok=True)
        extended = sorted(p.name for p in folder.glob("eval_*.json"))  # final evaluations before --extend
        for name in (*RUN_FILES, *extended):
            if (folder / name).exists():
                shutil.copy2(folder / name, dest / name)
                written.append(dest / name)
        prov = dest / "provenance.json"
        if prov.exists():  # committed data must not carry this machine's paths
            info = read_json(prov)
            info["argv"] = portable_argv(info.get("argv", []))
            write_json(prov, info)
        if (folder / "checkpoint.pt").exists() and folder.name in {f"seed{s}" for s in SHIPPED_SEEDS}:
            from rtw.evaluation.policies import export_student

            written += export_student(folder / "checkpoint.pt", dest)
    return written
