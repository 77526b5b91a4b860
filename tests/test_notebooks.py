"""The ordered notebooks: all execute without error in smoke mode; committed ones carry no machine paths."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

from rtw import notebooks

EXPECTED = [
    "00_overview",
    "01_reward_terms_and_weights",
    "02_navigation_env",
    "03_offroad_env_and_vehicle_model",
    "04_mppi_baseline",
    "05_teacher_and_training",
    "06_table2_results",
    "07_learning_curves",
    "08_weight_evolution",
    "09_physical_proxy",
    "10_trained_students",
    "11_open_questions",
]


def test_notebooks_are_the_ordered_sections() -> None:
    assert [p.stem for p in notebooks.notebook_paths()] == EXPECTED
    assert [p.stem for p in notebooks.notebook_paths(["06", "08_weight"])] == EXPECTED[6:7] + EXPECTED[8:9]
    with pytest.raises(FileNotFoundError, match="no notebook matches"):
        notebooks.notebook_paths(["99_nope"])


def test_committed_notebooks_have_no_errors_and_no_machine_paths() -> None:
    repo = str(notebooks.REPO)
    for path in notebooks.notebook_paths():
        nb = nbformat.read(path, as_version=4)
        for cell in nb.cells:
            for out in cell.get("outputs", []):
                assert out["output_type"] != "error", f"{path.name} holds an error output"
                text = str(out.get("text", "")) + str(out.get("data", {}).get("text/plain", ""))
                assert repo not in text and sys.prefix not in text, f"{path.name} leaks a machine path"
                data = out.get("data", {})
                shown = "image/png" in data or "<Figure size" not in data.get("text/plain", "")
                assert shown, f"{path.name} shows a figure as its repr only (wrap it: Image(report.to_png(fig)))"


def test_strip_paths_replaces_machine_folders() -> None:
    text = f"{notebooks.REPO}/data/smoke and {sys.prefix}/bin/python and /tmp/abc123/rtw/progress.csv"
    assert notebooks.strip_paths(text) == "<repo>/data/smoke and <venv>/bin/python and <tmp>"


def test_every_notebook_executes_in_smoke_mode() -> None:
    """Runs ``python -m rtw.notebooks --execute`` (no writes) as ``make notebooks-check`` does."""
    env = {**os.environ, "RTW_PROFILE": "smoke", "OMP_NUM_THREADS": "1"}
    proc = subprocess.run(
        [sys.executable, "-m", "rtw.notebooks", "--execute"],
        cwd=Path(notebooks.REPO),
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert f"all {len(EXPECTED)} notebooks ran without error" in proc.stdout
