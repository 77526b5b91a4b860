"""Every table and figure of the paper, regenerated from the committed results in ``data/`` (the report).

``make_all(data_dir, figures_dir)`` (``make figures``, ``rtw figures``) reads one result set
``data/<profile>/`` (``quick`` if present, else ``smoke``, labelled as such) and writes, without any
training:

- Table I (``table1_hyperparameters``): the student/teacher settings of the ``paper`` profile next to
  the paper's Table I, plus the settings the shown data were produced with;
- Table II (``table2_results``): every method on every task, mean ± std over seeds, next to
  :data:`PAPER_TABLE2`;
- Table III proxy (``table3_proxy``): the simulated rock-garden proxy (``<profile>/offroad_proxy/``)
  next to :data:`PAPER_TABLE3`, the paper's physical results;
- ``steps_to_threshold``: the training steps each method needs to reach :data:`THRESHOLDS`;
- Fig. 3 (``fig3_learning_curves``): held-out success rate vs environment steps, mean over seeds with a
  95 % Student-t band, one legend below the panels (steps to the threshold: ``steps_to_threshold``);
- Fig. 4 (``fig4_weight_evolution``): RTW's auxiliary weights vs environment steps, 95 % Student-t band, w = 1;
- ``claims.csv`` and ``README.md``: each claim of the paper, our number with its CI, and a verdict
  computed from the data.

Tables are written as Markdown, CSV and LaTeX; plots as PNG and PDF. Every artefact names the data it
shows (profile, seeds, commit, date). Missing tasks or methods are stated, never fatal.

The package: ``paper`` (the paper's numbers, labels, colours), ``resultset`` (:class:`ResultSet`,
:func:`load`), ``format`` (Markdown/LaTeX/CSV writers), ``tables``, ``plots``, ``claims``, ``build``
(:func:`make_all`: one step per artefact, then the REPRODUCTION block) and ``readmes`` (the generated
READMEs and the REPRODUCTION block's text); beside them the tables of the open questions
(``offroad``, ``landscape``, ``misspecified``) and ``teacher_signal`` (the teacher's power analysis). The
interval statistics are :mod:`rtw.analysis.results`'. Everything a notebook uses is importable from here.
"""

from __future__ import annotations

from rtw.report.build import make_all
from rtw.report.claims import VERDICTS, claims, weight_phases
from rtw.report.format import latex_table, markdown_table
from rtw.report.paper import (
    METHOD_COLORS,
    METHOD_LABELS,
    METHOD_ORDER,
    PAPER_FIG4,
    PAPER_SPEEDUP,
    PAPER_TABLE1,
    PAPER_TABLE2,
    PAPER_TABLE3,
    PAPER_TASKS,
    TABLE2_METRICS,
    TASK_LABELS,
    THRESHOLDS,
)
from rtw.report.plots import plot_learning_curves, plot_weight_evolution, seed_curves, to_png, weight_columns
from rtw.report.readmes import describe_data, update_report, write_data_readme
from rtw.report.resultset import ResultSet, load, profiles_in, select_profile
from rtw.report.tables import (
    ablation_display,
    ablation_table,
    compute_display,
    compute_table,
    table1,
    table1_display,
    table2,
    table2_display,
    table3,
    table3_display,
    threshold_hits,
    threshold_table,
)

__all__ = [
    "METHOD_COLORS",
    "METHOD_LABELS",
    "METHOD_ORDER",
    "PAPER_FIG4",
    "PAPER_SPEEDUP",
    "PAPER_TABLE1",
    "PAPER_TABLE2",
    "PAPER_TABLE3",
    "PAPER_TASKS",
    "TABLE2_METRICS",
    "TASK_LABELS",
    "THRESHOLDS",
    "VERDICTS",
    "ResultSet",
    "ablation_display",
    "ablation_table",
    "claims",
    "compute_display",
    "compute_table",
    "describe_data",
    "latex_table",
    "load",
    "make_all",
    "markdown_table",
    "plot_learning_curves",
    "plot_weight_evolution",
    "profiles_in",
    "seed_curves",
    "select_profile",
    "table1",
    "table1_display",
    "table2",
    "table2_display",
    "table3",
    "table3_display",
    "threshold_hits",
    "threshold_table",
    "to_png",
    "update_report",
    "weight_columns",
    "weight_phases",
    "write_data_readme",
]
