import re
from pathlib import Path

README = Path(__file__).resolve().parent.parent / "README.md"


def test_readme_sb3_example_runs_and_sets_weights():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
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
