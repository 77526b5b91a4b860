"""Writing tables: numbers as text, Markdown and LaTeX tables, and the three files of each table."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd


def fmt(x: float, digits: int = 2, signed: bool = False) -> str:
    """``x`` with ``digits`` decimals (and its sign, ``+`` too, if ``signed``), or an en dash where it is
    missing or not finite."""
    if x is None or not np.isfinite(x):
        return "–"
    return f"{x:+.{digits}f}" if signed else f"{x:.{digits}f}"


def fmt_interval(lo: float, hi: float, digits: int = 2, signed: bool = False) -> str:
    """``[lo, hi]``, each bound as :func:`fmt` writes it."""
    return f"[{fmt(lo, digits, signed)}, {fmt(hi, digits, signed)}]"


def fmt_ci(x: float, lo: float, hi: float, digits: int = 2, signed: bool = False) -> str:
    """``x [lo, hi]``: an estimate and its interval, each as :func:`fmt` writes it."""
    return f"{fmt(x, digits, signed)} {fmt_interval(lo, hi, digits, signed)}"


def fmt_pm(mean: float, std: float, n: int | None = None, digits: int = 2) -> str:
    """``mean ± std`` (``(n=1)`` appended for a single seed), or an en dash without a mean."""
    if not np.isfinite(mean):
        return "–"
    txt = f"{mean:.{digits}f} ± {fmt(std, digits)}"
    return f"{txt} (n={n})" if n is not None and n < 2 else txt


def pct_ci(table: pd.DataFrame, mean: str = "success_mean", low: str = "ci_low", high: str = "ci_high") -> list[str]:
    """Per row, fractions ``mean [low, high]`` as percent with one decimal (en dashes where missing)."""
    rows = zip(table[mean], table[low], table[high], strict=True)
    return [fmt_ci(100 * m, 100 * lo, 100 * hi, 1) for m, lo, hi in rows]


def markdown_table(df: pd.DataFrame) -> str:
    """A GitHub-flavoured Markdown table of ``df`` (all cells as strings)."""
    cols = [str(c) for c in df.columns]
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    for row in df.itertuples(index=False):
        lines.append("| " + " | ".join(str(v).replace("|", "/") for v in row) + " |")
    return "\n".join(lines) + "\n"


def _tex_escape(s: Any) -> str:
    out = str(s)
    for a, b in (("\\", r"\textbackslash{}"), ("&", r"\&"), ("%", r"\%"), ("_", r"\_"), ("#", r"\#")):
        out = out.replace(a, b)
    return out.replace("±", r"$\pm$").replace("–", "--")


def latex_table(df: pd.DataFrame, caption: str, footer: str = "") -> str:
    """A booktabs LaTeX ``table`` of ``df`` with ``caption`` (and ``footer``, a note below the rows)."""
    cols = "l" * len(df.columns)
    lines = [
        r"\begin{table}[tb]",
        r"\centering",
        rf"\caption{{{_tex_escape(caption)}}}",
        rf"\begin{{tabular}}{{{cols}}}",
        r"\toprule",
        " & ".join(_tex_escape(c) for c in df.columns) + r" \\",
        r"\midrule",
    ]
    lines += [" & ".join(_tex_escape(v) for v in row) + r" \\" for row in df.itertuples(index=False)]
    lines += [r"\bottomrule", r"\end{tabular}"]
    lines += [rf"\par\smallskip{{\footnotesize {_tex_escape(footer)}}}"] if footer else []
    lines += [r"\end{table}"]
    return "\n".join(lines) + "\n"


def write_table(
    out: Path,
    stem: str,
    tidy: pd.DataFrame,
    display: pd.DataFrame | list[tuple[str, pd.DataFrame]],
    title: str,
    label: str,
    extra_md: str = "",
    footer: str = "",
) -> list[Path]:
    """Write ``stem.csv`` (tidy numbers), ``stem.md`` and ``stem.tex`` (the display table(s), one per
    ``(subtitle, table)`` pair); ``footer``, if any, is a note below the last table."""
    parts = [("", display)] if isinstance(display, pd.DataFrame) else display
    paths = [out / f"{stem}.csv", out / f"{stem}.md", out / f"{stem}.tex"]
    tidy.to_csv(paths[0], index=False)
    md = "".join((f"## {sub}\n\n" if sub else "") + markdown_table(df) + "\n" for sub, df in parts)
    paths[1].write_text(f"# {title}\n\nData: {label}\n\n{extra_md}{md}" + (f"{footer}\n" if footer else ""))
    tex = "".join(
        latex_table(df, f"{title}{': ' + sub if sub else ''}. Data: {label}", footer if i == len(parts) - 1 else "")
        for i, (sub, df) in enumerate(parts)
    )
    paths[2].write_text(tex)
    return paths
