"""The files of a run folder that are plain text: atomic writes, JSON, the saved config, provenance.

Torch-free, so that reading run folders (:mod:`rtw.analysis.results`) does not load the training stack. The
checkpoint, the one binary file, is :mod:`rtw.runs.checkpoints`.
"""

from __future__ import annotations

import json
import math
import os
import platform
import subprocess
import sys
import time
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from rtw.runs.config import RunConfig


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that a crash leaves either the old or the new file."""
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode())


def write_json(path: Path, obj: Any) -> None:
    """``obj`` as strict, indented JSON with sorted keys, atomically (see :func:`strict_json`)."""
    atomic_write_text(path, strict_json(obj, indent=2, sort_keys=True) + "\n")


def strict_json(obj: Any, indent: int | None = None, sort_keys: bool = False) -> str:
    """``obj`` as strict JSON: NumPy scalars and arrays as numbers and lists, NaN and infinities
    (undefined values: a mean over no episodes) as ``null``, which every JSON parser accepts."""
    return json.dumps(defined(obj), indent=indent, sort_keys=sort_keys, allow_nan=False)


def defined(x: Any) -> Any:
    """``x`` with NumPy types as Python ones and NaN or infinite floats (undefined) as ``None``."""
    if isinstance(x, np.ndarray):
        x = x.tolist()
    elif isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: defined(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [defined(v) for v in x]
    if x is None or isinstance(x, str | int | bool):
        return x
    raise TypeError(f"not JSON serialisable: {type(x).__name__}")


def read_json(path: str | Path) -> Any:
    """The JSON content of ``path``; a file that is not JSON raises ``ValueError`` naming it."""
    try:
        return json.loads(Path(path).read_text())
    except ValueError as exc:  # not JSON, or not text
        raise ValueError(f"{path} is corrupt: not valid JSON ({exc})") from exc


def config_as_saved(cfg: RunConfig) -> dict[str, Any]:
    """``cfg`` as ``config.json`` holds it (JSON types), for comparing with a saved run."""
    return json.loads(strict_json(cfg.to_dict()))


def same_config(saved: dict[str, Any], expected: dict[str, Any]) -> bool:
    """Whether a run's ``config.json`` (``saved``) is the config ``expected`` (:func:`config_as_saved`).

    A field missing from ``saved`` counts as equal when ``expected`` holds its default: it was added
    to rtw after the run was made, with a default that keeps what the run did (a rule for every new
    config field), so a parked or partial run still resumes after such an addition."""
    if saved == expected:
        return True
    try:
        return config_as_saved(RunConfig(**saved)) == expected
    except (TypeError, ValueError):
        return False


def config_diff(saved: dict[str, Any], expected: dict[str, Any]) -> list[tuple[str, Any, Any]]:
    """``(field, saved value, expected value)`` for every field in which a run's ``config.json`` (``saved``)
    differs from ``expected`` (:func:`config_as_saved`), nested fields dotted (``student.n_steps``). A
    field missing from ``saved`` is read at its default, as :func:`same_config` does."""
    if same_config(saved, expected):
        return []
    try:
        saved = config_as_saved(RunConfig(**saved))
    except (TypeError, ValueError):
        pass  # not a readable run config: compare it as it is
    a, b = _flat(saved), _flat(expected)
    return [(k, a.get(k), b.get(k)) for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)]


def _flat(d: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        out.update(_flat(v, f"{prefix}{k}.") if isinstance(v, dict) else {f"{prefix}{k}": v})
    return out


def read_config(run_dir: str | Path) -> RunConfig:
    """The :class:`RunConfig` saved in ``run_dir/config.json``; ``ValueError`` naming the file if it is
    corrupt or not a run's config."""
    path = Path(run_dir) / "config.json"
    if not path.exists():
        raise FileNotFoundError(f"{run_dir} holds no run (no config.json)")
    saved = read_json(path)
    try:
        return RunConfig(**saved)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{path} is not the config of an rtw run ({exc})") from exc


def portable_argv(argv: list[str]) -> list[str]:
    """The command line without this machine's absolute paths (``/home/me/x/runs`` -> ``<path>/runs``)."""
    return [f"<path>/{Path(a).name}" if os.path.isabs(a) else a for a in argv]


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo`` on Linux, else :func:`platform.processor`), "" when unknown:
    the machine a run's minutes were measured on."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def provenance(cfg: RunConfig) -> dict[str, Any]:
    """rtw's version, its git commit (when rtw runs from a git checkout of itself), package versions,
    machine and command line of this run."""
    package = Path(__file__).resolve().parent.parent  # the rtw package (this module is rtw/runs/files.py)

    def git(*args: str) -> str:
        try:
            out = subprocess.run(["git", *args], cwd=package.parent, capture_output=True, text=True, timeout=10)
            return out.stdout.strip() if out.returncode == 0 else ""
        except (OSError, subprocess.SubprocessError):
            return ""

    # an installed rtw (site-packages) may lie inside someone else's repository (a .venv in a project):
    # its commit is rtw's only when the checkout's top level holds this very package
    top = git("rev-parse", "--show-toplevel")
    checkout = bool(top) and (Path(top) / "rtw").resolve() == package
    versions = {}
    for pkg in ("rtw", "torch", "stable-baselines3", "gymnasium", "numpy", "pybullet", "casadi", "mujoco"):
        try:
            versions[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            versions[pkg] = None
    import rtw

    return {
        "rtw_version": versions["rtw"] or rtw.__version__,
        "git_commit": git("rev-parse", "HEAD") if checkout else None,
        "git_dirty": bool(git("status", "--porcelain", "--untracked-files=no")) if checkout else None,
        "versions": versions,
        "python": sys.version.split()[0],
        "machine": {"platform": platform.platform(), "cpus": os.cpu_count(), "cpu": cpu_model()},
        "seed": cfg.seed,
        "argv": portable_argv(sys.argv),
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }
