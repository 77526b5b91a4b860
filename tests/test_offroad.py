"""The PyBullet off-road env: reward terms and terminations on scripted drives, seeding, API contract."""

import numpy as np
import pybullet as p
import pytest

from rtw.envs.offroad.config import OffroadConfig
from rtw.envs.offroad.env import EVAL_INSTANCES, METRICS, REWARD_SPEC, OffroadEnv, make_vec
from rtw.envs.offroad.terrain import Terrain
from rtw.envs.offroad.vehicle_casadi import VehicleParams
from rtw.envs.offroad.view import OffroadPlannerView

CFG = OffroadConfig()
K = CFG.patch_shape[0] * CFG.patch_shape[1]  # patch size of the default observation


def toward_goal(obs: np.ndarray, speed: float, cfg: OffroadConfig = CFG) -> np.ndarray:
    angle = np.arctan2(obs[K + 1], obs[K])
    return np.array([np.clip(angle / cfg.max_steer, -1, 1), 2 * speed / cfg.v_max - 1])


def drive(env, first_obs, policy, max_steps=400):
    obs, infos, rewards = first_obs, [], []
    for _ in range(max_steps):
        obs, r, term, trunc, info = env.step(policy(obs))
        infos.append(info)
        rewards.append(r)
        if term or trunc:
            return infos, rewards, term, trunc
    raise AssertionError("episode did not end")


@pytest.fixture(scope="module")
def env():
    e = OffroadEnv(OffroadConfig(stuck_time_s=2.0))
    yield e
    e.close()


def test_flat_run_to_goal(env):
    flat = Terrain.from_function(lambda x, y: 0 * x, 16.0, 0.2, start_xy=(-3, 0), start_yaw=0.3, goal_xy=(4, 1))
    obs, _ = env.reset(options={"terrain": flat})
    assert env.observation_space.contains(obs)
    d0 = np.hypot(7, 1)
    infos, rewards, term, trunc = drive(env, obs, lambda o: toward_goal(o, 3.0))
    last = infos[-1]
    assert term and not trunc and last["is_success"]
    assert last["reward_goal"] == 1000.0 and all(i["reward_goal"] == 0 for i in infos[:-1])
    assert set(last["metrics"]) == set(METRICS) and last["metrics"]["success"] == 1.0
    assert last["metrics"]["time_s"] == pytest.approx(0.1 * len(infos)) and len(infos) < 40
    progress = sum(i["reward_progress"] for i in infos)
    assert progress == pytest.approx(5.0 * (d0 - last["metrics"]["dist_to_goal_m"]), abs=0.3)
    for i, r in zip(infos, rewards, strict=True):  # env reward = ER = sum of all terms
        assert r == pytest.approx(sum(i[f"reward_{t}"] for t in REWARD_SPEC.terms))
        assert 0 <= i["reward_speed"] <= 0.1 and i["reward_tilt"] == 0
    assert sum(i["reward_stall"] != 0 for i in infos) <= 3  # only while accelerating
    assert last["metrics"]["abs_roll_deg_mean"] < 3 and last["metrics"]["abs_pitch_deg_mean"] < 3


def test_stall_against_a_wall_ends_stuck(env):
    wall = Terrain.from_function(
        lambda x, y: 0.6 * ((x > 3) & (x < 4)), 16.0, 0.1, start_xy=(0, 0), start_yaw=0.0, goal_xy=(6, 0)
    )
    obs, _ = env.reset(options={"terrain": wall})
    infos, _, term, trunc = drive(env, obs, lambda o: np.array([0.0, 0.0]))  # 2 m/s straight ahead
    m = infos[-1]["metrics"]
    assert term and m["stuck"] == 1 and m["success"] == 0 and m["rollover"] == 0
    assert 2.5 < m["dist_to_goal_m"] < 3.6  # stopped at the wall
    stalled = [i["reward_stall"] for i in infos[-15:]]
    assert all(s == pytest.approx(-0.05) for s in stalled)  # -0.5 per second x 0.1 s


def test_rollover_on_a_steep_side_slope(env):
    slope = np.tan(np.deg2rad(55))
    side = Terrain.from_function(
        lambda x, y: slope * np.clip(y, -1.5, 1.5), 12.0, 0.1, start_xy=(0, 0), start_yaw=0.0, goal_xy=(5, 0)
    )
    obs, _ = env.reset(options={"terrain": side})
    assert np.rad2deg(obs[K + 2]) > 45  # spawned resting on the slope, rolled
    infos, _, term, _ = drive(env, obs, lambda o: np.array([0.0, -0.5]))
    m = infos[-1]["metrics"]
    assert term and m["rollover"] == 1 and m["success"] == 0
    assert infos[0]["reward_tilt"] == pytest.approx(-0.05)


def _ridge_between_the_wheels(height: float) -> Terrain:
    """Flat ground with a 1 cm wide ridge on the car's centre line at x = 0.85-1.15 m: the wheels
    (inner edges at y = ±0.0775 m) straddle it, so only the body can touch it."""
    return Terrain.from_function(
        lambda x, y: height * ((np.abs(x - 1.0) < 0.15) & (np.abs(y) < 0.004)),
        8.0,
        0.01,
        start_xy=(-1.0, 0.0),
        start_yaw=0.0,
        goal_xy=(3.5, 0.0),
    )


@pytest.mark.parametrize("body_collision", [False, True])
def test_the_body_collides_with_a_rock_under_it(body_collision):
    """A ridge 10 cm tall: above the chassis' ~2 cm clearance, below the sensor boxes (12.5 cm)."""
    e = OffroadEnv(OffroadConfig(body_collision=body_collision, stuck_time_s=2.0))
    obs, _ = e.reset(options={"terrain": _ridge_between_the_wheels(0.10)})
    touched, xs = False, []
    for _ in range(50):
        obs, _, term, trunc, info = e.step(np.array([0.0, 2 * 1.0 / CFG.v_max - 1]))  # 1 m/s straight
        touched |= bool(p.getContactPoints(e._car, e._hf_body, linkIndexA=0, physicsClientId=e._cid))
        xs.append(e._pos[0])
        if term or trunc:
            break
    e.close()
    if body_collision:  # chassis (link 0) in contact, the car stops in front of the ridge and is stuck
        assert touched and info["metrics"]["stuck"] == 1
        assert max(xs) < 0.85 - 0.365 + 0.05  # rear axle + chassis front overhang, within the margin
    else:  # the body passes through: the car drives on over the ridge
        assert not touched and max(xs) > 1.5
    # the chassis link keeps the original car's mass and inertia (PyBullet would derive one from the box)
    with_body = OffroadEnv(OffroadConfig(body_collision=True))
    assert with_body._p.getDynamicsInfo(with_body._car, 0)[:3:2] == (0.1, (0.0, 0.0, 0.0))
    with_body.close()


def test_set_dynamics_scales_the_mass_from_the_urdf_and_sets_the_wheel_friction():
    """The proxy's domain randomisation: mass always from the URDF's (no compounding), friction on every wheel."""
    e = OffroadEnv(OffroadConfig())
    urdf_mass = e._p.getDynamicsInfo(e._car, -1)[0]
    for scale in (1.25, 0.8):  # the second draw scales the URDF's mass, not the first draw's
        e.set_dynamics(scale, wheel_friction=0.6)
        assert e._p.getDynamicsInfo(e._car, -1)[0] == pytest.approx(urdf_mass * scale)
    assert all(e._p.getDynamicsInfo(e._car, j)[1] == pytest.approx(0.6) for j in e.wheel_joints)
    with pytest.raises(ValueError, match="mass_scale must be > 0"):
        e.set_dynamics(0.0)
    e.close()


def test_the_proxy_draws_the_tyre_terrain_friction_anew_every_trial():
    """Each trial's friction factor reaches the contact: the wheels take it, the terrain keeps the base value
    (before 2026-12-22 the terrain kept the first trial's draw: the heightfield is built once per env)."""
    from rtw.evaluation.proxy import ProxyConfig, make_proxy_env

    venv = make_proxy_env(ProxyConfig(n_trials=3))
    wrapper = venv.envs[0]
    env, base = wrapper.unwrapped, wrapper.unwrapped.cfg.wheel_friction
    draws = []
    for _ in range(3):
        venv.reset()
        draws.append(wrapper.draw["friction_scale"])
        assert env._p.getDynamicsInfo(env._hf_body, -1)[1] == pytest.approx(base)
        for j in env.wheel_joints:
            assert env._p.getDynamicsInfo(env._car, j)[1] == pytest.approx(base * draws[-1])
    assert len(set(draws)) == 3
    venv.close()


@pytest.mark.parametrize("aux_per, scale", [("step", 1.0), ("second", 0.1)])
def test_each_auxiliary_term_per_step_at_its_configured_magnitude(aux_per, scale):
    """The paper's values, +1 · v / v_max, -0.5, -0.5, per control step (or per second × 0.1 s)."""
    cfg = OffroadConfig(aux_per=aux_per, stuck_time_s=2.0)
    e = OffroadEnv(cfg)
    flat = Terrain.from_function(lambda x, y: 0 * x, 16.0, 0.2, start_xy=(-3, 0), start_yaw=0.0, goal_xy=(6, 0))
    obs, _ = e.reset(options={"terrain": flat})
    for _ in range(15):  # 4 m/s straight at the goal
        obs, _, _, _, info = e.step(np.array([0.0, 1.0]))
    speed = float(np.clip(e._speed, 0, cfg.v_max))
    assert info["reward_speed"] == pytest.approx(scale * speed / cfg.v_max) and speed > 3.0
    assert info["reward_stall"] == 0 and info["reward_tilt"] == 0
    wall = Terrain.from_function(
        lambda x, y: 0.6 * ((x > 3) & (x < 4)), 16.0, 0.1, start_xy=(0, 0), start_yaw=0.0, goal_xy=(6, 0)
    )
    obs, _ = e.reset(options={"terrain": wall})
    infos, _, _, _ = drive(e, obs, lambda o: np.array([0.0, 0.0]))
    assert infos[-1]["reward_stall"] == pytest.approx(-0.5 * scale)
    side = Terrain.from_function(
        lambda x, y: np.tan(np.deg2rad(55)) * np.clip(y, -1.5, 1.5), 12.0, 0.1, start_xy=(0, 0), goal_xy=(5, 0)
    )
    e.reset(options={"terrain": side})
    _, _, _, _, info = e.step(np.array([0.0, -1.0]))
    assert info["reward_tilt"] == pytest.approx(-0.5 * scale)
    e.close()


def test_far_patch_and_body_rates_extend_the_observation():
    cfg = OffroadConfig(far_patch_forward_m=(4.5, 8.0), obs_body_rates=True)
    assert cfg.n_patch == 21 * 21 + 8 * 15 and cfg.obs_dim == cfg.n_patch + 12
    e = OffroadEnv(cfg)
    hill = Terrain.from_function(
        lambda x, y: 0.5 * (x > 6.0), 20.0, 0.1, start_xy=(0, 0), start_yaw=0.0, goal_xy=(8, 0)
    )
    obs, _ = e.reset(options={"terrain": hill})
    assert obs.shape == (cfg.obs_dim,) and e.observation_space.contains(obs)
    near, far = obs[: 21 * 21], obs[21 * 21 : cfg.n_patch].reshape(8, 15)
    assert np.all(np.abs(near) < 0.06)  # the step at 6 m is beyond the near patch (4 m)
    assert np.all(far[-3:] > 0.4) and np.all(np.abs(far[0]) < 0.06)  # ... and seen by the far one
    from rtw.evaluation.controllers import StraightAtGoalController

    drive_at_goal = StraightAtGoalController(2.0, cfg)
    for _ in range(10):
        obs, *_ = e.step(drive_at_goal.act(obs)[0])
    rates, lateral_vertical = obs[-5:-2], obs[-2:]
    assert np.all(np.abs(rates) < 1.0) and np.all(np.abs(lateral_vertical) < 0.1)  # flat and straight
    e.close()


def test_pybullet_ground_matches_the_numpy_terrain():
    env = OffroadEnv()
    for index in (0, 1):  # the second one replaces the heightfield data in place
        env.reset(options={"instance": index})
        x, y = np.random.default_rng(index).uniform(-12, 12, (2, 100))
        top, bottom = np.c_[x, y, np.full(100, 20.0)], np.c_[x, y, np.full(100, -20.0)]
        rays = p.rayTestBatch(top.tolist(), bottom.tolist(), physicsClientId=env._cid)
        z = np.array([r[3][2] for r in rays])
        err = np.abs(z - env.terrain.height(x, y))  # triangles vs bilinear: equal at nodes, cm apart inside
        assert np.median(err) < 0.01 and err.max() < 0.25  # boulder sides: up to ~ half a cell of slope 1-3
    env.close()


def open_loop(env: OffroadEnv, index: int, n: int = 40) -> np.ndarray:
    """Poses of a fixed open-loop drive on ``index`` (steering sweep at 2.5 m/s)."""
    env.reset(options={"instance": index})
    poses = []
    for t in range(n):
        env.step(np.array([0.6 * np.sin(0.3 * t), 0.25]))
        poses.append((*env._pos, env._roll, env._pitch, env._yaw))
    return np.array(poses)


def test_cached_terrain_replays_the_fresh_build():
    fresh = OffroadEnv(OffroadConfig(terrain_cache=1), split="eval")
    expected = {i: open_loop(fresh, i) for i in (0, 1, 2)}
    cached = OffroadEnv(OffroadConfig(terrain_cache=2), split="eval")
    # 0 and 1 generated; 0 again from the cache; 2 evicts 1; 1 is generated again
    for i in (0, 1, 0, 2, 1, 0):
        np.testing.assert_array_equal(open_loop(cached, i), expected[i], err_msg=f"instance {i}")
    assert list(cached._cache) == [1, 0]
    fresh.close()
    cached.close()


def test_training_replays_cached_terrains():
    env = OffroadEnv(OffroadConfig(terrain_repeats=4, terrain_cache=8), split="train", seed=3)
    picks = []
    for _ in range(200):
        picks.append(env._pick_instance())
        env._cache[picks[-1]] = env._cache.pop(picks[-1], None)  # the cache's bookkeeping, no build
        while len(env._cache) > 8:
            env._cache.popitem(last=False)
    assert 25 < len(set(picks)) < 90  # ~ 200 / 4 fresh terrains, each replayed a few times
    env.close()


def test_straight_drive_over_rock_fields_mostly_fails():
    """At the default difficulty the boulder fields stop or flip a car driven straight at 3 m/s."""
    from rtw.evaluation.controllers import StraightAtGoalController

    env = OffroadEnv(CFG, split="eval", instances=list(range(12)))
    drive_straight = StraightAtGoalController(3.0, CFG)
    outcome = []
    for _ in range(12):
        obs, _ = env.reset()
        while True:
            obs, _, term, trunc, info = env.step(drive_straight.act(obs)[0])
            if term or trunc:
                outcome.append(info["metrics"])
                break
    env.close()
    assert np.mean([m["stuck"] + m["rollover"] for m in outcome]) > 0.5
    assert np.mean([m["success"] for m in outcome]) < 0.3


def test_timeout_truncates_and_vecenv_reports_it():
    venv = make_vec(1, seed=0, split="eval", instances=[0], max_time_s=0.5)
    venv.reset()
    for _ in range(5):
        _, _, dones, infos = venv.step(np.array([[0.0, -1.0]]))  # standing still
    assert dones[0] and infos[0]["TimeLimit.truncated"] and infos[0]["metrics"]["timeout"] == 1
    assert "terminal_observation" in infos[0]
    venv.close()


def test_seeding_reproduces_terrain_and_first_steps():
    a, b = OffroadEnv(seed=7), OffroadEnv(seed=7)
    oa, ia = a.reset()
    ob, ib = b.reset()
    assert ia["instance"] == ib["instance"]
    np.testing.assert_array_equal(a.terrain.heights, b.terrain.heights)
    np.testing.assert_array_equal(oa, ob)
    for t in range(5):
        act = np.array([0.3 * np.sin(t), 0.5])
        np.testing.assert_array_equal(a.step(act)[0], b.step(act)[0])
    c = OffroadEnv(seed=8)
    assert c.reset()[1]["instance"] != ia["instance"]
    for e in (a, b, c):
        e.close()


def test_actions_are_clipped_and_nan_is_an_error():
    e = OffroadEnv(split="eval", instances=[2], env_index=3)
    o1 = (e.reset()[0], e.step(np.array([5.0, 9.0]))[0])
    o2 = (e.reset()[0], e.step(np.array([1.0, 1.0]))[0])
    np.testing.assert_array_equal(o1[1], o2[1])
    assert np.all(o1[1][-2:] == 1.0)  # last action in the observation is the clipped one
    with pytest.raises(ValueError, match="env 3.*NaN"):
        e.step(np.array([np.nan, 0.0]))
    with pytest.raises(ValueError, match="2 entries"):
        e.step(np.zeros(3))
    e.close()
    e.close()  # closing twice is fine
    with pytest.raises(RuntimeError, match="closed"):
        e.step(np.zeros(2))


def test_make_vec_contract_planner_view_and_render():
    assert EVAL_INSTANCES == 30 and REWARD_SPEC.auxiliary == ("progress", "speed", "stall", "tilt")
    with pytest.raises(TypeError, match="bogus"):
        make_vec(1, seed=0, bogus=3)
    with pytest.raises(ValueError, match="vec"):
        make_vec(1, seed=0, vec="ray")
    venv = make_vec(2, seed=0, split="eval", instances=[0, 1, 2, 3], vec="subproc", difficulty=0.5)
    venv.reset()
    assert venv.get_attr("instance") == [0, 1]
    venv.step(np.zeros((2, 2), dtype=np.float32))
    views = venv.env_method("planner_view")
    v = views[1]
    assert isinstance(v, OffroadPlannerView) and isinstance(v.vehicle_params, VehicleParams)
    assert v.terrain.name == "eval/1" and v.goal == v.terrain.goal_xy and v.dt == 0.1 and v.v_max == 4.0
    assert len(v.pose) == 6 and v.state.shape == (4,) and v.tilt_threshold_rad == pytest.approx(np.deg2rad(35))
    img = venv.env_method("render_rgb", indices=[0])[0]
    assert img.shape == (256, 256, 3) and img.dtype == np.uint8 and img.std() > 5
    venv.close()


def test_straight_at_goal_controller_steers_at_the_goal():
    from rtw.envs.offroad.config import OffroadConfig
    from rtw.evaluation.controllers import StraightAtGoalController

    cfg = OffroadConfig()
    k = cfg.patch_shape[0] * cfg.patch_shape[1]
    obs = np.zeros((3, cfg.obs_dim), np.float32)
    obs[:, k : k + 2] = [[1.0, 0.0], [1.0, 0.1], [0.0, -1.0]]  # ahead, slightly left, hard right
    a = StraightAtGoalController(3.0, cfg).act(obs)
    assert a.shape == (3, 2)
    np.testing.assert_allclose(a[:, 0], [0.0, np.arctan2(0.1, 1.0) / cfg.max_steer, -1.0], rtol=1e-6)
    np.testing.assert_allclose(a[:, 1], 2 * 3.0 / cfg.v_max - 1)
    with pytest.raises(ValueError, match="speed_mps"):
        StraightAtGoalController(9.0, cfg)
