"""Check that two ``figures/`` folders hold the same tables: every ``*.md`` and ``*.csv`` byte-identical
apart from the timing line of ``README.md`` ("... without training, in 2.5 s.").

Used to show that a refactor leaves ``make figures`` unchanged: copy ``figures/`` before the change,
run ``make figures`` after it, and compare.

    cp -r figures /tmp/figures_before && <change> && make figures
    python benchmarks/figures_identity.py /tmp/figures_before figures

Without a second folder, the tables are regenerated from ``data/`` into a temporary folder and compared
with the first (default: the committed ``figures/``, so that a bare run checks them against ``data/``).
``--renamed OLD=NEW ...`` compares modulo module names that the generated text cites and a refactor moved
(the only change a code move may make to them). Prints one line per differing file; last stdout line:
JSON ``{"files", "identical", "differing"}``;
exit status 1 if any file differs or is missing on one side.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import tempfile
from pathlib import Path

TIMING = re.compile(rb"\bin \d+(\.\d+)? s\. Do not edit\b")
"""The one line that changes from run to run: how long ``make figures`` took."""


def comparable(path: Path, renamed: dict[bytes, bytes] | None = None) -> bytes:
    """The file's bytes with the timing line blanked out and each old name of ``renamed`` (a module a
    generated text cites, moved by a refactor) replaced by its new one."""
    data = path.read_bytes()
    for old, new in (renamed or {}).items():
        data = re.sub(rb"(?<![\w.])" + re.escape(old) + rb"(?![\w])", new, data)
    return b"\n".join(TIMING.sub(b"in <t> s. Do not edit", line) for line in data.split(b"\n"))


def compare(before: Path, after: Path, renamed: dict[bytes, bytes] | None = None) -> dict[str, list[str]]:
    """``{"identical": [...], "differing": [...]}``: file names of ``*.md`` and ``*.csv`` in either folder."""
    names = sorted({p.name for d in (before, after) for p in d.iterdir() if p.suffix in (".md", ".csv")})
    out: dict[str, list[str]] = {"identical": [], "differing": []}
    for name in names:
        a, b = before / name, after / name
        same = a.exists() and b.exists() and comparable(a, renamed) == comparable(b)
        out["identical" if same else "differing"].append(name)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("before", type=Path, nargs="?", default=Path("figures"), help="figures folder made before")
    ap.add_argument("after", type=Path, nargs="?", help="figures folder made after it (default: regenerate)")
    ap.add_argument("--data", type=Path, default=Path("data"), help="results folder to regenerate from")
    ap.add_argument(
        "--renamed",
        nargs="*",
        default=[],
        metavar="OLD=NEW",
        help="module names the files of BEFORE cite that a refactor renamed (rtw.results=rtw.analysis.results)",
    )
    args = ap.parse_args()
    renamed = {a.split("=")[0].encode(): a.split("=")[1].encode() for a in args.renamed}
    with tempfile.TemporaryDirectory() as tmp:
        after = args.after
        if after is None:
            from rtw.report import make_all

            after = Path(tmp) / "figures"
            make_all(args.data, after)
        result = compare(args.before, after, renamed)
    for name in result["differing"]:
        print(f"differs: {name}")
    n = len(result["identical"]) + len(result["differing"])
    print(f"{len(result['identical'])} of {n} tables identical (timing line aside)")
    print(json.dumps({"files": n, "identical": len(result["identical"]), "differing": result["differing"]}))
    return 1 if result["differing"] else 0


if __name__ == "__main__":
    sys.exit(main())
