"""Each reward term's share of the off-road return, raw and as the student sees it.

The student's reward passes through ``VecNormalize(norm_reward=True)``: each step's shaped reward is
divided by the running standard deviation of the discounted return (γ of the student) and clipped
to ``±clip_reward``. A term the weights can move matters only through its share of what is left.
:func:`term_shares` drives a fixed controller (by default the straight-at-goal heuristic) over
held-out terrains with the expert weights (all 1), tracks the return statistics as ``VecNormalize``
would over the whole rollout, and reports for each term ``k``:

- ``raw``: ``Σ_t |r_k,t| / Σ_j Σ_t |r_j,t|`` (share of the absolute reward paid);
- ``seen``: the same after normalisation and clipping; a clipped step's terms are scaled alike
  (the clip cuts the step's sum, so each term keeps its part of it);
- ``per_step_mean``: the mean raw value per control step; ``goal_kept``: the fraction of the goal
  bonus that survives the clip on the steps that pay it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

TERMS = ("goal", "progress", "speed", "stall", "tilt")


def term_shares(
    env_overrides: dict[str, Any] | None = None,
    instances: Sequence[int] = range(30),
    speed_mps: float = 2.0,
    gamma: float = 0.99,
    clip_reward: float = 10.0,
    controller: Any = None,
) -> dict[str, Any]:
    """Shares of each term in the return of ``controller`` on the eval terrains ``instances``.

    :param env_overrides: fields of :class:`rtw.envs.offroad.config.OffroadConfig`.
    :param speed_mps: the heuristic's speed when no ``controller`` is given (m/s).
    :param gamma: discount of the student's return (``VecNormalize``'s ``gamma``).
    :param clip_reward: ``VecNormalize``'s clip on the normalised reward.
    """
    from rtw.envs.offroad.config import OffroadConfig
    from rtw.envs.offroad.env import OffroadEnv
    from rtw.evaluation.controllers import StraightAtGoalController

    cfg = OffroadConfig.from_overrides(**(env_overrides or {}))
    controller = controller or StraightAtGoalController(speed_mps, cfg)
    env = OffroadEnv(cfg, split="eval", instances=list(instances))
    rows: list[list[float]] = []
    episodes = successes = 0
    controller.reset(1)
    for _ in instances:
        obs, _ = env.reset()
        controller.episode_start(0)
        while True:
            views = [getattr(env, controller.view)()] if controller.view else None
            obs, _, term, trunc, info = env.step(controller.act(obs[None], views)[0])
            rows.append([info[f"reward_{k}"] for k in TERMS])
            if term or trunc:
                episodes += 1
                successes += bool(info.get("is_success"))
                rows.append([np.nan] * len(TERMS))  # episode boundary marker
                break
    env.close()
    r = np.array(rows)
    boundary = np.isnan(r[:, 0])
    # VecNormalize's return variance: ret = ret * gamma + reward, reset at episode ends (one env)
    ret, rets = 0.0, []
    for i, row in enumerate(r):
        if boundary[i]:
            ret = 0.0
            continue
        ret = ret * gamma + row.sum()
        rets.append(ret)
    std = float(np.std(rets)) + 1e-8
    terms = r[~boundary]
    total = terms.sum(axis=1)
    seen_total = np.clip(total / std, -clip_reward, clip_reward)
    scale = np.divide(seen_total, total, out=np.zeros_like(total), where=total != 0)
    raw_abs = np.abs(terms).sum(axis=0)
    seen_abs = np.abs(terms * scale[:, None]).sum(axis=0)
    goal_steps = terms[:, 0] != 0
    goal_kept = float((scale[goal_steps] * std).mean()) if goal_steps.any() else None
    return {
        "terms": list(TERMS),
        "raw": dict(zip(TERMS, (raw_abs / raw_abs.sum()).round(4).tolist(), strict=True)),
        "seen": dict(zip(TERMS, (seen_abs / seen_abs.sum()).round(4).tolist(), strict=True)),
        "per_step_mean": dict(zip(TERMS, terms.mean(axis=0).round(4).tolist(), strict=True)),
        "return_std": round(std, 3),
        "goal_kept": None if goal_kept is None else round(goal_kept, 3),
        "clipped_steps": float((np.abs(total / std) > clip_reward).mean()),
        "n_steps": int(len(terms)),
        "episodes": episodes,
        "success_rate": successes / max(episodes, 1),
    }
