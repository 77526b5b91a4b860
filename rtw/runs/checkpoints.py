"""The checkpoint of a run (``checkpoint.pt``): write, read and restore (a checkpoint as a policy: :func:`rtw.evaluation.policies.load_policy`).

A checkpoint holds, at an iteration boundary, the student (SB3 zip bytes), the weight source's state,
the progress rows so far, the RNG states, the ``VecMonitor`` counters, the env state of the NumPy tasks
and the ``VecNormalize`` statistics; it is written atomically (:func:`rtw.runs.files.atomic_write_bytes`).
"""

from __future__ import annotations

import io
import random
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecEnv, VecNormalize

from rtw.runs.config import StudentConfig
from rtw.runs.files import atomic_write_bytes
from rtw.method.shaping import RewardWeighting
from rtw.method.weights import WeightSource

FORMAT = 1
"""Version of the checkpoint layout."""


def checkpoint_bytes(
    model: PPO,
    source: WeightSource,
    env: VecEnv,
    weighting: RewardWeighting,
    raw: VecEnv,
    rows: list[dict[str, Any]],
    student: StudentConfig,
) -> bytes:
    """Student, weight source, progress rows, env and RNG state as the bytes of a checkpoint file.

    :param env: the outer training env (``VecNormalize`` when normalising); ``weighting`` the shaping
        wrapper (``VecMonitor`` inside it); ``raw`` the task's own env.
    """
    buf = io.BytesIO()
    model.save(buf)
    monitor = weighting.venv
    state = {
        "format": FORMAT,
        "student": buf.getvalue(),
        "source": source.state_dict(),
        "rows": rows,
        "rng": _get_rng_state(),
        "monitor": {k: getattr(monitor, k) for k in ("episode_returns", "episode_lengths", "episode_count")},
        "env": raw.state_dict() if hasattr(raw, "state_dict") else None,
        "normalize": _normalize_state(env),
        "student_cfg": asdict(student),
    }
    data = io.BytesIO()
    th.save(state, data)
    return data.getvalue()


def save_checkpoint(
    path: Path,
    model: PPO,
    source: WeightSource,
    env: VecEnv,
    weighting: RewardWeighting,
    raw: VecEnv,
    rows: list[dict[str, Any]],
    student: StudentConfig,
) -> None:
    """Atomically write :func:`checkpoint_bytes` of the arguments to ``path``."""
    atomic_write_bytes(path, checkpoint_bytes(model, source, env, weighting, raw, rows, student))


def load_checkpoint(path: Path) -> dict[str, Any]:
    """Read a checkpoint written by :func:`save_checkpoint`, or raise naming the bad file."""
    try:
        state = th.load(path, map_location="cpu", weights_only=False)
    except Exception as exc:  # torch raises several types for truncated or foreign files
        raise ValueError(f"checkpoint {path} is corrupt or not an rtw checkpoint ({exc})") from exc
    if not isinstance(state, dict) or state.get("format") != FORMAT:
        raise ValueError(f"checkpoint {path} is not an rtw checkpoint (format {FORMAT})")
    return state


def restore(env: VecEnv, weighting: RewardWeighting, raw: VecEnv, checkpoint: dict[str, Any]) -> None:
    """Put the monitor counters, the env state (if ``raw`` can take it), the ``VecNormalize`` statistics
    and the RNG states of ``checkpoint`` back (the student and the weight source are restored by their
    owners)."""
    monitor = weighting.venv
    for k, v in checkpoint["monitor"].items():
        setattr(monitor, k, v)
    if checkpoint["env"] is not None and hasattr(raw, "load_state_dict"):
        raw.load_state_dict(checkpoint["env"])
    if checkpoint["normalize"] is not None and isinstance(env, VecNormalize):
        env.ret_rms = checkpoint["normalize"]["ret_rms"]
        env.returns = checkpoint["normalize"]["returns"]
        env.obs_rms = checkpoint["normalize"]["obs_rms"]
    _set_rng_state(checkpoint["rng"])


def obs_normalizer(
    env: VecEnv | None, checkpoint: dict[str, Any] | None = None
) -> Callable[[np.ndarray], np.ndarray] | None:
    """A frozen observation normaliser (callable) of a run, or ``None`` if it trains on raw observations.

    :param env: the live training env (its ``VecNormalize`` statistics are used as they are now).
    :param checkpoint: a loaded checkpoint, used when no live env is given.
    """
    rms, clip, eps = None, 10.0, 1e-8
    if isinstance(env, VecNormalize):
        if not env.norm_obs:
            return None
        rms, clip, eps = env.obs_rms, env.clip_obs, env.epsilon
    elif checkpoint is not None and checkpoint.get("normalize") is not None:
        cfg = checkpoint.get("student_cfg", {})
        if not cfg.get("normalize_obs", False):
            return None
        rms = checkpoint["normalize"]["obs_rms"]
    if rms is None:
        return None
    mean, var = np.array(rms.mean), np.array(rms.var)

    def normalize(obs: np.ndarray) -> np.ndarray:
        return np.clip((obs - mean) / np.sqrt(var + eps), -clip, clip).astype(np.float32)

    return normalize


def _normalize_state(env: VecEnv) -> dict[str, Any] | None:
    if isinstance(env, VecNormalize):
        return {"ret_rms": env.ret_rms, "returns": env.returns, "obs_rms": env.obs_rms}
    return None


def _get_rng_state() -> dict[str, Any]:
    return {"torch": th.get_rng_state(), "numpy": np.random.get_state(), "python": random.getstate()}  # noqa: NPY002


def _set_rng_state(state: dict[str, Any]) -> None:
    th.set_rng_state(state["torch"])
    np.random.set_state(state["numpy"])  # noqa: NPY002  (SB3 shuffles minibatches with it)
    random.setstate(state["python"])
