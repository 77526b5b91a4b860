"""The command line: help and defaults on every option, bad names refused without leaving folders,
strict JSON summaries, a changed config refused without --extend."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from rtw import cli
from rtw.cli import commands as cli_commands
from rtw.cli import parser as cli_parser
from rtw.sweep.jobs import _job_summary, job_state, run_job
from rtw.sweep.profiles import CONTROLLER_METHODS, Job
from rtw.sweep.runner import sweep
from rtw.train.loop import METHODS


def strict_json(text: str):
    def refuse(constant: str):
        raise ValueError(f"not JSON: {constant}")

    return json.loads(text, parse_constant=refuse)


def run(argv: list[str], capsys) -> tuple[int, str, str]:
    """``rtw argv`` in this process: (exit code, stdout, stderr); argparse's exits included."""
    try:
        code = cli.main(argv)
    except SystemExit as exc:
        code = exc.code
    out = capsys.readouterr()
    return code, out.out, out.err


def subcommands():
    parser = cli_parser.build_parser()
    (action,) = [a for a in parser._actions if a.dest == "command"]
    return parser, action.choices


def test_every_option_has_help_and_shows_its_default():
    parser, commands = subcommands()
    formatter = cli_parser.Formatter("rtw")
    assert "RTW_PROFILE" in parser.format_help()
    for name, sub in commands.items():
        options = [a for a in sub._actions if a.option_strings and a.dest != "help"]
        for a in options:
            assert a.help and len(a.help) > 10, (name, a.dest)
            text = formatter._get_help_string(a)
            # a default is shown, or the option is required, or its help says what leaving it out means
            assert "%(default)s" in text or a.required or "(default: " in text, (name, a.dest, text)
        if any(a.dest == "profile" for a in options):
            assert "RTW_PROFILE" in sub.format_help(), name
    train_help = " ".join(commands["train"].format_help().split())
    assert f"(default: {cli_parser.DEFAULT_PROFILE})" in train_help and "(default: runs)" in train_help


def test_help_runs_as_a_command():
    done = subprocess.run([sys.executable, "-m", "rtw", "train", "--help"], capture_output=True, text=True, check=True)
    assert "--extend" in done.stdout and "default: 0" in done.stdout


@pytest.mark.parametrize(
    ("argv", "expect"),
    [
        (["sweep", "--tasks", "moon", "--methods", "xyz"], ["invalid choice: 'moon'", "'nav'", "'offroad'", "'tiny'"]),
        (["sweep", "--methods", "xyz"], ["invalid choice: 'xyz'", "'er'", "'rtw'"]),
        (["sweep", "--tasks", "tiny", "--methods", "mppi"], ["no run of profile 'smoke'", "tiny, nav", "er, rr"]),
        (["train", "--task", "moon", "--method", "er"], ["invalid choice: 'moon'", "'nav'", "'tiny'"]),
        (["train", "--task", "tiny", "--method", "xyz"], ["invalid choice: 'xyz'", "'er'", "'schedule'"]),
        (["train", "--task", "tiny", "--method", "er", "--seed", "-1"], ["--seed: must be an integer >= 0, got -1"]),
        (["train", "--task", "nav", "--method", "heuristic"], ["no 'heuristic' baseline for task 'nav'"]),
        (["sweep", "--workers", "0"], ["--workers: must be an integer >= 1"]),
        (["train", "--task", "tiny", "--method", "er", "--seed", str(2**32)], ["seed must be at most 2**32 - 1"]),
        (["train", "--task", "offroad_proxy", "--method", "er"], ["the proxy needs the finished run offroad/er/seed0"]),
        (["sweep", "--progress-every", "-5"], ["--progress-every: must be a finite number >= 0, got -5"]),
        (["sweep", "--progress-every", "nan"], ["--progress-every: must be a finite number >= 0, got nan"]),
        (["status", "--data", "/nonexistent"], ["--data /nonexistent: no such folder"]),
    ],
)
def test_bad_names_exit_non_zero_list_the_known_values_and_leave_no_folders(tmp_path, capsys, argv, expect):
    argv = [*argv, "--out", str(tmp_path / "runs")]
    if "--profile" not in argv:
        argv += ["--profile", "smoke"]
    code, _, err = run(argv, capsys)
    assert code == 2
    for text in expect:
        assert text in err, (text, err)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("command", ["train", "sweep", "status"])
def test_an_unknown_profile_lists_the_built_in_ones_and_leaves_no_folders(tmp_path, capsys, command):
    argv = [command, "--profile", "nope", "--out", str(tmp_path / "runs")]
    argv += ["--task", "tiny", "--method", "er"] if command == "train" else []
    code, _, err = run(argv, capsys)
    assert code == 2 and "unknown profile 'nope'" in err and "'smoke'" in err
    assert list(tmp_path.iterdir()) == []


def test_the_rtw_profile_variable_sets_the_default_profile(tmp_path):
    env = {"RTW_PROFILE": "nope", "PATH": "/usr/bin:/bin"}
    done = subprocess.run(
        [sys.executable, "-m", "rtw", "status", "--out", str(tmp_path)], capture_output=True, text=True, env=env
    )
    assert done.returncode == 2 and "unknown profile 'nope'" in done.stderr


def test_the_python_api_refuses_bad_jobs_before_making_folders(tmp_path):
    for job, match in [
        (Job("moon", "er", 0), "unknown task 'moon'; known tasks are nav, offroad, tiny"),
        (Job("tiny", "xyz", 0), "unknown method 'xyz'; known methods are er, rr, rtw"),
        (Job("tiny", "er", -3), "seed must be an integer >= 0, got -3"),
        (Job("tiny", "er", 2**32), r"seed must be at most 2\*\*32 - 1 = 4294967295 \(NumPy's seeds\), got 4294967296"),
    ]:
        with pytest.raises(ValueError, match=match):
            run_job("smoke", job, tmp_path)
        with pytest.raises(ValueError, match=match):
            sweep("smoke", tmp_path, only=[job], echo=lambda _: None)
    assert list(tmp_path.iterdir()) == []
    method_option = subcommands()[1]["train"]._option_string_actions["--method"]
    assert set(method_option.choices) == set(METHODS) | set(CONTROLLER_METHODS)


def test_the_largest_seed_seeds_every_weight_source():
    from rtw import envs
    from rtw.runs.config import RunConfig
    from rtw.train.loop import make_weight_source

    for method in METHODS:  # the teacher's seed is the run's + 1, wrapped into NumPy's range
        make_weight_source(RunConfig(task="tiny", method=method, seed=2**32 - 1), envs.reward_spec("tiny"))
    with pytest.raises(ValueError, match=r"seed must be in \[0, 2\*\*32 - 1 = 4294967295\], got 4294967296"):
        RunConfig(task="tiny", seed=2**32)


def test_training_refuses_bad_env_overrides_before_making_its_folder(tmp_path):
    from rtw.runs.config import RunConfig
    from rtw.train.loop import train

    with pytest.raises(ValueError, match="NavConfig.n_beams must be > 0, got 0"):
        train(RunConfig(task="nav", env={"n_beams": 0}), tmp_path / "run")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("table", "expect"),
    [
        ("[nav.env]\nn_beams = 0", "profile 'bad', [nav.env]: NavConfig.n_beams must be > 0, got 0"),
        ("[nav.env]\nn_beam = 36", "profile 'bad', [nav.env]: unknown NavConfig field(s): ['n_beam']"),
        ("[tiny.env]\nmax_step = 1.0", "'max_step' is now 'max_step_m'"),
        ("[proxy]\nenv = { max_time_s = -1 }", "profile 'bad', [proxy]: OffroadConfig.max_time_s must be > 0"),
    ],
)
def test_a_bad_env_override_is_refused_before_any_folder_is_made(tmp_path, capsys, table, expect):
    profile, out = tmp_path / "bad.toml", tmp_path / "runs"
    profile.write_text(f'extends = "smoke"\n{table}\n')
    task = {"[nav": "nav", "[tin": "tiny", "[pro": "offroad_proxy"}[table[:4]]
    for argv in (
        ["train", "--task", task, "--method", "er", "--no-progress"],
        ["sweep", "--tasks", task, "--methods", "er", "--data", str(tmp_path / "data")],
    ):
        code, _, err = run([*argv, "--profile", str(profile), "--out", str(out)], capsys)
        assert code == 2 and expect in err and len(err.strip().splitlines()) == 1, err
        assert not out.exists()


def test_summaries_are_strict_json_with_null_for_undefined(tmp_path, capsys):
    summary = _job_summary(Job("tiny", "er", 0), {"summary": {"success_rate": 0.0, "time_s": float("nan")}}, 1.0)
    assert summary["time_s"] is None
    cli_commands.print_json({"a": float("nan"), "b": [float("inf"), 1.5], "c": {"d": float("-inf")}})
    assert strict_json(capsys.readouterr().out) == {"a": None, "b": [None, 1.5], "c": {"d": None}}
    # a real run whose students never reach the goal: no traversal time
    code, out, _ = run(
        ["train", "--task", "tiny", "--method", "er", "--profile", "smoke", "--no-progress", "--out", str(tmp_path)],
        capsys,
    )
    assert code == 0
    line = strict_json(out.strip().splitlines()[-1])
    assert line["success_rate"] > 0 or line["time_s"] is None
    run_dir = tmp_path / "smoke" / "tiny" / "er" / "seed0"
    code, out, _ = run(["evaluate", str(run_dir)], capsys)
    assert code == 0 and "NaN" not in out and strict_json(out)["success_rate"] == line["success_rate"]


def test_a_changed_config_is_refused_without_extend(tmp_path, capsys):
    profile = tmp_path / "mine.toml"
    out = tmp_path / "runs"
    train = ["train", "--task", "tiny", "--method", "er", "--profile", str(profile), "--no-progress", "--out", str(out)]
    profile.write_text('extends = "smoke"\n[tiny]\ntotal_timesteps = 1024\n')
    assert run(train, capsys)[0] == 0
    run_dir = out / "mine" / "tiny" / "er" / "seed0"
    before = (run_dir / "eval.json").read_text()
    profile.write_text('extends = "smoke"\n[tiny]\ntotal_timesteps = 2048\n')
    for argv in (train, ["sweep", "--profile", str(profile), "--out", str(out), "--tasks", "tiny", "--methods", "er"]):
        code, stdout, err = run(argv, capsys)
        assert code == 2 and "--extend" in err and "total_timesteps 1024 -> 2048" in err, err
        assert (run_dir / "eval.json").read_text() == before and not stdout.strip().startswith("{")
    code, stdout, _ = run([*train, "--extend"], capsys)
    assert code == 0
    assert json.loads((run_dir / "eval.json").read_text())["timesteps"] == 2048
    assert (run_dir / "eval_1024.json").read_text() == before
    assert run(train, capsys)[0] == 0  # the same config again: its result, nothing trained


def test_status_of_a_profile_folder_lists_every_profile_s_runs(tmp_path, capsys, monkeypatch):
    from rtw.sweep.profiles import profile_names

    monkeypatch.chdir(tmp_path)
    (tmp_path / "landscape").mkdir()  # a folder here without profiles does not hide rtw/profiles/landscape
    names = profile_names("landscape")
    assert len(names) >= 6 and all(Path(n).parent.name == "landscape" and Path(n).is_absolute() for n in names)
    code, out, _ = run(["status", "--profile", "landscape", "--out", "runs"], capsys)  # no data/ here: none counted
    lines = out.splitlines()
    assert code == 0 and lines[-2] == f"missing={5 * len(names)}"
    assert lines[-1].startswith(f"training left: {5 * len(names)} runs, not timed;")  # no finished run to time by
    assert "missing      nav_landscape_c0_p0_s1: nav/er/seed0" in lines
    assert {line.split(": ")[0].split()[-1] for line in lines[:-2]} == {Path(n).stem for n in names}


def test_sweep_skip_committed_trains_and_counts_only_what_data_lacks(tmp_path, capsys):
    profile, out, data = tmp_path / "mine.toml", tmp_path / "runs", tmp_path / "data"
    profile.write_text('extends = "smoke"\n[sweep]\ntasks = ["tiny"]\nmethods = ["er"]\nseeds = [0, 1]\n')
    committed = Job("tiny", "er", 0).folder(data, "mine")
    committed.mkdir(parents=True)
    (committed / "eval.json").write_text("{}")
    argv = ["sweep", "--profile", str(profile), "--out", str(out), "--data", str(data), "--workers", "1"]
    code, stdout, err = run([*argv, "--skip-committed", "--progress-every", "0"], capsys)
    assert code == 0, err
    assert f"sweep mine: leaving out 1 runs committed in {data}/" in stdout
    assert "1/1" in err and "2/2" not in err  # the progress bar counts the one run trained
    assert [job_state(Job("tiny", "er", seed), out, "mine") for seed in (0, 1)] == ["missing", "done"]


def test_sweep_seeds_trains_only_the_seeds_named(tmp_path, capsys):
    profile, out = tmp_path / "mine.toml", tmp_path / "runs"
    profile.write_text(
        'extends = "smoke"\n[sweep]\ntasks = ["tiny"]\nmethods = ["er", "rtw"]\nseeds = [0, 1]\n'
        "[sweep.extra_seeds]\ntiny = { rtw = [2] }\n"
    )
    argv = ["sweep", "--profile", str(profile), "--out", str(out), "--workers", "1", "--progress-every", "0"]
    code, _, err = run([*argv, "--seeds", "2", "1"], capsys)
    assert code == 0, err
    states = {(m, s): job_state(Job("tiny", m, s), out, "mine") for m in ("er", "rtw") for s in (0, 1, 2)}
    assert [k for k, v in states.items() if v == "done"] == [("er", 1), ("rtw", 1), ("rtw", 2)]
    code, _, err = run([*argv, "--seeds", "7"], capsys)
    assert code == 2 and "no run of profile 'mine' matches" in err and "--seeds 7" in err, err
    assert "its seeds 0, 1, 2" in err, err


def test_output_paths_that_cannot_be_written_are_refused_before_any_work(tmp_path, capsys):
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    train = ["train", "--task", "tiny", "--method", "er", "--profile", "smoke", "--no-progress"]
    student = str(tmp_path / "not_run_yet")  # the paths are checked first: no evaluation is even looked for
    for argv, expect in [
        ([*train, "--out", str(a_file)], f"--out {a_file}: {a_file} is a file, not a folder"),
        (["sweep", "--profile", "smoke", "--out", f"{a_file}/runs"], f"--out {a_file}/runs: {a_file} is a file"),
        (["collect", "--profile", "smoke", "--data", str(a_file)], f"--data {a_file}: {a_file} is a file"),
        (["figures", "--figures", str(a_file)], f"--figures {a_file}: {a_file} is a file"),
        (["evaluate", student, "--json-out", f"{tmp_path}/no/r.json"], f"its folder {tmp_path}/no does not exist"),
        (["evaluate", student, "--json-out", f"{a_file}/r.json"], f"its folder {a_file} is a file, not a folder"),
        (["evaluate", student, "--json-out", str(tmp_path)], f"--json-out {tmp_path} is a folder, not a file"),
    ]:
        code, out, err = run(argv, capsys)
        assert code == 2 and err.startswith(f"rtw {argv[0]}: error: ") and expect in err, err
        assert len(err.splitlines()) == 1 and out == "", err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


def test_a_corrupt_run_file_is_named(tmp_path, capsys):
    from rtw.analysis.results import final_table
    from rtw.runs.files import write_json
    from rtw.sweep.profiles import load_profile

    folder = Job("tiny", "er", 0).folder(tmp_path, "smoke")
    folder.mkdir(parents=True)
    write_json(folder / "config.json", load_profile("smoke").saved_config("tiny", "er", 0))
    (folder / "eval.json").write_text('{"summary": ')  # a finished run whose result was cut short
    train = ["train", "--task", "tiny", "--method", "er", "--profile", "smoke", "--out", str(tmp_path)]
    code, _, err = run(train, capsys)
    assert code == 2 and err.startswith(f"rtw train: error: {folder}/eval.json is corrupt: not valid JSON"), err
    with pytest.raises(ValueError, match=f"{folder}/eval.json is corrupt"):
        final_table(tmp_path, "smoke")
    (folder / "config.json").write_bytes(b"\xff\xfe")
    code, _, err = run(train, capsys)
    assert code == 2 and err.startswith(f"rtw train: error: {folder}/config.json is corrupt"), err
