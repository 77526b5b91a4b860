"""Calibration probe: plain SB3 PPO on the navigation task's own reward (ER, all weights 1).

Trains for a wall-clock budget (or a step budget), then evaluates the deterministic policy once on
each of the 100 held-out maps and prints success overall and per clearance / difficulty band.
Last stdout line: one JSON object with the settings and the measured end point.

    python benchmarks/nav_er_calibration.py --minutes 10 --n-envs 64 --n-steps 128 --batch 2048
"""

from __future__ import annotations

import argparse
import json
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecMonitor

from rtw.envs import navigation as nav
from rtw.evaluation.controllers import PolicyController
from rtw.evaluation.protocol import evaluate_controller
from rtw.method.ppo import make_ppo
from rtw.runs.config import StudentConfig


class _Budget(BaseCallback):
    """Stops training after ``seconds`` of wall time; logs training success every rollout."""

    def __init__(self, seconds: float) -> None:
        super().__init__()
        self.seconds = seconds
        self.t0 = time.time()
        self.succ: list[float] = []
        self.log: list[tuple[int, float, float]] = []

    def _on_step(self) -> bool:
        for info, done in zip(self.locals["infos"], self.locals["dones"], strict=True):
            if done:
                self.succ.append(float(info["is_success"]))
        return time.time() - self.t0 < self.seconds

    def _on_rollout_end(self) -> None:
        if self.succ:
            rate = float(np.mean(self.succ[-500:]))
            self.log.append((self.num_timesteps, time.time() - self.t0, rate))
            if len(self.log) % 20 == 0:
                print(
                    f"steps {self.num_timesteps:>9d}  t {time.time() - self.t0:6.0f}s  train success {rate:.2f}",
                    flush=True,
                )


def evaluate(model: PPO, overrides: dict, n_maps: int = nav.EVAL_INSTANCES) -> list[dict]:
    """One deterministic episode on each held-out map (the evaluation protocol); the episodes' metrics."""
    return evaluate_controller("nav", PolicyController(model), range(n_maps), overrides, max_envs=n_maps)


def bands(episodes: list[dict], key: str, edges: list[float]) -> dict[str, tuple[int, float]]:
    out = {}
    vals = np.array([e[key] for e in episodes])
    succ = np.array([e["success"] for e in episodes])
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        sel = (vals >= lo) & (vals < hi)
        out[f"{key}[{lo:g},{hi:g})"] = (
            int(sel.sum()),
            float(succ[sel].mean()) if sel.any() else float("nan"),
        )
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--total-steps", type=int, default=50_000_000)
    ap.add_argument("--n-envs", type=int, default=64)
    ap.add_argument("--n-steps", type=int, default=128)
    ap.add_argument("--batch", type=int, default=2048)
    ap.add_argument("--epochs", type=int, default=10)
    ap.add_argument("--lr", type=float, default=3e-4)
    ap.add_argument("--gamma", type=float, default=0.99)
    ap.add_argument("--net", type=str, default="64,64")
    ap.add_argument("--beams", type=int, default=72)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--set", nargs="*", default=[], help="NavConfig overrides name=value")
    args = ap.parse_args()
    torch.set_num_threads(1)
    overrides: dict = {"n_beams": args.beams}
    for kv in args.set:
        k, v = kv.split("=")
        overrides[k] = type(getattr(nav.NavConfig(), k))(v)
    venv = VecMonitor(nav.make_vec(args.n_envs, seed=args.seed, split="train", **overrides))
    net = [int(x) for x in args.net.split(",")]
    student = StudentConfig(
        net_arch=net,
        n_steps=args.n_steps,
        batch_size=args.batch,
        n_epochs=args.epochs,
        learning_rate=args.lr,
        gamma=args.gamma,
    )  # the other fields at their defaults: SB3's
    model = make_ppo(venv, student, seed=args.seed)
    cb = _Budget(args.minutes * 60)
    t0 = time.time()
    model.learn(args.total_steps, callback=cb)
    train_s = time.time() - t0
    eps = evaluate(model, overrides)
    succ = float(np.mean([e["success"] for e in eps]))
    by_clear = bands(eps, "clearance_m", [0.0, 0.35, 0.40, 0.50, 10.0])
    by_tort = bands(eps, "tortuosity", [0.0, 1.05, 1.15, 10.0])
    print(f"trained {model.num_timesteps} steps in {train_s:.0f} s ({model.num_timesteps / train_s:.0f} steps/s)")
    print(f"held-out success {succ:.2f} on {len(eps)} maps")
    for k, (n, r) in {**by_clear, **by_tort}.items():
        print(f"  {k:<24s} n={n:3d} success={r:.2f}")
    fields = ("time_s", "dist_to_goal_m", "avg_speed_mps", "collision", "timeout")
    summary = {f: float(np.mean([e[f] for e in eps])) for f in fields}
    summary["time_s_success"] = float(np.mean([e["time_s"] for e in eps if e["success"]] or [np.nan]))
    print(
        json.dumps(
            {
                "success": succ,
                "timesteps": int(model.num_timesteps),
                "train_s": round(train_s, 1),
                "n_envs": args.n_envs,
                "n_steps": args.n_steps,
                "batch": args.batch,
                "epochs": args.epochs,
                "net": net,
                "beams": args.beams,
                "lr": args.lr,
                "gamma": args.gamma,
                "overrides": overrides,
                "bands": {k: v for k, v in {**by_clear, **by_tort}.items()},
                **summary,
                "curve": cb.log[:: max(1, len(cb.log) // 20)],
            }
        )
    )


if __name__ == "__main__":
    main()
