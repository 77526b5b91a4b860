import json
import re
from pathlib import Path

import pandas as pd
import pytest

from rtw.analysis.results import (
    aggregate,
    bootstrap_ci,
    final_table,
    iqm,
    progress_table,
    run_folders,
    steps_to_threshold,
    threshold_summary,
)
from rtw.sweep import jobs as experiments
from rtw.sweep import locks, profiles
from rtw.sweep.jobs import job_state
from rtw.sweep.plan import plan_sweep
from rtw.sweep.profiles import Job, load_profile
from rtw.sweep.runner import sweep


def test_smoke_sweep_runs_end_to_end_and_resumes_only_missing(tmp_path):
    profile = load_profile("smoke")
    jobs = profile.jobs()
    assert {(j.task, j.method) for j in jobs} >= {("tiny", m) for m in ("er", "rr", "rtw", "schedule")}
    # a "killed" sweep: only half of the runs finished
    first = jobs[: len(jobs) // 2]
    lines = []
    sweep("smoke", tmp_path, workers=1, only=first, echo=lines.append)
    assert all(job_state(j, tmp_path, "smoke") == "done" for j in first)
    stamps = {j: (j.folder(tmp_path, "smoke") / "eval.json").stat().st_mtime_ns for j in first}
    # the proxies of the off-road students trained so far ran with them
    proxies = [Job("offroad_proxy", j.method, j.seed) for j in first if j.task == "offroad"]
    assert proxies and all(job_state(j, tmp_path, "smoke") == "done" for j in proxies)
    left = [j for j in jobs if job_state(j, tmp_path, "smoke") != "done"]
    lines.clear()
    results = sweep("smoke", tmp_path, workers=2, echo=lines.append)
    assert len(results) == len(left) == len(jobs) - len(first) - len(proxies)
    assert all("error" not in r for r in results), results
    assert all(job_state(j, tmp_path, "smoke") == "done" for j in jobs)
    assert all((j.folder(tmp_path, "smoke") / "eval.json").stat().st_mtime_ns == stamps[j] for j in first)
    assert sweep("smoke", tmp_path, echo=lines.append) == []
    assert "nothing to do" in lines[-1]
    final = final_table(tmp_path, "smoke")
    assert len(final) == len(jobs)
    assert {"task", "method", "seed", "success_rate", "time_s"} <= set(final.columns)
    prog = progress_table(tmp_path, "smoke")
    assert {"iteration", "timesteps", "w_progress", "w_lure", "eval_success_rate"} <= set(prog.columns)


def test_status_reports_partial(tmp_path):
    job = Job("tiny", "er", 0)
    assert job_state(job, tmp_path, "smoke") == "missing"
    job.folder(tmp_path, "smoke").mkdir(parents=True)
    (job.folder(tmp_path, "smoke") / "progress.csv").write_text("iteration\n0\n")
    assert job_state(job, tmp_path, "smoke") == "partial"


def test_a_job_held_by_a_live_process_is_skipped_and_a_stale_lock_taken_over(tmp_path):
    import subprocess
    import sys

    from rtw.sweep.jobs import run_job

    job = Job("tiny", "er", 0)
    folder = job.folder(tmp_path, "smoke")
    folder.mkdir(parents=True)
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        (folder / "lock").write_text(str(live.pid))
        r = run_job("smoke", job, tmp_path)
        assert "skipped" in r and not (folder / "eval.json").exists()
        assert job_state(job, tmp_path, "smoke") == "running"
    finally:
        live.kill()
        live.wait()
    (folder / "lock").write_text(str(live.pid))  # now a dead process's lock
    r = run_job("smoke", job, tmp_path)
    assert "skipped" not in r and (folder / "eval.json").exists() and not (folder / "lock").exists()
    assert run_job("smoke", job, tmp_path)["wall_s"] == 0.0  # done meanwhile: not run again


def test_an_empty_lock_is_held_while_young_and_stale_after(tmp_path):
    import os

    lock = tmp_path / "lock"
    lock.write_text("")  # its creator has not written its pid yet
    assert locks.lock_is_held(lock)
    assert not locks.take_lock(lock)
    old = lock.stat().st_mtime - 2 * locks._LOCK_WRITE_GRACE_S
    os.utime(lock, (old, old))  # left empty by a crash
    assert not locks.lock_is_held(lock)
    assert locks.take_lock(lock) and lock.read_text() == str(os.getpid())
    assert not locks.lock_is_held(tmp_path / "absent")


def test_bad_profiles_are_named(tmp_path):
    with pytest.raises(ValueError, match="unknown profile 'fast'"):
        load_profile("fast")
    bad = tmp_path / "bad.toml"
    bad.write_text(
        '[sweep]\ntasks=["tiny"]\nmethods=["er"]\nseeds=[0]\n[tiny]\ntotal_timesteps=10\n[tiny.student]\nn_envz=3\n'
    )
    with pytest.raises(ValueError, match=r"unknown keys in \[tiny.student\]: \['n_envz'\]"):
        load_profile(bad)
    bad.write_text('[sweep]\ntasks=["tiny"]\nmethods=["er"]\nseeds=[0]\n[tiny]\ntotal_timesteps=-5\n')
    with pytest.raises(ValueError, match="total_timesteps"):
        load_profile(bad)
    bad.write_text('[sweep]\ntasks=["tiny"]\nmethods=["magic"]\nseeds=[0]\n[tiny]\n')
    with pytest.raises(ValueError, match="unknown methods"):
        load_profile(bad)
    bad.write_text("[sweep\n")
    with pytest.raises(ValueError, match="not valid TOML"):
        load_profile(bad)


def test_statistics_match_hand_computation():
    final = pd.DataFrame(
        {
            "task": ["nav"] * 5 + ["nav"] * 4,
            "method": ["er"] * 5 + ["rtw"] * 4,
            "seed": list(range(5)) + list(range(4)),
            "success_rate": [0.5, 0.6, 0.7, 0.8, 0.9, 0.1, 0.2, 0.3, 1.0],
        }
    )
    agg = aggregate(final, ["success_rate"]).set_index("method")
    assert agg.loc["er", "success_rate_mean"] == pytest.approx(0.7)
    assert agg.loc["er", "success_rate_std"] == pytest.approx(0.158113883, rel=1e-6)
    assert agg.loc["er", "success_rate_iqm"] == pytest.approx(0.7)  # middle three of five
    assert agg.loc["rtw", "success_rate_iqm"] == pytest.approx(0.25)  # middle two of four
    assert agg.loc["er", "n_seeds"] == 5
    low, high = agg.loc["er", "success_rate_ci_low"], agg.loc["er", "success_rate_ci_high"]
    assert 0.5 <= low <= 0.7 <= high <= 0.9
    assert iqm([1.0, 2.0, 3.0, 100.0]) == pytest.approx(2.5)
    assert bootstrap_ci([0.3, 0.3, 0.3]) == (0.3, 0.3)
    prog = pd.DataFrame(
        {
            "task": "nav",
            "method": ["er"] * 4 + ["rr"] * 4,
            "seed": 0,
            "timesteps": [100, 200, 300, 400] * 2,
            "eval_success_rate": [0.1, 0.85, 0.7, 0.9, 0.1, 0.2, 0.3, 0.4],
        }
    )
    hits = steps_to_threshold(prog, 0.8).set_index("method")
    assert hits.loc["er", "steps"] == 200
    assert pd.isna(hits.loc["rr", "steps"])
    summary = threshold_summary(steps_to_threshold(prog, 0.8)).set_index("method")
    assert summary.loc["er", "n_reached"] == 1 and summary.loc["rr", "n_reached"] == 0


def test_cli_train_and_status(tmp_path, capsys):
    from rtw.cli import main

    assert (
        main(
            [
                "train",
                "--task",
                "tiny",
                "--method",
                "er",
                "--seed",
                "0",
                "--profile",
                "smoke",
                "--out",
                str(tmp_path),
                "--no-progress",
            ]
        )
        == 0
    )
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["task"] == "tiny" and 0 <= summary["success_rate"] <= 1
    assert main(["status", "--profile", "smoke", "--out", str(tmp_path)]) == 0
    assert re.search(r"^done +tiny/er/seed0$", capsys.readouterr().out, flags=re.M)
    with pytest.raises(SystemExit) as exit_info:  # argparse refuses it (tests/test_cli.py has the rest)
        main(["train", "--task", "tiny", "--method", "nope", "--profile", "smoke", "--out", str(tmp_path)])
    assert exit_info.value.code == 2 and "invalid choice: 'nope'" in capsys.readouterr().err
    assert main(["evaluate", str(tmp_path / "missing")]) == 2
    assert profiles.PROFILES


def _results(out, profile="smoke"):
    """Everything a run writes that does not depend on timing: eval.json, and progress.csv without
    its clock columns."""
    progress = progress_table(out, profile).drop(columns=["rollout_s", "wall_s", "cpu_s"])
    keys = ["task", "method", "seed", "iteration"]
    progress = progress.sort_values(keys).reset_index(drop=True)
    evals = {p.relative_to(out).as_posix(): json.loads(p.read_text()) for p in sorted(out.rglob("eval.json"))}
    return progress, evals


def test_the_smoke_sweep_on_a_real_local_ray_cluster_equals_the_local_pool(tmp_path):
    import ray  # a dev extra: CI runs this test

    jobs = [j for j in load_profile("smoke").jobs() if j.seed == 0]  # every task, method and the proxy
    assert {j.task for j in jobs} == {"tiny", "nav", "offroad", "offroad_proxy"}
    local, on_ray = tmp_path / "local", tmp_path / "ray"
    assert all("error" not in r for r in sweep("smoke", local, workers=2, only=jobs, echo=lambda _: None))
    assert not ray.is_initialized()
    try:  # the sweep starts a local cluster of 2 CPUs itself (a raylet and worker processes, not local mode)
        results = sweep("smoke", on_ray, workers=2, backend="ray", only=jobs, echo=lambda _: None)
        assert ray.cluster_resources()["CPU"] == 2
    finally:
        ray.shutdown()
    assert all("error" not in r for r in results), results
    assert sorted((r["task"], r["method"]) for r in results) == sorted((j.task, j.method) for j in jobs)
    argv = json.loads((Job("nav", "rtw", 0).folder(on_ray, "smoke") / "provenance.json").read_text())["argv"]
    assert "default_worker.py" in argv[0]  # trained in a Ray worker process
    (p_local, e_local), (p_ray, e_ray) = _results(local), _results(on_ray)
    assert len(e_local) == len(jobs) and sorted(e_local) == sorted(e_ray)
    assert e_local == e_ray
    pd.testing.assert_frame_equal(p_local, p_ray)


def test_collect_accepts_a_profile_file(tmp_path):
    from rtw.cli import main

    profile = tmp_path / "probe.toml"
    profile.write_text('extends = "smoke"\n[sweep]\ntasks = ["tiny"]\nmethods = ["er"]\nseeds = [0]\n')
    experiments.run_job(str(profile), Job("tiny", "er", 0), tmp_path / "runs")
    run = tmp_path / "runs" / "probe" / "tiny" / "er" / "seed0"
    (run / "eval_100.json").write_text((run / "eval.json").read_text())  # as --extend leaves it
    data = tmp_path / "data"
    assert main(["collect", "--profile", str(profile), "--out", str(tmp_path / "runs"), "--data", str(data)]) == 0
    assert sorted(p.name for p in (data / "probe" / "tiny" / "er" / "seed0").iterdir()) == [
        "config.json",
        "eval.json",
        "eval_100.json",
        "policy.zip",  # seed 0 is shipped
        "progress.csv",
        "provenance.json",
    ]


def test_the_straight_at_goal_baseline_is_a_sweep_job(tmp_path):
    from rtw.sweep.jobs import run_job

    profile = tmp_path / "floor.toml"
    profile.write_text('extends = "smoke"\n[sweep]\ntasks = ["offroad"]\nmethods = []\nseeds = [0]\nheuristic = true\n')
    jobs = load_profile(profile).jobs()
    assert jobs == [Job("offroad", "heuristic", 0)]
    summary = run_job(str(profile), jobs[0], tmp_path / "runs")
    result = json.loads((jobs[0].folder(tmp_path / "runs", "floor") / "eval.json").read_text())
    assert result["method"] == "heuristic" and result["timesteps"] == 0
    assert [e["instance"] for e in result["episodes"]] == [0.0, 1.0]  # the profile's 2 held-out terrains
    assert summary["success_rate"] == result["summary"]["success_rate"]
    with pytest.raises(ValueError, match="only training runs"):
        run_job(str(profile), jobs[0], tmp_path / "runs", extend=True)


def test_sweep_shows_and_logs_the_runs_in_flight(tmp_path):
    lines = []
    jobs = [Job("nav", "er", 0), Job("nav", "rtw", 0)]
    # poll often: on a fast idle machine a smoke run can start and end between two polls 0.2 s apart
    sweep("smoke", tmp_path, workers=1, only=jobs, echo=lines.append, progress_every_s=0.02)
    flight = [x for x in lines if "in flight" in x]
    assert any("nav/er/seed0" in x for x in flight) and any("nav/rtw/seed0" in x for x in flight)
    assert any(" steps (" in x and "success" in x for x in flight), flight
    log = (tmp_path / "smoke" / "sweep.log").read_text()
    assert "in flight nav/" in log and "done nav/er/seed0" in log and "done nav/rtw/seed0" in log


def test_in_flight_line_reads_progress_of_a_locked_run(tmp_path):
    from rtw.sweep.progress import read_in_flight

    folder = tmp_path / "run"
    folder.mkdir()
    assert read_in_flight(folder, "nav/er/seed0") is None  # no lock: not running
    (folder / "lock").write_text("1")
    assert read_in_flight(folder, "nav/er/seed0").line().startswith("in flight nav/er/seed0: evaluating")
    (folder / "config.json").write_text('{"total_timesteps": 3000000}')
    (folder / "progress.csv").write_text(
        "iteration,timesteps,success_rate,eval_success_rate\n0,8192,0.1,0.25\n1,1500000,0.5,\n"
    )
    p = read_in_flight(folder, "nav/er/seed0", now=(folder / "lock").stat().st_mtime + 120)
    assert (p.timesteps, p.total_timesteps, p.success, p.held_out) == (1_500_000, 3_000_000, 0.5, 0.25)
    assert p.line() == (
        "in flight nav/er/seed0: 1.50M/3.00M steps (50 %), success 0.50, held-out 0.25, 2.0 min, ~2.0 min left"
    )
    assert read_in_flight(folder, "nav/er/seed0", is_running=lambda lock: False) is None
    # a Gymnasium task's success is only "did not fall": the line also gives that evaluation's primary return
    (folder / "progress.csv").write_text(
        "iteration,timesteps,success_rate,eval_success_rate,eval_primary_return\n"
        "0,8192,0.1,0.5,812.34\n1,1500000,0.5,,\n"
    )
    line = read_in_flight(folder, "walker/er/seed0", now=(folder / "lock").stat().st_mtime + 120).line()
    assert ", held-out 0.50 (primary return 812.3), 2.0 min" in line
    # a resumed run: the time left follows its whole training time (wall_s), not this session's
    (folder / "progress.csv").write_text("iteration,timesteps,success_rate,wall_s\n0,1500000,0.5,600\n")
    line = read_in_flight(folder, "nav/er/seed0", now=(folder / "lock").stat().st_mtime + 120).line()
    assert line.endswith("2.0 min, ~10.0 min left")


def test_parked_runs_resume_on_another_machine(tmp_path):
    """A sweep killed on one machine, its unfinished runs parked in data/_inflight, resumed from an empty
    runs/ elsewhere: the result equals the uninterrupted run (nav resumes step for step)."""
    import pandas as pd

    from rtw.sweep.collect import collect
    from rtw.sweep.parking import park
    from rtw.sweep.plan import status
    from rtw.train.loop import Run

    job = Job("nav", "rtw", 0)
    profile = tmp_path / "parktest.toml"
    profile.write_text('extends = "smoke"\n[nav]\ntotal_timesteps = 1024\ncheckpoint_every = 2\n')
    full = sweep(profile, tmp_path / "full", workers=1, only=[job], echo=lambda s: None, data=None)
    cfg = load_profile(profile).run_config("nav", "rtw", 0)
    first = tmp_path / "machine1"
    Run(cfg, job.folder(first, "parktest")).train(stop_after_iterations=5)  # killed after iteration 5
    data = tmp_path / "data"
    (parked_runs, _, _) = park(first, "parktest", data, load_profile(profile).saved_config)
    assert len(parked_runs) == 1 and (parked_runs[0] / "checkpoint.pt").exists()
    assert dict(status(profile, tmp_path / "machine2", data))[job] == "parked"
    lines = []
    sweep(profile, tmp_path / "machine2", workers=1, only=[job], echo=lines.append, data=data)
    assert any("resuming 1 runs parked" in x for x in lines)
    drop = ["wall_s", "rollout_s", "cpu_s"]
    a = pd.read_csv(job.folder(tmp_path / "full", "parktest") / "progress.csv").drop(columns=drop)
    b = pd.read_csv(job.folder(tmp_path / "machine2", "parktest") / "progress.csv").drop(columns=drop)
    pd.testing.assert_frame_equal(a, b)
    assert full and "error" not in full[0]
    collect(tmp_path / "machine2", "parktest", data)
    _, removed, _ = park(tmp_path / "machine2", "parktest", data)
    assert len(removed) == 1 and not (data / "_inflight" / "parktest").exists()
    assert dict(status(profile, tmp_path / "elsewhere", data))[job] == "committed"


def test_extra_seeds_add_runs_for_some_methods_only(tmp_path):
    profile = tmp_path / "more.toml"
    profile.write_text(
        'extends = "smoke"\n[sweep]\ntasks = ["tiny"]\nmethods = ["er", "rtw"]\nseeds = [0, 1]\n'
        "mppi = false\nproxy = false\n[sweep.extra_seeds]\ntiny = { rtw = [2, 3] }\n"
    )
    assert load_profile(profile).jobs() == [
        Job("tiny", "er", 0), Job("tiny", "rtw", 0), Job("tiny", "er", 1), Job("tiny", "rtw", 1),
        Job("tiny", "rtw", 2), Job("tiny", "rtw", 3),
    ]  # fmt: skip
    narrower = tmp_path / "narrower.toml"  # inherits the table but does not run rtw: no extra runs
    narrower.write_text('extends = "more.toml"\n[sweep]\nmethods = ["er"]\n')
    assert [j.seed for j in load_profile(narrower).jobs()] == [0, 1]
    narrower.write_text('extends = "more.toml"\n[sweep]\nseeds = [0, 1, 2]\n')  # own seeds: no inherited extras
    assert [j.seed for j in load_profile(narrower).jobs() if j.method == "rtw"] == [0, 1, 2]
    own = "extra_seeds = { tiny = { rtw = [2, 3, 3] } }"
    narrower.write_text(f'extends = "more.toml"\n[sweep]\nseeds = [0, 1, 2]\n{own}\n')
    assert [j.seed for j in load_profile(narrower).jobs() if j.method == "rtw"] == [0, 1, 2, 3]  # no repeats
    for table, message in (
        ("tiny = { xyz = [2] }", "unknown method tiny.xyz"),
        ("moon = { rtw = [2] }", "'moon' must be a task"),
        ("tiny = { rtw = [-1] }", "list of seeds >= 0"),
        ("tiny = { rtw = [true] }", "list of seeds >= 0"),
    ):
        profile.write_text(profile.read_text().rsplit("[sweep.extra_seeds]", 1)[0] + f"[sweep.extra_seeds]\n{table}\n")
        with pytest.raises(ValueError, match=message):
            load_profile(profile)


def test_quick_runs_ten_offroad_seeds_of_er_and_rtw_only():
    jobs = load_profile("quick").jobs()
    seeds = {(j.task, j.method): sorted(k.seed for k in jobs if (k.task, k.method) == (j.task, j.method)) for j in jobs}
    assert seeds[("offroad", "er")] == seeds[("offroad", "rtw")] == list(range(10))
    assert seeds[("offroad", "rr")] == seeds[("nav", "er")] == list(range(5))


def _fake_run(folder, rows: int, started: str = "t0", config: dict | None = None):
    """A run folder as training leaves it, without training: ``rows`` progress rows."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "config.json").write_text(json.dumps(config or {"total_timesteps": 100}))
    (folder / "progress.csv").write_text("iteration\n" + "".join(f"{i}\n" for i in range(rows)))
    (folder / "provenance.json").write_text(json.dumps({"started": started}))
    (folder / "checkpoint.pt").write_bytes(b"rows %d" % rows)
    return folder


def test_parking_never_goes_back_and_never_resumes_another_config(tmp_path):
    from rtw.sweep.parking import park, parked, unpark

    run = Path("p") / "nav" / "rtw" / "seed0"
    data, inflight = tmp_path / "data", tmp_path / "data" / "_inflight"
    same = lambda task, method, seed: {"total_timesteps": 100}  # noqa: E731  (the profile's config now)
    _fake_run(tmp_path / "b" / run, 30)
    assert len(park(tmp_path / "b", "p", data, same)[0]) == 1  # machine B got further and parked
    _fake_run(tmp_path / "a" / run, 10)
    assert park(tmp_path / "a", "p", data, same)[0] == []  # A, behind, does not overwrite B's copy
    assert (inflight / run / "checkpoint.pt").read_bytes() == b"rows 30"

    busy = _fake_run(tmp_path / "c" / run, 5)
    assert unpark(tmp_path / "c", "p", data, same, busy=lambda f: f == busy)[0] == []  # a sweep is training it
    assert unpark(tmp_path / "c", "p", data, same)[0] == [busy] and (busy / "checkpoint.pt").read_bytes() == b"rows 30"

    other = lambda task, method, seed: {"total_timesteps": 200}  # noqa: E731  (the profile changed since)
    assert unpark(tmp_path / "d", "p", data, other) == ([], [inflight / run])
    assert parked("p", data, other) == {("nav", "rtw", 0): False}
    _fake_run(tmp_path / "e" / run, 40)
    assert park(tmp_path / "e", "p", data, other)[2] == [tmp_path / "e" / run]  # not parked either


def test_a_parked_retrain_of_a_committed_run_is_still_resumed(tmp_path):
    from rtw.sweep.parking import park, parked, unpark

    run = Path("p") / "nav" / "er" / "seed0"
    data = tmp_path / "data"
    (_fake_run(data / run, 50, started="old") / "eval.json").write_text("{}")  # committed long ago
    (data / run / "checkpoint.pt").unlink()
    _fake_run(tmp_path / "a" / run, 10, started="new")  # retrained since, unfinished
    park(tmp_path / "a", "p", data)
    assert parked("p", data) == {("nav", "er", 0): True}
    assert unpark(tmp_path / "b", "p", data)[0] == [tmp_path / "b" / run]
    (data / run / "provenance.json").write_text(json.dumps({"started": "new"}))  # the retrain, collected
    assert parked("p", data) == {} and unpark(tmp_path / "c", "p", data)[0] == []
    assert park(tmp_path / "a", "p", data)[:2] == ([], [data / "_inflight" / run])  # dropped, not parked again


def test_a_folder_of_profiles_is_swept_in_one_pool_and_reported_per_profile(tmp_path):
    group = tmp_path / "group"
    group.mkdir()
    for name, seeds in (("variant_a", "[0]"), ("variant_b", "[0, 1]")):
        (group / f"{name}.toml").write_text(
            f'extends = "smoke"\n[sweep]\ntasks = ["tiny"]\nmethods = ["er"]\nseeds = {seeds}\n'
        )
    assert [Path(n).stem for n in profiles.profile_names(group)] == ["variant_a", "variant_b"]
    out, lines = tmp_path / "runs", []
    results = sweep(group, out, workers=2, echo=lines.append, data=None)
    assert sorted((r["profile"], r["seed"]) for r in results) == [("variant_a", 0), ("variant_b", 0), ("variant_b", 1)]
    assert all("error" not in r for r in results), results
    assert job_state(Job("tiny", "er", 1), out, "variant_b") == "done"
    assert not Job("tiny", "er", 1).folder(out, "variant_a").exists()
    assert any(line.startswith("done variant_b/tiny/er/seed1:") for line in lines)
    assert "done variant_a/tiny/er/seed0" in (out / "variant_a" / "sweep.log").read_text()
    assert "variant_b" not in (out / "variant_a" / "sweep.log").read_text()
    # one job filter across the group; a second pass has nothing to do; a job no profile lists is refused
    lines.clear()
    assert sweep(group, out, only=[Job("tiny", "er", 1)], echo=lines.append, data=None) == []
    assert lines == ["sweep variant_a: no run selected", "sweep variant_b: nothing to do, every run is done"]
    with pytest.raises(ValueError, match="run tiny/er/seed7 is in none of the profiles variant_a, variant_b"):
        sweep(group, out, only=[Job("tiny", "er", 7)], echo=lines.append, data=None)
    # a run committed in data/ is still one of its profile's runs: left out, not refused (rtw sweep's only)
    committed = Job("tiny", "er", 1).folder(tmp_path / "data", "variant_b")
    committed.mkdir(parents=True)
    (committed / "eval.json").write_text("{}")
    plans = plan_sweep(group, out, [Job("tiny", "er", 0), Job("tiny", "er", 1)], lines.append, tmp_path / "data", True)
    assert [(p.profile.name, p.jobs) for p in plans] == [
        ("variant_a", [Job("tiny", "er", 0)]),
        ("variant_b", [Job("tiny", "er", 0)]),
    ]
    # the same file named twice counts once
    same = [group / "variant_a.toml", str(group / "variant_a.toml").replace(str(tmp_path), str(tmp_path) + "/.")]
    assert len(profiles.profile_names(same)) == 1
    (group / "copy").mkdir()
    (group / "copy" / "variant_a.toml").write_text('extends = "smoke"\n')
    with pytest.raises(ValueError, match="share the name 'variant_a'"):
        profiles.profile_names([group, group / "copy" / "variant_a.toml"])
    with pytest.raises(ValueError, match="holds no .toml profile"):
        profiles.profile_names(tmp_path / "runs" / "variant_a" / "tiny")


def test_skip_committed_trains_only_what_data_lacks(tmp_path):
    data, out, lines = tmp_path / "data", tmp_path / "runs", []
    done = Job("tiny", "er", 0).folder(data, "smoke")
    done.mkdir(parents=True)
    (done / "eval.json").write_text("{}")
    jobs = [Job("tiny", "er", 0), Job("tiny", "er", 1)]
    results = sweep("smoke", out, workers=1, only=jobs, echo=lines.append, data=data, skip_committed=True)
    assert [(r["seed"], "error" in r) for r in results] == [(1, False)]
    assert lines[0] == f"sweep smoke: leaving out 1 runs committed in {data}/"
    assert not jobs[0].folder(out, "smoke").exists() and job_state(jobs[1], out, "smoke") == "done"
    # the plan a sweep runs (and the CLI sizes its progress bar by): committed left out, done not redone
    (plan,) = plan_sweep("smoke", out, [*jobs, Job("tiny", "er", 2)], lines.append, data, True)
    assert (plan.jobs, plan.todo) == ([jobs[1], Job("tiny", "er", 2)], [Job("tiny", "er", 2)])
    # without the flag a committed run is trained again, and the sweep says so before it starts
    lines.clear()
    (plan,) = plan_sweep("smoke", tmp_path / "fresh", jobs, lines.append, data, False)
    assert plan.todo == jobs
    assert lines == [
        f"sweep smoke: 1 run that {data}/ holds finished will be trained again into {tmp_path / 'fresh'}/ (a "
        f"reproduction of them); to train only what {data}/ lacks, press Ctrl-C and rerun with --skip-committed"
    ]
    # a proxy whose student is committed (no checkpoint in out) cannot run: left out, not failed
    student = Job("offroad", "er", 0).folder(data, "smoke")
    student.mkdir(parents=True)
    (student / "eval.json").write_text("{}")
    lines.clear()
    proxy = [Job("offroad", "er", 0), Job("offroad_proxy", "er", 0)]
    assert sweep("smoke", out, only=proxy, echo=lines.append, data=data, skip_committed=True) == []
    assert "leaving out 1 proxy runs whose students are committed" in lines[1]
    with pytest.raises(ValueError, match="skip_committed needs the data folder"):
        sweep("smoke", out, only=jobs, data=None, skip_committed=True)


def test_a_proxy_runs_from_its_students_shipped_policy_on_a_machine_that_never_trained_it(tmp_path):
    """An off-road student's proxy runs as soon as it is trained (its checkpoint is here then); with
    --skip-committed, a proxy whose student is committed with a shipped policy (seed 0) runs from that policy,
    and gives the same trials as from the checkpoint."""
    import shutil

    from rtw.runs.files import read_json
    from rtw.sweep.collect import collect

    jobs = [Job("offroad", "er", 0), Job("offroad_proxy", "er", 0)]
    first, data, lines = tmp_path / "runs_a", tmp_path / "data", []
    assert all("error" not in r for r in sweep("smoke", first, only=jobs[:1], echo=lines.append, data=None))
    assert job_state(jobs[1], first, "smoke") == "done"  # run right after its student, not by a job of its own
    collect(first, "smoke", data)
    shutil.rmtree(data / "smoke" / "offroad_proxy")  # the student committed and shipped, its proxy not
    assert (data / "smoke" / "offroad" / "er" / "seed0" / "policy.zip").exists()
    second = tmp_path / "runs_b"
    partial = jobs[0].folder(second, "smoke")  # an interrupted retrain of the student: left as it is
    partial.mkdir(parents=True)
    (partial / "progress.csv").write_text("iteration\n0\n")
    results = sweep("smoke", second, only=jobs, echo=lines.append, data=data, skip_committed=True)
    assert [(r["task"], "error" in r) for r in results] == [("offroad_proxy", False)]
    assert "sweep smoke: 1 proxy students taken from their shipped policies in" in " ".join(lines)
    assert job_state(jobs[0], second, "smoke") == "partial" and sorted(p.name for p in partial.iterdir()) == [
        "progress.csv"
    ]
    assert (second / "_shipped" / "smoke" / "offroad" / "er" / "seed0" / "policy.zip").exists()
    assert all("_shipped" not in str(f) for f in run_folders(second))
    trials = [
        read_json(root / "smoke" / "offroad_proxy" / "er" / "seed0" / "eval.json")["episodes"]
        for root in (first, second)
    ]
    assert trials[0] == trials[1]


def test_a_job_another_sweep_finished_before_the_lock_was_taken_is_not_run_again(tmp_path, monkeypatch):
    """Two sweeps on one out/: the second lists the proxy unfinished, the first finishes it, then the second
    takes the lock. It must report the finished result, not drive the student a second time."""
    job = Job("offroad_proxy", "er", 0)
    folder = job.folder(tmp_path, "smoke")
    finished = {"summary": {"success_rate": 0.4, "time_s": 12.0}}
    real_lock = experiments.take_lock

    def finished_meanwhile(path):
        (folder / "eval.json").write_text(json.dumps(finished))
        return real_lock(path)

    def must_not_run(*args, **kwargs):
        raise AssertionError("the proxy ran again")

    monkeypatch.setattr(experiments, "take_lock", finished_meanwhile)
    monkeypatch.setattr(experiments, "_proxy_student", lambda *a: tmp_path / "checkpoint.pt")
    monkeypatch.setattr(experiments, "evaluate_proxy", must_not_run)
    summary = experiments.run_job("smoke", job, tmp_path)
    assert (summary["success_rate"], summary["time_s"], summary["wall_s"]) == (0.4, 12.0, 0.0)
    assert not (folder / "lock").exists()


def test_an_extended_off_road_student_gets_its_proxy_run_again(tmp_path, monkeypatch):
    """After --extend the old proxy result drove a student that no longer exists (its ``timesteps`` differ):
    it is run again, however the extension ended."""
    from rtw.runs.files import read_json

    profile = tmp_path / "longer.toml"
    text = 'extends = "smoke"\n[sweep]\ntasks = ["offroad"]\nmethods = ["er"]\nseeds = [0]\n[offroad]\n'
    profile.write_text(text + "total_timesteps = 256\n")
    student, out = Job("offroad", "er", 0), tmp_path / "runs"
    experiments.run_job(str(profile), student, out)
    proxy_result = student.proxy.folder(out, "longer") / "eval.json"
    assert read_json(proxy_result)["timesteps"] == 256
    profile.write_text(text + "total_timesteps = 512\n")
    experiments.run_job(str(profile), student, out, extend=True)
    assert read_json(student.folder(out, "longer") / "eval.json")["timesteps"] == 512
    assert read_json(proxy_result)["timesteps"] == 512
    # an extension whose process stops before its proxy ran: the old result is stale, the proxy job reruns it
    profile.write_text(text + "total_timesteps = 768\n")
    with monkeypatch.context() as m:
        m.setattr(experiments, "_proxy_now", lambda *a: None)
        experiments.run_job(str(profile), student, out, extend=True)
    assert job_state(student.proxy, out, "longer") == "stale"
    assert experiments.run_job(str(profile), student.proxy, out)["wall_s"] > 0
    assert read_json(proxy_result)["timesteps"] == 768 and job_state(student.proxy, out, "longer") == "done"
    # an extension to the steps it already has changes nothing: its proxy is not run again
    monkeypatch.setattr(experiments, "evaluate_proxy", lambda *a: pytest.fail("the proxy ran again"))
    experiments.run_job(str(profile), student, out, extend=True)


def test_a_proxy_job_names_its_student_and_the_student_its_proxy():
    proxy, student = Job("offroad_proxy", "rtw", 3), Job("offroad", "rtw", 3)
    assert (proxy.student, student.proxy) == (student, proxy)
    with pytest.raises(ValueError, match="nav/er/seed0 is not an off-road student"):
        _ = Job("nav", "er", 0).proxy
    with pytest.raises(ValueError, match="offroad/mppi/seed0 is not an off-road student"):
        _ = Job("offroad", "mppi", 0).proxy
    with pytest.raises(ValueError, match="is not a Table III proxy job"):
        _ = student.student


def test_every_committed_json_file_is_strict_json():
    """NaN, Infinity and -Infinity are not JSON: strict parsers (JavaScript's JSON.parse) refuse them."""
    import json
    from pathlib import Path

    def refuse(constant: str) -> None:
        raise ValueError(constant)

    files = sorted((Path(__file__).parent.parent / "data").rglob("*.json"))
    assert len(files) > 100
    for path in files:
        try:
            json.loads(path.read_text(), parse_constant=refuse)
        except ValueError as err:
            raise AssertionError(f"{path} holds {err}") from None


def test_write_json_turns_undefined_numbers_into_null(tmp_path):
    import json

    import numpy as np

    from rtw.runs.files import write_json

    write_json(tmp_path / "x.json", {"a": float("nan"), "b": [np.float32(np.inf), np.int64(3)], "c": np.array([1.5])})
    assert json.loads((tmp_path / "x.json").read_text()) == {"a": None, "b": [None, 3], "c": [1.5]}


def test_no_job_starts_once_a_stop_is_requested(tmp_path):
    """After a Ctrl-C or SIGTERM (rtw.runs.interrupt) a sweep's worker starts no job, and a sweep stops at once,
    in one line (tests/test_interrupt.py stops real sweeps)."""
    import signal

    from rtw.runs import interrupt

    interrupt.request(signal.SIGTERM)
    try:
        result = experiments._run_job_safely("smoke", Job("tiny", "er", 0), str(tmp_path))
        assert result == {"task": "tiny", "method": "er", "seed": 0, "not_started": True}
        assert not list(tmp_path.iterdir())
        jobs = [Job("tiny", "er", 0), Job("tiny", "rr", 0)]
        with pytest.raises(interrupt.Interrupted) as caught:
            sweep("smoke", tmp_path, workers=1, only=jobs, echo=lambda _: None, data=None)
    finally:
        interrupt.clear()
    line = "sweep smoke: stopped by SIGTERM; 2 runs not started; rerun the same command to resume"
    assert caught.value.message == line and caught.value.exit_code == 143
    assert line in (tmp_path / "smoke" / "sweep.log").read_text()
    assert all(job_state(j, tmp_path, "smoke") == "missing" for j in jobs)
    assert experiments.interrupted_line("nav/er/seed0", {"iterations": 5, "n_iterations": 64}) == (
        "nav/er/seed0 at iteration 5/64"
    )


def test_status_shows_steps_done_and_the_cpu_hours_left(tmp_path, capsys):
    """A partial run's steps come from its progress.csv, a parked one's from its parked copy, a stale parked
    one counts 0; the hours left are the finished runs' CPU seconds per step (pooled over the runs of the same
    task, student and env) times the steps left."""
    from rtw.cli import main
    from rtw.sweep import plan
    from rtw.sweep.parking import INFLIGHT

    total = load_profile("smoke").run_config("tiny", "er", 0).total_timesteps
    done = Job("tiny", "er", 0).folder(tmp_path, "smoke")
    done.mkdir(parents=True)
    (done / "eval.json").write_text("{}")
    (done / "progress.csv").write_text(f"iteration,timesteps,cpu_s\n0,{total // 2},1.0\n1,{total},36.0\n")
    partial = Job("tiny", "rr", 0).folder(tmp_path, "smoke")
    partial.mkdir(parents=True)
    (partial / "progress.csv").write_text(f"iteration,timesteps,cpu_s\n0,{total // 4},0.5\n")
    rows = plan.status("smoke", tmp_path, None)
    progress = plan.job_progress("smoke", rows, tmp_path, None)
    assert (progress[Job("tiny", "rr", 0)].done_steps, progress[Job("tiny", "rr", 0)].total_steps) == (
        total // 4,
        total,
    )
    assert Job("tiny", "er", 0) not in progress and progress[Job("tiny", "rtw", 0)].done_steps == 0
    rates = plan.cpu_rates("smoke", rows, tmp_path, None)
    key = progress[Job("tiny", "rr", 0)].rate_key
    assert rates == {key: [pytest.approx(36.0 / total)]} and progress[Job("tiny", "rtw", 0)].rate_key == key
    tiny_left = [p for j, p in progress.items() if j.task == "tiny"]
    hours, unknown = plan.cpu_hours_left(progress, rates)
    steps_left = sum(p.total_steps - p.done_steps for p in tiny_left)
    assert hours == pytest.approx(36.0 / total * steps_left / 3600)
    assert unknown == len(progress) - len(tiny_left)  # nav and off-road: no finished run to time them by
    data = tmp_path / "data"
    parked = Job("tiny", "rtw", 0).folder(data / INFLIGHT, "smoke")
    parked.mkdir(parents=True)
    (parked / "progress.csv").write_text(f"iteration,timesteps\n0,{total // 2}\n")
    states = {j: "parked" if j == Job("tiny", "rtw", 0) else s for j, s in rows}
    again = plan.job_progress("smoke", list(states.items()), tmp_path, data)
    assert again[Job("tiny", "rtw", 0)].done_steps == total // 2
    states[Job("tiny", "rtw", 0)] = "parked-stale"  # a sweep does not resume it: it starts over
    assert plan.job_progress("smoke", list(states.items()), tmp_path, data)[Job("tiny", "rtw", 0)].done_steps == 0
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["status", "--profile", "smoke", "--out", str(tmp_path), "--data", str(empty)]) == 0
    out = capsys.readouterr().out
    assert f"partial      tiny/rr/seed0  {total // 4 / 1e3:.0f}k/{total / 1e3:.0f}k steps" in out
    assert f"training left: {len(progress)} runs, ~" in out
    assert f"(+ {unknown} runs with no finished run of the same task and student" in out
