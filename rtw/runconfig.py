"""The configs of a training run, in one module that imports neither torch nor Stable-Baselines3.

:class:`RunConfig` is what ``config.json`` holds; it nests :class:`StudentConfig` (Table I,
"Student"), :class:`TeacherConfig` (Table I, "Teacher") and :class:`EvalConfig`. Reading a run folder
(:mod:`rtw.results`, :mod:`rtw.runfiles`) needs these and nothing heavier.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

from rtw import envs
from rtw.config import check_types

METHODS = ("er", "rr", "rtw", "schedule", "half", "primary_only")
"""ER: expert weights; RR: uniform random each iteration; RTW: the teacher; schedule: linear
annealing from ``schedule_start`` to ``schedule_end``; half: all weights fixed at 0.5 (a control
separating "adaptive weights" from "auxiliary terms at half scale"); primary_only: all auxiliary
weights 0 (the sparse primary reward alone, a control for whether shaping helps at all)."""


@dataclass
class StudentConfig:
    """The student's PPO (Table I, "Student"). ``n_steps`` is SB3's rollout length per env."""

    learning_rate: float = 3e-4
    """Adam step size."""
    n_steps: int = 256
    """Steps per env per iteration (Table I "timesteps/iter")."""
    batch_size: int = 64
    """PPO minibatch size."""
    n_epochs: int = 10
    """PPO epochs per iteration."""
    n_envs: int = 8
    """Parallel environments."""
    net_arch: list[int] = field(default_factory=lambda: [64, 64])
    """Hidden layers of both the policy and the value network."""
    gamma: float = 0.99
    """Discount per control step."""
    gae_lambda: float = 0.95
    """GAE lambda."""
    clip_range: float = 0.2
    """PPO clip range."""
    ent_coef: float = 0.0
    """Entropy bonus."""
    vf_coef: float = 0.5
    """Value loss weight."""
    max_grad_norm: float = 0.5
    """Gradient clipping."""
    log_std_init: float = 0.0
    """Initial log std of the Gaussian policy."""
    normalize_reward: bool = False
    """Wrap the shaped reward in ``VecNormalize(norm_reward=True)`` (for +1000 goal bonuses)."""
    normalize_obs: bool = False
    """Normalise observations with running statistics (``VecNormalize(norm_obs=True)``); the
    statistics are saved in the checkpoint and applied, frozen, in evaluation."""
    vec: str = "dummy"
    """``"dummy"`` (one process) or ``"subproc"`` (one process per env; PyBullet tasks only)."""
    clip_reward: float = 10.0
    """``VecNormalize``'s bound on the normalised reward (SB3's default 10); with a +1000 goal bonus
    the default clips the goal step (off-road: ~390 raw of the 1000 reach the student)."""

    def __post_init__(self) -> None:
        check_types(self, "student ")
        for name in ("n_steps", "batch_size", "n_epochs", "n_envs"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"student {name} must be >= 1, got {getattr(self, name)}")
        if self.learning_rate <= 0:
            raise ValueError(f"student learning_rate must be > 0, got {self.learning_rate}")
        if self.batch_size > self.n_steps * self.n_envs:
            raise ValueError(
                f"student batch_size {self.batch_size} exceeds the rollout size "
                f"n_steps * n_envs = {self.n_steps * self.n_envs}"
            )
        if self.vec not in ("dummy", "subproc"):
            raise ValueError(f"student vec must be 'dummy' or 'subproc', got {self.vec!r}")
        if not self.clip_reward > 0:
            raise ValueError(f"student clip_reward must be > 0, got {self.clip_reward}")


@dataclass
class EvalConfig:
    """Evaluation during and after training (deterministic policy, held-out instances)."""

    every_iterations: int = 10
    """Periodic evaluation period in iterations (0 disables it)."""
    periodic_instances: int = 20
    """Held-out instances used by the periodic evaluation (the first ones of the eval split)."""
    final_instances: int = 100
    """Held-out instances of the final evaluation (``eval.json``)."""
    max_envs: int = 100
    """At most this many envs evaluate in parallel (PyBullet tasks: keep small)."""

    def __post_init__(self) -> None:
        check_types(self, "eval ")


SEED_MAX = 2**32 - 1
"""The largest seed of a run: NumPy's global seed (which SB3 sets) takes no more."""
TEACHER_REWARDS = ("primary_per_step", "primary_per_episode", "success_rate")


@dataclass
class TeacherConfig:
    """Hyperparameters of the RTW teacher (Table I, "Teacher"); see :mod:`rtw.teacher` for the choices."""

    learning_rate: float = 3e-4
    """Adam step size of the teacher's PPO."""
    n_epochs: int = 10
    """PPO epochs per teacher update."""
    n_steps: int = 10
    """Teacher transitions (student iterations) per update: Table I "episodes per update"."""
    batch_size: int | None = None
    """Minibatch size; ``None`` = one minibatch of ``n_steps``."""
    history: int = 1
    """H: number of past iterations in the state (state size ``H * (2K + 1)``)."""
    gamma: float = 0.9
    """Teacher discount per student iteration."""
    gae_lambda: float = 0.95
    """GAE lambda of the teacher."""
    log_std_init: float = -1.0
    """Initial log std of the teacher's Gaussian action (in the [-1, 1] action space)."""
    initial_weight: float = 0.5
    """Mean weight of the untrained teacher, in [0, 1] (the bias of its action layer, ``a = 2 w - 1``;
    the action layer's weights start near 0). 1.0 starts from the expert weights."""
    net_arch: list[int] = field(default_factory=lambda: [64, 64])
    """Hidden layers of the teacher's policy and value networks."""
    ent_coef: float = 0.0
    """Entropy bonus of the teacher's PPO."""
    clip_range: float = 0.2
    """PPO clip range."""
    normalize_advantage: bool = False
    """Normalise advantages per minibatch (off: the minibatch is tiny)."""
    reward: str = "primary_per_episode"
    """Teacher reward: one of ``TEACHER_REWARDS``."""
    reward_scale: float = 1.0
    """Fixed factor applied to the teacher reward (e.g. 1 / primary bonus)."""
    reward_lag: int = 1
    """0: credit ``w_t`` with iteration ``t``'s primary reward; 1: with iteration ``t + 1``'s."""
    state_scale: float = 1.0
    """Factor applied to the reward entries ``(p, r)`` of the state; the state is clipped to ±10."""
    episode_length: int | None = None
    """Teacher episode length in iterations; ``None`` = one continuing episode for the whole run."""
    center_weights: bool = False
    """Beyond the paper: hold ``w - 0.5`` instead of ``w`` in the state. The weights are then no
    always-positive input the critic can use as a bias while it learns a positive return, which
    makes ``V`` rise with ``w`` and, through the bootstrap ``γ V(s_t+1)`` (``s_t+1`` holds
    ``w_t``), credits larger weights whatever the reward (docs/decisions.md, "The teacher's drift")."""

    def __post_init__(self) -> None:
        check_types(self, "teacher ")
        if self.reward not in TEACHER_REWARDS:
            raise ValueError(f"teacher reward must be one of {TEACHER_REWARDS}, got {self.reward!r}")
        if self.reward_lag not in (0, 1):
            raise ValueError(f"teacher reward_lag must be 0 or 1, got {self.reward_lag}")
        for name in ("n_steps", "n_epochs", "history"):
            if getattr(self, name) < 1:
                raise ValueError(f"teacher {name} must be >= 1, got {getattr(self, name)}")
        if self.batch_size is not None and not 1 <= self.batch_size <= self.n_steps:
            raise ValueError(f"teacher batch_size must be in [1, n_steps={self.n_steps}], got {self.batch_size}")
        if self.episode_length is not None and self.episode_length < 1:
            raise ValueError(f"teacher episode_length must be >= 1 or None, got {self.episode_length}")
        if not (0.0 <= self.gamma <= 1.0 and 0.0 <= self.gae_lambda <= 1.0):
            raise ValueError("teacher gamma and gae_lambda must lie in [0, 1]")
        if self.learning_rate <= 0:
            raise ValueError(f"teacher learning_rate must be > 0, got {self.learning_rate}")
        if not 0.0 <= self.initial_weight <= 1.0:
            raise ValueError(f"teacher initial_weight must lie in [0, 1], got {self.initial_weight}")


@dataclass
class RunConfig:
    """Everything that defines one training run (the resolved config written to ``config.json``)."""

    task: str = "tiny"
    """Task name (see :data:`rtw.envs.TASKS`)."""
    method: str = "rtw"
    """Weight source (see :data:`METHODS`)."""
    seed: int = 0
    """Seed of the student, the envs and the weight source."""
    total_timesteps: int = 20_000
    """Student environment steps (rounded up to whole iterations)."""
    student: StudentConfig = field(default_factory=StudentConfig)
    teacher: TeacherConfig = field(default_factory=TeacherConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)
    env: dict[str, Any] = field(default_factory=dict)
    """Overrides of the task's config dataclass for training and evaluation."""
    fixed_weights: list[float] | None = None
    """ER method: the fixed weights, one per auxiliary term in [0, 1] (default: the task's expert
    weights); the weight-landscape profiles (``rtw/profiles/landscape/``) set it."""
    schedule_start: list[float] | None = None
    """Schedule method: first weights (default: expert weights)."""
    schedule_end: list[float] | None = None
    """Schedule method: final weights (default: zeros, the training wheels removed)."""
    schedule_fraction: float = 1.0
    """Schedule method: fraction of the run over which the weights ramp."""
    checkpoint_every: int = 10
    """Iterations between checkpoints."""
    torch_threads: int = 1
    """``torch.set_num_threads`` for this run (a sweep runs one run per core)."""

    def __post_init__(self) -> None:
        if isinstance(self.student, dict):
            self.student = StudentConfig(**self.student)
        if isinstance(self.teacher, dict):
            self.teacher = TeacherConfig(**self.teacher)
        if isinstance(self.eval, dict):
            self.eval = EvalConfig(**self.eval)
        check_types(self)
        if self.method not in METHODS:
            raise ValueError(f"unknown method {self.method!r}; known methods are {METHODS}")
        if self.task not in envs.TASKS:
            raise ValueError(f"unknown task {self.task!r}; known tasks are {sorted(envs.TASKS)}")
        if not 0 <= self.seed <= SEED_MAX:
            raise ValueError(f"seed must be in [0, 2**32 - 1 = {SEED_MAX}], got {self.seed}")
        if self.total_timesteps < 1:
            raise ValueError(f"total_timesteps must be >= 1, got {self.total_timesteps}")
        if self.checkpoint_every < 1:
            raise ValueError(f"checkpoint_every must be >= 1, got {self.checkpoint_every}")
        if self.fixed_weights is not None and self.method != "er":
            raise ValueError(f"fixed_weights is a setting of the 'er' method, not of {self.method!r}")
        if not 0 < self.schedule_fraction <= 1:
            raise ValueError(f"schedule_fraction must be in (0, 1], got {self.schedule_fraction}")

    @property
    def iteration_steps(self) -> int:
        return self.student.n_steps * self.student.n_envs

    @property
    def n_iterations(self) -> int:
        return -(-self.total_timesteps // self.iteration_steps)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)
