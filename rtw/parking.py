"""Sweeps that span machines: park unfinished runs in the repository, pick them up on the next machine.

A sweep too long for one working session leaves partial run folders in ``runs/``, which a fresh machine
does not have. :func:`park` copies each unfinished run's resumable files (``config.json``,
``progress.csv``, ``provenance.json`` and its ``checkpoint.pt``, < 1 MB) to
``data/_inflight/<profile>/<task>/<method>/seed<N>/`` to be committed, and drops parked copies whose run has
since been collected into ``data/<profile>/``. :func:`unpark` (run by every sweep before it starts)
copies a parked run back into the sweep's ``out`` folder when ``out`` has nothing newer for it, so the
sweep resumes it from its checkpoint instead of starting over. ``data/_inflight`` is not a result set:
the report never reads it.
"""

from __future__ import annotations

import shutil
from pathlib import Path

INFLIGHT = "_inflight"
"""The folder of ``data/`` that holds parked runs."""
PARKED_FILES = ("config.json", "progress.csv", "provenance.json", "checkpoint.pt")


def _progress_rows(folder: Path) -> int:
    path = folder / "progress.csv"
    if not path.exists():
        return -1
    with open(path) as fh:
        return sum(1 for _ in fh) - 1


def _runs(root: Path) -> list[Path]:
    return sorted(p.parent for p in root.glob("*/*/seed*/checkpoint.pt"))


def park(out: str | Path, profile: str, data: str | Path = "data") -> tuple[list[Path], list[Path]]:
    """Copy the unfinished runs of ``profile`` in ``out`` to ``data/_inflight/<profile>/``; remove parked
    runs that are finished and collected. Returns ``(parked, removed)`` folders."""
    src, dest_root, done_root = Path(out) / profile, Path(data) / INFLIGHT / profile, Path(data) / profile
    parked, removed = [], []
    for folder in _runs(src) if src.exists() else []:
        if (folder / "eval.json").exists():
            continue
        dest = dest_root / folder.relative_to(src)
        dest.mkdir(parents=True, exist_ok=True)
        for name in PARKED_FILES:
            if (folder / name).exists():
                shutil.copy2(folder / name, dest / name)
        parked.append(dest)
    for folder in _runs(dest_root) if dest_root.exists() else []:
        if (done_root / folder.relative_to(dest_root) / "eval.json").exists():
            shutil.rmtree(folder)
            removed.append(folder)
    for d in sorted(dest_root.glob("**/"), key=lambda p: -len(p.parts)) if dest_root.exists() else []:
        if d.is_dir() and not any(d.iterdir()):
            d.rmdir()  # emptied task/method folders
    return parked, removed


def unpark(out: str | Path, profile: str, data: str | Path = "data") -> list[Path]:
    """Copy parked runs of ``profile`` into ``out`` where ``out`` has no finished run and no partial one
    at least as far along; returns the folders written."""
    src, dst_root = Path(data) / INFLIGHT / profile, Path(out) / profile
    written = []
    for folder in _runs(src) if src.exists() else []:
        dest = dst_root / folder.relative_to(src)
        if (dest / "eval.json").exists() or _progress_rows(dest) >= _progress_rows(folder):
            continue
        dest.mkdir(parents=True, exist_ok=True)
        for name in PARKED_FILES:
            if (folder / name).exists():
                shutil.copy2(folder / name, dest / name)
        written.append(dest)
    return written


def parked(profile: str, data: str | Path = "data") -> set[tuple[str, str, int]]:
    """``(task, method, seed)`` of every parked run of ``profile``."""
    root = Path(data) / INFLIGHT / profile
    return {
        (f.parts[-3], f.parts[-2], int(f.name.removeprefix("seed"))) for f in (_runs(root) if root.exists() else [])
    }
