"""The ``rtw`` command line's arguments: every sub-command, its options, their checks and defaults."""

from __future__ import annotations

import argparse
import math
import os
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


class Formatter(argparse.ArgumentDefaultsHelpFormatter):
    """Every option's help ends with its default, except options that have none (required ones, and
    those whose help says what leaving them out means)."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        if action.default is None or action.required:
            return action.help
        return super()._get_help_string(action)


def build_parser() -> argparse.ArgumentParser:
    """The ``rtw`` command line: one sub-command per :data:`rtw.cli.commands.COMMANDS` entry."""
    from rtw.sweep.profiles import KNOWN_METHODS, known_tasks

    tasks, methods = known_tasks(), KNOWN_METHODS
    p = argparse.ArgumentParser(
        prog="rtw",
        description="Reward Training Wheels: train, sweep, evaluate, plot.",
        epilog=EPILOG % {"profile": DEFAULT_PROFILE},
        formatter_class=Formatter,
    )
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _add_train(sub, tasks, methods)
    _add_sweep(sub, tasks, methods)
    _add_evaluate(sub, tasks)
    _add_status(sub)
    _add_park(sub)
    _add_collect(sub)
    _add_video(sub)
    _add_figures(sub)
    return p


def _command(sub: Any, name: str, text: str) -> argparse.ArgumentParser:
    return sub.add_parser(name, help=text, description=text, formatter_class=Formatter)


def _profile_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--profile", default=DEFAULT_PROFILE, help=PROFILE_HELP)


def _profiles_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--profile",
        nargs="+",
        default=[DEFAULT_PROFILE],
        metavar="PROFILE",
        help=PROFILE_HELP + "; several, or a folder of .toml profiles (e.g. rtw/profiles/landscape), for each",
    )


def _out_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--out", default="runs", help="parent folder of run folders (<out>/[<group>/]<profile>/<task>/...)"
    )


def _add_train(sub: Any, tasks: tuple[str, ...], methods: tuple[str, ...]) -> None:
    t = _command(sub, "train", "train one run (resumes a partial run in the same folder); prints its summary as JSON")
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
    _profile_option(t)
    _out_option(t)
    t.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    t.add_argument(
        "--extend",
        action="store_true",
        help="train a finished (or partial) run further after raising total_timesteps in its profile; "
        "without it, a run folder trained under another config is refused",
    )


def _add_sweep(sub: Any, tasks: tuple[str, ...], methods: tuple[str, ...]) -> None:
    s = _command(sub, "sweep", "every task x method x seed of a profile, skipping finished runs, resuming partial ones")
    _profiles_option(s)
    _out_option(s)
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
        "--seeds",
        nargs="+",
        type=_int_at_least(0),
        metavar="SEED",
        help="only these seeds (default: every seed of the profile, its extra seeds included)",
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
        "<out>/[<group>/]<profile>/sweep.log; 0 turns it off",
    )


def _add_evaluate(sub: Any, tasks: tuple[str, ...]) -> None:
    from rtw.sweep.profiles import PROXY_TASK

    e = _command(
        sub,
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


def _add_status(sub: Any) -> None:
    st = _command(
        sub, "status", "what is done, running, partial, parked, committed or missing in the sweep of a profile"
    )
    _profiles_option(st)
    _out_option(st)
    st.add_argument(
        "--data",
        help="committed results and parked runs (<data>/_inflight) to count too (default: data, where that folder "
        "exists)",
    )


def _add_park(sub: Any) -> None:
    pk = _command(
        sub,
        "park",
        "copy a profile's unfinished runs (checkpoints included) to <data>/_inflight to commit, so that a sweep on "
        "another machine resumes them; drops parked runs since collected",
    )
    _profiles_option(pk)
    _out_option(pk)
    pk.add_argument("--data", default="data", help="folder of committed results (written: <data>/_inflight/...)")


def _add_collect(sub: Any) -> None:
    c = _command(sub, "collect", "copy the small result files of a profile's run folders into data/")
    _profiles_option(c)
    _out_option(c)
    c.add_argument(
        "--data", default="data", help="folder of committed results (written: <data>/[<group>/]<profile>/...)"
    )


def _add_video(sub: Any) -> None:
    v = _command(
        sub,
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


def _add_figures(sub: Any) -> None:
    f = _command(sub, "figures", "regenerate every table and figure from data/ (no training)")
    f.add_argument("--data", default="data", help="folder of committed results to read")
    f.add_argument("--figures", default="figures", help="folder the tables and plots are written to")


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


def check_outputs(args: argparse.Namespace) -> None:
    """Refuse the output paths that could not be written, before anything is trained or evaluated."""
    if args.command in ("train", "sweep", "status", "park", "collect"):  # --out: the parent of run folders
        _folder_option("--out", args.out)
    if args.command in ("collect", "park"):
        _folder_option("--data", args.data)
    if args.command == "figures":
        _folder_option("--figures", args.figures)
    if getattr(args, "json_out", None) is not None:
        _file_option("--json-out", args.json_out)
