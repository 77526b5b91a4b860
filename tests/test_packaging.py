"""What a built wheel ships: every profile file of the source tree, the licence, its SPDX metadata; and
what an installed wheel records of itself in a run's provenance."""

import json
import os
import shutil
import subprocess
import sys
import tomllib
import zipfile
from email.parser import Parser
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> zipfile.ZipFile:
    # from a clean copy: a build/ or *.egg-info left in the work tree (an editable install writes one)
    # lists files that the package-data rules alone would leave out
    src, out = tmp_path_factory.mktemp("src"), tmp_path_factory.mktemp("wheel")
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, src / name)
    shutil.copytree(ROOT / "rtw", src / "rtw", ignore=shutil.ignore_patterns("__pycache__"))
    # no build isolation: the venv's setuptools (a dev extra) builds it offline, in a few seconds
    cmd = [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(out), str(src)]
    subprocess.run(cmd, check=True, capture_output=True, cwd=src)
    (path,) = out.glob("rtw-*.whl")
    return zipfile.ZipFile(path)


def test_wheel_ships_every_profile_of_the_source_tree(wheel):
    source = {p.relative_to(ROOT).as_posix(): p.read_bytes() for p in (ROOT / "rtw" / "profiles").rglob("*.toml")}
    packaged = {n: wheel.read(n) for n in wheel.namelist() if n.startswith("rtw/profiles/") and n.endswith(".toml")}
    assert any("/calibration/" in n for n in source) and any("/ablations/" in n for n in source)
    assert sorted(packaged) == sorted(source)
    assert packaged == source


def test_wheel_carries_the_licence_and_an_spdx_expression(wheel):
    names = wheel.namelist()
    (meta_name,) = [n for n in names if n.endswith(".dist-info/METADATA")]
    meta = Parser().parsestr(wheel.read(meta_name).decode())
    assert meta["License-Expression"] == "MIT"
    assert meta.get_all("License-File") == ["LICENSE"]
    (licence,) = [n for n in names if n.endswith(".dist-info/licenses/LICENSE")]
    assert wheel.read(licence) == (ROOT / "LICENSE").read_bytes()
    assert b"MIT License" in wheel.read(licence) and b"the rtw authors" in wheel.read(licence)


def test_pyproject_license_is_an_spdx_string():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["license"] == "MIT" and project["license-files"] == ["LICENSE"]


def test_provenance_names_rtw_s_own_commit_only(wheel, tmp_path):
    from rtw.runs.config import RunConfig
    from rtw.runs.files import provenance

    project = tmp_path / "project"  # a user's own repository, rtw installed from the wheel into its .venv
    site = project / ".venv" / "site-packages"
    wheel.extractall(site)
    (project / "notes.txt").write_text("mine\n")
    git = ["git", "-c", "user.name=u", "-c", "user.email=u@example.org"]
    for args in (["init", "-q"], ["add", "notes.txt"], ["commit", "-q", "-m", "mine"]):
        subprocess.run([*git, *args], cwd=project, check=True, capture_output=True)
    code = (
        "import json, rtw.runs.files as r; from rtw.runs.config import RunConfig; "
        "print(json.dumps([r.__file__, r.provenance(RunConfig())]))"
    )
    env = {**os.environ, "PYTHONPATH": str(site)}
    done = subprocess.run(
        [sys.executable, "-c", code], cwd=project, env=env, capture_output=True, text=True, check=True
    )
    module, installed = json.loads(done.stdout.splitlines()[-1])
    assert Path(module).is_relative_to(site)
    assert installed["rtw_version"] == "0.1.0" and installed["versions"]["rtw"] is not None
    assert installed["git_commit"] is None and installed["git_dirty"] is None  # not the project's commit
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    if head:  # rtw run from its own checkout (this one): its commit
        assert provenance(RunConfig())["git_commit"] == head


def test_provenance_names_the_cpu_its_minutes_were_measured_on():
    from rtw.runs.config import RunConfig
    from rtw.runs.files import cpu_model, provenance

    machine = provenance(RunConfig())["machine"]
    assert machine["cpu"] == cpu_model() and isinstance(machine["cpu"], str)
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.exists() and "model name" in cpuinfo.read_text():  # x86 Linux; ARM's cpuinfo names no model
        assert machine["cpu"], "a Linux machine that names its CPU in /proc/cpuinfo"
