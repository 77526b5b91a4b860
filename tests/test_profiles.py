import pytest

from rtw import envs
from rtw.experiments import PROFILES, load_profile
from rtw.figures import PAPER_TABLE1


def resolved(cfg, key):
    section, _, name = key.partition(".")
    name = name.split(" ")[0]
    if name == "state_size":
        return cfg.teacher.history * (2 * envs.reward_spec(cfg.task).n_aux + 1)
    if name == "action_size":
        return envs.reward_spec(cfg.task).n_aux
    return getattr(getattr(cfg, section), name)


@pytest.mark.parametrize("task", ["nav", "offroad"])
def test_paper_profile_is_table_1_field_by_field(task):
    cfg = load_profile("paper").run_config(task, "rtw", 0)
    for key, paper_value in PAPER_TABLE1[task].items():
        assert resolved(cfg, key) == paper_value, key
    assert cfg.student.n_steps * cfg.student.n_envs == {"nav": 256 * 128, "offroad": 3000 * 5}[task]


def test_builtin_profiles_load_and_cover_the_sweep():
    assert set(PROFILES) >= {"smoke", "quick", "paper"}
    for name in ("quick", "paper"):
        p = load_profile(name)
        assert set(p.tasks) == {"nav", "offroad"}
        assert set(p.methods) >= {"er", "rr", "rtw", "schedule"}
        assert len(p.seeds) >= 5
        assert any(j.method == "mppi" for j in p.jobs())
    quick = load_profile("quick")
    for task in ("nav", "offroad"):
        assert quick.run_config(task, "rtw", 0).n_iterations >= 200  # the teacher needs hundreds of iterations
