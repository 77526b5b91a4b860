"""What each ``rtw`` sub-command does (:data:`COMMANDS`): the arguments parsed by :mod:`rtw.cli.parser` in,
the exit status out."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any


def print_json(obj: Any, indent: int | None = None) -> None:
    """Print ``obj`` as strict JSON: NaN and infinities (undefined values) become ``null``."""
    from rtw.runs.files import strict_json

    print(strict_json(obj, indent=indent))


def _train(args: argparse.Namespace) -> int:
    """``rtw train``: one run to completion, resumed if partial; its summary as JSON."""
    from rtw.runs import interrupt
    from rtw.sweep import jobs, profiles

    job = profiles.Job(args.task, args.method, args.seed)
    try:
        summary = jobs.run_job(args.profile, job, args.out, progress_bar=not args.no_progress, extend=args.extend)
    except interrupt.Interrupted as exc:
        run = jobs.interrupted_line(f"{job.task}/{job.method}/seed{job.seed}", exc.checkpoint)
        saved = "" if exc.checkpoint is None else f", checkpoint {exc.checkpoint['path']}"
        raise interrupt.Interrupted(
            exc.signum,
            f"rtw train: stopped by {interrupt.signal_name(exc.signum)}: {run}{saved}; "
            "rerun the same command to resume",
        ) from None
    print_json(summary)
    return 0


def _sweep(args: argparse.Namespace) -> int:
    """``rtw sweep``: every unfinished run of the profiles, in one pool of workers; exit 1 if any failed."""
    from rtw.sweep import plan, profiles, runner

    chosen = {n: profiles.load_profile(n) for n in profiles.profile_names(args.profile)}
    picked = {
        n: [
            j
            for j in profile.jobs()
            if (not args.tasks or j.task in args.tasks)
            and (not args.methods or j.method in args.methods)
            and (args.seeds is None or j.seed in args.seeds)
        ]
        for n, profile in chosen.items()
    }
    if not any(picked.values()):
        every = [j for profile in chosen.values() for j in profile.jobs()]
        which = ", ".join(repr(p.name) for p in chosen.values())
        raise ValueError(
            f"no run of profile {which} matches --tasks {' '.join(args.tasks or ['(any)'])} "
            f"--methods {' '.join(args.methods or ['(any)'])} "
            f"--seeds {' '.join(map(str, args.seeds)) if args.seeds is not None else '(any)'}; its tasks are "
            f"{', '.join(dict.fromkeys(j.task for j in every))}, its methods "
            f"{', '.join(dict.fromkeys(j.method for j in every))} and its seeds "
            f"{', '.join(map(str, sorted({j.seed for j in every})))}"
        )
    from tqdm.auto import tqdm

    plans = plan.plan_sweep(
        list(chosen),
        args.out,
        only=list(dict.fromkeys(j for jobs in picked.values() for j in jobs)),
        data=args.data,
        skip_committed=args.skip_committed,
    )
    desc = f"sweep {plans[0].profile.name}" if len(plans) == 1 else f"sweep of {len(plans)} profiles"
    with tqdm(total=sum(len(p.todo) for p in plans), desc=desc, unit="run") as bar:

        def echo(line: str) -> None:
            bar.write(line)
            if line.startswith(("done ", "FAILED ")):
                bar.update(1)

        results = runner.run_sweep(plans, args.out, args.workers, args.backend, echo, args.progress_every)
    return 1 if any("error" in r for r in results) else 0


def _status(args: argparse.Namespace) -> int:
    """``rtw status``: the state of every run of the profiles, one line each, then the counts."""
    from rtw.sweep import plan, profiles
    from rtw.sweep.progress import format_steps

    data = args.data
    if data is None:
        data = "data" if Path("data").is_dir() else None
    elif not Path(data).is_dir():
        raise FileNotFoundError(f"--data {data}: no such folder (the committed results to count)")
    names = profiles.profile_names(args.profile)
    counts: dict[str, int] = {}
    progress: dict = {}
    rates: dict[str, list[float]] = {}
    for name in names:
        prefix = f"{profiles.load_profile(name).name}: " if len(names) > 1 else ""
        rows = plan.status(name, args.out, data)
        mine = plan.job_progress(name, rows, args.out, data)
        for job, state in rows:
            counts[state] = counts.get(state, 0) + 1
            p = mine.get(job)
            steps = f"  {format_steps(p.done_steps)}/{format_steps(p.total_steps)} steps" if p and p.done_steps else ""
            print(f"{state:12s} {prefix}{job.task}/{job.method}/seed{job.seed}{steps}")
        progress.update({(name, job): p for job, p in mine.items()})
        for key, r in plan.cpu_rates(name, rows, args.out, data).items():  # pooled over the profiles named
            rates.setdefault(key, []).extend(r)
    print(" ".join(f"{k}={v}" for k, v in sorted(counts.items())))
    hours, unknown = plan.cpu_hours_left(progress, rates)
    if hours or unknown:
        timed = f"~{hours:.1f} CPU-hours at the CPU time per step of the finished runs" if hours else "not timed"
        rest = (
            f" (+ {unknown} runs with no finished run of the same task and student to time them)"
            if hours and unknown
            else ""
        )
        n = len(progress)
        print(f"training left: {n} runs, {timed}{rest}; final evaluations and proxies not counted")
    legend = {
        "committed": (
            f"committed: its result is in {data}/ (a sweep into {args.out}/ trains it again; "
            "--skip-committed trains only what data/ lacks)"
        ),
        "parked": "parked: the next rtw sweep resumes it from its checkpoint",
        "parked-stale": "parked-stale: parked under another config; a sweep will not resume it",
        "stale": "stale: a proxy result from before its student was extended; the next sweep runs it again",
    }
    for state, text in legend.items():
        if state in counts:
            print(text)
    return 0


def _park(args: argparse.Namespace) -> int:
    """``rtw park``: the profiles' unfinished runs copied to <data>/_inflight for another machine."""
    from rtw.sweep import profiles
    from rtw.sweep.parking import park

    for name in profiles.profile_names(args.profile):
        profile = profiles.load_profile(name)
        parked, removed, skipped = park(args.out, profile.result_set, args.data, profile.saved_config)
        print(
            f"parked {len(parked)} unfinished runs in {args.data}/_inflight/{profile.result_set} "
            "(commit that folder); "
            f"removed {len(removed)} since collected"
        )
        for folder in skipped:
            print(f"not parked: {folder} was trained with another config than profile {profile.name!r}'s")
    return 0


def _evaluate(args: argparse.Namespace) -> int:
    """``rtw evaluate``: a trained student evaluated again or on other instances; its summary as JSON."""
    from rtw.evaluation.student import evaluate_run, evaluate_trained

    path = Path(args.run)
    if path.is_dir() and (path / "checkpoint.pt").exists() and args.instances is None and args.grids is None:
        result = evaluate_run(path)
    else:
        result = evaluate_trained(path, args.task, args.instances, args.grids, args.cell_size, args.transpose)
    if args.json_out:
        from rtw.runs.files import write_json

        write_json(Path(args.json_out), result)
    print_json(result["summary"], indent=2)
    return 0


def _collect(args: argparse.Namespace) -> int:
    """``rtw collect``: the profiles' finished runs copied into data/, and data/README.md rewritten."""
    from rtw.report import write_data_readme
    from rtw.sweep import profiles
    from rtw.sweep.collect import collect

    written = []
    for name in profiles.profile_names(args.profile):
        written += collect(args.out, profiles.load_profile(name).result_set, args.data)
    write_data_readme(args.data)
    print(f"collected {len(written)} files into {args.data}/")
    return 0


def _video(args: argparse.Namespace) -> int:
    """``rtw video``: one episode of a policy as a GIF; what was written as JSON."""
    from rtw.evaluation.video import make_video

    made = make_video(
        args.run,
        args.out,
        task=args.task,
        instance=args.instance,
        grids=args.grids,
        cell_size=args.cell_size,
        transpose=args.transpose,
        size=args.size,
        fps=args.fps,
        every=args.every,
        max_seconds=args.seconds,
        seed=args.seed,
    )
    print_json(made, indent=2)
    return 0


def _figures(args: argparse.Namespace) -> int:
    """``rtw figures``: every table and figure regenerated from data/."""
    from rtw.report import make_all

    made = make_all(args.data, args.figures)
    print(f"wrote {len(made)} files into {args.figures}/")
    return 0


COMMANDS: dict[str, Any] = {
    "train": _train,
    "sweep": _sweep,
    "status": _status,
    "park": _park,
    "evaluate": _evaluate,
    "collect": _collect,
    "video": _video,
    "figures": _figures,
}
"""The handler of each command: ``args`` in, the exit status out."""
