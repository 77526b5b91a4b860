"""The paper's own numbers, labels and colours: what every table and figure is set beside.

Wang, Xu, Lu, Xiao, "Reward Training Wheels: Adaptive Auxiliary Rewards for Robotics Reinforcement
Learning": Tables I-III as printed, the Fig. 3 speed-up and Fig. 4 weight-pattern claims, the
success thresholds of the steps-to-threshold claims, and how methods and tasks are named and drawn.
"""

from __future__ import annotations

from typing import Any

from rtw.envs import GYM_TASKS

PAPER = "Wang, Xu, Lu, Xiao: Reward Training Wheels: Adaptive Auxiliary Rewards for Robotics RL"


PAPER_TABLE1: dict[str, dict[str, Any]] = {
    # Table I of the paper ("Hyperparameters for RTW Implementation"): navigation, mobility (offroad).
    "nav": {
        "teacher.learning_rate": 3e-4,
        "teacher.n_epochs": 10,
        "teacher.state_size": 7,
        "teacher.action_size": 3,
        "teacher.n_steps": 10,
        "student.learning_rate": 3e-4,
        "student.n_epochs": 10,
        "student.batch_size": 64,
        "student.n_steps": 256,
        "student.net_arch (policy)": [512, 512],
        "student.net_arch (value)": [512, 512],
        "student.n_envs": 128,
    },
    "offroad": {
        "teacher.learning_rate": 3e-4,
        "teacher.n_epochs": 10,
        "teacher.state_size": 9,
        "teacher.action_size": 4,
        "teacher.n_steps": 2,
        "student.learning_rate": 5e-4,
        "student.n_epochs": 5,
        "student.batch_size": 1500,
        "student.n_steps": 3000,
        "student.net_arch (policy)": [64, 64],
        "student.net_arch (value)": [64, 64],
        "student.n_envs": 5,
    },
}
"""The paper's Table I. ``student.n_steps`` is Table I's "Timesteps/iter", read as SB3's rollout
length per env (see :class:`rtw.runs.config.StudentConfig`)."""


TABLE1_LABELS = {
    "teacher.learning_rate": "Teacher learning rate",
    "teacher.n_epochs": "Teacher PPO epochs",
    "teacher.state_size": "Teacher state size (H(2K+1))",
    "teacher.action_size": "Teacher action size (K)",
    "teacher.n_steps": "Teacher episodes per update",
    "student.learning_rate": "Student learning rate",
    "student.n_epochs": "Student PPO epochs",
    "student.batch_size": "Student batch size",
    "student.n_steps": "Student timesteps/iter (per env)",
    "student.net_arch (policy)": "Policy network",
    "student.net_arch (value)": "Value network",
    "student.n_envs": "Number of environments",
}


PAPER_TABLE2: dict[tuple[str, str], dict[str, tuple[float, float]]] = {
    # Table II of the paper (mean ± std): success in %, times in s, distance in m, speed in m/s, angles in deg.
    ("nav", "er"): {
        "success_rate": (80.32, 1.98),
        "time_s": (6.23, 0.65),
        "dist_to_goal_m": (1.52, 0.19),
        "avg_speed_mps": (1.24, 0.43),
    },
    ("nav", "rr"): {
        "success_rate": (76.15, 2.74),
        "time_s": (6.89, 0.97),
        "dist_to_goal_m": (1.76, 0.37),
        "avg_speed_mps": (1.12, 0.31),
    },
    ("nav", "mppi"): {
        "success_rate": (71.01, 2.21),
        "time_s": (6.10, 1.02),
        "dist_to_goal_m": (1.89, 0.47),
        "avg_speed_mps": (0.91, 0.36),
    },
    ("nav", "rtw"): {
        "success_rate": (82.67, 1.95),
        "time_s": (6.02, 0.86),
        "dist_to_goal_m": (1.37, 0.17),
        "avg_speed_mps": (1.32, 0.28),
    },
    ("offroad", "er"): {
        "success_rate": (34.44, 9.56),
        "time_s": (31.68, 0.83),
        "abs_roll_deg": (5.47, 0.08),
        "abs_pitch_deg": (5.33, 0.06),
    },
    ("offroad", "rr"): {
        "success_rate": (12.22, 6.85),
        "time_s": (30.43, 1.25),
        "abs_roll_deg": (5.16, 0.35),
        "abs_pitch_deg": (5.12, 0.13),
    },
    ("offroad", "mppi"): {
        "success_rate": (53.33, 2.03),
        "time_s": (30.26, 1.54),
        "abs_roll_deg": (5.10, 16.00),
        "abs_pitch_deg": (6.51, 35.39),
    },
    ("offroad", "rtw"): {
        "success_rate": (76.67, 2.72),
        "time_s": (29.39, 0.56),
        "abs_roll_deg": (5.52, 0.17),
        "abs_pitch_deg": (6.06, 0.37),
    },
}
"""Table II of :data:`PAPER`, typed in once from the paper (mean ± std as printed)."""


PAPER_TABLE3: dict[str, dict[str, tuple[float, float]]] = {
    # Table III of the paper: 5 physical trials per policy on a rock testbed (Verti-4-Wheeler).
    "rtw": {"successes": (5, 5), "time_s": (6.05, 0.95), "abs_roll_deg": (4.8, 5.01), "abs_pitch_deg": (7.09, 3.71)},
    "er": {"successes": (2, 5), "time_s": (6.48, 0.58), "abs_roll_deg": (9.12, 7.35), "abs_pitch_deg": (7.33, 4.91)},
    "rr": {"successes": (1, 5), "time_s": (8.68, 2.88), "abs_roll_deg": (7.82, 9.61), "abs_pitch_deg": (8.99, 7.70)},
}
"""Table III of :data:`PAPER` (physical robot); ``successes`` is (successes, trials)."""


THRESHOLDS: dict[str, float] = {"nav": 0.8, "offroad": 0.2, "tiny": 0.5}
"""Success-rate thresholds of the steps-to-threshold claims (fraction of held-out instances).

nav: 80 %, the paper's. offroad: the paper says RTW reaches "the same performance threshold" ~3x
faster than ER but also that ER's success never exceeds ~20 % during training; 20 % is therefore the
highest threshold at which "faster than ER" is defined, and the one used here. tiny: 50 %, for the demo
task only (no paper claim)."""


PAPER_SPEEDUP = {"nav": ("fraction", 0.35), "offroad": ("ratio", 3.0)}
"""Fig. 3 claims: nav "35 % faster than ER" (1 - steps_RTW / steps_ER), offroad "3X faster" (steps_ER /
steps_RTW)."""


PAPER_FIG4 = {
    "progress": "stable (0.45) early, then decreases (to 0.32) in later stages",
    "tilt": "inverted U: increases (0.47 to 0.55), then decreases (to 0.42)",
    "speed": "increases (0.52 to 0.65) in the latter half of training",
    "stall": "increases (0.53 to 0.65) in the latter half of training",
}
"""The off-road weight pattern of the paper's Fig. 4 (section IV-A, "Auxiliary Weights Evolution")."""


METHOD_ORDER = ("er", "rr", "mppi_local", "mppi", "rtw", "schedule", "half", "primary_only", "heuristic")


PAPER_MPPI_STAND_IN = {"nav": "mppi_local", "offroad": "mppi"}
"""Which of our MPPI planners is set beside the paper's MPPI row, per task. The paper's navigation MPPI
is a local planner that sees what the robot's lidar sees (its weakest method there); ours is
``mppi_local`` (:mod:`rtw.mppi.local`), and the privileged ``mppi`` (whole map) is a row of its own. Off
road there is one MPPI, on the whole heightfield."""


def paper_method(task: str, method: str) -> str | None:
    """The paper's Table II method that our ``method`` is compared with on ``task`` (``None``: none)."""
    if method in ("mppi", "mppi_local"):
        return "mppi" if PAPER_MPPI_STAND_IN.get(task) == method else None
    return method


def our_method(task: str, paper: str) -> str:
    """Our method that stands for the paper's Table II method ``paper`` on ``task``."""
    return PAPER_MPPI_STAND_IN.get(task, paper) if paper == "mppi" else paper


METHOD_LABELS = {
    "er": "ER",
    "rr": "RR",
    "mppi": "MPPI (privileged)",
    "mppi_local": "MPPI (lidar only)",
    "rtw": "RTW",
    "schedule": "Schedule",
    "half": "Half (w=0.5)",
    "primary_only": "Primary only (w=0)",
    "heuristic": "Straight at goal, best fixed speed (no learning)",
}


METHOD_COLORS = {
    "er": "tab:blue",
    "rr": "tab:orange",
    "mppi": "tab:gray",
    "mppi_local": "black",
    "rtw": "tab:red",
    "schedule": "tab:green",
    "half": "tab:purple",
    "primary_only": "tab:olive",
    "heuristic": "tab:brown",
}


PAPER_TASKS = ("nav", "offroad")


TASK_LABELS = {
    "nav": "Confined-space navigation",
    "offroad": "Off-road mobility",
    "tiny": "Tiny corridor (demo)",
    **{name: task.label or task.gym_id for name, task in GYM_TASKS.items()},
}


# (metric, column header, factor applied for display, "up" if higher is better)
TABLE2_METRICS: dict[str, list[tuple[str, str, float, str]]] = {
    "nav": [
        ("success_rate", "Success (%)", 100.0, "up"),
        ("time_s", "Time (s)", 1.0, "down"),
        ("dist_to_goal_m", "Dist. to goal (m)", 1.0, "down"),
        ("avg_speed_mps", "Avg. speed (m/s)", 1.0, "up"),
    ],
    "offroad": [
        ("success_rate", "Success (%)", 100.0, "up"),
        ("time_s", "Time (s)", 1.0, "down"),
        ("abs_roll_deg", "Abs. roll (deg)", 1.0, "down"),
        ("abs_pitch_deg", "Abs. pitch (deg)", 1.0, "down"),
    ],
    "tiny": [
        ("success_rate", "Success (%)", 100.0, "up"),
        ("time_s", "Time (s)", 1.0, "down"),
        ("dist_to_goal_m", "Dist. to goal (m)", 1.0, "down"),
    ],
}


GYM_METRICS = [
    ("primary_return", "Primary return", 1.0, "up"),
    ("env_return", "Env return (the profile's env reward, w = 1)", 1.0, "up"),
    ("distance_m", "Distance (m)", 1.0, "up"),
    ("success_rate", "Reached the time limit (%)", 100.0, "up"),
]
"""The columns of a Gymnasium task (:mod:`rtw.envs.gym_tasks`): returns over held-out episodes, distance
travelled, and the share of episodes that did not terminate early (for a walker: did not fall)."""
TABLE2_METRICS.update({name: GYM_METRICS for name in GYM_TASKS})


DEFAULT_METRICS = [("success_rate", "Success (%)", 100.0, "up"), ("time_s", "Time (s)", 1.0, "down")]


def task_metrics(task: str) -> list[tuple[str, str, float, str]]:
    return TABLE2_METRICS.get(task, DEFAULT_METRICS)
