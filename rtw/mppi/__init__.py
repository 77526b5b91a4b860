"""Model Predictive Path Integral control (MPPI), batched in NumPy, and the two tasks' MPPI baselines.

:class:`MPPI` is the information-theoretic MPPI of Williams et al. (2017; :mod:`rtw.mppi.sampler`).

The paper's planning baseline (Table II, "MPPI", 2.0 s horizon) for each task is a
:class:`rtw.evaluation.controllers.Controller`
(:mod:`rtw.evaluation.controllers`) that runs one :class:`MPPI` per environment on the env's privileged
*planner view* (map or terrain, pose, goal, limits):

- :class:`NavMPPIController`: unicycle at the env's limits; cost from the distance to the goal (or the
  geodesic cost-to-go on the map, the default) and the map's distance field (collision, clearance).
- :class:`NavLocalMPPIController` (:mod:`rtw.mppi.local`): the same planner given only the robot's
  sensor view (lidar scans, pose, goal; no map): obstacles from a rolling costmap of recent scans, a
  straight-line goal cost. The paper's navigation MPPI is of this kind.
- :class:`OffroadMPPIController`: the NumPy twin of the vehicle model on the terrain; cost from the
  distance to the goal, roll and pitch of the terrain surface under the vehicle, speed and rollover
  risk (terrain tilt plus the lateral acceleration of the turn).

The package is NumPy (and SciPy) only: it never imports CasADi (the off-road dynamics are the vehicle
model's NumPy twin, :mod:`rtw.envs.offroad.vehicle_numpy`). ``sampler`` holds :class:`MPPI` and the per-env
controller, ``nav`` and ``offroad`` each task's cost and controller.
"""

from __future__ import annotations

from rtw.mppi.local import LocalCostmap, LocalCostmapConfig, NavLocalMPPIController
from rtw.mppi.nav import (
    NAV_MPPI_CONFIG,
    NavCost,
    NavCostWeights,
    NavMPPIController,
    geodesic_cost_to_go,
    grid_bilinear,
    unicycle_rollout,
    unicycle_step,
)
from rtw.mppi.offroad import OFFROAD_MPPI_CONFIG, OffroadCost, OffroadCostWeights, OffroadMPPIController
from rtw.mppi.sampler import MPPI, Dynamics, MPPIConfig, MPPIController, TrajectoryCost

__all__ = [
    "MPPI",
    "NAV_MPPI_CONFIG",
    "OFFROAD_MPPI_CONFIG",
    "Dynamics",
    "LocalCostmap",
    "LocalCostmapConfig",
    "MPPIConfig",
    "MPPIController",
    "NavCost",
    "NavCostWeights",
    "NavLocalMPPIController",
    "NavMPPIController",
    "OffroadCost",
    "OffroadCostWeights",
    "OffroadMPPIController",
    "TrajectoryCost",
    "geodesic_cost_to_go",
    "grid_bilinear",
    "make_controller",
    "unicycle_rollout",
    "unicycle_step",
]


def make_controller(task: str, seed: int = 0, straight_line_goal: bool = False) -> MPPIController:
    """The MPPI baseline of ``task`` with its tuned defaults (K = 800, T = 20 at 10 Hz = 2.0 s).

    :param straight_line_goal: nav only; replace the geodesic cost-to-go (a privileged global plan
        from the map's distance field) by the straight-line distance to the goal (local MPPI only).
    """
    if task == "nav":
        return NavMPPIController(weights=NavCostWeights(geodesic=not straight_line_goal), seed=seed)
    if task == "offroad":
        return OffroadMPPIController(seed=seed)
    raise ValueError(f"no MPPI baseline for task {task!r}; use 'nav' or 'offroad'")
