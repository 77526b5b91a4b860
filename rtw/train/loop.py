"""Algorithm 1 of the paper on Stable-Baselines3: one ``learn()`` call for the student.

Each PPO rollout is one iteration. At rollout start, :class:`WeightCallback` asks the weight
source for ``w`` and hands it to the :class:`rtw.method.shaping.RewardWeighting` wrapper, which rebuilds
every step's reward as ``p + sum_k w_k r_k``; at rollout end it tells the source the iteration's
statistics and appends a row to ``progress.csv``.

A run folder holds ``config.json`` (resolved config), ``provenance.json``, ``progress.csv`` (one row
per iteration), ``checkpoint.pt`` (student, weight source, env and RNG state; atomically replaced),
``tb/`` (TensorBoard), and at the end ``eval.json``. ``resume=True`` continues a killed run from
its last checkpoint; on the NumPy tasks the continued run is step-for-step the uninterrupted one. A
stop requested by a signal (:mod:`rtw.runs.interrupt`; a ``KeyboardInterrupt`` too) is noticed at the next
step and writes the state of the last iteration boundary as the last checkpoint, losing no iteration
but the one in progress.

This module is the loop; what it is built from lives below it: the configs (:mod:`rtw.runs.config`), the
run folder's text files (:mod:`rtw.runs.files`), the checkpoint (:mod:`rtw.runs.checkpoints`), the
student's env and PPO (:mod:`rtw.train.student`) and its evaluation (:mod:`rtw.evaluation.student`).
"""

from __future__ import annotations

import io
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import configure
from stable_baselines3.common.vec_env import VecEnv

from rtw import envs
from rtw.evaluation.controllers import PolicyController
from rtw.evaluation.student import final_evaluation, periodic_evaluator
from rtw.method.rewards import RewardSpec
from rtw.method.shaping import RewardWeighting
from rtw.method.teacher import Teacher
from rtw.method.teacher_config import TeacherConfig
from rtw.method.weights import Fixed, Random, Schedule, WeightSource
from rtw.runs import interrupt
from rtw.runs.checkpoints import checkpoint_bytes, load_checkpoint, obs_normalizer, restore, save_checkpoint
from rtw.runs.config import METHODS, EvalConfig, RunConfig, StudentConfig
from rtw.runs.files import (
    atomic_write_bytes,
    atomic_write_text,
    config_as_saved,
    config_diff,
    provenance,
    read_json,
    same_config,
    write_json,
)
from rtw.train.student import make_student, make_student_env

SNAPSHOT_MIN_S = 1.0
"""Iterations at least this long (s) keep a snapshot of their start, so that a stop (Ctrl-C) within them
is immediate; shorter ones run to their end first (the snapshot costs ~10 ms)."""

__all__ = [
    "METHODS",
    "EvalConfig",
    "Run",
    "RunConfig",
    "StudentConfig",
    "TeacherConfig",
    "WeightCallback",
    "extend_run",
    "make_weight_source",
    "train",
]


def make_weight_source(cfg: RunConfig, spec: RewardSpec) -> WeightSource:
    """The weight source of ``cfg.method`` for a task with reward terms ``spec``."""
    k = spec.n_aux
    if cfg.method == "er":
        return Fixed(spec.expert_weights if cfg.fixed_weights is None else spec.validate_weights(cfg.fixed_weights))
    if cfg.method == "half":
        return Fixed(np.full(k, 0.5))
    if cfg.method == "primary_only":
        return Fixed(np.zeros(k))
    if cfg.method == "rr":
        return Random(k, seed=cfg.seed)
    if cfg.method == "schedule":
        start = spec.expert_weights if cfg.schedule_start is None else cfg.schedule_start
        end = np.zeros(k) if cfg.schedule_end is None else cfg.schedule_end
        return Schedule(start, end, max(1, round(cfg.schedule_fraction * cfg.n_iterations)))
    return Teacher(k, cfg.teacher, seed=(cfg.seed + 1) % 2**32)  # a seed NumPy takes, the largest run seed's too


# --- the callback ----------------------------------------------------------------------------------
class WeightCallback(BaseCallback):
    """Asks the weight source at each rollout start and tells it at each rollout end (Algorithm 1).

    :param source: the weight source (ER, RR, schedule or the RTW teacher).
    :param weighting: the wrapper that applies the weights (held directly, not via ``set_attr``).
    :param on_iteration_end: called with the iteration's progress row (``Run`` appends it to progress.csv).
    :param on_iteration_start: called with the iteration index before the weights are asked
        (checkpoints are written here, after the previous PPO update).
    """

    def __init__(
        self,
        source: WeightSource,
        weighting: RewardWeighting,
        on_iteration_end: Callable[[dict[str, Any]], None] | None = None,
        on_iteration_start: Callable[[], None] | None = None,
    ) -> None:
        super().__init__()
        self.source = source
        self.weighting = weighting
        self.on_iteration_end = on_iteration_end
        self.on_iteration_start = on_iteration_start
        self.weights = weighting.weights
        self._t0 = 0.0

    def _on_rollout_start(self) -> None:
        if self.on_iteration_start is not None:
            self.on_iteration_start()
        self.weights = self.source.ask()
        self.weighting.set_weights(self.weights)
        self._t0 = time.perf_counter()

    def _on_step(self) -> bool:
        interrupt.check()  # a requested stop (Ctrl-C, SIGTERM): Run.train writes its last checkpoint
        return True

    def _on_rollout_end(self) -> None:
        stats = self.weighting.pop_stats()
        log = self.source.tell(stats)
        spec = self.weighting.spec
        row: dict[str, Any] = {
            "iteration": self.source.iteration - 1,
            "timesteps": self.num_timesteps,
            "rollout_s": time.perf_counter() - self._t0,
            "primary_mean": stats.primary_mean,
            "success_rate": stats.success_rate,
            "n_episodes": stats.n_episodes,
            "expert_return_mean": stats.expert_return_mean,
        }
        for name, w, r in zip(spec.auxiliary, self.weights, stats.aux_means, strict=True):
            row[f"w_{name}"] = float(w)
            row[f"aux_{name}"] = float(r)
        row.update({f"teacher_{k}": v for k, v in log.items()})
        for key, value in row.items():
            if key not in ("iteration", "timesteps") and np.isfinite(value):
                ns = "weights" if key.startswith("w_") else "teacher" if key.startswith("teacher_") else "student"
                self.logger.record(f"{ns}/{key.removeprefix('teacher_')}", value)
        if self.on_iteration_end is not None:
            self.on_iteration_end(row)


class _StopEarly(Exception):
    """Raised by :class:`_IterationHooks` after ``stop_after_iterations`` (a simulated kill in tests)."""


class _IterationHooks:
    """What a run does at each iteration boundary (:meth:`start`) and end (:meth:`end`).

    At a boundary it keeps the state serialised (a checkpoint's bytes, :attr:`last`): a stop requested
    mid-iteration writes it, so that the run resumes exactly from that boundary. The state is taken at the
    first boundary and, once an iteration took ``SNAPSHOT_MIN_S`` or more, at every one (~1 % of the time);
    iterations shorter than that are not interrupted (``interrupt.hold``): the stop waits for their end.
    At the end of an iteration it stamps the row with wall and CPU time, evaluates when due, and writes
    ``progress.csv``.
    """

    def __init__(
        self,
        run: Run,
        model: PPO,
        source: WeightSource,
        env: VecEnv,
        weighting: RewardWeighting,
        raw: VecEnv,
        bar: Any,
        stop_after_iterations: int | None,
    ) -> None:
        self.run, self.model, self.source, self.env, self.weighting, self.raw = run, model, source, env, weighting, raw
        self.bar, self.stop_after = bar, stop_after_iterations
        self.evaluator = periodic_evaluator(run.cfg)
        self.started_at = len(run.rows)
        self.t_start, self.cpu_start = time.perf_counter(), time.process_time()
        self.wall_offset = run.rows[-1]["wall_s"] if run.rows else 0.0
        self.cpu_offset = run.rows[-1].get("cpu_s", 0.0) if run.rows else 0.0
        self.last: dict[str, Any] = {}
        self.at, self.longest = 0.0, 0.0

    def start(self) -> None:
        cfg, it, now = self.run.cfg, self.source.iteration, time.perf_counter()
        if it > self.started_at:
            self.longest = max(self.longest, now - self.at)
        self.at = now
        due = it > self.started_at and it % cfg.checkpoint_every == 0
        stopping = interrupt.requested() is not None
        if due or stopping or it == self.started_at or self.longest >= SNAPSHOT_MIN_S:
            data = checkpoint_bytes(
                self.model, self.source, self.env, self.weighting, self.raw, self.run.rows, cfg.student
            )
            self.last.update(data=data, iterations=it, timesteps=self.model.num_timesteps, written=False)
            if due:
                atomic_write_bytes(self.run.checkpoint_path, data)
                self.last["written"] = True
        interrupt.hold(self.last.get("iterations") != it)  # no snapshot of this boundary: stop at the next one
        if self.stop_after is not None and it - self.started_at >= self.stop_after:
            raise _StopEarly
        interrupt.check()

    def end(self, row: dict[str, Any]) -> None:
        cfg = self.run.cfg
        row["wall_s"] = self.wall_offset + time.perf_counter() - self.t_start
        row["cpu_s"] = self.cpu_offset + time.process_time() - self.cpu_start  # this process's CPU time
        if self.evaluator is not None and self.evaluator.due(row["iteration"], cfg.n_iterations):
            row.update(self.evaluator(self.model, self.env))
        self.run.rows.append(row)
        atomic_write_text(self.run.dir / "progress.csv", pd.DataFrame(self.run.rows).to_csv(index=False))
        if self.bar is not None:
            w = " ".join(f"{row[f'w_{n}']:.2f}" for n in self.weighting.spec.auxiliary)
            self.bar.set_postfix_str(f"succ={row['success_rate']:.2f} w=[{w}]")
            self.bar.update(1)


# --- the run ---------------------------------------------------------------------------------------
class Run:
    """One training run in its folder: build, train with checkpoints, resume, final evaluation.

    :param cfg: the resolved run config.
    :param run_dir: the run folder (created).
    :param progress_bar: show a tqdm bar over iterations.
    """

    def __init__(self, cfg: RunConfig, run_dir: str | Path, progress_bar: bool = False) -> None:
        self.cfg = cfg
        self.dir = Path(run_dir)
        self.progress_bar = progress_bar
        self.rows: list[dict[str, Any]] = []
        self.checkpoint_path = self.dir / "checkpoint.pt"

    @property
    def finished(self) -> bool:
        return (self.dir / "eval.json").exists()

    def check_config(self) -> None:
        """Raise if the folder already holds a run of a different config."""
        config_path = self.dir / "config.json"
        if not config_path.exists():
            return
        saved = read_json(config_path)
        if not same_config(saved, config_as_saved(self.cfg)):
            raise ValueError(
                f"run folder {self.dir} holds a run with a different config; use another --out folder, "
                "delete it, or (to train it for more steps) raise total_timesteps and pass --extend"
            )

    def train(self, resume: bool = True, stop_after_iterations: int | None = None) -> PPO:
        """Train to ``total_timesteps`` (continuing from a checkpoint if ``resume``); return the student.

        :param stop_after_iterations: stop early after this many iterations of this call (tests use
            it to simulate a kill: the run folder is then left as a crash would leave it).
        """
        cfg = self.cfg
        th.set_num_threads(cfg.torch_threads)
        envs.task_config(cfg.task, **cfg.env)  # bad env overrides: refused before the folder is made
        self.dir.mkdir(parents=True, exist_ok=True)
        if resume:
            self.check_config()
        write_json(self.dir / "config.json", cfg.to_dict())
        env, weighting, raw = make_student_env(cfg)
        source = make_weight_source(cfg, weighting.spec)
        model = self._start_or_resume(resume, env, weighting, raw, source)
        model.set_logger(configure(str(self.dir / "tb"), ["tensorboard"]))
        bar = None
        if self.progress_bar:
            from tqdm.auto import tqdm

            bar = tqdm(total=cfg.n_iterations, initial=len(self.rows), desc=f"{cfg.task}/{cfg.method}/s{cfg.seed}")
        hooks = _IterationHooks(self, model, source, env, weighting, raw, bar, stop_after_iterations)
        callback = WeightCallback(source, weighting, hooks.end, hooks.start)
        remaining = cfg.n_iterations * cfg.iteration_steps - model.num_timesteps
        try:
            if remaining > 0:
                model.learn(remaining, callback=callback, reset_num_timesteps=False)
        except _StopEarly:
            env.close()
            return model
        except (interrupt.Interrupted, KeyboardInterrupt) as exc:  # Ctrl-C, SIGTERM, a cancelled Ray task
            last = hooks.last
            if last and not last["written"]:
                atomic_write_bytes(self.checkpoint_path, last["data"])
            model.logger.close()  # TensorBoard's events so far
            env.close()
            exc.checkpoint = self._saved(last.get("iterations"), last.get("timesteps"))
            raise
        finally:
            interrupt.hold(False)
            if bar is not None:
                bar.close()
        self.save_checkpoint(model, source, env, weighting, raw)
        self.model, self.env = model, env
        return model

    def _start_or_resume(
        self, resume: bool, env: VecEnv, weighting: RewardWeighting, raw: VecEnv, source: WeightSource
    ) -> PPO:
        """The student, new (provenance written) or restored with everything else from the checkpoint."""
        checkpoint = load_checkpoint(self.checkpoint_path) if resume and self.checkpoint_path.exists() else None
        if checkpoint is None:
            write_json(self.dir / "provenance.json", provenance(self.cfg))
            self.rows = []
            return make_student(self.cfg, env)
        # envs that can restore their state (the NumPy tasks) continue their episodes step for step;
        # the others (PyBullet) are reset: their in-progress episodes restart on resume
        restorable = checkpoint["env"] is not None and hasattr(raw, "load_state_dict")
        model = PPO.load(io.BytesIO(checkpoint["student"]), env=env, device="cpu", force_reset=not restorable)
        source.load_state_dict(checkpoint["source"])
        self.rows = checkpoint["rows"]
        restore(env, weighting, raw, checkpoint)
        return model

    def _saved(self, iterations: int | None, timesteps: int | None) -> dict[str, Any]:
        """What an interrupted run's last checkpoint holds (for the line that says so)."""
        return {
            "path": str(self.checkpoint_path),
            "iterations": iterations,
            "n_iterations": self.cfg.n_iterations,
            "timesteps": timesteps,
            "total_timesteps": self.cfg.n_iterations * self.cfg.iteration_steps,
        }

    def save_checkpoint(
        self, model: PPO, source: WeightSource, env: VecEnv, weighting: RewardWeighting, raw: VecEnv
    ) -> None:
        """Atomically write student, weight source, env and RNG state at an iteration boundary."""
        save_checkpoint(self.checkpoint_path, model, source, env, weighting, raw, self.rows, self.cfg.student)


def extend_run(cfg: RunConfig, run_dir: str | Path) -> bool:
    """Prepare the run in ``run_dir`` to continue to ``cfg.total_timesteps`` (more than it was trained for).

    Allowed when ``cfg`` differs from the saved config in ``total_timesteps`` only, upwards, and the
    method does not depend on the length of training (every method but ``schedule``; the learning
    rates are constant). The run's final evaluation is kept as ``eval_<timesteps>.json`` and the
    extension is recorded in ``provenance.json``. Returns whether the run was extended (``False``
    when the configs are equal: nothing to do).
    """
    run_dir = Path(run_dir)
    config_path = run_dir / "config.json"
    if not config_path.exists():
        raise FileNotFoundError(f"{run_dir} holds no run to extend (no config.json)")
    saved = read_json(config_path)
    new = config_as_saved(cfg)
    differing = [k for k, _, _ in config_diff(saved, new)]
    if not differing:
        return False
    if differing != ["total_timesteps"]:
        raise ValueError(f"cannot extend {run_dir}: its config differs in {differing}, not only in total_timesteps")
    if new["total_timesteps"] < saved["total_timesteps"]:
        raise ValueError(
            f"cannot extend {run_dir} from {saved['total_timesteps']} to fewer steps ({new['total_timesteps']})"
        )
    if cfg.method == "schedule":
        raise ValueError(f"cannot extend {run_dir}: the schedule's ramp depends on total_timesteps")
    final = run_dir / "eval.json"
    if final.exists():
        timesteps = read_json(final).get("timesteps", saved["total_timesteps"])
        final.replace(run_dir / f"eval_{timesteps}.json")
    prov_path = run_dir / "provenance.json"
    prov = read_json(prov_path) if prov_path.exists() else {}
    prov.setdefault("extensions", []).append(
        {"from_total_timesteps": saved["total_timesteps"], "to_total_timesteps": new["total_timesteps"]}
    )
    write_json(prov_path, prov)
    write_json(config_path, cfg.to_dict())
    return True


def train(
    cfg: RunConfig, run_dir: str | Path, resume: bool = True, progress_bar: bool = False, extend: bool = False
) -> Run:
    """Train one run into ``run_dir`` and write its final evaluation ``eval.json``.

    :param extend: continue a run trained for fewer steps to ``cfg.total_timesteps`` (:func:`extend_run`).
    """
    if extend and (Path(run_dir) / "config.json").exists():
        extend_run(cfg, run_dir)
    run = Run(cfg, run_dir, progress_bar=progress_bar)
    if run.finished:
        run.check_config()
        return run
    model = run.train(resume=resume)
    try:
        result = final_evaluation(cfg, PolicyController(model, obs_normalizer=obs_normalizer(run.env)))
    except (interrupt.Interrupted, KeyboardInterrupt) as exc:  # trained and checkpointed: a rerun evaluates
        exc.checkpoint = {**run._saved(cfg.n_iterations, model.num_timesteps), "evaluating": True}
        raise
    finally:
        run.env.close()
    write_json(run.dir / "eval.json", result)
    return run
