"""Confined-space navigation (paper, section IV-A): a lidar robot crosses BARN-style maps.

:class:`NavigationVecEnv` is a Stable-Baselines3 ``VecEnv`` that steps all environments at once in
NumPy (the only per-env Python code runs at resets and when building the ``info`` dicts SB3 needs).
The robot is a Clearpath-Jackal-sized differential drive (0.42 m x 0.33 m rectangle), commanded with
``v in [0, v_max]`` m/s and ``omega in [-omega_max, omega_max]`` rad/s every ``control_dt`` s. Its
2-D lidar spans 270 degrees centred on the heading, ``n_beams`` beams, ranges clipped at ``range_max_m``.

Lidar: exact ray casting on the map's square cells (:mod:`rtw.envs.navigation.lidar`).

Collision: the footprint rectangle against every occupied square near the robot, by the separating
axis theorem (exact), at ``collision_substeps`` points along each control period
(:mod:`rtw.envs.navigation.footprint`).

Reward terms (``info["reward_<term>"]``, coefficients in :class:`NavConfig`; ER = their sum):

- ``goal``: +20 on the step the robot centre comes within ``goal_radius_m`` of the goal without a
  collision (episode ends, success).
- ``collision``: -2 on the step the footprint touches an obstacle (episode ends).
- ``progress``: +2 per metre the distance to the goal decreased this step (negative when it grows);
  it telescopes, so it cannot be farmed by moving back and forth.
- ``safety``: +1 per metre of *new* progress (the distance to the goal falling below its best value so
  far in the episode) made while the robot centre is at least ``safety_distance_m`` from every
  obstacle.
  Why per metre and not per second: a per-second bonus (+1 x control_dt per step) is worth ~10 at gamma = 0.99
  over a 40 s episode, as much as the goal, and teaches the robot to loiter in open space; a tiny
  per-step bonus (0.01) is dominated by the progress term and the robot learns to rush and crash. Tied
  to new progress, the safety bonus is bounded by ``safety_coef x`` the start-goal distance (8 per
  episode at most), cannot be collected by standing still or oscillating, and still pays the robot
  to make its progress along routes that keep a margin. ``safety_mode="time"`` selects the plain
  per-second form (``safety_coef x control_dt`` per safe step) for comparison. Measured (PPO [64, 64],
  64 envs x 128 steps, 72 beams, 5 min on a shared 2-core machine, one seed each): 81 % held-out
  success with the per-metre form, 83 % with the per-second form, so on maps with a guaranteed
  clearance the loitering reported for the per-second form did not appear; the per-metre form is kept
  as the default because it is bounded and cannot be farmed by any policy.

Episode metrics (``info["metrics"]`` at episode end): :data:`METRICS`.

The package: ``config`` (:class:`NavConfig`, the reward terms, the metrics), ``maps`` (the BARN-style maps,
train and held-out), ``gridpaths`` (8-connected grid shortest paths), ``lidar``, ``footprint``, ``view``
(:class:`NavPlannerView` and :class:`NavSensorView`, what MPPI may see), ``vec_env``
(:class:`NavigationVecEnv`, :func:`make_vec`), ``gym_env`` (:class:`NavigationEnv`, one robot as a
``gymnasium.Env``) and ``render`` (a top-down picture).
"""

from rtw.envs.navigation.config import EVAL_INSTANCES, METRICS, REWARD_SPEC, NavConfig
from rtw.envs.navigation.footprint import footprint_hits
from rtw.envs.navigation.gym_env import NavigationEnv
from rtw.envs.navigation.lidar import cast_rays, map_ranges
from rtw.envs.navigation.vec_env import NavigationVecEnv, make_vec
from rtw.envs.navigation.view import NavPlannerView, NavSensorView

__all__ = [
    "EVAL_INSTANCES",
    "METRICS",
    "REWARD_SPEC",
    "NavConfig",
    "NavPlannerView",
    "NavSensorView",
    "NavigationEnv",
    "NavigationVecEnv",
    "cast_rays",
    "footprint_hits",
    "make_vec",
    "map_ranges",
]
