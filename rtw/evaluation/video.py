"""Watch a policy: one episode of a trained student or of MPPI, as an animated GIF (``rtw video``).

- Navigation: top-down frames of the map (obstacles dark), the goal (green disc), the path so far
  (blue), the lidar rays (orange) and the robot's footprint (red), on a held-out map or on one of the
  user's occupancy grids (:func:`rtw.evaluation.policies.read_grids`, as ``rtw evaluate --grids`` reads them).
- Off-road: a chase camera behind and above the car (:meth:`rtw.envs.offroad.env.OffroadEnv.render_chase`,
  PyBullet's TinyRenderer: no screen or GPU needed), with the top-down map (trail, goal, car) as an
  inset, on a held-out terrain.

Students act deterministically with their run's frozen observation normalisation
(:func:`rtw.evaluation.policies.load_student`: a shipped folder's ``vecnormalize.pkl`` or a checkpoint's
statistics), on the task config they were trained with (their ``config.json`` ``env``), as the
evaluation plays them (:mod:`rtw.evaluation.protocol`); MPPI gets the env's privileged planner view, as in its
evaluation. The evaluation steps up to 100 envs at once and a policy's float rounding depends a little
on the batch, so an off-road episode (chaotic on rough ground) can end a few steps apart from the same
terrain's entry in ``eval.json``.

The GIF is written with Pillow (a dependency of matplotlib): one frame per control step (every
``every``-th with ``every`` > 1), ``fps`` frames per second (10 at ``every = 1`` is real time at the
tasks' 10 Hz control), the last frame held :data:`HOLD_LAST_S`. Only ``.gif`` is written: no video
encoder (ffmpeg, imageio) is installed with rtw.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rtw.envs.navigation import NavigationVecEnv
from rtw.evaluation.controllers import Controller

FORMATS = (".gif",)
"""Files :func:`write_gif` writes (by suffix)."""
HOLD_LAST_S = 1.5
"""How long the last frame (the episode's end) is shown (s)."""
MPPI = "mppi"
"""The ``RUN`` that names the MPPI planner instead of a student."""
_CAMERA_YAW_SMOOTHING = 0.25
"""Fraction of the heading change the off-road chase camera follows per control step (0-1): a steady
picture on bumpy ground."""


@dataclass
class Episode:
    """The frames of one recorded episode and its metrics.

    :param frames: RGB frames, each ``(height, width, 3) uint8``, the last one the episode's end.
    :param metrics: the env's episode metrics (``success``, ``time_s`` ...); when the recording stopped
        at ``max_seconds`` before the episode ended, only ``time_s`` and ``stopped_early = 1.0``.
    :param dt: simulated time between two frames (s).
    """

    frames: list[np.ndarray]
    metrics: dict[str, float]
    dt: float


def load_driver(run: str | Path, task: str | None = None, seed: int = 0) -> tuple[Controller, str, dict[str, Any]]:
    """What drives the robot: ``(controller, task, env overrides)``.

    :param run: ``"mppi"`` (the task's MPPI baseline, :func:`rtw.mppi.make_controller`; ``task`` needed),
        a run folder (``config.json`` + ``checkpoint.pt``), a shipped student folder (``policy.zip``,
        ``config.json``, optional ``vecnormalize.pkl``) or an SB3 ``.zip`` (``task`` needed when no
        ``config.json`` lies beside it).
    :param task: ``"nav"`` or ``"offroad"``; checked against the student's ``config.json`` when given.
    :param seed: MPPI's sampling seed.
    """
    if str(run) == MPPI:
        if task is None:
            raise ValueError("rtw video mppi needs --task nav or --task offroad")
        from rtw.mppi import make_controller

        return make_controller(task, seed=seed), task, {}
    from rtw.evaluation.policies import load_student
    from rtw.runs.files import read_config

    path = Path(run)
    if not path.exists():
        raise FileNotFoundError(f"no trained student at {path} (a run folder, a shipped student folder, a .zip)")
    folder = path if path.is_dir() else path.parent
    env: dict[str, Any] = {}
    if (folder / "config.json").exists():
        cfg = read_config(folder)
        if task is not None and task != cfg.task:
            raise ValueError(f"--task {task} contradicts the student's config.json (task {cfg.task!r})")
        task, env = cfg.task, dict(cfg.env)
    if task is None:
        raise ValueError(f"{path} has no config.json beside it: name the task with --task")
    if task not in ("nav", "offroad"):
        raise ValueError(f"rtw video shows the nav and offroad tasks, not {task!r}")
    return load_student(path), task, env


def _fit(img: np.ndarray, size: int) -> np.ndarray:
    """``img`` scaled so that its longer side is ``size`` pixels (area averaging when shrinking)."""
    from PIL import Image

    h, w = img.shape[:2]
    scale = size / max(h, w)
    shape = (max(1, round(w * scale)), max(1, round(h * scale)))
    if shape == (w, h):
        return img
    resample = Image.Resampling.BOX if scale < 1 else Image.Resampling.NEAREST
    return np.asarray(Image.fromarray(img).resize(shape, resample))


def _caption(img: np.ndarray, text: str) -> np.ndarray:
    """``img`` with ``text`` in white on a dark band along its top (Pillow's built-in font, ~11 px)."""
    from PIL import Image, ImageDraw, ImageFont

    im = Image.fromarray(img)
    draw = ImageDraw.Draw(im)
    font = ImageFont.load_default(size=max(8, min(11, im.width // 20)))
    _, _, right, bottom = draw.textbbox((3, 1), text, font=font)
    draw.rectangle((0, 0, min(im.width, right + 3), bottom + 2), fill=(20, 20, 20))
    draw.text((3, 1), text, fill=(255, 255, 255), font=font)
    return np.asarray(im)


def _outcome(task: str, metrics: dict[str, float]) -> str:
    if metrics.get("stopped_early"):
        return "stopped"
    if metrics.get("success", 0.0) > 0.5:
        return "goal"
    keys = ("collision", "timeout") if task == "nav" else ("rollover", "stuck", "out_of_bounds", "timeout")
    return next((k.replace("_", " ") for k in keys if metrics.get(k, 0.0) > 0.5), "ended")


class _NavRecorder(NavigationVecEnv):
    """A navigation vec env that renders env 0 just before it starts the next episode: the vec env resets
    in the step that ends an episode, so the end itself is otherwise never seen."""

    terminal_frame: np.ndarray | None = None
    px_per_cell: int = 12

    def _reset_envs(self, idx: np.ndarray) -> None:
        if self.steps[0] > 0:  # a step ended the episode (not the first reset)
            self.terminal_frame = self.render_rgb(0, self.px_per_cell)
        super()._reset_envs(idx)


def record_nav(
    controller: Controller,
    instance: int = 0,
    env: dict[str, Any] | None = None,
    grid: np.ndarray | None = None,
    cell_size: float = 0.15,
    transpose: bool = False,
    size: int = 256,
    every: int = 1,
    max_seconds: float | None = None,
    label: str = "",
) -> Episode:
    """One navigation episode of ``controller`` as top-down frames (map, path, lidar, footprint, goal).

    :param instance: held-out map index (eval split, ``0 <= instance < EVAL_INSTANCES``), unless ``grid``.
    :param env: :class:`rtw.envs.navigation.NavConfig` overrides (the student's ``config.json`` ``env``).
    :param grid: a user occupancy grid (0 free, 1 occupied) played instead of a held-out map.
    :param cell_size: the grid's cell size (m); ``transpose``: its rows, not columns, are the travel direction.
    :param size: longer side of the frames (pixels).
    :param every: keep one frame per this many control steps (the end is always kept).
    :param max_seconds: stop recording after this much simulated time (s); ``None``: the whole episode.
    :param label: text at the start of each frame's caption (e.g. the student's name).
    """
    from rtw.envs.navigation import EVAL_INSTANCES, NavConfig, maps

    _check_common(size, every, max_seconds)
    cfg = NavConfig.from_overrides(None, **(env or {}))
    if grid is None:
        if not 0 <= instance < EVAL_INSTANCES:
            raise ValueError(f"navigation held-out maps are 0 to {EVAL_INSTANCES - 1}, got --instance {instance}")
        venv = _NavRecorder(1, seed=0, split="eval", instances=[instance], config=cfg)
        where = f"map {instance}"
    else:
        world = maps.load_grid(grid, cell_size, cfg.map_config, cfg.robot_radius, transpose)
        venv = _NavRecorder(1, seed=0, instances=[0], config=cfg, user_maps=[world])
        where = "your grid"
    ny, nx = venv.map_of(0).occupancy.shape
    venv.px_per_cell = max(1, math.ceil(size / max(ny, nx)))
    dt = cfg.control_dt
    prefix = f"{label} | {where}" if label else where
    frames: list[np.ndarray] = []
    try:
        obs = venv.reset()
        controller.reset(1)
        controller.episode_start(0)
        for step in range(cfg.max_steps + 1):
            if step % every == 0:
                frames.append(
                    _caption(_fit(venv.render_rgb(0, venv.px_per_cell), size), f"{prefix} | {step * dt:.1f} s")
                )
            if max_seconds is not None and step * dt >= max_seconds - 1e-9:
                return Episode(frames, {"time_s": step * dt, "stopped_early": 1.0}, dt * every)
            obs, _, done, infos = venv.step(
                controller.act(obs, venv.env_method(controller.view) if controller.view else None)
            )
            if done[0]:
                metrics = dict(infos[0]["metrics"])
                metrics.setdefault("success", float(infos[0].get("is_success", False)))
                end = venv.terminal_frame if venv.terminal_frame is not None else venv.render_rgb(0, venv.px_per_cell)
                text = f"{prefix} | {(step + 1) * dt:.1f} s | {_outcome('nav', metrics)}"
                frames.append(_caption(_fit(end, size), text))
                return Episode(frames, metrics, dt * every)
    finally:
        venv.close()
    raise RuntimeError("the navigation episode did not end within its time limit")  # the env truncates first


def record_offroad(
    controller: Controller,
    instance: int = 0,
    env: dict[str, Any] | None = None,
    size: int = 256,
    every: int = 1,
    max_seconds: float | None = None,
    label: str = "",
) -> Episode:
    """One off-road episode of ``controller`` from a chase camera, the top-down map as an inset.

    :param instance: held-out terrain index (eval split, >= 0; the quick profile evaluates 0-99).
    :param env: :class:`rtw.envs.offroad.config.OffroadConfig` overrides (the student's ``config.json`` ``env``).
    :param size: width of the frames (pixels); their height is 3/4 of it.
    :param every: keep one frame per this many control steps (the end is always kept).
    :param max_seconds: stop recording after this much simulated time (s); ``None``: the whole episode.
    :param label: text at the start of each frame's caption.
    """
    from rtw.envs.offroad.config import OffroadConfig
    from rtw.envs.offroad.env import OffroadEnv

    _check_common(size, every, max_seconds)
    if instance < 0:
        raise ValueError(f"off-road held-out terrains are numbered from 0, got --instance {instance}")
    width, height = size, max(1, round(size * 3 / 4))
    inset = max(16, height // 3)  # side of the top-down map in the corner (pixels; rendering only)
    cfg = OffroadConfig.from_overrides(**{**(env or {}), "render_size": inset})
    car = OffroadEnv(cfg, split="eval", instances=[instance])  # as the evaluation's first env plays it
    dt = cfg.control_dt
    prefix = f"{label} | terrain {instance}" if label else f"terrain {instance}"
    camera_yaw: float | None = None

    def frame(text: str) -> np.ndarray:
        nonlocal camera_yaw
        yaw = car.planner_view().pose[5]
        if camera_yaw is None:
            camera_yaw = yaw
        camera_yaw += _CAMERA_YAW_SMOOTHING * math.remainder(yaw - camera_yaw, 2 * math.pi)
        img = car.render_chase(width, height, yaw=camera_yaw)
        small = car.render_rgb()
        img[-small.shape[0] - 2 : -2, -small.shape[1] - 2 : -2] = small
        return _caption(img, text)

    frames: list[np.ndarray] = []
    try:
        obs = car.reset()[0][None]
        controller.reset(1)
        controller.episode_start(0)
        max_steps = int(round(cfg.max_time_s / dt))
        for step in range(max_steps + 1):
            if step % every == 0:
                frames.append(frame(f"{prefix} | {step * dt:.1f} s"))
            if max_seconds is not None and step * dt >= max_seconds - 1e-9:
                return Episode(frames, {"time_s": step * dt, "stopped_early": 1.0}, dt * every)
            views = [getattr(car, controller.view)()] if controller.view else None  # MPPI: the planner view
            obs, _, terminated, truncated, info = car.step(np.asarray(controller.act(obs, views))[0])
            obs = obs[None]
            if terminated or truncated:
                metrics = dict(info["metrics"])
                frames.append(frame(f"{prefix} | {(step + 1) * dt:.1f} s | {_outcome('offroad', metrics)}"))
                return Episode(frames, metrics, dt * every)
    finally:
        car.close()
    raise RuntimeError("the off-road episode did not end within its time limit")  # the env truncates first


def _check_common(size: int, every: int, max_seconds: float | None) -> None:
    if size < 16:
        raise ValueError(f"--size must be >= 16 pixels, got {size}")
    if every < 1:
        raise ValueError(f"--every must be >= 1, got {every}")
    if max_seconds is not None and not max_seconds > 0:
        raise ValueError(f"--seconds must be > 0, got {max_seconds}")


def check_out(path: str | Path) -> Path:
    """``path`` if a GIF can be written there (a ``.gif`` name in an existing folder), else ``ValueError``."""
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"--out {path} is a folder; name a .gif file")
    if path.suffix.lower() not in FORMATS:
        raise ValueError(
            f"--out {path}: rtw video writes .gif files (Pillow); no video encoder for "
            f"{path.suffix or 'a file without a suffix'} (ffmpeg, imageio) is installed with rtw"
        )
    if not path.parent.is_dir():
        raise ValueError(f"--out {path}: folder {path.parent} does not exist")
    return path


def write_gif(
    path: str | Path, frames: Sequence[np.ndarray], fps: float = 10.0, hold_last_s: float = HOLD_LAST_S
) -> Path:
    """Write ``frames`` (RGB ``uint8`` arrays of one shape) as a looping GIF, ``fps`` frames per second,
    the last frame shown ``hold_last_s`` seconds. GIF stores delays in hundredths of a second (and
    Pillow merges identical consecutive frames into one longer frame)."""
    from PIL import Image

    path = check_out(path)
    if not frames:
        raise ValueError("no frames to write")
    if not fps > 0:
        raise ValueError(f"--fps must be > 0, got {fps}")
    if len({f.shape for f in frames}) != 1:
        raise ValueError("frames must all have one shape")
    delay = max(20, round(1000.0 / fps / 10.0) * 10)  # ms; browsers slow delays under 20 ms to 100 ms
    durations = [delay] * (len(frames) - 1) + [max(delay, round(1000.0 * hold_last_s / 10.0) * 10)]
    images = [Image.fromarray(np.asarray(f, dtype=np.uint8)) for f in frames]
    images[0].save(path, save_all=True, append_images=images[1:], duration=durations, loop=0, optimize=True)
    return path


def make_video(
    run: str | Path,
    out: str | Path,
    task: str | None = None,
    instance: int = 0,
    grids: str | Path | None = None,
    cell_size: float = 0.15,
    transpose: bool = False,
    size: int = 256,
    fps: float = 10.0,
    every: int = 1,
    max_seconds: float | None = None,
    seed: int = 0,
) -> dict[str, Any]:
    """Record one episode of ``run`` (:func:`load_driver`) and write it to the GIF ``out``.

    :param instance: the held-out map or terrain, or with ``grids`` the index of the grid in that file.
    :param grids: navigation: a ``.npy`` / ``.npz`` of occupancy grids (:func:`rtw.evaluation.policies.read_grids`).
    :param size: longer side (nav) or width (off-road) of the frames, pixels.
    :param fps: frames per second of the GIF (10 with ``every = 1``: real time).
    :param every: keep one frame per this many control steps.
    :param max_seconds: stop after this much simulated time (s).
    :param seed: MPPI's sampling seed.
    :return: ``{"out", "task", "source", "instance", "grids", "frames", "gif_seconds", "size", "metrics"}``
        (``size``: width, height in pixels; ``metrics``: the episode's, as in ``eval.json``).
    """
    out = check_out(out)
    if not fps > 0:
        raise ValueError(f"--fps must be > 0, got {fps}")
    if instance < 0:
        raise ValueError(f"--instance must be >= 0, got {instance}")
    _check_common(size, every, max_seconds)
    controller, task, env = load_driver(run, task, seed)
    label = MPPI if str(run) == MPPI else _student_label(Path(run))
    if task == "nav":
        grid = None
        if grids is not None:
            from rtw.evaluation.policies import read_grids

            stack = read_grids(grids)
            if instance >= len(stack):
                raise ValueError(f"--instance {instance}: {grids} holds {len(stack)} grids (0 to {len(stack) - 1})")
            grid = stack[instance]
        episode = record_nav(controller, instance, env, grid, cell_size, transpose, size, every, max_seconds, label)
    else:
        if grids is not None:
            raise ValueError("--grids are navigation occupancy grids; the off-road task plays held-out terrains")
        episode = record_offroad(controller, instance, env, size, every, max_seconds, label)
    write_gif(out, episode.frames, fps)
    h, w = episode.frames[0].shape[:2]
    return {
        "out": str(out),
        "task": task,
        "source": str(run),
        "instance": instance,
        "grids": None if grids is None else str(grids),
        "frames": len(episode.frames),
        "gif_seconds": round((len(episode.frames) - 1) / fps + HOLD_LAST_S, 2),
        "size": [w, h],
        "metrics": episode.metrics,
    }


def _student_label(path: Path) -> str:
    """A short name of a student for captions: ``<method> seed<k>`` of a run folder, else the file name."""
    folder = path if path.is_dir() else path.parent
    if folder.name.startswith("seed") and folder.parent.name:
        return f"{folder.parent.name} {folder.name}"
    return path.name
