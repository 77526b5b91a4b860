"""Gymnasium environments that report their reward terms in ``info``, as RTW tasks, by naming them.

Gymnasium's MuJoCo v5 environments report every term of their reward on every step
(``info["reward_forward"]``, ``info["reward_ctrl"]``, ...), each already multiplied by the env's own
coefficient, and their reward is the sum of the terms: RTW's convention (:mod:`rtw.method.rewards`). Such an
env becomes a task of :data:`rtw.envs.TASKS` by one entry of :data:`GYM_TASKS`:

===============  ==================  =======  ==============  ==========================================
task             Gymnasium id        primary  auxiliary       ``make`` kwargs (``[<task>.env]``)
===============  ==================  =======  ==============  ==========================================
``walker``       ``Walker2d-v5``     forward  ctrl, survive   ``Walker2dEnv`` args, ``max_episode_steps``
``halfcheetah``  ``HalfCheetah-v5``  forward  ctrl            ``HalfCheetahEnv`` args, ``max_episode_steps``
===============  ==================  =======  ==============  ==========================================

ER is the env's own reward (every ``w = 1``); ``primary_only`` keeps the primary term alone (``w = 0``).
Another env is one more line, ``name: GymTask("Hopper-v5", "forward", ("ctrl", "survive"))``; ``key_map``
names the ``info`` key of a term that is not ``reward_<term>``. The env's package (``mujoco`` here, the
``mujoco`` extra of ``pyproject.toml``) is imported only when a task env is made or checked.

- **Instances and splits.** An instance is an episode's reset seed. Training env ``i`` of a run of seed
  ``s`` is reset once with a seed drawn from ``(s, i)`` in ``[0, 2**31)`` and then continues its own
  random stream; held-out instance ``k`` is the episode reset with seed ``EVAL_SEED_BASE + k``
  (``2**31 + k``): the two seed ranges are disjoint. With ``instances``, env ``i`` plays
  ``instances[i], instances[i + n_envs], ...`` in turn, each from its own seed (what evaluation does).
  The seed a caller passes to ``reset`` (SB3 seeds its envs so) is ignored: the split decides.
- **Episode metrics** (``info["metrics"]`` at an episode's end; :func:`rtw.evaluation.protocol.summarize` averages
  them): ``success`` (the episode reached the time limit without terminating: the walker did not fall;
  always 1 for envs that never terminate), ``time_s``, ``n_steps``, ``env_return`` (the env's own reward
  summed: ER's return), ``primary_return`` (the primary term summed), ``return_<term>`` for every term,
  ``distance_m`` (change of ``info["x_position"]`` from reset to the end) and ``avg_speed_mps``.
- **Resume.** The vec env's ``state_dict()`` holds every env's episode in progress (the wrapper's sums and
  seed counter, the time limit's step count, the env's random stream and, for a MuJoCo env, the simulator's
  whole integration state, ``mj_getState(mjSTATE_INTEGRATION)``), so that a run resumed from a checkpoint
  continues its episodes step for step as the uninterrupted run does.
- **Overrides** (``rtw.envs.make(..., **overrides)``, a profile's ``[<task>.env]``): the env
  constructor's keyword arguments (Walker2d: ``forward_reward_weight``, ``ctrl_cost_weight``,
  ``healthy_reward``, ``terminate_when_unhealthy``, ...) and ``max_episode_steps`` (Gymnasium's time
  limit, 1000 for both); an unknown name raises ``TypeError`` listing the known ones.
"""

from __future__ import annotations

import copy
import functools
import inspect
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np

from rtw.checks import check_names
from rtw.method.rewards import RewardSpec

if TYPE_CHECKING:  # importing SB3 loads torch: ``import rtw.envs`` stays light
    from stable_baselines3.common.vec_env import VecEnv

EVAL_SEED_BASE = 2**31
"""Held-out instance ``k`` is the episode reset with seed ``EVAL_SEED_BASE + k``; training seeds lie below."""
TIME_LIMIT_KEY = "max_episode_steps"
"""The one override that is not the env constructor's: Gymnasium's ``TimeLimit``."""


class MissingDependency(ImportError, ValueError):
    """A Gymnasium task's env package is not installed (a ``ValueError`` too, so the CLI names it)."""


@dataclass(frozen=True)
class GymTask:
    """A Gymnasium env that reports its reward terms in ``info``, as an RTW task.

    It exposes what a task module of :data:`rtw.envs.TASKS` exposes: ``REWARD_SPEC``, ``METRICS``,
    ``EVAL_INSTANCES`` and ``make_vec(...)``.

    :param gym_id: the Gymnasium id (``"Walker2d-v5"``).
    :param primary: the primary term (``info["reward_<primary>"]`` unless ``key_map`` says otherwise).
    :param auxiliary: the auxiliary terms, in the order of the weight vector.
    :param key_map: term -> ``info`` key, for terms not reported as ``reward_<term>``.
    :param position_key: the ``info`` key of the position whose change is ``distance_m`` (``None``: none).
    :param eval_instances: size of the full held-out set (seeds ``EVAL_SEED_BASE + 0 ...``).
    :param label: the task's name in tables and figures.
    """

    gym_id: str
    primary: str
    auxiliary: tuple[str, ...]
    key_map: Mapping[str, str] = field(default_factory=dict)
    position_key: str | None = "x_position"
    eval_instances: int = 1000
    label: str = ""

    @property
    def REWARD_SPEC(self) -> RewardSpec:  # the names every task module exposes
        """The task's terms; the expert weights are all ones: the env's own reward."""
        return RewardSpec(self.primary, tuple(self.auxiliary), key_map=dict(self.key_map))

    @property
    def METRICS(self) -> tuple[str, ...]:
        """The names of ``info["metrics"]`` at an episode's end."""
        terms = tuple(f"return_{t}" for t in self.REWARD_SPEC.terms)
        head = ("success", "time_s", "primary_return", "env_return", "distance_m", "avg_speed_mps", "n_steps")
        return (*head, *terms)

    @property
    def EVAL_INSTANCES(self) -> int:
        return self.eval_instances

    def env_class(self) -> type:
        """The env's class (imports its package, e.g. ``mujoco``)."""
        from gymnasium.envs.registration import load_env_creator

        try:
            creator = load_env_creator(gym.spec(self.gym_id).entry_point)
        except (ImportError, gym.error.DependencyNotInstalled) as exc:
            raise MissingDependency(
                f"{self.gym_id} cannot be made: {exc} (Gymnasium's MuJoCo envs need rtw's mujoco extra: "
                "pip install -e '.[mujoco]'; make setup installs it)"
            ) from exc
        return creator

    def defaults(self) -> dict[str, Any]:
        """Every override this task takes, with its default."""
        params = inspect.signature(self.env_class().__init__).parameters.values()
        skip = (inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD)
        out = {p.name: p.default for p in params if p.name != "self" and p.kind not in skip}
        out.update(gym.spec(self.gym_id).kwargs)
        out[TIME_LIMIT_KEY] = gym.spec(self.gym_id).max_episode_steps
        return out

    def config(self, **overrides: Any) -> dict[str, Any]:
        """:meth:`defaults` with ``overrides`` laid on them; an unknown name raises ``TypeError`` naming the
        known ones, a value the env refuses ``ValueError`` (the env is built once, then closed)."""
        known = self.defaults()
        check_names(overrides, known, f"{self.gym_id} make() kwargs")
        try:
            self._make_env(overrides).close()
        except MissingDependency:
            raise
        except (TypeError, ValueError, AssertionError, OSError) as exc:
            raise ValueError(f"{self.gym_id} refuses {overrides}: {exc}") from exc
        return {**known, **overrides}

    def _make_env(self, overrides: Mapping[str, Any]) -> gym.Env:
        self.env_class()  # a missing package: MissingDependency naming it
        return gym.make(self.gym_id, **overrides)

    def make_vec(
        self, n_envs: int, seed: int, split: str = "train", instances: Sequence[int] | None = None, **overrides: Any
    ) -> VecEnv:
        """``n_envs`` copies of the env in one ``DummyVecEnv``, each seeded as the module docstring says."""
        from stable_baselines3.common.vec_env import DummyVecEnv

        check_names(overrides, self.defaults(), f"{self.gym_id} make() kwargs")
        base = EVAL_SEED_BASE if split == "eval" else 0
        if instances is not None:
            instances = [int(k) for k in instances]
            if len(instances) < n_envs:
                raise ValueError(f"{len(instances)} instances for {n_envs} envs")
            if any(not 0 <= k < EVAL_SEED_BASE for k in instances):
                raise ValueError(f"instances must lie in [0, 2**31), got {instances}")
        plans = [
            [base + k for k in instances[i::n_envs]] if instances is not None else [base + stream_seed(seed, i)]
            for i in range(n_envs)
        ]
        return _resumable(DummyVecEnv)([_EnvFactory(self, dict(overrides), p, instances is not None) for p in plans])


def stream_seed(seed: int, index: int) -> int:
    """The first reset seed of training env ``index`` of a run of seed ``seed``, in ``[0, 2**31)``."""
    return int(np.random.SeedSequence([int(seed), int(index)]).generate_state(1)[0]) % EVAL_SEED_BASE


@dataclass(frozen=True)
class _EnvFactory:
    """Builds one env of :meth:`GymTask.make_vec` (picklable, for process-based vec envs too)."""

    task: GymTask
    overrides: dict[str, Any]
    seeds: list[int]
    every_episode: bool

    def __call__(self) -> gym.Env:
        return TermEpisodes(self.task._make_env(self.overrides), self.task, self.seeds, self.every_episode)


class TermEpisodes(gym.Wrapper):
    """Seeds the episodes of one env (see the module docstring) and sums their reward terms, writing
    ``info["metrics"]`` and ``info["is_success"]`` at each episode's end.

    :param seeds: the reset seeds, played in turn (cycling) when ``every_episode``; else only the first
        reset is seeded and the env's random stream goes on from there.
    """

    STATE = ("_next", "_sums", "_env_return", "_steps", "_x0")
    """The attributes of an episode in progress (saved for resume)."""

    def __init__(self, env: gym.Env, task: GymTask, seeds: Sequence[int], every_episode: bool) -> None:
        super().__init__(env)
        self.task, self.spec_terms = task, task.REWARD_SPEC
        self._keys = [self.spec_terms.info_key(t) for t in self.spec_terms.terms]
        self._seeds, self._every, self._next = list(seeds), every_episode, 0
        self._dt = float(getattr(env.unwrapped, "dt", float("nan")))
        self._sums = np.zeros(len(self._keys))
        self._env_return, self._steps, self._x0 = 0.0, 0, float("nan")

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[Any, dict]:
        chosen = None
        if self._every or self._next == 0:
            chosen = self._seeds[self._next % len(self._seeds)]
            self._next += 1
        obs, info = self.env.reset(seed=chosen, options=options)
        self._sums[:] = 0.0
        self._env_return, self._steps = 0.0, 0
        self._x0 = self._position(info)
        return obs, info

    def _position(self, info: Mapping[str, Any]) -> float:
        key = self.task.position_key
        return float(info[key]) if key is not None and key in info else float("nan")

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._steps += 1
        self._env_return += float(reward)
        self._sums += [float(info[k]) for k in self._keys]
        if terminated or truncated:
            info = dict(info)
            success = bool(truncated and not terminated)
            distance = self._position(info) - self._x0
            time_s = self._steps * self._dt
            metrics = {
                "success": float(success),
                "time_s": time_s,
                "primary_return": float(self._sums[0]),
                "env_return": self._env_return,
                "distance_m": distance,
                "avg_speed_mps": distance / time_s if time_s > 0 else float("nan"),
                "n_steps": float(self._steps),
            }
            metrics.update({f"return_{t}": float(v) for t, v in zip(self.spec_terms.terms, self._sums, strict=True)})
            info["is_success"], info["metrics"] = success, metrics
        return obs, reward, terminated, truncated, info


def _env_state(env: gym.Env) -> dict[str, Any]:
    """One env's episode in progress (see the module docstring, "Resume")."""
    state: dict[str, Any] = {"rng": env.unwrapped.np_random.bit_generator.state}
    layer = env
    while isinstance(layer, gym.Wrapper):
        if isinstance(layer, TermEpisodes):
            state["terms"] = {k: copy.deepcopy(getattr(layer, k)) for k in TermEpisodes.STATE}
        elif isinstance(layer, gym.wrappers.TimeLimit):
            state["elapsed_steps"] = layer._elapsed_steps
        elif isinstance(layer, gym.wrappers.OrderEnforcing):
            state["has_reset"] = layer._has_reset
        layer = layer.env
    sim = _mujoco_parts(env)
    if sim is not None:
        mujoco, model, data = sim
        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        buf = np.empty(mujoco.mj_stateSize(model, spec))
        mujoco.mj_getState(model, data, buf, spec)
        state["mujoco"] = buf
    return state


def _load_env_state(env: gym.Env, state: Mapping[str, Any]) -> None:
    env.unwrapped.np_random.bit_generator.state = state["rng"]
    layer = env
    while isinstance(layer, gym.Wrapper):
        if isinstance(layer, TermEpisodes):
            for k, v in state["terms"].items():
                setattr(layer, k, copy.deepcopy(v))
        elif isinstance(layer, gym.wrappers.TimeLimit):
            layer._elapsed_steps = state["elapsed_steps"]
        elif isinstance(layer, gym.wrappers.OrderEnforcing):
            layer._has_reset = state["has_reset"]
        elif isinstance(layer, gym.wrappers.PassiveEnvChecker):  # its checks ran before the checkpoint
            layer.checked_reset = layer.checked_step = layer.checked_data_reuse = True
            layer._previous_data = None
        layer = layer.env
    sim = _mujoco_parts(env)
    if (sim is None) != ("mujoco" not in state):
        raise ValueError("the env state and the env disagree on whether it is a MuJoCo env")
    if sim is not None:
        mujoco, model, data = sim
        if len(state["mujoco"]) != mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_INTEGRATION):
            raise ValueError("the MuJoCo state saved is not of this env's model")
        mujoco.mj_setState(model, data, np.asarray(state["mujoco"], float), mujoco.mjtState.mjSTATE_INTEGRATION)


def _mujoco_parts(env: gym.Env) -> tuple[Any, Any, Any] | None:
    """``(mujoco, model, data)`` of a Gymnasium MuJoCo env, else ``None``."""
    base = env.unwrapped
    if not (hasattr(base, "model") and hasattr(base, "data")):
        return None
    import mujoco

    return (mujoco, base.model, base.data) if isinstance(base.data, mujoco.MjData) else None


@functools.cache
def _resumable(base: type) -> type:
    """``base`` (SB3's ``DummyVecEnv``, imported late) with ``state_dict`` / ``load_state_dict`` of its envs."""

    class ResumableVecEnv(base):
        """A ``DummyVecEnv`` of :class:`TermEpisodes` envs whose episodes in progress can be saved and restored."""

        def state_dict(self) -> dict[str, Any]:
            """Every env's episode in progress, for exact resume (module docstring, "Resume")."""
            return {"num_envs": self.num_envs, "envs": [_env_state(e) for e in self.envs]}

        def load_state_dict(self, state: Mapping[str, Any]) -> None:
            """Restore a :meth:`state_dict` of a vec env made with the same arguments."""
            if state["num_envs"] != self.num_envs:
                raise ValueError(f"env state of {state['num_envs']} envs cannot load into {self.num_envs} envs")
            for env, s in zip(self.envs, state["envs"], strict=True):
                _load_env_state(env, s)

    return ResumableVecEnv


GYM_TASKS: dict[str, GymTask] = {
    "walker": GymTask("Walker2d-v5", "forward", ("ctrl", "survive"), label="Walker2d-v5 (Gymnasium MuJoCo)"),
    "halfcheetah": GymTask("HalfCheetah-v5", "forward", ("ctrl",), label="HalfCheetah-v5 (Gymnasium MuJoCo)"),
}
"""Task name -> the Gymnasium env and its terms. A new entry is a task everywhere (``rtw train --task``,
profiles, sweeps, evaluation, the report)."""
