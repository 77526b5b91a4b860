"""Command line: ``rtw train | sweep | evaluate | status | collect | figures`` (also ``python -m rtw``)."""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path
from typing import Any

DEFAULT_PROFILE = os.environ.get("RTW_PROFILE", "quick")
PROFILE_HELP = "smoke (seconds), quick, paper, or a .toml path; $RTW_PROFILE sets the default"
EPILOG = (
    "environment: RTW_PROFILE sets the default --profile of every command (now: %(profile)s). "
    "A first run of seconds: rtw train --task nav --method er --profile smoke. "
    "'rtw COMMAND --help' shows each command's options and their defaults."
)


def _int_at_least(minimum: int):
    """An argparse ``type``: an integer >= ``minimum`` (``--seed`` >= 0, ``--workers`` >= 1)."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or value < minimum:
            raise argparse.ArgumentTypeError(f"must be an integer >= {minimum}, got {text}")
        return value

    return parse


def _number_above(minimum: float, or_equal: bool = False):
    """An argparse ``type``: a finite number > ``minimum`` (>= with ``or_equal``)."""
    sign = ">=" if or_equal else ">"

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not math.isfinite(value) or value < minimum or (value == minimum and not or_equal):
            raise argparse.ArgumentTypeError(f"must be a finite number {sign} {minimum:g}, got {text}")
        return value

    return parse


class _Formatter(argparse.ArgumentDefaultsHelpFormatter):
    """Every option's help ends with its default, except options that have none (required ones, and
    those whose help says what leaving them out means)."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        if action.default is None or action.required:
            return action.help
        return super()._get_help_string(action)


def _parser() -> argparse.ArgumentParser:
    from rtw.sweep.profiles import KNOWN_METHODS, PROXY_TASK, known_tasks

    tasks, methods = known_tasks(), KNOWN_METHODS
    fmt = _Formatter
    p = argparse.ArgumentParser(
        prog="rtw",
        description="Reward Training Wheels: train, sweep, evaluate, plot.",
        epilog=EPILOG % {"profile": DEFAULT_PROFILE},
        formatter_class=fmt,
    )
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def command(name: str, text: str) -> argparse.ArgumentParser:
        return sub.add_parser(name, help=text, description=text, formatter_class=fmt)

    def profile_option(parser: argparse.ArgumentParser) -> None:
        parser.add_argument("--profile", default=DEFAULT_PROFILE, help=PROFILE_HELP)

    def profiles_option(parser: argparse.ArgumentParser) -> None:
        parser.add_argument(
            "--profile",
            nargs="+",
            default=[DEFAULT_PROFILE],
            metavar="PROFILE",
            help=PROFILE_HELP + "; several, or a folder of .toml profiles (e.g. rtw/profiles/landscape), for each",
        )

    def out_option(parser: argparse.ArgumentParser) -> None:
        parser.add_argument("--out", default="runs", help="parent folder of run folders (<out>/<profile>/<task>/...)")

    t = command("train", "train one run (resumes a partial run in the same folder); prints its summary as JSON")
    t.add_argument(
        "--task",
        required=True,
        choices=tasks,
        help="the task, required (offroad_proxy: the Table III proxy of a finished offroad run)",
    )
    t.add_argument(
        "--method",
        required=True,
        choices=methods,
        help="the method, required (mppi and heuristic: controllers that do not learn)",
    )
    t.add_argument("--seed", type=_int_at_least(0), default=0, help="seed of the run (>= 0)")
    profile_option(t)
    out_option(t)
    t.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    t.add_argument(
        "--extend",
        action="store_true",
        help="train a finished (or partial) run further after raising total_timesteps in its profile; "
        "without it, a run folder trained under another config is refused",
    )

    s = command("sweep", "every task x method x seed of a profile, skipping finished runs, resuming partial ones")
    profiles_option(s)
    out_option(s)
    s.add_argument(
        "--workers", type=_int_at_least(1), default=2, help="parallel runs (one per core; a local Ray cluster's CPUs)"
    )
    s.add_argument(
        "--backend",
        default="local",
        choices=["local", "ray"],
        help="local process pool, or Ray (the cluster named by $RAY_ADDRESS, else a local one)",
    )
    s.add_argument(
        "--tasks",
        nargs="+",
        choices=tasks,
        metavar="TASK",
        help=f"only these tasks, of {', '.join(tasks)} (default: every task of the profile)",
    )
    s.add_argument(
        "--methods",
        nargs="+",
        choices=methods,
        metavar="METHOD",
        help=f"only these methods, of {', '.join(methods)} (default: every method of the profile)",
    )

    s.add_argument(
        "--data",
        default="data",
        help="runs parked in <data>/_inflight by another machine (rtw park) are resumed first",
    )
    s.add_argument(
        "--skip-committed",
        action="store_true",
        help="leave out runs whose results are committed in <data>/ (rtw status: 'committed'): train only "
        "what data/ lacks; without it every run of the profile is trained into --out",
    )
    s.add_argument(
        "--progress-every",
        type=_number_above(0, or_equal=True),
        default=60.0,
        metavar="SECONDS",
        help="show each run in flight (task, method, seed, steps, success) this often, also in "
        "<out>/<profile>/sweep.log; 0 turns it off",
    )

    e = command(
        "evaluate",
        "evaluate a trained student on the held-out set or on your occupancy grids; prints its summary as JSON",
    )
    e.add_argument(
        "run",
        help="a run folder (config.json, checkpoint.pt: its final evaluation is redone and eval.json rewritten "
        "unless --instances or --grids is given), a shipped student folder (policy.zip, config.json) or an "
        "SB3 .zip of your own (with --task; a vecnormalize.pkl beside it is used)",
    )
    e.add_argument(
        "--task", choices=[t for t in tasks if t != PROXY_TASK], help="task of the student (default: its config.json)"
    )
    e.add_argument(
        "--instances",
        type=_int_at_least(1),
        help="play the first N held-out instances, or with --grids the first N grids (default: the run's final "
        "set; every grid)",
    )
    e.add_argument(
        "--grids",
        help="navigation: a .npy occupancy grid (0 free, 1 occupied; or a stack n x rows x cols) or a .npz of "
        "them, played once each instead of the held-out maps (rtw.envs.navigation.maps.load_grid) "
        "(default: the held-out maps)",
    )
    e.add_argument("--cell-size", type=_number_above(0), default=0.15, help="size of a grid cell (m), with --grids")
    e.add_argument("--transpose", action="store_true", help="with --grids: rows, not columns, are the travel direction")
    e.add_argument(
        "--json-out",
        help="also write the summary and every episode to this JSON file (default: print the summary only)",
    )

    st = command("status", "what is done, running, partial, parked, committed or missing in the sweep of a profile")
    profiles_option(st)
    out_option(st)
    st.add_argument(
        "--data",
        help="committed results and parked runs (<data>/_inflight) to count too (default: data, where that folder "
        "exists)",
    )

    pk = command(
        "park",
        "copy a profile's unfinished runs (checkpoints included) to <data>/_inflight to commit, so that a sweep on "
        "another machine resumes them; drops parked runs since collected",
    )
    profiles_option(pk)
    out_option(pk)
    pk.add_argument("--data", default="data", help="folder of committed results (written: <data>/_inflight/...)")

    c = command("collect", "copy the small result files of a profile's run folders into data/")
    profiles_option(c)
    out_option(c)
    c.add_argument("--data", default="data", help="folder of committed results (written: <data>/<profile>/...)")

    v = command(
        "video",
        "watch a policy: one episode of a student or of MPPI as a GIF (navigation from above with the lidar, "
        "off-road from a chase camera); prints what it wrote as JSON",
    )
    v.add_argument(
        "run",
        help="a run folder (config.json, checkpoint.pt), a shipped student folder (policy.zip, config.json), an "
        "SB3 .zip (with --task), or 'mppi' (the MPPI planner, with --task)",
    )
    v.add_argument("--out", required=True, help="the .gif to write, required (its folder must exist)")
    v.add_argument(
        "--task", choices=["nav", "offroad"], help="task of the student (default: its config.json); needed for mppi"
    )
    v.add_argument(
        "--instance",
        type=_int_at_least(0),
        default=0,
        help="held-out map (nav, 0-99) or terrain (offroad) to play; with --grids, which grid of the file",
    )
    v.add_argument(
        "--grids",
        help="navigation: a .npy occupancy grid (0 free, 1 occupied; or a stack) or a .npz, as for rtw evaluate "
        "(default: the held-out maps)",
    )
    v.add_argument("--cell-size", type=float, default=0.15, help="size of a grid cell (m), with --grids")
    v.add_argument("--transpose", action="store_true", help="with --grids: rows, not columns, are the travel direction")
    v.add_argument("--size", type=_int_at_least(16), default=256, help="frame width (pixels; nav: the longer side)")
    v.add_argument(
        "--fps", type=float, default=10.0, help="frames per second of the GIF (10 with --every 1: real time)"
    )
    v.add_argument("--every", type=_int_at_least(1), default=1, help="keep one frame per this many control steps")
    v.add_argument(
        "--seconds",
        type=float,
        metavar="S",
        help="stop after this much simulated time (s) (default: the whole episode)",
    )
    v.add_argument("--seed", type=_int_at_least(0), default=0, help="sampling seed of mppi")

    f = command("figures", "regenerate every table and figure from data/ (no training)")
    f.add_argument("--data", default="data", help="folder of committed results to read")
    f.add_argument("--figures", default="figures", help="folder the tables and plots are written to")
    return p


def _print_json(obj: Any, indent: int | None = None) -> None:
    """Print ``obj`` as strict JSON: NaN and infinities (undefined values) become ``null``."""
    from rtw.runs.files import strict_json

    print(strict_json(obj, indent=indent))


def _folder_option(option: str, path: str) -> None:
    """Refuse a folder to write into that is a file, or lies under one (before any work)."""
    for p in (Path(path), *Path(path).parents):
        if p.exists():
            if not p.is_dir():
                raise ValueError(f"{option} {path}: {p} is a file, not a folder")
            return


def _file_option(option: str, path: str) -> None:
    """Refuse a file to write that is a folder, or whose folder does not exist (before any work)."""
    p = Path(path)
    if p.is_dir():
        raise ValueError(f"{option} {path} is a folder, not a file")
    if not p.parent.is_dir():
        what = "is a file, not a folder" if p.parent.exists() else "does not exist"
        raise ValueError(f"{option} {path}: its folder {p.parent} {what}")


def _check_outputs(args: argparse.Namespace) -> None:
    """Refuse the output paths that could not be written, before anything is trained or evaluated."""
    if args.command in ("train", "sweep", "status", "park", "collect"):  # --out: the parent of run folders
        _folder_option("--out", args.out)
    if args.command in ("collect", "park"):
        _folder_option("--data", args.data)
    if args.command == "figures":
        _folder_option("--figures", args.figures)
    if getattr(args, "json_out", None) is not None:
        _file_option("--json-out", args.json_out)


STOPPABLE = ("train", "sweep", "evaluate")
"""The commands that Ctrl-C (SIGINT) and SIGTERM stop at a clean point, in one line, with a last
checkpoint (:mod:`rtw.runs.interrupt`); a second signal exits at once. Others stop as Python does."""


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    from rtw.runs import interrupt

    try:
        _check_outputs(args)
        if args.command not in STOPPABLE:
            return _dispatch(args)
        with interrupt.graceful(f"rtw {args.command}"):
            return _dispatch(args)
    except interrupt.Interrupted as exc:  # one line; 130 for SIGINT, 143 for SIGTERM
        line = exc.message if exc.message.startswith(("rtw ", "sweep ")) else f"rtw {args.command}: {exc.message}"
        print(line, file=sys.stderr)
        return exc.exit_code
    except (ValueError, FileNotFoundError, KeyError) as exc:
        print(f"rtw {args.command}: error: {exc}", file=sys.stderr)
        return 2


def _dispatch(args: argparse.Namespace) -> int:
    from rtw.sweep import jobs, plan, profiles, runner

    if args.command == "train":
        from rtw.runs import interrupt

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
        _print_json(summary)
        return 0
    if args.command == "sweep":
        chosen = {n: profiles.load_profile(n) for n in profiles.profile_names(args.profile)}
        picked = {
            n: [
                j
                for j in profile.jobs()
                if (not args.tasks or j.task in args.tasks) and (not args.methods or j.method in args.methods)
            ]
            for n, profile in chosen.items()
        }
        if not any(picked.values()):
            every = [j for profile in chosen.values() for j in profile.jobs()]
            which = ", ".join(repr(p.name) for p in chosen.values())
            raise ValueError(
                f"no run of profile {which} matches --tasks {' '.join(args.tasks or ['(any)'])} "
                f"--methods {' '.join(args.methods or ['(any)'])}; its tasks are "
                f"{', '.join(dict.fromkeys(j.task for j in every))} and its methods "
                f"{', '.join(dict.fromkeys(j.method for j in every))}"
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
    if args.command == "status":
        data = args.data
        if data is None:
            data = "data" if Path("data").is_dir() else None
        elif not Path(data).is_dir():
            raise FileNotFoundError(f"--data {data}: no such folder (the committed results to count)")
        names = profiles.profile_names(args.profile)
        counts: dict[str, int] = {}
        for name in names:
            prefix = f"{profiles.load_profile(name).name}: " if len(names) > 1 else ""
            for job, state in plan.status(name, args.out, data):
                counts[state] = counts.get(state, 0) + 1
                print(f"{state:12s} {prefix}{job.task}/{job.method}/seed{job.seed}")
        print(" ".join(f"{k}={v}" for k, v in sorted(counts.items())))
        legend = {
            "committed": f"committed: its result is in {data}/ (a sweep into {args.out}/ trains it again)",
            "parked": "parked: the next rtw sweep resumes it from its checkpoint",
            "parked-stale": "parked-stale: parked under another config; a sweep will not resume it",
        }
        for state, text in legend.items():
            if state in counts:
                print(text)
        return 0
    if args.command == "park":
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
    if args.command == "evaluate":
        from rtw.evaluation.student import evaluate_run, evaluate_trained

        path = Path(args.run)
        if path.is_dir() and (path / "checkpoint.pt").exists() and args.instances is None and args.grids is None:
            result = evaluate_run(path)
        else:
            result = evaluate_trained(path, args.task, args.instances, args.grids, args.cell_size, args.transpose)
        if args.json_out:
            from rtw.runs.files import write_json

            write_json(Path(args.json_out), result)
        _print_json(result["summary"], indent=2)
        return 0
    if args.command == "collect":
        from rtw.report import write_data_readme
        from rtw.sweep.collect import collect

        written = []
        for name in profiles.profile_names(args.profile):
            written += collect(args.out, profiles.load_profile(name).result_set, args.data)
        write_data_readme(args.data)
        print(f"collected {len(written)} files into {args.data}/")
        return 0
    if args.command == "video":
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
        _print_json(made, indent=2)
        return 0
    if args.command == "figures":
        from rtw.report import make_all

        made = make_all(args.data, args.figures)
        print(f"wrote {len(made)} files into {args.figures}/")
        return 0
    raise AssertionError(args.command)
