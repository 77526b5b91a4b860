"""Sweeps that span machines: park unfinished runs in the repository, pick them up on the next machine.

A sweep too long for one working session leaves partial run folders in ``runs/``, which a fresh machine
does not have. :func:`park` copies each unfinished run's resumable files (``config.json``,
``progress.csv``, ``provenance.json`` and its ``checkpoint.pt``, < 1 MB) to
``data/_inflight/[<group>/]<profile>/<task>/<method>/seed<N>/`` to be committed, and drops parked copies whose run has
since been collected into ``data/[<group>/]<profile>/``. :func:`unpark` (run by every sweep before it starts)
copies a parked run back into the sweep's ``out`` folder when ``out`` has no run of it as far along, so
the sweep resumes it from its checkpoint instead of starting over. Both check each run's ``config.json``
against the profile's current config (``config_of``): a run of another config is neither parked nor
resumed, but named, so that no stale checkpoint is passed off as the new config's. ``data/_inflight`` is
not a result set: the report never reads it.
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

from rtw.runs.files import same_config

INFLIGHT = "_inflight"
"""The folder of ``data/`` that holds parked runs."""
PARKED_FILES = ("config.json", "progress.csv", "provenance.json", "checkpoint.pt")

ConfigOf = Callable[[str, str, int], dict[str, Any]]
"""``(task, method, seed) -> config as saved`` (:func:`rtw.runs.files.config_as_saved`) of the profile now."""


def _progress_rows(folder: Path) -> int:
    path = folder / "progress.csv"
    if not path.exists():
        return -1
    with open(path) as fh:
        return sum(1 for _ in fh) - 1


def _runs(root: Path) -> list[Path]:
    return sorted(p.parent for p in root.glob("*/*/seed*/checkpoint.pt"))


def _key(folder: Path) -> tuple[str, str, int]:
    return folder.parts[-3], folder.parts[-2], int(folder.name.removeprefix("seed"))


def is_current(folder: Path, config_of: ConfigOf | None) -> bool:
    """Whether the run in ``folder`` was made with the config ``config_of`` gives now (always, without one)."""
    if config_of is None:
        return True
    try:
        saved = json.loads((folder / "config.json").read_text())
    except (FileNotFoundError, json.JSONDecodeError):
        return False
    try:
        expected = config_of(*_key(folder))
    except ValueError:  # the profile no longer has this run's task or method
        return False
    return same_config(saved, json.loads(json.dumps(expected)))


def _started(folder: Path) -> Any:
    try:
        return json.loads((folder / "provenance.json").read_text()).get("started")
    except (FileNotFoundError, json.JSONDecodeError):
        return None


def collected(parked_folder: Path, result_folder: Path) -> bool:
    """Whether ``result_folder`` (in ``data/[<group>/]<profile>/``) holds the finished result of the run parked in
    ``parked_folder``: the same run (the same start time in ``provenance.json``) with its ``eval.json``. A
    committed result of an earlier run of the same job (a retrain) does not count."""
    return (result_folder / "eval.json").exists() and _started(result_folder) == _started(parked_folder)


def _copy(src: Path, dest: Path) -> None:
    dest.mkdir(parents=True, exist_ok=True)
    for name in PARKED_FILES:
        if (src / name).exists():
            shutil.copy2(src / name, dest / name)


def park(
    out: str | Path, profile: str, data: str | Path = "data", config_of: ConfigOf | None = None
) -> tuple[list[Path], list[Path], list[Path]]:
    """Copy the unfinished runs of ``profile`` in ``out`` to ``data/_inflight/[<group>/]<profile>/`` (unless the parked
    copy is further along); remove parked runs that are finished and collected.

    :param config_of: the profile's config per run; runs made with another config are not parked.
    :returns: ``(parked, removed, skipped)``: folders written, parked folders removed, and run folders in
        ``out`` left out because their config is not the profile's.
    """
    src, dest_root, done_root = Path(out) / profile, Path(data) / INFLIGHT / profile, Path(data) / profile
    parked, removed, skipped = [], [], []
    for folder in _runs(src) if src.exists() else []:
        dest = dest_root / folder.relative_to(src)
        if (folder / "eval.json").exists() or _progress_rows(dest) > _progress_rows(folder):
            continue
        if collected(folder, done_root / folder.relative_to(src)):
            continue
        if not is_current(folder, config_of):
            skipped.append(folder)
            continue
        _copy(folder, dest)
        parked.append(dest)
    for folder in _runs(dest_root) if dest_root.exists() else []:
        if collected(folder, done_root / folder.relative_to(dest_root)):
            shutil.rmtree(folder)
            removed.append(folder)
    for d in sorted(dest_root.glob("**/"), key=lambda p: -len(p.parts)) if dest_root.exists() else []:
        if d.is_dir() and not any(d.iterdir()):
            d.rmdir()  # emptied task/method folders
    return parked, removed, skipped


def unpark(
    out: str | Path,
    profile: str,
    data: str | Path = "data",
    config_of: ConfigOf | None = None,
    busy: Callable[[Path], bool] = lambda folder: False,
) -> tuple[list[Path], list[Path]]:
    """Copy parked runs of ``profile`` into ``out`` unless ``data/[<group>/]<profile>/`` holds their result already
    (collected) or ``out`` has a finished run, a partial one at least as far along, a run of another
    config or a run in progress (``busy(folder)``).

    :returns: ``(written, stale)``: folders written in ``out``, and parked folders left alone because their
        config is not the profile's (``config_of``).
    """
    src, dst_root, done_root = Path(data) / INFLIGHT / profile, Path(out) / profile, Path(data) / profile
    written, stale = [], []
    for folder in _runs(src) if src.exists() else []:
        dest = dst_root / folder.relative_to(src)
        if collected(folder, done_root / folder.relative_to(src)):
            continue
        if not is_current(folder, config_of):
            stale.append(folder)
            continue
        if (dest / "eval.json").exists() or _progress_rows(dest) >= _progress_rows(folder) or busy(dest):
            continue
        if (dest / "config.json").exists() and not is_current(dest, config_of):
            continue  # a local run of another config: the sweep's own refusal names it
        _copy(folder, dest)
        written.append(dest)
    return written, stale


def parked(
    profile: str, data: str | Path = "data", config_of: ConfigOf | None = None
) -> dict[tuple[str, str, int], bool]:
    """``(task, method, seed)`` of every parked run of ``profile`` not yet collected, mapped to whether
    its config is the profile's (``config_of``; ``True`` without one)."""
    root, done_root = Path(data) / INFLIGHT / profile, Path(data) / profile
    runs = [f for f in (_runs(root) if root.exists() else []) if not collected(f, done_root / f.relative_to(root))]
    return {_key(f): is_current(f, config_of) for f in runs}
