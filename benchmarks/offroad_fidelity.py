"""Does a faster physics setting keep the off-road task? Outcomes of the same 30 held-out terrains.

For each variant of the env (fields of ``OffroadConfig`` laid on a base), the straight-at-goal
heuristic (2 m/s) and privileged MPPI play the first ``--n`` held-out terrains; printed per variant:
success / rollover / stuck counts, how many terrains end with the same outcome as the reference
(the first variant), the mean |roll| and |pitch| (degrees) and the p99 of max(|roll|, |pitch|) of
the heuristic on flat ground at 4 m/s, and the env's control steps per second on this core.

    python benchmarks/offroad_fidelity.py [--n 30] [--no-mppi]

Last stdout line: JSON ``{variant: {"heuristic": {...}, "mppi": {...}, "flat_tilt_p99_deg", "steps_per_s"}}``.
"""

from __future__ import annotations

import argparse
import json
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from rtw.envs.offroad.config import OffroadConfig  # noqa: E402
from rtw.evaluation.controllers import StraightAtGoalController  # noqa: E402
from rtw.evaluation.protocol import evaluate_controller  # noqa: E402

BASE = {"body_collision": True}
VARIANTS: dict[str, dict] = {
    "solver10_settle20": {},
    "solver5_settle5": {"solver_iterations": 5, "settle_steps": 5},
}
"""The reference first: the physics of the committed runs, with the body colliding."""


def outcome(ep: dict) -> str:
    for k in ("success", "rollover", "stuck", "timeout", "out_of_bounds"):
        if ep.get(k):
            return k
    return "other"


def summary(episodes: list[dict], reference: list[dict] | None) -> dict:
    outs = [outcome(e) for e in episodes]
    out = {k: outs.count(k) for k in ("success", "rollover", "stuck", "timeout", "out_of_bounds")}
    out["abs_roll_deg_mean"] = round(float(np.mean([e["abs_roll_deg_mean"] for e in episodes])), 2)
    out["abs_pitch_deg_mean"] = round(float(np.mean([e["abs_pitch_deg_mean"] for e in episodes])), 2)
    if reference is not None:
        out["same_outcome"] = sum(a == outcome(b) for a, b in zip(outs, reference, strict=True))
    return out


def flat_tilt_and_speed(overrides: dict, steps: int = 1500) -> tuple[float, float]:
    """p99 of max(|roll|, |pitch|) (deg) at 4 m/s on flat ground after 0.5 s, and steps/s."""
    from rtw.envs.offroad.env import OffroadEnv

    cfg = OffroadConfig.from_overrides(**overrides)
    env = OffroadEnv(cfg.from_overrides(cfg, difficulty=0.0), split="eval", instances=list(range(10)))
    drive = StraightAtGoalController(4.0, cfg)
    obs, _ = env.reset()
    tilts, t, t0 = [], 0, time.perf_counter()
    for _ in range(steps):
        obs, _, term, trunc, _ = env.step(drive.act(obs)[0])
        t += 1
        if term or trunc:
            obs, t = env.reset()[0], 0
        elif t > 5:
            tilts.append(np.rad2deg(max(abs(env._roll), abs(env._pitch))))
    rate = steps / (time.perf_counter() - t0)
    env.close()
    return float(np.percentile(tilts, 99)), rate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=30)
    ap.add_argument("--no-mppi", action="store_true")
    args = ap.parse_args()
    from rtw.mppi import make_controller

    instances = range(args.n)
    result: dict[str, dict] = {}
    ref: dict[str, list[dict]] = {}
    for name, extra in VARIANTS.items():
        overrides = {**BASE, **extra}
        row: dict = {}
        controllers = {"heuristic": StraightAtGoalController(2.0, OffroadConfig.from_overrides(**overrides))}
        if not args.no_mppi:
            controllers["mppi"] = make_controller("offroad", seed=0)
        for kind, controller in controllers.items():
            t0 = time.perf_counter()
            eps = evaluate_controller("offroad", controller, instances, overrides, max_envs=1)
            row[kind] = summary(eps, ref.get(kind))
            row[kind]["wall_s"] = round(time.perf_counter() - t0, 1)
            ref.setdefault(kind, eps)
        p99, rate = flat_tilt_and_speed(overrides)
        row["flat_tilt_p99_deg"], row["steps_per_s"] = round(p99, 2), round(rate, 1)
        result[name] = row
        print(name, overrides, json.dumps(row), flush=True)
    print(json.dumps(result))


if __name__ == "__main__":
    main()
