"""Command line: ``rtw train | sweep | evaluate | status | park | collect | video | figures`` (also
``python -m rtw``). Its arguments: :mod:`rtw.cli.parser`; what each command does: :mod:`rtw.cli.commands`."""

from __future__ import annotations

import sys

from rtw.cli.parser import build_parser, check_outputs

STOPPABLE = ("train", "sweep", "evaluate")
"""The commands that Ctrl-C (SIGINT) and SIGTERM stop at a clean point, in one line, with a last
checkpoint (:mod:`rtw.runs.interrupt`); a second signal exits at once. Others stop as Python does."""


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from rtw.cli.commands import COMMANDS
    from rtw.runs import interrupt

    try:
        check_outputs(args)
        if args.command not in STOPPABLE:
            return COMMANDS[args.command](args)
        with interrupt.graceful(f"rtw {args.command}"):
            return COMMANDS[args.command](args)
    except interrupt.Interrupted as exc:  # one line; 130 for SIGINT, 143 for SIGTERM
        line = exc.message if exc.message.startswith(("rtw ", "sweep ")) else f"rtw {args.command}: {exc.message}"
        print(line, file=sys.stderr)
        return exc.exit_code
    except (ValueError, FileNotFoundError, KeyError) as exc:
        print(f"rtw {args.command}: error: {exc}", file=sys.stderr)
        return 2
