"""The configs of a training run, in one module that imports neither torch nor Stable-Baselines3.

:class:`RunConfig` is what ``config.json`` holds; it nests :class:`StudentConfig` (Table I,
"Student"), the teacher's :class:`rtw.method.teacher_config.TeacherConfig` (Table I, "Teacher") and
:class:`EvalConfig`. Reading a run folder
(:mod:`rtw.analysis.results`, :mod:`rtw.runs.files`) needs these and nothing heavier.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

from rtw import envs
from rtw.checks import check_types
from rtw.method.teacher_config import TeacherConfig

METHODS = ("er", "rr", "rtw", "schedule", "half", "primary_only")
"""ER: expert weights; RR: uniform random each iteration; RTW: the teacher; schedule: linear
annealing from ``schedule_start`` to ``schedule_end``; half: all weights fixed at 0.5 (a control
separating "adaptive weights" from "auxiliary terms at half scale"); primary_only: all auxiliary
weights 0 (the sparse primary reward alone, a control for whether shaping helps at all)."""


ACTIVATIONS = ("tanh", "relu")
"""The hidden layers' activations a student may take (:attr:`StudentConfig.activation`; their torch classes
are :data:`rtw.method.ppo.ACTIVATION_FNS`: config.py imports no torch)."""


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
    activation: str = "tanh"
    """Hidden layers' activation, ``"tanh"`` (SB3's default) or ``"relu"``."""
    ortho_init: bool = True
    """Orthogonal initialisation of the networks (SB3's default)."""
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
        if self.activation not in ACTIVATIONS:
            raise ValueError(f"student activation must be one of {ACTIVATIONS}, got {self.activation!r}")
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
