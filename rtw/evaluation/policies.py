"""Trained students as plain Stable-Baselines3 files: export from a checkpoint, load, and evaluate.

A shipped student is a folder (``data/<profile>/<task>/<method>/seed0/``) holding the run's
``config.json`` and ``eval.json`` and, in the rl-baselines3-zoo layout, ``policy.zip`` (the SB3 PPO
model, ``PPO.load``) and, when the run normalised observations or rewards, ``vecnormalize.pkl``
(``VecNormalize.load(path, venv)``). Nothing of rtw is needed to use them in SB3; with rtw,
:func:`load_student` gives a deterministic controller that :func:`evaluate_student` drives on the
held-out instances or on a user's occupancy grids (:func:`rtw.envs.navigation.maps.load_grid`).
"""

from __future__ import annotations

import io
import math
import pickle
import re
import zipfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from rtw.evaluation.controllers import PolicyController
from rtw.method.ppo import SpacesOnlyEnv
from rtw.runs.checkpoints import load_checkpoint, obs_normalizer
from rtw.runs.files import atomic_write_bytes, read_config

POLICY_FILE = "policy.zip"
NORMALIZE_FILE = "vecnormalize.pkl"


def _same_zip_members(data: bytes, path: Path) -> bool:
    """Whether the zip file ``path`` holds the same members as the zip bytes ``data``, dates and the
    memory addresses in SB3's class descriptions aside."""
    if not path.exists():
        return False

    def member(z: zipfile.ZipFile, name: str) -> bytes:
        return re.sub(rb" at 0x[0-9a-f]+", b"", z.read(name))

    with zipfile.ZipFile(io.BytesIO(data)) as a, zipfile.ZipFile(path) as b:
        names = sorted(a.namelist())
        return names == sorted(b.namelist()) and all(member(a, n) == member(b, n) for n in names)


def export_student(checkpoint: str | Path, dest: str | Path) -> list[Path]:
    """Write the student of ``checkpoint`` to ``dest`` as ``policy.zip`` (+ ``vecnormalize.pkl`` if the
    run normalised); returns the files written."""
    state = load_checkpoint(Path(checkpoint))
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    written = [dest / POLICY_FILE]
    model = PPO.load(io.BytesIO(state["student"]), device="cpu")
    buf = io.BytesIO()
    model.save(buf)
    if not _same_zip_members(buf.getvalue(), written[0]):  # a re-collect leaves the committed file alone
        atomic_write_bytes(written[0], buf.getvalue())
    norm, cfg = state.get("normalize"), state.get("student_cfg", {})
    stale = dest / NORMALIZE_FILE
    if norm is None:
        stale.unlink(missing_ok=True)
        return written
    venv = DummyVecEnv([lambda: SpacesOnlyEnv(model.observation_space, model.action_space)])
    vn = VecNormalize(
        venv,
        training=False,
        norm_obs=bool(cfg.get("normalize_obs", False)),
        norm_reward=bool(cfg.get("normalize_reward", False)),
        gamma=float(cfg.get("gamma", 0.99)),
    )
    vn.obs_rms, vn.ret_rms = norm["obs_rms"], norm["ret_rms"]
    vn.save(str(stale))
    written.append(stale)
    return written


def load_policy(path: str | Path) -> PolicyController:
    """The trained student of checkpoint ``path`` as a deterministic :class:`PolicyController`, with the
    run's frozen observation normalisation; the SB3 model is its ``.model``."""
    checkpoint = load_checkpoint(Path(path))
    model = PPO.load(io.BytesIO(checkpoint["student"]), device="cpu")
    return PolicyController(model, obs_normalizer=obs_normalizer(None, checkpoint))


def load_student(path: str | Path, deterministic: bool = True) -> PolicyController:
    """A trained student as a controller: a shipped folder (``policy.zip``, optional
    ``vecnormalize.pkl``), an SB3 ``.zip`` (a ``vecnormalize.pkl`` beside it is used), or a run folder
    or ``checkpoint.pt``."""
    path = Path(path)
    if path.is_dir() and not (path / POLICY_FILE).exists() and (path / "checkpoint.pt").exists():
        path = path / "checkpoint.pt"
    if path.suffix == ".pt":
        from rtw.evaluation.policies import load_policy

        return load_policy(path)
    zip_path = path / POLICY_FILE if path.is_dir() else path
    if not zip_path.exists():
        raise FileNotFoundError(f"no trained student at {path} (expected {POLICY_FILE}, a .zip or checkpoint.pt)")
    norm_path = zip_path.parent / NORMALIZE_FILE
    if not norm_path.exists() and (zip_path.parent / "config.json").exists():
        if read_config(zip_path.parent).student.normalize_obs:
            raise FileNotFoundError(
                f"{zip_path.parent} lacks {NORMALIZE_FILE}: its config.json says the student was trained on "
                "normalised observations (normalize_obs), which it needs"
            )
    model = PPO.load(zip_path, device="cpu")
    normalize = obs_normalizer(_read_normalize(norm_path)) if norm_path.exists() else None
    return PolicyController(model, deterministic=deterministic, obs_normalizer=normalize)


def _read_normalize(path: Path) -> VecNormalize:
    """The ``VecNormalize`` saved at ``path``, or ``ValueError`` naming the file."""
    try:
        with open(path, "rb") as fh:
            vn = pickle.load(fh)  # noqa: S301  (our own file, as VecNormalize.load does)
    except Exception as exc:  # a truncated or foreign pickle raises almost anything
        raise ValueError(f"{path} is corrupt: not a VecNormalize saved by Stable-Baselines3") from exc
    if not isinstance(vn, VecNormalize):
        raise ValueError(f"{path} is not a VecNormalize saved by Stable-Baselines3 (it holds a {type(vn).__name__})")
    return vn


def read_grids(path: str | Path) -> list[np.ndarray]:
    """Occupancy grids of a ``.npy`` (one 2-D grid, or a stack of shape (n, rows, cols)) or ``.npz``
    (each array a grid or a stack), in file order; 0 free, 1 occupied (:func:`rtw.envs.navigation.maps.load_grid`)."""
    path = Path(path)
    if path.suffix not in (".npy", ".npz"):
        raise ValueError(f"grids file {path} must be .npy or .npz")
    if not path.is_file():
        raise FileNotFoundError(f"grids file {path} does not exist")
    try:
        loaded = np.load(path)  # pickled objects refused: a grid file holds numbers only
        arrays = [loaded] if isinstance(loaded, np.ndarray) else [loaded[k] for k in loaded.files]
    except (ValueError, OSError, EOFError, zipfile.BadZipFile) as exc:
        raise ValueError(
            f"grids file {path} is not a valid {path.suffix} grid file (arrays of numbers, as numpy.save or "
            "numpy.savez write them)"
        ) from exc
    grids: list[np.ndarray] = []
    for a in arrays:
        if a.ndim == 2:
            grids.append(a)
        elif a.ndim == 3:
            grids.extend(a)
        else:
            raise ValueError(f"grids file {path}: arrays must be 2-D grids or 3-D stacks, got shape {a.shape}")
    if not grids:
        raise ValueError(f"grids file {path} holds no grid")
    return grids


def evaluate_student(
    controller: PolicyController,
    task: str,
    env: dict[str, Any] | None = None,
    instances: int = 100,
    grids: Sequence[np.ndarray] | None = None,
    cell_size: float = 0.15,
    transpose: bool = False,
) -> dict[str, Any]:
    """Play ``controller`` once on each of the first ``instances`` held-out instances of ``task``, or on
    each of the user's ``grids`` (navigation only); returns ``{"summary": ..., "episodes": [...]}``.

    :param env: the task-config overrides the student was trained with (its ``config.json`` ``env``).
    :param cell_size: size of a grid cell (m), for ``grids``.
    """
    from rtw.evaluation.protocol import evaluate_controller, run_episodes, summarize

    env = dict(env or {})
    if not (math.isfinite(cell_size) and cell_size > 0):
        raise ValueError(f"cell_size must be a finite number of metres > 0, got {cell_size}")
    if grids is None:
        if instances < 1:
            raise ValueError(f"instances must be >= 1, got {instances}")
        episodes = evaluate_controller(task, controller, range(instances), env)
        return {"summary": summarize(task, episodes), "episodes": episodes}
    if task != "nav":
        raise ValueError(f"user grids are occupancy grids of the navigation task, not of {task!r}")
    from rtw.envs.navigation import NavConfig, NavigationVecEnv, maps

    cfg = NavConfig.from_overrides(None, **env)
    episodes: list[dict[str, float]] = []
    by_shape: dict[tuple[int, ...], list[int]] = {}
    for k, g in enumerate(grids):  # one env per grid shape: a vec env's maps share one world grid
        by_shape.setdefault(np.shape(g), []).append(k)
    results: dict[int, dict[str, float]] = {}
    for ks in by_shape.values():
        world = []
        for k in ks:
            try:
                world.append(maps.load_grid(grids[k], cell_size, cfg.map_config, cfg.robot_radius, transpose))
            except ValueError as exc:
                raise ValueError(f"grid {k}: {exc}") from exc
        venv = NavigationVecEnv(len(ks), seed=0, instances=range(len(ks)), config=cfg, user_maps=world)
        try:
            per_env = run_episodes(venv, controller, [1] * len(ks))
        finally:
            venv.close()
        for j, k in enumerate(ks):
            results[k] = {**per_env[j][0], "instance": float(k)}
    episodes = [results[k] for k in range(len(grids))]
    return {"summary": summarize(task, episodes), "episodes": episodes}


def shipped_students(data: str | Path = "data") -> list[dict[str, Any]]:
    """Every shipped student under ``data`` (one dict per folder holding a ``policy.zip``: profile, task,
    method, seed, folder, whether it has a ``vecnormalize.pkl``), sorted."""
    rows = []
    for zip_path in sorted(Path(data).glob(f"*/*/*/seed*/{POLICY_FILE}")):
        folder = zip_path.parent
        profile, task, method = folder.parts[-4:-1]
        rows.append(
            {
                "profile": profile,
                "task": task,
                "method": method,
                "seed": int(folder.name.removeprefix("seed")),
                "folder": folder,
                "normalized": (folder / NORMALIZE_FILE).exists(),
            }
        )
    return rows


def rollout_nav(
    controller: PolicyController,
    instance: int = 0,
    env: dict[str, Any] | None = None,
    grid: np.ndarray | None = None,
    cell_size: float = 0.15,
) -> tuple[np.ndarray, dict[str, float]]:
    """Drive one navigation episode on held-out map ``instance`` (or on the user's occupancy ``grid``);
    returns the last frame before the episode ended (map, path so far, lidar, robot; an RGB array) and the
    episode's metrics (``success``, ``time_s``, ``collision``, ...)."""
    from rtw.envs.navigation import NavConfig, NavigationVecEnv, maps

    cfg = NavConfig.from_overrides(None, **(env or {}))
    if grid is None:
        venv = NavigationVecEnv(1, seed=0, split="eval", instances=[instance], config=cfg)
    else:
        world = maps.load_grid(grid, cell_size, cfg.map_config, cfg.robot_radius)
        venv = NavigationVecEnv(1, seed=0, instances=[0], config=cfg, user_maps=[world])
    obs = venv.reset()
    controller.reset(1)
    controller.episode_start(0)
    for _ in range(cfg.max_steps + 1):
        frame = venv.render_rgb(0)
        obs, _, done, infos = venv.step(controller.act(obs))
        if done[0]:
            return frame, infos[0]["metrics"]
    raise RuntimeError("the episode did not end within the time limit")  # the env truncates before this
