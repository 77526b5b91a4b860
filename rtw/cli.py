"""Command line: ``rtw train | sweep | evaluate | status | collect | figures`` (also ``python -m rtw``)."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

DEFAULT_PROFILE = os.environ.get("RTW_PROFILE", "quick")


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rtw", description="Reward Training Wheels: train, sweep, evaluate, plot.")
    sub = p.add_subparsers(dest="command", required=True)

    t = sub.add_parser("train", help="train one run (resumes a partial run in the same folder)")
    t.add_argument("--task", required=True, help="nav, offroad or tiny")
    t.add_argument("--method", required=True, help="er, rr, rtw, schedule, half or primary_only")
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--profile", default=DEFAULT_PROFILE, help="smoke, quick, paper or a .toml path")
    t.add_argument("--out", default="runs", help="parent folder of run folders")
    t.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    t.add_argument(
        "--extend",
        action="store_true",
        help="train a finished (or partial) run further after raising total_timesteps in its profile",
    )

    s = sub.add_parser("sweep", help="every task x method x seed of a profile, skipping finished runs")
    s.add_argument("--profile", default=DEFAULT_PROFILE)
    s.add_argument("--out", default="runs")
    s.add_argument("--workers", type=int, default=2, help="parallel runs (one per core)")
    s.add_argument("--backend", default="local", choices=["local", "ray"])
    s.add_argument("--tasks", nargs="*", help="restrict to these tasks")
    s.add_argument("--methods", nargs="*", help="restrict to these methods (mppi included)")

    e = sub.add_parser("evaluate", help="final evaluation of a run folder on the full held-out set")
    e.add_argument("run", help="run folder (holds config.json and checkpoint.pt)")

    st = sub.add_parser("status", help="what is done, running, partial or missing")
    st.add_argument("--profile", default=DEFAULT_PROFILE)
    st.add_argument("--out", default="runs")

    c = sub.add_parser("collect", help="copy small result files from run folders into data/")
    c.add_argument("--profile", default=DEFAULT_PROFILE)
    c.add_argument("--out", default="runs")
    c.add_argument("--data", default="data")

    f = sub.add_parser("figures", help="regenerate every table and figure from data/")
    f.add_argument("--data", default="data")
    f.add_argument("--figures", default="figures")
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        return _dispatch(args)
    except (ValueError, FileNotFoundError, KeyError) as exc:
        print(f"rtw {args.command}: error: {exc}", file=sys.stderr)
        return 2


def _dispatch(args: argparse.Namespace) -> int:
    from rtw import experiments

    if args.command == "train":
        profile = experiments.load_profile(args.profile)
        job = experiments.Job(args.task, args.method, args.seed)
        summary = experiments.run_job(
            args.profile, job, args.out, progress_bar=not args.no_progress, extend=args.extend
        )
        print(json.dumps(summary))
        return 0
    if args.command == "sweep":
        profile = experiments.load_profile(args.profile)
        jobs = [
            j
            for j in profile.jobs()
            if (not args.tasks or j.task in args.tasks) and (not args.methods or j.method in args.methods)
        ]
        from tqdm.auto import tqdm

        todo = [j for j in jobs if experiments.job_state(j, Path(args.out), profile.name) != "done"]
        with tqdm(total=len(todo), desc=f"sweep {profile.name}", unit="run") as bar:

            def echo(line: str) -> None:
                bar.write(line)
                if line.startswith(("done ", "FAILED ")):
                    bar.update(1)

            results = experiments.sweep(args.profile, args.out, args.workers, args.backend, only=jobs, echo=echo)
        return 1 if any("error" in r for r in results) else 0
    if args.command == "status":
        rows = experiments.status(args.profile, args.out)
        counts: dict[str, int] = {}
        for job, state in rows:
            counts[state] = counts.get(state, 0) + 1
            print(f"{state:8s} {job.task}/{job.method}/seed{job.seed}")
        print(" ".join(f"{k}={v}" for k, v in sorted(counts.items())))
        return 0
    if args.command == "evaluate":
        from rtw.evaluate import evaluate_run

        result = evaluate_run(Path(args.run))
        print(json.dumps(result["summary"], indent=2))
        return 0
    if args.command == "collect":
        from rtw.report import write_data_readme
        from rtw.results import collect

        name = experiments.load_profile(args.profile).name  # a profile file's results folder is its stem
        written = collect(args.out, name, args.data)
        write_data_readme(args.data)
        print(f"collected {len(written)} files into {args.data}/")
        return 0
    if args.command == "figures":
        from rtw.report import make_all

        made = make_all(args.data, args.figures)
        print(f"wrote {len(made)} files into {args.figures}/")
        return 0
    raise AssertionError(args.command)
