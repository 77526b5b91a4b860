"""Evaluation after training: the final evaluation of a run folder, again, from its checkpoint.

The protocol itself (every controller on the same held-out instances, the paper's metrics) is
:mod:`rtw.episodes`; a student's evaluation during and at the end of training is :mod:`rtw.student`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rtw.checkpoints import load_policy
from rtw.runfiles import read_config, write_json
from rtw.student import final_evaluation


def evaluate_run(run_dir: Path) -> dict[str, Any]:
    """Re-run the final evaluation of a run folder from its checkpoint; (re)writes ``eval.json``."""
    run_dir = Path(run_dir)
    config_path, ckpt_path = run_dir / "config.json", run_dir / "checkpoint.pt"
    if not config_path.exists() or not ckpt_path.exists():
        raise FileNotFoundError(f"{run_dir} is not a run folder (needs config.json and checkpoint.pt)")
    result = final_evaluation(read_config(run_dir), load_policy(ckpt_path))
    write_json(run_dir / "eval.json", result)
    return result
