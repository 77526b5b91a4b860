"""Task calibration: the straight-at-goal heuristic at fixed speeds on the held-out terrains.

The off-road task must need learning: at the default difficulty, steering straight at the goal at
1, 2, 3 or 4 m/s should succeed on at most half of the 30 held-out terrains. Also prints how
often each penalty term fires (share of steps) and the failure modes.

    python benchmarks/offroad_calibration.py [--difficulty 1.0] [--n 30] [--speeds 1 2 3 4] [--runs DIR ...]

``--runs`` names trained run folders (``eval.json`` and ``config.json`` of ``rtw train``); each
policy's final held-out episodes on the same first ``n`` terrains are set beside the best heuristic
speed, paired by terrain: success difference with a 95 % bootstrap CI over terrains. "Clearly better"
means the CI's lower end is above 0.

Last stdout line: JSON ``{"difficulty", "n_terrains", "success": {speed: rate}, "max_success", ...}``
(and ``"policies"`` with ``--runs``).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from rtw.analysis.results import bootstrap_ci
from rtw.envs.offroad.config import OffroadConfig
from rtw.envs.offroad.env import EVAL_INSTANCES, OffroadEnv
from rtw.evaluation.controllers import StraightAtGoalController


def run(speed: float, n: int, cfg: OffroadConfig) -> dict:
    env = OffroadEnv(cfg, split="eval", instances=list(range(n)))
    controller = StraightAtGoalController(speed, cfg)
    metrics, fires, steps = [], {"stall": 0, "tilt": 0}, 0
    for _ in range(n):
        obs, _ = env.reset()
        while True:
            obs, _, term, trunc, info = env.step(controller.act(obs)[0])
            steps += 1
            for k in fires:
                fires[k] += info[f"reward_{k}"] != 0
            if term or trunc:
                metrics.append(info["metrics"])
                break
    env.close()
    mean = {k: float(np.mean([m[k] for m in metrics])) for k in metrics[0]}
    return {
        "speed": speed,
        "success": mean["success"],
        "rollover": mean["rollover"],
        "stuck": mean["stuck"],
        "timeout": mean["timeout"],
        "out_of_bounds": mean["out_of_bounds"],
        "abs_roll_deg": mean["abs_roll_deg_mean"],
        "abs_pitch_deg": mean["abs_pitch_deg_mean"],
        "stall_fire": fires["stall"] / steps,
        "tilt_fire": fires["tilt"] / steps,
        "steps": steps,
        "per_terrain": [m["success"] for m in metrics],
    }


def trained_policy(run_dir: Path, n: int, difficulty: float) -> list[float]:
    """Success (0/1) of a trained run's final evaluation on eval terrains ``0 .. n - 1``."""
    cfg = json.loads((run_dir / "config.json").read_text())
    run_difficulty = cfg.get("env", {}).get("difficulty", OffroadConfig.difficulty)
    if cfg.get("task") != "offroad":
        raise SystemExit(f"{run_dir}: not an off-road run (task {cfg.get('task')!r})")
    if abs(run_difficulty - difficulty) > 1e-9:
        raise SystemExit(f"{run_dir}: trained and evaluated at difficulty {run_difficulty}, not {difficulty}")
    episodes = {int(e["instance"]): e["success"] for e in json.loads((run_dir / "eval.json").read_text())["episodes"]}
    missing = [i for i in range(n) if i not in episodes]
    if missing:
        raise SystemExit(f"{run_dir}: its final evaluation lacks terrains {missing[:5]}... (use a smaller --n)")
    return [float(episodes[i]) for i in range(n)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--difficulty", type=float, default=OffroadConfig.difficulty)
    ap.add_argument("--n", type=int, default=EVAL_INSTANCES)
    ap.add_argument("--speeds", type=float, nargs="+", default=[1.0, 2.0, 3.0, 4.0])
    ap.add_argument("--runs", type=Path, nargs="*", default=[], help="trained off-road run folders")
    args = ap.parse_args()
    cfg = OffroadConfig(difficulty=args.difficulty)
    t0 = time.time()
    rows = []
    for v in args.speeds:
        r = run(v, args.n, cfg)
        rows.append(r)
        print(
            f"v={v:.1f} m/s  success {r['success']:.2f}  rollover {r['rollover']:.2f}  stuck {r['stuck']:.2f}  "
            f"timeout {r['timeout']:.2f}  out {r['out_of_bounds']:.2f}  |roll| {r['abs_roll_deg']:.1f}°  "
            f"|pitch| {r['abs_pitch_deg']:.1f}°  stall fires {r['stall_fire']:.2f}  tilt fires {r['tilt_fire']:.2f}"
        )
    print(f"difficulty {args.difficulty}, {args.n} held-out terrains, {time.time() - t0:.0f} s")
    out = {
        "difficulty": args.difficulty,
        "n_terrains": args.n,
        "success": {str(r["speed"]): r["success"] for r in rows},
        "max_success": max(r["success"] for r in rows),
        "tilt_fire": {str(r["speed"]): round(r["tilt_fire"], 3) for r in rows},
        "stall_fire": {str(r["speed"]): round(r["stall_fire"], 3) for r in rows},
    }
    best = max(rows, key=lambda r: r["success"])
    policies = {}
    for run_dir in args.runs:
        pol = np.array(trained_policy(run_dir, args.n, args.difficulty))
        diff = pol - np.array(best["per_terrain"])
        lo, hi = bootstrap_ci(diff)
        policies[str(run_dir)] = {
            "success": float(pol.mean()),
            "minus_best_heuristic": float(diff.mean()),
            "ci95": [lo, hi],
        }
        verdict = "clearly better" if lo > 0 else ("clearly worse" if hi < 0 else "not clearly different")
        print(
            f"{run_dir}: success {pol.mean():.2f}; minus the heuristic at {best['speed']:.0f} m/s "
            f"{diff.mean():+.2f} [{lo:+.2f}, {hi:+.2f}] (paired by terrain): {verdict}"
        )
    if policies:
        out["policies"] = policies
    print(json.dumps(out))


if __name__ == "__main__":
    main()
