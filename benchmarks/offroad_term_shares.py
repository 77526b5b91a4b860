"""Each off-road reward term's share of the return, raw and after VecNormalize's scaling and clip.

For the committed runs' form (speed, stall and tilt per second, clip 10) and the paper's per-step
form, with and without the clip, on the offroad_paper task (``rtw/profiles/offroad_paper.toml``'s env
settings but the form: the body collides): the straight-at-goal heuristic (2 m/s) and privileged MPPI
drive the first ``--n`` held-out terrains with the expert weights (see :mod:`rtw.evaluation.term_shares`).
The controllers read no more of the student's observation than the goal's bearing, so its options (the
far patch and body rates, on in the measurement of 2026-12-18) do not change the shares.

    python benchmarks/offroad_term_shares.py [--n 30] [--no-mppi]

Last stdout line: JSON ``{form: {controller: {"raw", "seen", "per_step_mean", "goal_kept", ...}}}``.
"""

from __future__ import annotations

import argparse
import json

from rtw.evaluation.term_shares import term_shares
from rtw.sweep.profiles import load_profile

TASK = {k: v for k, v in load_profile("offroad_paper").env("offroad").items() if k != "aux_per"}
FORMS = {
    "per_second_clip10": ({"aux_per": "second"}, 10.0),
    "per_second_noclip": ({"aux_per": "second"}, 1e6),
    "per_step_clip10": ({"aux_per": "step"}, 10.0),
    "per_step_noclip": ({"aux_per": "step"}, 1e6),
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=30)
    ap.add_argument("--no-mppi", action="store_true")
    args = ap.parse_args()
    from rtw.mppi import make_controller

    out: dict[str, dict] = {}
    for form, (env, clip) in FORMS.items():
        out[form] = {}
        controllers = {"heuristic": None} if args.no_mppi else {"heuristic": None, "mppi": "mppi"}
        for name, kind in controllers.items():
            ctl = make_controller("offroad", seed=0) if kind == "mppi" else None
            res = term_shares({**TASK, **env}, range(args.n), clip_reward=clip, controller=ctl)
            out[form][name] = res
            print(form, name, "raw", res["raw"], "seen", res["seen"], "goal kept", res["goal_kept"], flush=True)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
