"""Makefile targets whose behaviour depends on the machine: ``make lab`` as root and as a user."""

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.skipif(shutil.which("make") is None, reason="needs GNU make")
@pytest.mark.parametrize(("uid", "flag"), [("0", True), ("1000", False)])
def test_make_lab_allows_root_only_for_root(tmp_path, uid, flag):
    fake_id = tmp_path / "id"  # `id -u` as the Makefile calls it
    fake_id.write_text(f"#!/bin/sh\necho {uid}\n")
    fake_id.chmod(0o755)
    env = {"PATH": f"{tmp_path}:/usr/bin:/bin"}
    dry = subprocess.run(["make", "-n", "lab"], cwd=ROOT, env=env, capture_output=True, text=True, check=True)
    (line,) = [ln for ln in dry.stdout.splitlines() if "jupyter lab" in ln]
    assert ("--allow-root" in line) == flag, line
