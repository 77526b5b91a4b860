"""Speed and quality of :mod:`rtw.mppi` against ``pytorch-mppi`` on both tasks' full costs, one core.

For each task, held-out instances (nav maps, offroad terrains) are played through the task's env
(``rtw.envs.make(task, 1, seed=0, split="eval", instances=[i])``: the exact unicycle with footprint
collisions for nav, the PyBullet car for offroad), once per engine. Both engines get identical
dynamics and trajectory cost (a PyTorch transcription of ``rtw.mppi``'s, checked against it to
round-off below), K = 800, T = 20, lambda, sigma, bounds, initial plan and seeds. NumPy's and
PyTorch's generators differ, so the noise streams differ; an identical-noise check shows that one
update of both engines gives the same plan (in float64; rtw.mppi runs in its default float32, whose
plan after the same update is printed beside). The shared settings use the information-theoretic control
cost (``control_cost_weight = 1``), the only form ``pytorch-mppi`` implements, lambda = 0.1 and no
smoothing; ``shipped`` is rtw.mppi with the task's tuned defaults on the same episodes.

Speed: the engines take turns on the same start states (interleaved, so that load changes on a shared
machine hit all alike), timed in wall and in this process's CPU time; ``speed_ratio_vs_pytorch_mppi``
is ours / theirs (their faster dtype) in wall time, the worse of the two tasks (``..._cpu``: CPU time).
Quality: the mean over episodes of the planner's cost of the executed trajectory, success and steps.
``ms_per_step_<task>`` is the shipped config's median ms per control step in the closed loop. The last
stdout line is one JSON object.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import replace
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import torch  # noqa: E402
from pytorch_mppi import MPPI as TorchMPPI  # noqa: E402

import rtw.envs  # noqa: E402
from rtw.envs.offroad.vehicle_casadi import roll_pitch_numpy, step_numpy  # noqa: E402
from rtw.envs.offroad.vehicle_numpy import HeightTable, roll_pitch_table, rollout_table  # noqa: E402
from rtw.mppi import (  # noqa: E402
    MPPI,
    NAV_MPPI_CONFIG,
    OFFROAD_MPPI_CONFIG,
    MPPIConfig,
    NavCost,
    NavCostWeights,
    OffroadCost,
    OffroadCostWeights,
    unicycle_rollout,
    unicycle_step,
)

torch.set_num_threads(1)
K, T = 800, 20
N_INSTANCES = {"nav": 6, "offroad": 8}


# ------------------------------------------------------------------------------------------ torch twins
def t_bilinear(grid: torch.Tensor, res: float, origin: tuple[float, float], u: torch.Tensor, v: torch.Tensor):
    """Bilinear lookup in ``grid[a, b]`` at ``a = (u - origin[0]) / res``, ``b = (v - origin[1]) / res``,
    clamped to the grid; returns values and whether each point was inside."""
    na, nb = grid.shape
    ga, gb = (u - origin[0]) / res, (v - origin[1]) / res
    inside = (ga >= 0) & (ga <= na - 1) & (gb >= 0) & (gb <= nb - 1)
    ga, gb = ga.clamp(0, na - 1), gb.clamp(0, nb - 1)
    a0 = ga.floor().long().clamp(max=na - 2)
    b0 = gb.floor().long().clamp(max=nb - 2)
    fa, fb = ga - a0, gb - b0
    flat = grid.reshape(-1)
    k = a0 * nb + b0
    g00, g01, g10, g11 = flat[k], flat[k + 1], flat[k + nb], flat[k + nb + 1]
    return (g00 * (1 - fb) + g01 * fb) * (1 - fa) + (g10 * (1 - fb) + g11 * fb) * fa, inside


class TorchNav:
    """``unicycle_step`` and :class:`NavCost` in PyTorch, on one planner view."""

    def __init__(self, view: Any, cost: NavCost, dtype: torch.dtype) -> None:
        self.view, self.np_cost, self.dtype, self.dt = view, cost, dtype, float(view.dt)
        # the distance field is indexed [iy, ix]: a = y, b = x
        self.df = torch.as_tensor(np.asarray(view.distance_field, dtype=np.float64), dtype=dtype)
        self.ctg = None if cost.cost_to_go is None else torch.as_tensor(cost.cost_to_go, dtype=dtype)
        self.origin_yx = (float(view.df_origin[1]), float(view.df_origin[0]))
        self.res = float(view.df_resolution)

    def dynamics(self, s: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
        yaw_mid = s[:, 2] + 0.5 * self.dt * u[:, 1]
        ds = self.dt * u[:, 0]
        return torch.stack(
            [
                s[:, 0] + ds * torch.cos(yaw_mid),
                s[:, 1] + ds * torch.sin(yaw_mid),
                s[:, 2] + self.dt * u[:, 1],
            ],
            1,
        )

    def cost(self, states: torch.Tensor, controls: torch.Tensor) -> torch.Tensor:
        w, c = self.np_cost.w, self.np_cost
        x, y = states[..., 0], states[..., 1]
        straight = torch.hypot(x - c.goal[0], y - c.goal[1])
        reached = torch.cummax((straight <= c.goal_radius).to(torch.uint8), dim=1).values.bool()
        if self.ctg is None:
            dist = straight
        else:
            geo, _ = t_bilinear(self.ctg, self.res, self.origin_yx, y, x)
            ny, nx = self.ctg.shape
            lo = np.asarray(self.view.df_origin, dtype=np.float64)
            hi = lo + np.array([nx - 1, ny - 1]) * self.res
            outside = torch.hypot(
                (lo[0] - x).clamp(min=0) + (x - hi[0]).clamp(min=0),
                (lo[1] - y).clamp(min=0) + (y - hi[1]).clamp(min=0),
            )
            dist = torch.where(straight <= c.goal_radius, straight, geo + outside)
        df, inside = t_bilinear(self.df, self.res, self.origin_yx, y, x)
        clear = torch.where(inside, df, torch.zeros_like(df)) - c.robot_radius
        collided = torch.cummax((clear < w.collision_margin).to(torch.uint8), dim=1).values.bool() & ~reached
        shortfall = (w.safe_margin - clear).clamp(min=0)
        active = (~reached).to(self.dtype)
        step = w.goal * dist * active + w.clearance * shortfall**2 * active + w.collision * collided.to(self.dtype)
        return step.sum(1) + w.terminal_goal * dist[:, -1] * active[:, -1]


class TorchOffroad:
    """``rtw.envs.offroad.vehicle_numpy.step_numpy`` and :class:`OffroadCost` (footprint roll/pitch) in PyTorch."""

    def __init__(self, view: Any, cost: OffroadCost, dtype: torch.dtype) -> None:
        self.view, self.np_cost, self.dtype = view, cost, dtype
        tr = view.terrain
        self.h = torch.as_tensor(tr.heights, dtype=dtype)  # heights[i, j] at (x0 + i res, y0 + j res)
        self.origin, self.res = tr.origin, tr.resolution
        self.p, self.dt = view.vehicle_params, float(view.dt)

    def height(self, x: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
        return t_bilinear(self.h, self.res, self.origin, x, y)[0]

    def dynamics(self, s: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
        p, dt = self.p, self.dt
        x, y, yaw, v = s.unbind(1)
        steer, cmd = u.unbind(1)
        L = p.wheelbase
        c, sn = torch.cos(yaw), torch.sin(yaw)
        g = (self.height(x + L * c, y + L * sn) - self.height(x, y)) / L
        target = p.speed_gain * cmd
        v1 = target + (v - target) * float(np.exp(-dt / p.tau_speed)) - p.slope_gain * g * dt
        vm = 0.5 * (v + v1)
        rate = vm * torch.tan(p.steer_gain * steer) / (L * (1.0 + p.understeer * vm * vm))
        ym = yaw + 0.5 * dt * rate
        vh = vm / torch.sqrt(1.0 + g * g) * dt
        return torch.stack([x + vh * torch.cos(ym), y + vh * torch.sin(ym), yaw + dt * rate, v1], 1)

    def roll_pitch(self, x: torch.Tensor, y: torch.Tensor, yaw: torch.Tensor):
        p = self.p
        c, s = torch.cos(yaw), torch.sin(yaw)
        cx, cy = x + 0.5 * p.wheelbase * c, y + 0.5 * p.wheelbase * s
        hl, hw = 0.5 * p.wheelbase, 0.5 * p.track
        g_f = (self.height(cx + hl * c, cy + hl * s) - self.height(cx - hl * c, cy - hl * s)) / p.wheelbase
        g_l = (self.height(cx - hw * s, cy + hw * c) - self.height(cx + hw * s, cy - hw * c)) / p.track
        return torch.atan(g_l / torch.sqrt(1.0 + g_f**2)), -torch.atan(g_f)

    def cost(self, states: torch.Tensor, controls: torch.Tensor) -> torch.Tensor:
        w, c = self.np_cost.w, self.np_cost
        x, y, yaw, v = states.unbind(-1)
        dist = torch.hypot(x - c.goal[0], y - c.goal[1])
        reached = torch.cummax((dist <= c.goal_radius).to(torch.uint8), dim=1).values.bool()
        active = (~reached).to(self.dtype)
        roll, pitch = self.roll_pitch(x, y, yaw)
        steer = controls[..., 0]
        lateral = torch.atan(v**2 * torch.tan(steer) / (c.wheelbase * 9.81))
        eff_roll = (roll + lateral).abs()
        limit = c.tilt_threshold if w.rollover_deg is None else float(np.deg2rad(w.rollover_deg))
        tipped = (eff_roll > limit) | (pitch.abs() > limit)
        over = torch.cummax(tipped.to(torch.uint8), dim=1).values.to(self.dtype)
        soft = w.tilt_fraction * c.tilt_threshold
        excess = (eff_roll - soft).clamp(min=0) ** 2 + (pitch.abs() - soft).clamp(min=0) ** 2
        dsteer = torch.diff(steer, dim=1, prepend=torch.full_like(steer[:, :1], c.steer_prev))
        step = (
            w.goal * dist
            + w.tilt * (roll**2 + pitch**2)
            + w.tilt_excess * excess
            + w.speed * (1.0 - v / c.v_max).clamp(min=0)
            + w.steer_rate * dsteer**2
        ) * active + w.rollover * over * active
        return step.sum(1) + w.terminal_goal * dist[:, -1] * active[:, -1]


# ------------------------------------------------------------------------------------------ problems
def comparison_config(task: str) -> MPPIConfig:
    """Settings both engines share: K, T, the issue's lambda = 0.1, the task's sigma, the information-
    theoretic control cost (pytorch-mppi's only form), no smoothing (pytorch-mppi has none)."""
    base = NAV_MPPI_CONFIG if task == "nav" else OFFROAD_MPPI_CONFIG
    return replace(base, n_samples=K, horizon=T, temperature=0.1, control_cost_weight=1.0, smoothing="none")


class Problem:
    """One held-out instance: numpy dynamics, cost and bounds built from its env's first planner view."""

    def __init__(self, task: str, index: int, config: MPPIConfig) -> None:
        self.task, self.index, self.cfg = task, index, config
        venv = self.make_env()
        venv.reset()
        self.view = view = venv.env_method("planner_view")[0]
        venv.close()
        if task == "nav":
            self.cost = NavCost(view, NavCostWeights())
            dt = float(view.dt)
            self.dynamics = lambda s, u: unicycle_step(s, u, dt)
            self.rollout = lambda s, u: unicycle_rollout(s, u, dt)
            self.u_min, self.u_max = np.array([0.0, -view.omega_max]), np.array([view.v_max, view.omega_max])
            self.u_init = np.array([0.5 * view.v_max, 0.0])
        else:
            tr, prm, dt = view.terrain, view.vehicle_params, float(view.dt)
            # the controller's fast path (whole-horizon rollout, coefficient-table lookups) in the
            # samples' float type; step_numpy / roll_pitch_numpy are the same model (checked below)
            tables = {np.dtype(d): HeightTable(tr, d) for d in (np.float32, np.float64)}
            rp = lambda st: roll_pitch_table(st, tables[st.dtype], prm)  # noqa: E731
            self.cost = OffroadCost(view, prm.wheelbase, OffroadCostWeights(), rp)
            self.dynamics = lambda s, u: step_numpy(s, u, tr, prm, dt)
            self.rollout = lambda s, u: rollout_table(s, u, tables[u.dtype], prm, dt)
            self.rp_reference = lambda st: roll_pitch_numpy(st, tr, prm)
            self.u_min, self.u_max = np.array([-view.max_steer, 0.0]), np.array([view.max_steer, view.v_max])
            self.u_init = np.array([0.0, 0.5 * view.v_max])

    def make_env(self):
        return rtw.envs.make(self.task, 1, seed=0, split="eval", instances=[self.index])

    def state(self, view: Any) -> np.ndarray:
        if self.task == "nav":
            return np.asarray(view.pose, dtype=np.float64)[:3]
        return np.asarray(view.state, dtype=np.float64)

    def normalize(self, u: np.ndarray) -> np.ndarray:
        v = self.view
        if self.task == "nav":
            return np.array([[2.0 * u[0] / v.v_max - 1.0, u[1] / v.omega_max]])
        return np.array([[u[0] / v.max_steer, 2.0 * u[1] / v.v_max - 1.0]])

    def torch_twin(self, dtype: torch.dtype) -> TorchNav | TorchOffroad:
        return (TorchNav if self.task == "nav" else TorchOffroad)(self.view, self.cost, dtype)


def ours(problem: Problem, seed: int, closed_form: bool = True, dtype: str | None = None) -> MPPI:
    rollout = problem.rollout if closed_form else None
    cfg = replace(problem.cfg, seed=seed, dtype=dtype or problem.cfg.dtype)
    return MPPI(problem.dynamics, problem.cost, problem.u_min, problem.u_max, cfg, problem.u_init, rollout)


def theirs(problem: Problem, seed: int, dtype: torch.dtype) -> tuple[TorchMPPI, Any]:
    twin = problem.torch_twin(dtype)
    sigma = torch.as_tensor(problem.cfg.noise_sigma, dtype=dtype)
    torch.manual_seed(seed)
    m = TorchMPPI(
        twin.dynamics,
        lambda s, u: torch.zeros(s.shape[0], dtype=dtype),
        nx=3 if problem.task == "nav" else 4,
        noise_sigma=torch.diag(sigma**2),
        num_samples=problem.cfg.n_samples,
        horizon=problem.cfg.horizon,
        lambda_=problem.cfg.temperature,
        u_min=torch.as_tensor(problem.u_min, dtype=dtype),
        u_max=torch.as_tensor(problem.u_max, dtype=dtype),
        u_init=torch.as_tensor(problem.u_init, dtype=dtype),
        U_init=torch.as_tensor(np.tile(problem.u_init, (problem.cfg.horizon, 1)), dtype=dtype),
        terminal_state_cost=lambda states, actions: twin.cost(states[0], actions[0]),
    )
    return m, twin


def closed_loop(problem: Problem, engine: str, seed: int, dtype: torch.dtype = torch.float64) -> dict[str, float]:
    """One episode of the task's env driven by one engine; the planner's cost of the executed trajectory,
    the env's success and length, and the median ms per command."""
    if engine == "theirs":
        planner, _ = theirs(problem, seed, dtype)

        def command(s: np.ndarray) -> np.ndarray:
            return planner.command(torch.as_tensor(s, dtype=dtype)).numpy().astype(np.float64)

    else:
        mppi = ours(problem, seed, closed_form=engine == "ours")
        command = mppi.command
    venv = problem.make_env()
    obs = venv.reset()
    states, controls, times = [], [], []
    try:
        while True:
            view = venv.env_method("planner_view")[0]
            s = problem.state(view)
            problem.cost.steer_prev = float(controls[-1][0]) if controls else 0.0  # read by the torch twin too
            t0 = time.perf_counter()
            u = command(s)
            times.append(time.perf_counter() - t0)
            obs, _, done, infos = venv.step(problem.normalize(u))
            states.append(s)
            controls.append(u)
            if done[0]:
                break
    finally:
        venv.close()
    problem.cost.steer_prev = 0.0
    traj = np.array(states[1:] + [states[-1]])[None]  # the state after each control (last one repeated)
    return {
        "cost": float(problem.cost(traj, np.array(controls)[None])[0]),
        "success": float(infos[0]["is_success"]),
        "steps": float(len(controls)),
        "ms_per_step": 1000.0 * float(np.median(times[1:] if len(times) > 1 else times)),
    }


def interleaved_timing(problem: Problem, rounds: int = 6, calls: int = 10) -> dict[str, float]:
    """Median ms per command of each engine from the instance's start state, the engines taking turns
    (``rounds`` x ``calls`` commands each) so that changes in machine load hit all of them alike.
    Keys are the engine names (wall time) and ``cpu_<engine>`` (this process's CPU time,
    ``time.process_time``, which other processes on a shared machine inflate far less)."""
    s0 = problem.state(problem.view)
    engines: dict[str, Any] = {"ours": ours(problem, 0).command}
    if problem.rollout is not None:
        engines["ours_loop"] = ours(problem, 0, closed_form=False).command
    for name, dtype in (("torch64", torch.float64), ("torch32", torch.float32)):
        m, _ = theirs(problem, 0, dtype)
        st = torch.as_tensor(s0, dtype=dtype)
        engines[name] = lambda _s, m=m, st=st: m.command(st)
    wall: dict[str, list[float]] = {k: [] for k in engines}
    cpu: dict[str, list[float]] = {k: [] for k in engines}
    for fn in engines.values():  # warm-up
        fn(s0)
    for _ in range(rounds):
        for name, fn in engines.items():
            for _ in range(calls):
                t0, c0 = time.perf_counter(), time.process_time()
                fn(s0)
                c1, t1 = time.process_time(), time.perf_counter()
                wall[name].append(t1 - t0)
                cpu[name].append(c1 - c0)
    out = {k: 1000.0 * float(np.median(v)) for k, v in wall.items()}
    out.update({f"cpu_{k}": 1000.0 * float(np.median(v)) for k, v in cpu.items()})
    return out


class _FixedNoise:
    def __init__(self, z: np.ndarray) -> None:
        self.z = z

    def standard_normal(self, shape: tuple[int, ...]) -> np.ndarray:
        assert shape == self.z.shape
        return self.z


def equivalence(problem: Problem) -> tuple[float, float, float, float]:
    """In float64: max |cost_ours - cost_torch| (relative) over random rollouts, max |plan_ours -
    plan_theirs| after one update with identical noise, and max |whole-horizon rollout - step loop|
    (m); then the largest |float32 plan - float64 plan| after one update with identical noise."""
    rng = np.random.default_rng(0)
    u = rng.uniform(problem.u_min, problem.u_max, size=(K, T, problem.u_min.size))
    s0 = problem.state(problem.view)
    m = ours(problem, 0, closed_form=False, dtype="float64")
    states = m.rollout(s0, u)
    rollout_err = float(np.max(np.abs(problem.rollout(s0, u) - states)[..., :2]))
    c_np = problem.cost(states, u)
    their, twin = theirs(problem, 0, torch.float64)
    ut = torch.as_tensor(u)
    x = torch.as_tensor(s0).expand(K, -1)
    st = []
    for t in range(T):
        x = twin.dynamics(x, ut[:, t])
        st.append(x)
    c_t = twin.cost(torch.stack(st, 1), ut).numpy()
    finite = np.isfinite(c_np)
    cost_err = float(np.max(np.abs(c_np[finite] - c_t[finite]) / np.maximum(1.0, np.abs(c_np[finite]))))
    z = rng.standard_normal((K, T, problem.u_min.size))
    m.rng = _FixedNoise(np.ascontiguousarray(z.transpose(2, 0, 1)))  # rtw.mppi samples (nu, K, T)
    plan = m.optimize(s0)
    sig = torch.as_tensor(problem.cfg.noise_sigma, dtype=torch.float64)
    their._sample_noise = lambda shape: torch.as_tensor(z) * sig
    their.command(torch.as_tensor(s0), shift_nominal_trajectory=False)
    m32 = ours(problem, 0, dtype="float32")
    m32._standard_normal = lambda shape: z.transpose(2, 0, 1).astype(np.float32)
    plan32 = m32.optimize(s0)
    f32_err = float(np.max(np.abs(plan32 - plan)))
    return cost_err, float(np.max(np.abs(plan - their.U.numpy()))), rollout_err, f32_err


LABELS = {
    "ours": "rtw.mppi (numpy f32)",
    "ours_loop": "rtw.mppi, step loop",
    "torch64": "pytorch-mppi f64",
    "torch32": "pytorch-mppi f32",
    "shipped": "rtw.mppi shipped config",
}


def sensor_only_timing(instances: range) -> dict[str, float]:
    """The sensor-only nav MPPI (:mod:`rtw.mppi.local`) against the privileged one with a straight-line goal,
    each controller's whole ``act`` per control step (the local one rebuilds its costmap in it), taking
    turns episode by episode on the same held-out maps; median ms per step and success."""
    from rtw.mppi import make_controller
    from rtw.mppi.local import NavLocalMPPIController

    controllers = {"local": NavLocalMPPIController(), "privileged": make_controller("nav", straight_line_goal=True)}
    times: dict[str, list[float]] = {k: [] for k in controllers}
    cpu: dict[str, list[float]] = {k: [] for k in controllers}
    success: dict[str, list[float]] = {k: [] for k in controllers}
    for i in instances:
        for name, c in controllers.items():
            venv = rtw.envs.make("nav", 1, seed=0, split="eval", instances=[i])
            obs = venv.reset()
            c.reset(1)
            c.episode_start(0)
            try:
                while True:
                    views = venv.env_method(c.view)
                    t0, c0 = time.perf_counter(), time.process_time()
                    action = c.act(obs, views)
                    times[name].append(time.perf_counter() - t0)
                    cpu[name].append(time.process_time() - c0)
                    obs, _, done, infos = venv.step(action)
                    if done[0]:
                        success[name].append(float(infos[0]["is_success"]))
                        break
            finally:
                venv.close()
    return {
        "ms_per_step_nav_local": 1000.0 * float(np.median(times["local"])),
        "ms_per_step_nav_privileged_straight": 1000.0 * float(np.median(times["privileged"])),
        "cpu_ms_per_step_nav_local": 1000.0 * float(np.median(cpu["local"])),
        "cpu_ms_per_step_nav_privileged_straight": 1000.0 * float(np.median(cpu["privileged"])),
        "local_vs_privileged_cpu_ratio": float(np.median(cpu["local"]) / np.median(cpu["privileged"])),
        "success_nav_local": float(np.mean(success["local"])),
        "success_nav_privileged_straight": float(np.mean(success["privileged"])),
    }


def main() -> None:
    load = os.getloadavg()[0]
    print(f"K = {K}, T = {T} (2.0 s at 10 Hz), one thread; load average (1 min) {load:.2f}, {os.cpu_count()} cores")
    out: dict[str, Any] = {}
    ratios, cpu_ratios = [], []
    for task, n in N_INSTANCES.items():
        cfg = comparison_config(task)
        problems = [Problem(task, i, cfg) for i in range(n)]
        cost_err, plan_err, rollout_err, f32_err = equivalence(problems[0])
        print(
            f"\n[{task}] {n} held-out instances through the env; shared settings: sigma {cfg.noise_sigma}, "
            f"lambda {cfg.temperature}, control cost weight 1, no smoothing"
        )
        print(
            f"  torch twin vs numpy cost: max rel. error {cost_err:.1e}; one update with identical noise: "
            f"max plan difference {plan_err:.1e}; whole-horizon rollout vs step loop: max position "
            f"difference {rollout_err:.1e} m; float32 vs float64 plan, identical noise: {f32_err:.1e}"
        )
        rows: dict[str, list[dict[str, float]]] = {k: [] for k in LABELS}
        if task != "nav":
            del rows["ours_loop"]  # closed loop with the step loop: nav only (both are timed below)
        shipped = NAV_MPPI_CONFIG if task == "nav" else OFFROAD_MPPI_CONFIG
        for i, pb in enumerate(problems):
            rows["ours"].append(closed_loop(pb, "ours", seed=i))
            if "ours_loop" in rows:
                rows["ours_loop"].append(closed_loop(pb, "ours_loop", seed=i))
            rows["torch64"].append(closed_loop(pb, "theirs", seed=i, dtype=torch.float64))
            rows["torch32"].append(closed_loop(pb, "theirs", seed=i, dtype=torch.float32))
            pb.cfg = replace(shipped, n_samples=K, horizon=T)
            rows["shipped"].append(closed_loop(pb, "ours", seed=i))
            pb.cfg = cfg
        summary = {name: {k: float(np.mean([e[k] for e in r])) for k in r[0]} for name, r in rows.items()}
        timing = [interleaved_timing(pb) for pb in problems[:2]]
        timed = {k: float(np.mean([t[k] for t in timing])) for k in timing[0]}
        print(
            "  interleaved timing from the start states (ms per command, shared settings, wall / CPU): "
            + ", ".join(f"{LABELS[k]} {v:.2f} / {timed['cpu_' + k]:.2f}" for k, v in timed.items() if k in LABELS)
        )
        for name, sm in summary.items():
            print(
                f"  {LABELS[name]:24s} {sm['ms_per_step']:6.2f} ms/step  closed-loop cost {sm['cost']:9.1f}  "
                f"success {sm['success']:.2f}  steps {sm['steps']:.1f}"
            )
        ms = timed["ours"]
        best_theirs = min(timed["torch64"], timed["torch32"])
        ratio = ms / best_theirs
        cpu_ratio = timed["cpu_ours"] / min(timed["cpu_torch64"], timed["cpu_torch32"])
        ratios.append(ratio)
        cpu_ratios.append(cpu_ratio)
        ms_shipped = summary["shipped"]["ms_per_step"]
        print(
            f"  shipped config: {ms_shipped:.2f} ms per control step = {100.0 / ms_shipped:.1f}x real time at "
            f"10 Hz; shared settings: ours / pytorch-mppi (its faster dtype) = {ratio:.3f} wall, {cpu_ratio:.3f} CPU"
        )
        out[f"ms_per_step_{task}"] = ms_shipped
        out[f"realtime_factor_{task}"] = 100.0 / ms_shipped
        out[f"ms_per_step_{task}_shared_settings"] = ms
        out[f"pytorch_mppi_ms_per_step_{task}"] = best_theirs
        out[f"speed_ratio_{task}"] = ratio
        out[f"speed_ratio_{task}_cpu"] = cpu_ratio
        out[f"cpu_ms_per_step_{task}_shared_settings"] = timed["cpu_ours"]
        out[f"pytorch_mppi_cpu_ms_per_step_{task}"] = min(timed["cpu_torch64"], timed["cpu_torch32"])
        if "ours_loop" in summary:
            out[f"speed_ratio_{task}_step_loop"] = timed["ours_loop"] / best_theirs
        out[f"closed_loop_cost_{task}_ours"] = summary["ours"]["cost"]
        out[f"closed_loop_cost_{task}_pytorch_mppi"] = summary["torch64"]["cost"]
        out[f"closed_loop_cost_{task}_pytorch_mppi_f32"] = summary["torch32"]["cost"]
        out[f"success_{task}_ours"] = summary["ours"]["success"]
        out[f"success_{task}_pytorch_mppi"] = summary["torch64"]["success"]
        out[f"success_{task}_shipped"] = summary["shipped"]["success"]
        out[f"twin_cost_rel_err_{task}"] = cost_err
        out[f"identical_noise_plan_diff_{task}"] = plan_err
        out[f"rollout_vs_step_loop_max_err_m_{task}"] = rollout_err
        out[f"float32_vs_float64_plan_diff_{task}"] = f32_err
    local = sensor_only_timing(range(N_INSTANCES["nav"]))
    print(
        f"\n[nav, sensor-only] {local['ms_per_step_nav_local']:.2f} ms per control step, "
        f"{local['cpu_ms_per_step_nav_local']:.2f} CPU-ms (costmap from the last scans + MPPI); privileged with a "
        f"straight-line goal {local['ms_per_step_nav_privileged_straight']:.2f} ms, "
        f"{local['cpu_ms_per_step_nav_privileged_straight']:.2f} CPU-ms; "
        f"success {local['success_nav_local']:.2f} vs {local['success_nav_privileged_straight']:.2f} on "
        f"{N_INSTANCES['nav']} maps"
    )
    out.update(local)
    out["speed_ratio_vs_pytorch_mppi"] = float(max(ratios))
    out["speed_ratio_vs_pytorch_mppi_cpu"] = float(max(cpu_ratios))
    out["load_avg_1min_start"] = load
    out["load_avg_1min_end"] = os.getloadavg()[0]
    print(
        f"\nspeed_ratio_vs_pytorch_mppi (the worse task) = {out['speed_ratio_vs_pytorch_mppi']:.3f} wall, "
        f"{out['speed_ratio_vs_pytorch_mppi_cpu']:.3f} CPU; "
        f"load average (1 min) now {out['load_avg_1min_end']:.2f}"
    )
    print(json.dumps(out))


if __name__ == "__main__":
    main()
