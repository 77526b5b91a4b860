"""Execute the ordered notebooks of ``notebooks/`` (``make notebooks``, ``make notebooks-check``, CI).

``python -m rtw.notebooks --execute [--inplace] [names...]`` runs every notebook (or those whose file
name starts with one of ``names``, e.g. ``06`` or ``06_table2_results``) top to bottom with nbclient,
in order, on the ``python3`` kernel of the current interpreter (its kernel spec is installed into
``sys.prefix`` if Jupyter cannot find one). ``RTW_PROFILE`` (e.g. ``smoke``) is passed to the kernels
through the environment; the notebooks read it. Any cell error fails the run (exit status 1).

With ``--inplace`` the executed notebooks are written back with their outputs, after machine paths
(the repository, the interpreter prefix, the home and temporary folders) have been replaced by
placeholders and per-cell execution timestamps dropped, so that committed notebooks carry no machine
details. Without it they are executed and discarded (a check).

Every notebook starts with the same line, ``nb = setup()`` (:func:`setup`): the profile asked for
through ``RTW_PROFILE`` and the committed results; ``nb.results()`` is the result set it shows.
"""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import re
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import rtw
from rtw import report

REPO = Path(__file__).resolve().parent.parent
NOTEBOOK_DIR = REPO / "notebooks"
KERNEL = "python3"
INLINE_BACKEND = "module://matplotlib_inline.backend_inline"


@dataclass(frozen=True)
class Setup:
    """What every notebook starts from (:func:`setup`)."""

    profile: str | None
    """``RTW_PROFILE`` (e.g. ``"smoke"`` in CI), or ``None``: show the best result set of ``data``."""
    data: Path
    """The committed results (``data/``)."""

    @property
    def live_profile(self) -> str:
        """The profile of the short runs a notebook trains live: ``profile``, else ``"smoke"``."""
        return self.profile or "smoke"

    def results(self) -> report.ResultSet:
        """The result set shown: ``profile``'s if ``data`` holds it, else the best one (quick, then smoke)."""
        return report.load(self.data, self.profile if self.profile in report.profiles_in(self.data) else None)


def setup(data: str | Path = REPO / "data") -> Setup:
    """The first line of every notebook: the profile asked for through ``RTW_PROFILE`` and the data folder."""
    return Setup(profile=os.environ.get("RTW_PROFILE"), data=Path(data))


def package_modules() -> list[dict[str, str]]:
    """Every module of :mod:`rtw` with the first line of its docstring (the map of notebook 00)."""
    rows = []
    for info in pkgutil.walk_packages(rtw.__path__, "rtw."):
        if info.name == "rtw.__main__":  # running it is the command line
            continue
        doc = (importlib.import_module(info.name).__doc__ or "").strip()
        rows.append({"module": info.name, "what it is": doc.splitlines()[0] if doc else ""})
    return rows


def notebook_paths(names: list[str] | None = None, folder: Path = NOTEBOOK_DIR) -> list[Path]:
    """The notebooks of ``folder`` in order; with ``names``, those whose file name starts with one of them."""
    paths = sorted(p for p in Path(folder).glob("*.ipynb") if not p.name.startswith("."))
    if not names:
        if not paths:
            raise FileNotFoundError(f"no notebooks in {folder}")
        return paths
    chosen = [p for p in paths if any(p.name.startswith(n.removesuffix(".ipynb")) for n in names)]
    unknown = [n for n in names if not any(p.name.startswith(n.removesuffix(".ipynb")) for p in paths)]
    if unknown:
        raise FileNotFoundError(f"no notebook matches {unknown} in {folder}; have {[p.stem for p in paths]}")
    return chosen


def ensure_kernel(name: str = KERNEL) -> str:
    """Make sure Jupyter finds kernel ``name``; install ipykernel's spec into ``sys.prefix`` if not.

    jupyter_client starts a spec whose command is ``python`` with ``sys.executable``, so the kernel
    runs in this interpreter's environment (the venv) in either case.
    """
    from jupyter_client.kernelspec import KernelSpecManager, NoSuchKernel

    try:
        KernelSpecManager().get_kernel_spec(name)
    except NoSuchKernel:
        from ipykernel.kernelspec import install

        install(kernel_name=name, prefix=sys.prefix)
    return name


def _path_patterns() -> list[tuple[re.Pattern[str], str]]:
    pairs = [(str(REPO), "<repo>"), (sys.prefix, "<venv>"), (str(Path.home()), "~")]
    pats = [(re.compile(re.escape(a)), b) for a, b in sorted(pairs, key=lambda p: -len(p[0])) if len(a) > 1]
    tmp = re.escape(tempfile.gettempdir().rstrip("/"))
    pats.append((re.compile(tmp + r"/[^\s'\"]*"), "<tmp>"))
    return pats


def strip_paths(text: str, patterns: list[tuple[re.Pattern[str], str]] | None = None) -> str:
    """``text`` with machine paths replaced by ``<repo>``, ``<venv>``, ``~`` and ``<tmp>``."""
    for pat, repl in patterns or _path_patterns():
        text = pat.sub(repl, text)
    return text


def clean(nb: Any) -> Any:
    """Strip machine paths from every text output and drop execution timestamps (in place)."""
    pats = _path_patterns()

    def fix(value: Any) -> Any:
        if isinstance(value, str):
            return strip_paths(value, pats)
        if isinstance(value, list):
            return [fix(v) for v in value]
        return value

    for cell in nb.cells:
        cell.get("metadata", {}).pop("execution", None)
        for out in cell.get("outputs", []):
            if "text" in out:
                out["text"] = fix(out["text"])
            if "traceback" in out:
                out["traceback"] = fix(out["traceback"])
            for mime, value in out.get("data", {}).items():
                if mime.startswith("text/") or mime in ("application/json",):
                    out["data"][mime] = fix(value)
    nb.metadata["kernelspec"] = {"display_name": "Python 3 (ipykernel)", "language": "python", "name": KERNEL}
    return nb


def execute(path: Path, inplace: bool = False, timeout: int = 600) -> float:
    """Run notebook ``path`` top to bottom (cwd: its folder); raise on the first cell error.

    :param inplace: write the executed, cleaned notebook back to ``path``.
    :param timeout: per-cell limit in seconds.
    :return: wall time in seconds.
    """
    import nbformat
    from nbclient import NotebookClient

    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(
        nb,
        timeout=timeout,
        kernel_name=ensure_kernel(),
        resources={"metadata": {"path": str(path.parent)}},
        record_timing=False,
    )
    t0 = time.perf_counter()
    client.execute()
    seconds = time.perf_counter() - t0
    if inplace:
        nbformat.write(clean(nb), path)
    return seconds


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m rtw.notebooks", description=__doc__.split("\n")[0])
    p.add_argument("names", nargs="*", help="notebook name prefixes (default: all), e.g. 06 07_learning_curves")
    p.add_argument("--execute", action="store_true", help="execute the notebooks (required)")
    p.add_argument("--inplace", action="store_true", help="write the executed notebooks back with outputs")
    p.add_argument("--timeout", type=int, default=600, help="per-cell timeout in seconds")
    p.add_argument("--folder", type=Path, default=NOTEBOOK_DIR, help="notebook folder")
    args = p.parse_args(argv)
    if not args.execute:
        p.error("nothing to do: pass --execute")
    # the kernels inherit this environment: plots inline (``make`` exports MPLBACKEND=Agg), one thread
    os.environ["MPLBACKEND"] = INLINE_BACKEND
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    profile = os.environ.get("RTW_PROFILE", "(unset: notebooks use their defaults)")
    try:
        paths = notebook_paths(args.names, args.folder)
    except FileNotFoundError as exc:
        print(f"rtw.notebooks: error: {exc}", file=sys.stderr)
        return 2
    print(f"executing {len(paths)} notebooks, RTW_PROFILE={profile}, inplace={args.inplace}")
    total = 0.0
    for path in paths:
        try:
            seconds = execute(path, inplace=args.inplace, timeout=args.timeout)
        except Exception as exc:  # nbclient raises CellExecutionError, DeadKernelError, timeouts
            print(f"FAILED {path.name}:\n{strip_paths(str(exc))}", file=sys.stderr)
            return 1
        total += seconds
        print(f"ok {path.name}: {seconds:.1f} s")
    print(f"all {len(paths)} notebooks ran without error in {total:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
