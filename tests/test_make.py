"""Makefile targets whose behaviour depends on the machine: ``make lab`` as root and as a user, ``make setup``'s
word on a CUDA torch without a GPU."""

import shutil
import subprocess
import sys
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


@pytest.mark.skipif(shutil.which("make") is None, reason="needs GNU make")
@pytest.mark.parametrize(
    ("cuda", "gpu", "warned"), [(None, False, False), ("12.8", True, False), ("12.8", False, True)]
)
def test_make_setup_says_so_when_its_torch_is_a_cuda_build_without_a_gpu(tmp_path, cuda, gpu, warned):
    fake = tmp_path / "torch"  # the torch that pip installed, as the check after it sees it
    fake.mkdir()
    (fake / "__init__.py").write_text(
        f"__version__ = '2.13.0'\nclass version:\n    cuda = {cuda!r}\n"
        f"class cuda:\n    is_available = staticmethod(lambda: {gpu})\n"
    )
    dry = subprocess.run(["make", "-n", "-B", "setup"], cwd=ROOT, capture_output=True, text=True, check=True)
    lines = dry.stdout.splitlines()
    (start,) = [i for i, ln in enumerate(lines) if "torch.version.cuda" in ln]
    end = start
    while lines[end].endswith("\\"):  # the shell joins the continued lines
        end += 1
    command = "\n".join(lines[start : end + 1]).replace(".venv/bin/python", sys.executable)
    env = {"PATH": "/usr/bin:/bin", "PYTHONPATH": str(tmp_path)}
    out = subprocess.run(["bash", "-c", command], env=env, capture_output=True, text=True, check=True).stdout
    said = out.splitlines()
    assert said[0] == f"torch 2.13.0 | CUDA {cuda or 'none (CPU build)'}"
    assert len(said) == (2 if warned else 1), out
    if warned:
        assert said[1].startswith("torch: a CUDA 12.8 build on a machine without a GPU")
        assert "rm -rf .venv && make setup TORCH_INDEX=https://download.pytorch.org/whl/cpu" in said[1]
