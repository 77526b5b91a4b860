from pathlib import Path

import pytest

from rtw import envs
from rtw.report import PAPER_TABLE1
from rtw.runs.config import RunConfig
from rtw.sweep.profiles import PROFILE_DIR as PROFILES_DIR
from rtw.sweep.profiles import PROFILES, Job, load_profile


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
    # the teacher needs ~a hundred iterations or more: nav 366, off-road 120 (5000 steps each, the
    # student's rollout size calibrated on ER; docs/decisions.md)
    assert quick.run_config("nav", "rtw", 0).n_iterations >= 200
    assert quick.run_config("offroad", "rtw", 0).n_iterations >= 100


def test_extends_lays_a_variant_over_its_base(tmp_path):
    (tmp_path / "base.toml").write_text(
        'extends = "quick"\n[sweep]\ntasks = ["nav"]\nmethods = ["rtw"]\nseeds = [7]\n[nav.teacher]\nhistory = 3\n'
    )
    (tmp_path / "variant.toml").write_text('extends = "base.toml"\n[nav.teacher]\nn_steps = 4\n')
    p = load_profile(tmp_path / "variant.toml")
    quick = load_profile("quick").run_config("nav", "rtw", 7)
    cfg = p.run_config("nav", "rtw", 7)
    assert p.name == "variant" and p.seeds == [7] and p.methods == ["rtw"]
    assert (cfg.teacher.history, cfg.teacher.n_steps) == (3, 4)  # from both files, key by key
    assert cfg.teacher.reward_scale == quick.teacher.reward_scale  # the rest from quick
    assert cfg.student == quick.student and cfg.total_timesteps == quick.total_timesteps


def test_extends_errors_name_the_problem(tmp_path):
    (tmp_path / "a.toml").write_text('extends = "b.toml"\n')
    (tmp_path / "b.toml").write_text('extends = "a.toml"\n')
    with pytest.raises(ValueError, match="extends itself"):
        load_profile(tmp_path / "a.toml")
    (tmp_path / "c.toml").write_text('extends = "nope"\n')
    with pytest.raises(ValueError, match="unknown profile 'nope'"):
        load_profile(tmp_path / "c.toml")


def test_ablation_profiles_change_one_teacher_setting_of_their_base():
    """Each teacher ablation is its base profile (quick on navigation, offroad_paper off-road) with one
    teacher setting changed, on one task."""
    files = sorted((Path(PROFILES_DIR) / "ablations").glob("*.toml"))
    assert files
    for f in files:
        p = load_profile(f)
        (task,) = p.tasks
        base = load_profile({"nav": "quick", "offroad": "offroad_paper"}[task]).run_config(task, "rtw", 0)
        cfg = p.run_config(task, "rtw", 0)
        changed = [k for k, v in vars(cfg.teacher).items() if v != getattr(base.teacher, k)]
        if "reward" in changed:  # another teacher reward comes with the scale that puts it on the same size
            changed.remove("reward_scale")
        assert len(changed) == 1, (f.name, changed)
        assert cfg.student == base.student and cfg.total_timesteps == base.total_timesteps
        assert cfg.env == base.env, f.name


def test_landscape_profiles_differ_from_quick_in_exactly_the_weights():
    """The 2-level factorial over (collision, progress, safety): six profiles of ER with fixed weights; the
    corners (1, 1, 1) and (0, 0, 0) are quick's er and primary_only runs."""
    from itertools import product

    from rtw.envs.navigation import REWARD_SPEC
    from rtw.train.loop import make_weight_source

    quick = load_profile("quick").run_config("nav", "er", 0).to_dict()
    files = sorted((Path(PROFILES_DIR) / "landscape").glob("nav_landscape_*.toml"))
    seen = set()
    for f in files:
        p = load_profile(f)
        assert (p.tasks, p.methods, p.seeds) == (["nav"], ["er"], [0, 1, 2, 3, 4]), f.name
        cfg = p.run_config("nav", "er", 2)
        d = cfg.to_dict()
        assert {k for k in d if d[k] != quick[k]} == {"fixed_weights", "seed"}, f.name
        w = tuple(make_weight_source(cfg, REWARD_SPEC).weights)
        assert w == tuple(cfg.fixed_weights) and f.stem == "nav_landscape_" + "_".join(
            f"{t[0]}{int(v)}" for t, v in zip(REWARD_SPEC.auxiliary, w, strict=True)
        )
        seen.add(w)
    assert seen == set(product((0.0, 1.0), repeat=3)) - {(1.0, 1.0, 1.0), (0.0, 0.0, 0.0)}
    with pytest.raises(ValueError, match="setting of the 'er' method"):
        RunConfig(task="nav", method="rtw", fixed_weights=[0.0, 1.0, 1.0])


def test_misspecified_profile_changes_only_the_safety_term():
    quick = load_profile("quick")
    p = load_profile(Path(PROFILES_DIR) / "misspecified" / "nav_misspecified.toml")
    assert (p.tasks, p.methods, len(p.seeds)) == (["nav"], ["er", "rtw"], 5)
    for method in p.methods:
        mine, base = p.run_config("nav", method, 0).to_dict(), quick.run_config("nav", method, 0).to_dict()
        assert {k for k in mine if mine[k] != base[k]} == {"env"}
        assert {k: v for k, v in mine["env"].items() if base["env"].get(k) != v} == {
            "safety_mode": "time",
            "safety_coef": 10.0,
        }


@pytest.mark.parametrize(
    ("text", "name"),
    [("[navv]\nn_steps = 4\n", "navv"), ("bogus_key = 3\n", "bogus_key"), ("[sweeps]\nseeds = [0]\n", "sweeps")],
)
def test_an_unknown_top_level_key_or_table_is_refused_by_name(tmp_path, text, name):
    path = tmp_path / "typo.toml"
    path.write_text('extends = "smoke"\n' + text)
    with pytest.raises(ValueError, match=rf"profile file {path}: unknown top-level keys or tables: \['{name}'\]"):
        load_profile(path)
    (tmp_path / "base.toml").write_text(text)  # in a file that another extends: named as well
    path.write_text('extends = "base.toml"\n')
    with pytest.raises(ValueError, match=rf"base.toml: unknown top-level keys or tables: \['{name}'\]"):
        load_profile(path)


@pytest.mark.parametrize(
    ("table", "expect"),
    [
        ('[nav.student]\nlearning_rate = "fast"', "[nav]: student learning_rate must be of type float, got 'fast'"),
        ("[nav]\ntotal_timesteps = 2.5e4", "[nav]: total_timesteps must be of type int, got 25000.0"),
        ("[nav.teacher]\nnet_arch = [64, true]", "[nav]: teacher net_arch must be of type list[int], got [64, True]"),
        ('[nav.eval]\nmax_envs = "4"', "[nav]: eval max_envs must be of type int, got '4'"),
    ],
)
def test_a_value_of_the_wrong_type_is_refused_naming_the_field_and_its_type(tmp_path, table, expect):
    path = tmp_path / "typed.toml"
    path.write_text(f'extends = "smoke"\n{table}\n')
    with pytest.raises(ValueError) as info:
        load_profile(path)
    assert str(info.value) == f"profile 'typed', {expect}"


def test_a_grouped_profile_keeps_its_results_in_its_group_folder():
    """A profile of a group of rtw/profiles/ (ablations, landscape, ...) has its runs in <out>/<group>/<name>/
    and data/<group>/<name>/; it can be named by that result set; a profile file elsewhere keeps its stem."""
    from rtw.report.resultset import profiles_in
    from rtw.sweep.profiles import GROUPS, result_set_of

    assert {"ablations", "calibration", "landscape", "misspecified"} <= set(GROUPS)
    by_path = load_profile(Path(PROFILES_DIR) / "ablations" / "nav_rtw_lag0.toml")
    by_name = load_profile("ablations/nav_rtw_lag0")
    assert by_path.name == by_name.name == "nav_rtw_lag0"
    assert by_path.result_set == by_name.result_set == "ablations/nav_rtw_lag0"
    assert Job("nav", "rtw", 0).folder(Path("runs"), by_name.result_set) == Path(
        "runs/ablations/nav_rtw_lag0/nav/rtw/seed0"
    )
    assert load_profile("quick").result_set == "quick" and result_set_of(Path("/elsewhere/ablations/x.toml")) == "x"
    committed = profiles_in(Path(__file__).resolve().parent.parent / "data")  # the committed sets, grouped alike
    assert "ablations/nav_rtw_lag0" in committed and "landscape/nav_landscape_c0_p0_s1" in committed
    assert "quick" in committed and not any(name.startswith("_") for name in committed)
