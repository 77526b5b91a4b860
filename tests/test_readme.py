import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"


def python_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)


def test_readme_sb3_example_runs_and_sets_weights():
    blocks = python_blocks()
    assert blocks, "README has no python example"
    scope: dict = {}
    exec(compile(blocks[0], "README.md", "exec"), scope)
    teacher, shaped, model = scope["teacher"], scope["shaped"], scope["model"]
    assert model.num_timesteps >= 20_000
    assert teacher.iteration >= 39 and teacher.n_updates >= 7
    assert ((shaped.weights >= 0) & (shaped.weights <= 1)).all()


def test_readme_shows_the_two_commands():
    text = README.read_text()
    assert "make reproduce" in text and "make test" in text


def test_readme_gymnasium_example_runs():
    (block,) = [b for b in python_blocks() if 'gym.make("rtw/' in b and "PPO.load" not in b]
    scope: dict = {}
    exec(compile(block, "README.md", "exec"), scope)
    assert scope["env"].unwrapped.cfg.n_beams == 36 and scope["offroad"].unwrapped.cfg.difficulty == 1.15
    assert {"reward_goal", "reward_progress"} <= set(scope["info"])


def test_readme_shipped_student_example_runs():
    (block,) = [b for b in python_blocks() if "PPO.load" in b]
    scope: dict = {}
    exec(compile(block, "README.md", "exec"), scope)
    assert scope["nav"].action_space.contains(scope["action"])


def test_readme_first_run_works_and_leaves_the_folder_it_names(tmp_path):
    text = README.read_text()
    folder = re.search(r"its run folder in `(runs/smoke/[^`]+)`", text).group(1)
    task = folder.split("/")[2]  # the first run's task, as the folder it names says
    (command,) = re.findall(rf"^\.venv/bin/rtw (train --task {task} [^#\n]*--profile smoke)", text, flags=re.M)
    args = command.split()
    done = subprocess.run([sys.executable, "-m", "rtw", *args, "--no-progress"], cwd=tmp_path, capture_output=True)
    assert done.returncode == 0, done.stderr
    for name in ("config.json", "progress.csv", "eval.json", "checkpoint.pt", "provenance.json"):
        assert (tmp_path / folder / name).exists(), name


def test_benchmark_tables_live_on_their_own_page_linked_from_the_readme():
    assert "(docs/benchmarks.md)" in README.read_text()
    bench = (ROOT / "docs" / "benchmarks.md").read_text()
    assert "| what | figure | target | command |" in bench and "benchmarks/nav_env.py" in bench
