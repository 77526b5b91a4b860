"""``rtw.figures``: the entry points of ``make figures`` under the name the generated files cite.

``figures/README.md``, ``figures/steps_to_threshold.md`` and ``data/README.md`` point readers to
``rtw.figures.make_all``, ``rtw.figures.claims``, ``rtw.figures.THRESHOLDS`` and
``rtw.figures.write_data_readme``; they live in :mod:`rtw.report`, where everything else of the report
is (import from there).
"""

from __future__ import annotations

from rtw.report import THRESHOLDS, claims, make_all, write_data_readme

__all__ = ["THRESHOLDS", "claims", "make_all", "write_data_readme"]
