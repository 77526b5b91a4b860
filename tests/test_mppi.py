"""Tests of the MPPI planner and the two tasks' MPPI controllers (rtw.mppi), on small synthetic views."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pytest

import rtw.envs
from rtw.envs.offroad.terrain import Terrain
from rtw.envs.offroad.vehicle_casadi import VehicleParams, roll_pitch_numpy, step_numpy
from rtw.envs.offroad.vehicle_numpy import HeightTable, roll_pitch_table, rollout_table
from rtw.evaluation.controllers import Controller
from rtw.evaluation.protocol import evaluate_controller
from rtw.mppi import (
    MPPI,
    NAV_MPPI_CONFIG,
    MPPIConfig,
    NavCost,
    NavCostWeights,
    NavMPPIController,
    OffroadCostWeights,
    OffroadMPPIController,
    grid_bilinear,
    unicycle_rollout,
    unicycle_step,
)


@dataclass
class NavView:
    """The fields of the nav env's NavPlannerView that the planner may use."""

    distance_field: np.ndarray
    df_resolution: float
    df_origin: tuple[float, float]
    pose: tuple[float, float, float]
    goal: tuple[float, float]
    goal_radius: float = 0.3
    robot_radius: float = 0.27
    v_max: float = 2.0
    omega_max: float = np.pi
    dt: float = 0.1

    def clearance(self, xy: np.ndarray) -> np.ndarray:
        return grid_bilinear(self.distance_field, self.df_resolution, self.df_origin, np.asarray(xy))

    def in_collision(self, x: float, y: float, yaw: float) -> bool:
        return bool(self.clearance(np.array([x, y])) < self.robot_radius)


def nav_view(circles: list[tuple[float, float, float]], res: float = 0.05) -> NavView:
    """Open ground (-1..9 m, -3..3 m) with circular obstacles (cx, cy, r); start (0, 0), goal (8, 0)."""
    lo = (-1.0, -3.0)
    xs, ys = np.arange(-1.0, 9.0 + 1e-9, res), np.arange(-3.0, 3.0 + 1e-9, res)
    x, y = np.meshgrid(xs, ys)
    d = np.full(x.shape, 10.0)
    for cx, cy, r in circles:
        d = np.minimum(d, np.hypot(x - cx, y - cy) - r)
    return NavView(d.astype(np.float32), res, lo, (0.0, 0.0, 0.0), (8.0, 0.0))


def drive_nav(ctrl: Controller, view: NavView, steps: int = 80) -> tuple[bool, int, float, np.ndarray]:
    """Closed loop on the exact unicycle; returns (reached, steps, min clearance, actions)."""
    ctrl.reset(1)
    ctrl.episode_start(0)
    s = np.array(view.pose, dtype=np.float64)[None]
    min_clear, actions = np.inf, []
    for k in range(steps):
        view.pose = tuple(s[0])
        a = ctrl.act(np.zeros((1, 4)), [view])
        actions.append(a[0])
        u = np.array([[(a[0, 0] + 1) * view.v_max / 2, a[0, 1] * view.omega_max]])
        s = unicycle_step(s, u, view.dt)
        min_clear = min(min_clear, float(view.clearance(s[0, :2])))
        if np.hypot(s[0, 0] - view.goal[0], s[0, 1] - view.goal[1]) <= view.goal_radius:
            return True, k + 1, min_clear, np.array(actions)
    return False, steps, min_clear, np.array(actions)


def test_nav_controller_is_a_controller():
    assert isinstance(NavMPPIController(), Controller)
    assert isinstance(OffroadMPPIController(), Controller)
    assert NavMPPIController.view == "planner_view"


@pytest.mark.parametrize("geodesic", [False, True])
def test_nav_reaches_goal_in_open_space(geodesic):
    view = nav_view([])
    ok, steps, _, actions = drive_nav(NavMPPIController(weights=NavCostWeights(geodesic=geodesic)), view)
    assert ok
    assert steps <= 50  # 8 m at up to 2 m/s is 40 steps: MPPI drives near full speed
    assert actions[:, 0].mean() > 0.6  # mostly fast, normalized speed action


@pytest.mark.parametrize("geodesic", [False, True])
def test_nav_avoids_single_obstacle(geodesic):
    view = nav_view([(4.0, 0.0, 0.6)])  # right on the straight line to the goal
    ok, _, min_clear, _ = drive_nav(NavMPPIController(weights=NavCostWeights(geodesic=geodesic)), view)
    assert ok
    assert min_clear > view.robot_radius


def test_nav_geodesic_escapes_concave_trap():
    # A cup open towards the start: straight-line cost pulls into it, the geodesic cost-to-go does not.
    circles = [(4.0, y, 0.25) for y in np.linspace(-1.2, 1.2, 9)]
    circles += [(x, s * 1.2, 0.25) for x in (3.3, 2.6) for s in (-1, 1)]
    view = nav_view(circles)
    ok, _, min_clear, _ = drive_nav(NavMPPIController(weights=NavCostWeights(geodesic=True)), view, steps=120)
    assert ok and min_clear > view.robot_radius


def test_generic_mppi_solves_double_integrator():
    # Drive a 1-D point mass from 0 to 1 and stop there.
    dt = 0.1

    def dyn(s: np.ndarray, u: np.ndarray) -> np.ndarray:
        return np.stack([s[:, 0] + dt * s[:, 1], s[:, 1] + dt * u[:, 0]], axis=1)

    def cost(states: np.ndarray, controls: np.ndarray) -> np.ndarray:
        return ((states[..., 0] - 1.0) ** 2 + 0.1 * states[..., 1] ** 2).sum(axis=1)

    mppi = MPPI(dyn, cost, [-2.0], [2.0], MPPIConfig(n_samples=400, horizon=20, noise_sigma=(1.0,)), [0.0])
    s = np.zeros(2)
    for _ in range(60):
        s = dyn(s[None], mppi.command(s)[None])[0]
    assert abs(s[0] - 1.0) < 0.05 and abs(s[1]) < 0.2


@pytest.mark.parametrize("smoothing", ["none", "savgol", "moving_average"])
def test_respects_input_bounds(smoothing):
    seen = []

    def dyn(s: np.ndarray, u: np.ndarray) -> np.ndarray:
        seen.append(u.copy())
        return s + u

    def cost(states: np.ndarray, controls: np.ndarray) -> np.ndarray:
        return -(states**2).sum(axis=(1, 2))  # rewards hitting the bounds as hard as possible

    lo, hi = np.array([0.0, -1.0]), np.array([2.0, 0.5])
    cfg = MPPIConfig(n_samples=200, horizon=10, noise_sigma=(5.0, 5.0), smoothing=smoothing)
    mppi = MPPI(dyn, cost, lo, hi, cfg)
    for _ in range(5):
        u = mppi.command(np.zeros(2))
        assert np.all(u >= lo) and np.all(u <= hi)
        assert np.all(mppi.plan >= lo) and np.all(mppi.plan <= hi)
    samples = np.concatenate(seen)
    assert np.all(samples >= lo) and np.all(samples <= hi)
    assert samples[:, 0].max() == pytest.approx(2.0) and samples[:, 1].min() == pytest.approx(-1.0)


def test_controller_actions_normalized():
    view = nav_view([(1.0, 0.0, 0.3)])
    _, _, _, actions = drive_nav(NavMPPIController(), view, steps=15)
    assert actions.dtype == np.float32
    assert np.all(actions >= -1.0) and np.all(actions <= 1.0)


def test_same_seed_same_plan():
    runs = []
    for seed in (3, 3, 4):
        _, _, _, actions = drive_nav(NavMPPIController(seed=seed), nav_view([(4.0, 0.0, 0.6)]), steps=10)
        runs.append(actions)
    np.testing.assert_array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0], runs[2])


def test_episode_start_resets_warm_start():
    view = nav_view([(4.0, 0.0, 0.6)])
    used = NavMPPIController(seed=1)
    used.reset(2)
    used.act(None, [view, view])
    warm = used.act(None, [view, view])
    used.episode_start(1)  # env 1's second episode: fresh plan, noise stream (seed, env 1, episode 1)
    restarted = used.act(None, [view, view])
    fresh = NavMPPIController(seed=1)
    fresh.reset(2)
    fresh.episode_start(1)
    first = fresh.act(None, [view, view])
    np.testing.assert_array_equal(restarted[1], first[1])
    assert not np.array_equal(restarted[1], warm[1])


def test_smoothing_reduces_plan_roughness():
    def dyn(s: np.ndarray, u: np.ndarray) -> np.ndarray:
        return s

    def cost(states: np.ndarray, controls: np.ndarray) -> np.ndarray:
        return np.zeros(controls.shape[0])  # flat cost: the update is pure noise

    rough = []
    for smoothing in ("none", "savgol", "moving_average"):
        cfg = MPPIConfig(n_samples=4, horizon=20, noise_sigma=(1.0,), smoothing=smoothing, seed=0)
        mppi = MPPI(dyn, cost, [-10.0], [10.0], cfg)
        mppi.optimize(np.zeros(1))
        rough.append(np.abs(np.diff(mppi.plan[:, 0])).mean())
    assert rough[1] < rough[0] and rough[2] < rough[0]


def test_bad_input_raises():
    def dyn(s: np.ndarray, u: np.ndarray) -> np.ndarray:
        return s

    def cost(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return np.zeros(len(x))

    with pytest.raises(ValueError, match="noise_sigma"):
        MPPI(dyn, cost, [0.0, 0.0], [1.0, 1.0], MPPIConfig(noise_sigma=(1.0,)))
    with pytest.raises(ValueError, match="u_max"):
        MPPI(dyn, cost, [0.0], [0.0], MPPIConfig(noise_sigma=(1.0,)))
    with pytest.raises(ValueError, match="temperature"):
        MPPIConfig(temperature=0.0)
    with pytest.raises(ValueError, match="smoothing"):
        MPPIConfig(smoothing="kalman")
    with pytest.raises(ValueError, match="dtype"):
        MPPIConfig(dtype="float16")
    mppi = MPPI(dyn, cost, [0.0], [1.0], MPPIConfig(noise_sigma=(1.0,)))
    with pytest.raises(ValueError, match="finite"):
        mppi.command(np.array([np.nan]))
    with pytest.raises(ValueError, match="planner views"):
        NavMPPIController().act(np.zeros((1, 3)), None)


def test_import_does_not_load_casadi():
    code = "import sys, rtw.mppi; assert 'casadi' not in sys.modules, 'casadi imported'"
    root = Path(__file__).resolve().parents[1]  # the repo, so that rtw imports without installation
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=root)
    assert out.returncode == 0, out.stderr


def test_unicycle_rollout_matches_stepping():
    rng = np.random.default_rng(0)
    controls = np.stack([rng.uniform(0, 2, (50, 20)), rng.uniform(-np.pi, np.pi, (50, 20))], axis=-1)
    s0 = np.array([0.3, -0.2, 0.7])
    x, steps = np.tile(s0, (50, 1)), []
    for t in range(20):
        x = unicycle_step(x, controls[:, t], 0.1)
        steps.append(x)
    np.testing.assert_allclose(unicycle_rollout(s0, controls, 0.1), np.stack(steps, 1), atol=1e-12)


# ----------------------------------------------------------------------------- the real tasks' views


def test_nav_cost_reads_the_env_view_like_its_clearance():
    venv = rtw.envs.make("nav", 1, seed=0, split="eval", instances=[3])
    venv.reset()
    view = venv.env_method("planner_view")[0]
    venv.close()
    cost = NavCost(view)
    rng = np.random.default_rng(1)
    xy = np.stack([rng.uniform(-4, 8, (200, 20)), rng.uniform(-1, 6, (200, 20))], axis=-1)  # some outside
    clear, dist, _ = cost.lookup(xy)
    np.testing.assert_allclose(clear, view.clearance(xy), atol=1e-9)
    start = np.asarray(view.pose)[None, None, :2]
    # the geodesic cost-to-go from the start is at least the straight distance and finite
    d0 = cost.lookup(start)[1].item()
    assert np.hypot(*(start[0, 0] - np.asarray(view.goal))) - 0.05 <= d0 < 20.0


def test_nav_mppi_crosses_held_out_maps_in_the_env():
    ctrl = NavMPPIController(seed=0)
    episodes = evaluate_controller("nav", ctrl, range(3), max_envs=3)
    assert all(e["success"] == 1.0 for e in episodes), episodes
    assert all(e["collision"] == 0.0 for e in episodes)


def bump_terrain(height: float) -> Terrain:
    """Flat ground with one round dome of ``height`` m (radius 1 m) at (3, 0); start (0, 0), goal (6, 0)."""

    def f(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        r = np.hypot(x - 3.0, y)
        return height * np.clip(1 - r**2, 0, None)

    return Terrain.from_function(f, 16.0, 0.1, start_xy=(0.0, 0.0), goal_xy=(6.0, 0.0))


@dataclass(frozen=True)
class OffroadView:
    """The fields of the off-road env's OffroadPlannerView that the planner may use."""

    terrain: Terrain
    pose: tuple[float, float, float, float, float, float]
    speed: float
    goal: tuple[float, float]
    goal_radius: float = 0.5
    max_steer: float = 0.5
    v_max: float = 4.0
    dt: float = 0.1
    tilt_threshold_rad: float = float(np.deg2rad(30.0))
    vehicle_params: VehicleParams = VehicleParams()


def drive_offroad(ctrl: Controller, terrain: Terrain, steps: int = 80) -> tuple[bool, float, np.ndarray]:
    """Closed loop on the vehicle twin itself; returns (reached, max |pitch| or |roll| in deg, path)."""
    view = OffroadView(terrain, (0.0, 0.0, 0.0, 0.0, 0.0, 0.0), 0.0, terrain.goal_xy)
    ctrl.reset(1)
    ctrl.episode_start(0)
    s, path, tilt = np.zeros((1, 4)), [], 0.0
    for _ in range(steps):
        view = replace(view, pose=(s[0, 0], s[0, 1], 0.0, 0.0, 0.0, s[0, 2]), speed=float(s[0, 3]))
        a = ctrl.act(None, [view])[0]
        assert np.all(np.abs(a) <= 1.0)
        u = np.array([[a[0] * view.max_steer, (a[1] + 1) * view.v_max / 2]])
        s = step_numpy(s, u, terrain, view.vehicle_params, view.dt)
        roll, pitch = roll_pitch_numpy(s, terrain, view.vehicle_params)
        tilt = max(tilt, float(np.rad2deg(max(abs(roll[0]), abs(pitch[0])))))
        path.append(s[0].copy())
        if np.hypot(s[0, 0] - view.goal[0], s[0, 1] - view.goal[1]) <= view.goal_radius:
            return True, tilt, np.array(path)
    return False, tilt, np.array(path)


def test_fast_vehicle_path_matches_step_numpy():
    # the off-road planner's whole-horizon rollout and footprint tilt are the vehicle twin's model
    terrain = Terrain.generate("eval", 0)
    params = VehicleParams()
    rng = np.random.default_rng(0)
    u = np.stack([rng.uniform(-0.5, 0.5, (40, 20)), rng.uniform(0.0, 3.0, (40, 20))], axis=-1)
    s0 = np.array([0.5, -0.3, 0.4, 1.0])
    x, steps = np.tile(s0, (40, 1)), []
    for t in range(20):
        x = step_numpy(x, u[:, t], terrain, params, 0.1)
        steps.append(x)
    ref = np.stack(steps, 1)
    roll, pitch = roll_pitch_numpy(ref.reshape(-1, 4), terrain, params)
    for dtype, tol in ((np.float64, 1e-12), (np.float32, 1e-4)):
        table = HeightTable(terrain, dtype)
        xy = rng.uniform(-12.0, 12.0, (2, 500))  # some beyond the map: clamped like Terrain.height
        np.testing.assert_allclose(table.height(*xy), terrain.height(*xy), atol=tol)
        states = rollout_table(s0, u.astype(dtype), table, params, 0.1)
        assert states.dtype == dtype and states.shape == (40, 20, 4)
        np.testing.assert_allclose(states, ref, atol=tol)
        r, p = roll_pitch_table(states.reshape(-1, 4), table, params)
        np.testing.assert_allclose(r, roll, atol=tol)
        np.testing.assert_allclose(p, pitch, atol=tol)


def test_float32_plan_matches_float64():
    # one update from the same standard-normal draws: the float32 fast path is the float64 plan to round-off
    view = nav_view([(3.0, 0.3, 0.6)])
    plans = []
    z = np.random.default_rng(3).standard_normal((2, 800, 20))
    for dtype in ("float32", "float64"):
        mppi = NavMPPIController()._build(view, replace(NAV_MPPI_CONFIG, dtype=dtype))
        mppi._standard_normal = lambda shape, d=dtype: z.astype(d)
        plans.append(mppi.optimize(np.array(view.pose)[:3]))
        assert mppi.last_states.dtype == np.dtype(dtype)
    np.testing.assert_allclose(plans[0], plans[1], atol=1e-4)


def test_offroad_reaches_goal_over_gentle_bump():
    ok, tilt, path = drive_offroad(OffroadMPPIController(seed=0), bump_terrain(0.1))
    assert ok
    assert np.abs(path[:, 1]).max() < 1.0  # roughly straight: a 6 degree bump is not worth a detour
    assert len(path) < 50 and path[:, 3].max() > 1.5  # 6 m in under 5 s: it drives, it does not crawl


def test_offroad_avoids_steep_dome():
    # a 1.2 m dome of radius 1 m: slopes up to 67 degrees, beyond the rollover angle; MPPI goes round it
    terrain = bump_terrain(1.2)
    ok, tilt, path = drive_offroad(OffroadMPPIController(seed=0), terrain)
    assert ok
    assert tilt < OffroadCostWeights().rollover_deg
    assert np.abs(path[:, 1]).max() > 0.8


def test_offroad_mppi_drives_the_pybullet_env():
    venv = rtw.envs.make("offroad", 1, seed=0, split="eval", instances=[0])
    ctrl = OffroadMPPIController(seed=0)
    ctrl.reset(1)
    ctrl.episode_start(0)
    obs = venv.reset()
    start = venv.env_method("planner_view")[0]
    d0 = np.hypot(start.pose[0] - start.goal[0], start.pose[1] - start.goal[1])
    for _ in range(20):
        actions = ctrl.act(obs, venv.env_method("planner_view"))
        assert actions.shape == (1, 2) and np.all(np.abs(actions) <= 1.0)
        obs, _, _, _ = venv.step(actions)
    view = venv.env_method("planner_view")[0]
    venv.close()
    assert np.hypot(view.pose[0] - view.goal[0], view.pose[1] - view.goal[1]) < d0 - 1.0  # 2 s of progress


# --- the sensor-only navigation MPPI (rtw.mppi.local) -------------------------------------------------
def test_sensor_view_holds_no_map():
    from dataclasses import fields

    from rtw.envs.navigation import NavSensorView

    names = {f.name for f in fields(NavSensorView)}
    assert names == {
        "ranges", "beam_angles", "range_max", "pose", "goal", "goal_radius", "robot_radius", "v_max", "omega_max", "dt"
    }  # fmt: skip
    venv = rtw.envs.make("nav", 2, seed=0, split="eval", instances=[0, 1])
    venv.reset()
    view = venv.env_method("sensor_view")[1]
    np.testing.assert_array_equal(view.ranges, venv.ranges[1])
    assert view.hits().shape[1] == 2 and len(view.hits()) <= len(view.ranges)


class _NoMapEnv:
    """A nav vec env whose every map-bearing method raises: what the sensor-only planner may not call."""

    def __init__(self, venv):
        self._venv = venv

    def env_method(self, name, *args, **kwargs):
        if name != "sensor_view":
            raise AssertionError(f"the sensor-only planner asked for {name!r}")
        return self._venv.env_method(name, *args, **kwargs)

    def __getattr__(self, name):
        if name in ("planner_view", "map_of", "_maps", "_occ", "_squares"):
            raise AssertionError(f"the sensor-only planner read {name!r}")
        return getattr(self._venv, name)


def test_sensor_only_mppi_crosses_held_out_maps_without_the_map():
    from rtw.evaluation.protocol import run_episodes
    from rtw.mppi.local import NavLocalMPPIController

    ctrl = NavLocalMPPIController(seed=0)
    assert ctrl.view == "sensor_view" and ctrl.weights.geodesic is False
    venv = _NoMapEnv(rtw.envs.make("nav", 2, seed=0, split="eval", instances=[1, 2]))
    episodes = [e for per_env in run_episodes(venv, ctrl, [1, 1]) for e in per_env]
    assert all(e["success"] == 1.0 for e in episodes), episodes


def test_local_costmap_remembers_the_last_scans_only():
    from rtw.envs.navigation import NavSensorView
    from rtw.mppi.local import LocalCostmap, LocalCostmapConfig

    def scan(x: float) -> NavSensorView:  # one beam straight ahead hitting a wall 1 m away
        return NavSensorView(np.array([1.0, 5.0]), np.array([0.0, 1.0]), 5.0, (x, 0.0, 0.0), (9.0, 0.0), 0.3,
                             0.27, 2.0, 1.5, 0.1)  # fmt: skip

    cm = LocalCostmap(LocalCostmapConfig(memory_steps=2, resolution=0.1), half_extent=3.0)
    grid = cm.update(scan(0.0))
    clearance = NavCost(grid, NavCostWeights(geodesic=False)).lookup(np.array([[1.0, 0.0], [0.0, 0.0], [1.0, 2.0]]))[0]
    np.testing.assert_allclose(clearance, [0.0, 1.0, 2.0], atol=0.08)  # the return at (1, 0); nothing else seen
    cm.update(scan(0.5))
    grid = cm.update(scan(1.0))  # the first scan's return at x = 1 has left the memory
    near_first = NavCost(grid, NavCostWeights(geodesic=False)).lookup(np.array([[1.0, 0.0]]))[0]
    assert near_first[0] == pytest.approx(0.5, abs=0.08)  # the nearest return now: (1.5, 0)


def test_offroad_cost_sees_a_rock_under_the_chassis_only_when_the_body_collides():
    """High-centring: a ridge between the wheels, 10 cm tall, under the chassis of a state on it."""
    from types import SimpleNamespace

    from rtw.envs.offroad.terrain import Terrain
    from rtw.mppi.offroad import OffroadCost

    ridge = Terrain.from_function(lambda x, y: 0.10 * ((np.abs(x - 1.0) < 0.15) & (np.abs(y) < 0.004)), 8.0, 0.01)
    view = dict(terrain=ridge, goal=(3.5, 0.0), goal_radius=1.0, v_max=4.0, tilt_threshold_rad=0.6)
    states = np.array([[[0.85, 0.0, 0.0, 1.0], [-1.0, 0.0, 0.0, 1.0]]])  # on the ridge, on flat ground
    on_body = OffroadCost(SimpleNamespace(**view, body_collision=True), 0.325)
    assert on_body.body
    np.testing.assert_allclose(on_body._high_centred(states)[0], [1.0, 0.0])
    controls = np.zeros((1, 2, 2))
    without = OffroadCost(SimpleNamespace(**view, body_collision=False), 0.325)
    assert not without.body
    extra = on_body(states[:, :1], controls[:, :1]) - without(states[:, :1], controls[:, :1])
    assert extra[0] == pytest.approx(on_body.w.body)
