"""Navigation task: lidar, collision, reward terms, observation bounds, seeding, VecEnv contract."""

import math

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from rtw import envs as registry
from rtw.envs import navigation as nav
from rtw.envs.navigation import lidar, maps

CFG = maps.MapConfig()


def world(field: np.ndarray) -> maps.NavMap:
    """A hand-built world around a 30 x 30 field grid (no feasibility check)."""
    return maps.analyse(maps.build_world(field.astype(bool), CFG), 0.27)


def env_on(field: np.ndarray, n_envs: int = 1, **overrides) -> nav.NavigationVecEnv:
    return nav.NavigationVecEnv(n_envs, seed=0, user_maps=[world(field)], instances=[0], **overrides)


def brute_ranges(m: maps.NavMap, x, y, ang, rmax=5.0, step=1e-3):
    """Fine march: first sample (every ``step`` m) inside an occupied cell."""
    t = np.arange(0.0, rmax + step, step)
    px = x[:, None] + np.cos(ang)[:, None] * t
    py = y[:, None] + np.sin(ang)[:, None] * t
    cx = np.floor((px - m.origin[0]) / m.cell_size + 0.5).astype(int)
    cy = np.floor((py - m.origin[1]) / m.cell_size + 0.5).astype(int)
    hit = m.occupancy[np.clip(cy, 0, m.shape[0] - 1), np.clip(cx, 0, m.shape[1] - 1)]
    first = np.where(hit.any(axis=1), hit.argmax(axis=1), len(t) - 1)
    return np.minimum(t[first], rmax)


def test_lidar_wall_and_corridor_analytic():
    field = np.zeros((30, 30))
    field[:, 20] = 1  # wall across the field at x in [3.0, 3.15]
    env = env_on(field, n_beams=73, range_max_m=6.0)
    env.reset()
    r = env.ranges[0]
    ang = env.beam_angles
    centre = np.argmin(np.abs(ang))
    assert ang[centre] == pytest.approx(0.0)
    assert r[centre] == pytest.approx(2.25 + 3.0, abs=1e-4)
    left, right = np.argmin(np.abs(ang - np.pi / 2)), np.argmin(np.abs(ang + np.pi / 2))
    assert r[left] == pytest.approx(2.25, abs=1e-4) and r[right] == pytest.approx(2.25, abs=1e-4)
    # a beam to the back wall at -135 deg: back wall inner face at x = -3.0
    assert r[0] == pytest.approx(0.75 / math.cos(math.radians(45)), abs=1e-4)
    # corridor: rows 13..16 free (y in [1.95, 2.55]), robot inside it facing +x
    field = np.ones((30, 30))
    field[13:17, :] = 0
    env = env_on(field, n_beams=73)
    env.reset()
    env.pose[0] = (1.0, 2.30, 0.0)
    env._observe(np.arange(1))
    r = env.ranges[0]
    assert r[left] == pytest.approx(2.55 - 2.30, abs=1e-4)
    assert r[right] == pytest.approx(2.30 - 1.95, abs=1e-4)
    assert r[centre] == 5.0  # far wall at x = 6.6 is 5.6 m away: clipped
    # diagonal beams: from (1.0, 2.30) the corridor's walls are 0.25 m above and 0.35 m below
    ang = np.array([math.pi / 4, -math.pi / 4, 3 * math.pi / 4, math.pi, 0.0])
    ray = nav.map_ranges(env.map_of(0), np.full(5, 1.0), np.full(5, 2.30), ang, 5.0)
    want = [0.25 * math.sqrt(2), 0.35 * math.sqrt(2), 0.25 * math.sqrt(2), 4.0, 5.0]  # back wall at -3
    assert ray == pytest.approx(want, abs=1e-4)


def test_lidar_matches_brute_force_march():
    rng = np.random.default_rng(1)
    env = nav.make_vec(8, seed=3, split="train", train_maps=8, n_beams=90)
    env.reset()
    errs = []
    for _ in range(5):
        env.step(rng.uniform(-1, 1, (8, 2)).astype(np.float32))
        for i in range(8):
            m = env.map_of(i)
            x = np.full(90, env.pose[i, 0])
            y = np.full(90, env.pose[i, 1])
            ang = env.pose[i, 2] + env.beam_angles
            errs.append(np.abs(env.ranges[i] - brute_ranges(m, x, y, ang)))
    errs = np.concatenate(errs)
    assert np.percentile(errs, 99) <= 2e-3
    assert np.mean(errs > 0.01) < 0.005


def test_lidar_tail_traversal_equals_marching_to_the_end(monkeypatch):
    """The few-ray tail finished by one boundary traversal gives the ranges of marching every ray out."""
    rng = np.random.default_rng(2)
    env = nav.make_vec(64, seed=4, split="train", train_maps=16, n_beams=72)
    env.reset()
    for _ in range(3):
        env.step(rng.uniform(-1, 1, (64, 2)).astype(np.float32))
    idx = np.arange(64)
    monkeypatch.setattr(lidar, "_TAIL_RAYS", 0)
    marched = env._lidar(idx)
    for tail in (64, 4096):
        monkeypatch.setattr(lidar, "_TAIL_RAYS", tail)
        np.testing.assert_allclose(env._lidar(idx), marched, atol=1e-9)


def test_footprint_collision_exact():
    field = np.zeros((30, 30))
    field[14, 10] = 1  # one cell: x in [1.5, 1.65], y in [2.1, 2.25]
    m = world(field)
    hits = lambda x, y, yaw: nav.footprint_hits(m.occupancy, m.cell_size, m.origin, x, y, yaw, 0.21, 0.165)[0]  # noqa: E731
    # facing the cell's left face: front at x = 1.5 - gap
    assert not hits(1.5 - 0.21 - 0.002, 2.2, 0.0)
    assert hits(1.5 - 0.21 + 0.002, 2.2, 0.0)
    # side clearance: cell top at y = 2.25; robot above with half width 0.165
    assert not hits(1.575, 2.25 + 0.17, 0.0)
    assert hits(1.575, 2.25 + 0.16, 0.0)
    # rotated by 90 deg the half length (0.21) faces the cell
    assert hits(1.575, 2.25 + 0.20, math.pi / 2)
    assert not hits(1.575, 2.25 + 0.22, math.pi / 2)
    # random poses against a dense sampling of the footprint
    rng = np.random.default_rng(0)
    x = rng.uniform(1.0, 2.2, 3000)
    y = rng.uniform(1.6, 2.8, 3000)
    yaw = rng.uniform(-np.pi, np.pi, 3000)
    got, clear = nav.footprint_hits(m.occupancy, m.cell_size, m.origin, x, y, yaw, 0.21, 0.165, 0.35)
    u, v = np.meshgrid(np.linspace(-0.21, 0.21, 43), np.linspace(-0.165, 0.165, 34))
    px = x[:, None] + np.cos(yaw)[:, None] * u.ravel() - np.sin(yaw)[:, None] * v.ravel()
    py = y[:, None] + np.sin(yaw)[:, None] * u.ravel() + np.cos(yaw)[:, None] * v.ravel()
    inside = (np.abs(px - 1.575) <= 0.075) & (np.abs(py - 2.175) <= 0.075)
    want = inside.any(axis=1)
    assert np.all(got[want])  # every sampled overlap is detected
    assert np.mean(got != want) < 0.01  # misses only within the sampling gap
    exact = np.hypot(np.maximum(np.abs(x - 1.575) - 0.075, 0), np.maximum(np.abs(y - 2.175) - 0.075, 0))
    near = exact < 0.35
    assert np.allclose(clear[near], exact[near], atol=1e-9)


def test_straight_drive_goal_progress_safety():
    env = env_on(np.zeros((30, 30)))
    env.reset()
    terms, done, info = [], False, {}
    while not done:
        _, r, d, infos = env.step(np.array([[1.0, 0.0]], dtype=np.float32))
        info = infos[0]
        terms.append([info[f"reward_{t}"] for t in nav.REWARD_SPEC.terms])
        assert r[0] == pytest.approx(sum(terms[-1]), abs=1e-5)
        done = d[0]
    terms = np.array(terms)
    n = len(terms)
    assert n == math.ceil((8.0 - 0.5) / 0.2 - 1e-9)
    assert np.allclose(terms[:-1, 0], 0) and terms[-1, 0] == 20.0  # goal on the last step only
    assert np.allclose(terms[:, 1], 0)  # no collision
    assert np.allclose(terms[:, 2], 2.0 * 0.2)  # +2 per metre, 0.2 m per step
    assert np.allclose(terms[:, 3], 1.0 * 0.2)  # safe all the way: +1 per metre of new progress
    assert info["is_success"] and not info["TimeLimit.truncated"]
    met = info["metrics"]
    assert met["success"] == 1 and met["collision"] == 0 and met["timeout"] == 0
    assert met["time_s"] == pytest.approx(n * 0.1) and met["avg_speed_mps"] == pytest.approx(2.0)
    assert met["dist_to_goal_m"] <= 0.5
    assert set(nav.METRICS) == set(met)


def test_collision_term_and_episode_end():
    field = np.zeros((30, 30))
    field[:, 0] = 1  # wall at the field's near edge, x in [0, 0.15]
    env = env_on(field)
    env.reset()
    n_steps, d = 0, [False]
    while not d[0] and n_steps < 30:
        _, r, d, infos = env.step(np.array([[1.0, 0.0]], dtype=np.float32))
        n_steps += 1
    # front bumper at x = -2.25 + 0.21 + 0.2 k reaches the wall (x = 0) at k = 11 (substep check)
    assert n_steps == 11
    info = infos[0]
    assert info["reward_collision"] == -2.0 and info["reward_goal"] == 0.0
    assert not info["is_success"] and info["metrics"]["collision"] == 1.0
    assert info["TimeLimit.truncated"] is False


def test_safety_term_off_near_obstacles_and_not_farmable():
    field = np.zeros((30, 30))
    field[12, :] = 1  # wall along the path: y in [1.8, 1.95], 0.30 m from the centre line
    env = env_on(field)
    env.reset()
    xs, safety, collided = [], [], False
    for _ in range(40):
        _, _, d, infos = env.step(np.array([[1.0, 0.0]], dtype=np.float32))
        xs.append(env.pose[0, 0] if not d[0] else np.nan)
        safety.append(infos[0]["reward_safety"])
        collided |= infos[0]["reward_collision"] < 0
        if d[0]:
            break
    xs, safety = np.array(xs), np.array(safety)
    assert not collided
    inside = (xs > 0.3) & (xs < 4.2)
    assert inside.sum() > 10 and np.all(safety[inside] == 0.0)
    assert np.all(safety[xs < -1.0] > 0)
    # circling in open space (loitering) earns safety only for the first half circle's progress
    env = env_on(np.zeros((30, 30)))
    env.reset()
    total = 0.0
    for _ in range(40):
        _, _, d, infos = env.step(np.array([[0.0, 1.0]], dtype=np.float32))  # 1 m/s, pi rad/s
        total += infos[0]["reward_safety"]
        assert not d[0]
    assert total == pytest.approx(1.0 * (8.0 - env.best_dist[0]))  # bounded by the best progress
    assert total < 0.7  # a per-second bonus would have paid 4.0
    # per-second mode pays dt per safe step
    env = env_on(np.zeros((30, 30)), safety_mode="time")
    env.reset()
    _, _, _, infos = env.step(np.array([[-1.0, 0.0]], dtype=np.float32))
    assert infos[0]["reward_safety"] == pytest.approx(0.1)


def test_observations_bounded_random_extreme_and_nan():
    env = nav.make_vec(16, seed=1, split="train", train_maps=16)
    obs = env.reset()
    space = env.observation_space
    rng = np.random.default_rng(0)
    for k in range(150):
        if k % 3 == 0:
            a = rng.uniform(-1, 1, (16, 2))
        elif k % 3 == 1:
            a = rng.choice([-1e6, 1e6, -1.0, 1.0], size=(16, 2))
        else:
            a = np.tile([1.0, 0.0], (16, 1))
        obs, rew, done, infos = env.step(a.astype(np.float32))
        assert np.all(np.isfinite(obs)) and np.all(np.isfinite(rew))
        assert all(space.contains(o) for o in obs)
    bad = np.zeros((16, 2), dtype=np.float32)
    bad[5, 1] = np.nan
    with pytest.raises(ValueError, match="env index \\[5\\]"):
        env.step(bad)


def test_seeding_reproduces_maps_and_trajectories():
    def run(seed):
        env = nav.make_vec(4, seed=seed, split="train", train_maps=50)
        obs = [env.reset()]
        rng = np.random.default_rng(7)
        inst = [env.instance.copy()]
        for _ in range(60):
            o, _, _, _ = env.step(rng.uniform(-1, 1, (4, 2)).astype(np.float32))
            obs.append(o)
            inst.append(env.instance.copy())
        return np.array(obs), np.array(inst)

    o1, i1 = run(11)
    o2, i2 = run(11)
    o3, i3 = run(12)
    assert np.array_equal(o1, o2) and np.array_equal(i1, i2)
    assert not np.array_equal(i1, i3)


def test_vecenv_contract_and_timeout():
    env = nav.make_vec(3, seed=0, split="eval", instances=[4, 5, 6, 7, 8], max_time_s=1.0)
    obs = env.reset()
    assert obs.shape == (3, 76) and obs.dtype == np.float32
    assert env.instance.tolist() == [4, 5, 6]
    for k in range(10):
        obs, rew, done, infos = env.step(np.tile([-1.0, 0.0], (3, 1)).astype(np.float32))  # stand still
        assert rew.shape == (3,) and rew.dtype == np.float32 and done.dtype == bool
        if k < 9:
            assert not done.any()
    assert done.all()
    for info in infos:
        assert info["TimeLimit.truncated"] is True
        assert info["terminal_observation"].shape == (76,)
        assert info["metrics"]["timeout"] == 1.0 and info["is_success"] is False
    assert env.instance.tolist() == [7, 8, 4]  # env j plays instances[j + n_envs] next, cycling
    assert [m["instance"] for m in (i["metrics"] for i in infos)] == [4, 5, 6]
    assert env.env_is_wrapped(object) == [False] * 3
    assert env.get_attr("instance", indices=[1]) == [8]
    env.set_attr("goal_radius_test", 1.0)
    assert env.get_attr("goal_radius_test") == [1.0] * 3
    with pytest.raises(AttributeError, match="unknown env method"):
        env.env_method("fly")
    with pytest.raises(TypeError, match="unknown NavConfig field"):
        nav.make_vec(1, seed=0, warp_speed=3)
    with pytest.raises(TypeError, match="'time_limit' is now 'max_time_s'"):
        nav.make_vec(1, seed=0, time_limit=3.0)
    with pytest.raises(TypeError, match="map_config: unknown MapConfig field"):
        nav.make_vec(1, seed=0, map_config={"fill": 0.2})
    cfg = nav.NavConfig.from_overrides(map_config={"fill_range": [0.1, 0.2]})
    assert cfg.map_config == maps.MapConfig(fill_range=(0.1, 0.2))
    venv = registry.make("nav", 2, seed=0, split="eval", instances=[0, 1])
    assert venv.num_envs == 2 and nav.REWARD_SPEC.auxiliary == ("collision", "progress", "safety")


def test_planner_view_and_render():
    env = nav.make_vec(2, seed=0, split="eval", instances=[0, 1])
    env.reset()
    views = env.env_method("planner_view")
    v = views[1]
    assert isinstance(v, nav.NavPlannerView)
    assert v.distance_field.dtype == np.float32 and v.distance_field.shape == (96, 198)
    assert v.pose == (-2.25, 2.25, 0.0) and v.goal == (5.75, 2.25)
    assert v.robot_radius == pytest.approx(0.5 * math.hypot(0.42, 0.33))
    # clearance at the start: 0.75 m to the back wall
    assert v.clearance(np.array([-2.25, 2.25])) == pytest.approx(0.75, abs=0.03)
    assert v.clearance(np.array([[-100.0, 0.0]])).tolist() == [0.0]
    # the view's collision check agrees with the env's
    rng = np.random.default_rng(0)
    xy = rng.uniform([-3, 0], [6.6, 4.5], (500, 2))
    yaw = rng.uniform(-np.pi, np.pi, 500)
    m = env.map_of(1)
    want, _ = nav.footprint_hits(m.occupancy, m.cell_size, m.origin, xy[:, 0], xy[:, 1], yaw, 0.21, 0.165)
    assert np.array_equal(v.in_collision(xy[:, 0], xy[:, 1], yaw), want)
    img = env.env_method("render_rgb", indices=[0])[0]
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3


def test_gymnasium_single_env_view():
    env = nav.NavigationEnv(split="eval", instances=[0, 1, 2])
    check_env(env, skip_render_check=True)
    obs, info = env.reset(seed=3)
    obs2, _ = nav.NavigationEnv(split="eval", instances=[0, 1, 2]).reset(seed=3)
    assert np.array_equal(obs, obs2)
    _, _, term, trunc, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
    assert "reward_goal" in info and not (term or trunc)
