"""Identify the bicycle model of :mod:`rtw.envs.offroad.vehicle_casadi` from PyBullet drives and report its
prediction error.

Logs drives of the PyBullet car (:class:`rtw.envs.offroad.env.OffroadEnv`) under random piecewise-constant
controls (steer in ±max_steer, speed command in [0.5, v_max], each held 0.5-1.5 s) on moderately
rough train terrains, fits ``tau_speed, speed_gain, slope_gain, steer_gain, understeer`` with
``casadi.nlpsol('ipopt')`` (:func:`rtw.envs.offroad.vehicle_casadi.identify`, 1 s windows), and reports the 1 s and 2 s
open-loop position error on held-out drives (other terrains) for the initial guess and the fit.

    python benchmarks/vehicle_identification.py [--drives 10] [--difficulty 0.6]

Last stdout line: JSON with the fitted values and the errors. The fitted values are the defaults of
:class:`rtw.envs.offroad.vehicle_numpy.VehicleParams`.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from dataclasses import asdict

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from rtw.envs.offroad.config import OffroadConfig  # noqa: E402
from rtw.envs.offroad.env import OffroadEnv
from rtw.envs.offroad.vehicle_casadi import FIT_NAMES, DriveLog, VehicleParams, identify, open_loop_error  # noqa: E402


def log_drives(
    n: int, split: str, difficulty: float, steps: int = 150, seed: int = 0, first_index: int = 1000
) -> list[DriveLog]:
    """``n`` PyBullet drives of up to ``steps`` control steps each (cut at the first termination)."""
    cfg = OffroadConfig(difficulty=difficulty, stuck_time_s=1e3, max_time_s=1e3)
    env = OffroadEnv(cfg, split=split, instances=list(range(first_index, first_index + n)))
    rng = np.random.default_rng(seed)
    logs = []
    for _ in range(n):
        env.reset()
        states = [(env._pos[0], env._pos[1], env._yaw, env._speed)]
        controls, hold, a = [], 0, np.zeros(2)
        for _ in range(steps):
            if hold == 0:
                a = np.array([rng.uniform(-1, 1), rng.uniform(2 * 0.5 / cfg.v_max - 1, 1)])
                hold = int(rng.integers(5, 16))
            hold -= 1
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                break
            controls.append((a[0] * cfg.max_steer, (a[1] + 1) * cfg.v_max / 2))
            states.append((env._pos[0], env._pos[1], env._yaw, env._speed))
        s = np.array(states)
        s[:, 2] = np.unwrap(s[:, 2])
        if len(controls) >= 20:
            logs.append(DriveLog(env.terrain, s, np.array(controls), cfg.control_dt))
    env.close()
    return logs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--drives", type=int, default=10)
    ap.add_argument("--difficulty", type=float, default=0.6)
    args = ap.parse_args()
    t0 = time.time()
    fit_logs = log_drives(args.drives, "train", args.difficulty, seed=0)
    test_logs = log_drives(max(4, args.drives // 2), "train", args.difficulty, seed=1, first_index=2000)
    n_fit = sum(len(g.controls) for g in fit_logs)
    n_test = sum(len(g.controls) for g in test_logs)
    print(
        f"logged {len(fit_logs)} fit drives ({n_fit} steps), {len(test_logs)} test drives ({n_test} steps) "
        f"at difficulty {args.difficulty} in {time.time() - t0:.0f} s"
    )
    init = VehicleParams(tau_speed=0.3, speed_gain=1.0, slope_gain=5.0, steer_gain=1.0, understeer=0.0)
    t1 = time.time()
    fitted, info = identify(fit_logs, init=init, horizon=10, stride=2)
    print(
        f"ipopt: {info['status']} after {info['iterations']} iterations, {info['windows']} windows, "
        f"cost {info['cost']:.4g}, {time.time() - t1:.1f} s"
    )
    print("fitted: " + ", ".join(f"{n} = {getattr(fitted, n):.4f}" for n in FIT_NAMES))
    result = {"fitted": {n: round(getattr(fitted, n), 4) for n in FIT_NAMES}, "status": info["status"]}
    for label, params in (("initial", init), ("fitted", fitted)):
        for horizon in (10, 20):
            e = open_loop_error(test_logs, params, horizon)
            print(
                f"{label:8s} {horizon / 10:.0f} s open-loop position error on held-out drives: "
                f"mean {e['mean']:.3f} m, median {e['median']:.3f} m, p90 {e['p90']:.3f} m (n={e['n']})"
            )
            result[f"{label}_err_{horizon // 10}s_m"] = round(e["mean"], 4)
    result["defaults"] = {k: round(v, 4) for k, v in asdict(VehicleParams()).items()}
    print(json.dumps(result))


if __name__ == "__main__":
    main()
