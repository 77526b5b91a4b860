"""The RTW teacher's hyperparameters (Table I, "Teacher"), beside the teacher (:mod:`rtw.method.teacher`) but
in a module of their own that imports neither torch nor Stable-Baselines3, so that reading a run's
``config.json`` stays light.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from rtw.checks import check_types

TEACHER_REWARDS = ("primary_per_step", "primary_per_episode", "success_rate")
HOLD_REWARDS = ("level", "change")


@dataclass
class TeacherConfig:
    """Hyperparameters of the RTW teacher (Table I, "Teacher"); see :mod:`rtw.method.teacher` for the choices."""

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
    hold_iterations: int = 1
    """Beyond the paper (1: Algorithm 1): one teacher decision per this many student iterations, its weights
    held for all of them, so that a decision acts on the student ``k`` times before it is rewarded. The
    decision's reward is read at the first iteration after the hold (``reward_lag`` 1 at the level of
    decisions); the teacher's state is the last iteration's."""
    hold_reward: str = "level"
    """With holds: ``"level"``, the teacher reward of the first iteration after the hold (1 iteration:
    the paper's); ``"change"``, that minus the teacher reward of the hold's first iteration (collected
    before the held weights trained the student), i.e. the change in success the hold brought."""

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
        if self.hold_iterations < 1:
            raise ValueError(f"teacher hold_iterations must be >= 1, got {self.hold_iterations}")
        if self.hold_reward not in HOLD_REWARDS:
            raise ValueError(f"teacher hold_reward must be one of {HOLD_REWARDS}, got {self.hold_reward!r}")
        if self.reward_lag == 0 and (self.hold_iterations > 1 or self.hold_reward != "level"):
            raise ValueError("teacher hold_iterations > 1 and hold_reward 'change' need reward_lag = 1")
