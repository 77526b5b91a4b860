"""The Gymnasium ids: ``gymnasium.make`` after ``import rtw``, both env checkers, kwargs reach the config."""

import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import rtw  # noqa: F401  (registers the ids)
from rtw.envs import TASKS
from rtw.envs.registration import IDS

CONFIG_KWARGS = {  # one non-default field per task, and where make() puts the resolved config
    "rtw/Navigation-v0": ({"n_beams": 16, "goal_reward": 5.0}, "cfg"),
    "rtw/Offroad-v0": ({"difficulty": 0.4, "v_max": 3.0}, "cfg"),
    "rtw/TinyCorridor-v0": ({"goal_bonus": 3.0, "max_steps": 25}, "config"),
}


def test_every_task_has_an_id_and_the_ids_need_only_import_rtw():
    assert set(IDS) == set(TASKS)
    code = (
        "import sys, gymnasium as gym, rtw\n"
        "assert {'rtw/Navigation-v0', 'rtw/Offroad-v0', 'rtw/TinyCorridor-v0'} <= set(gym.registry)\n"
        "assert 'pybullet' not in sys.modules and 'torch' not in sys.modules, 'import rtw must stay light'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
    # the module:id form imports rtw itself (for tools that take an id string only)
    code = "import gymnasium as gym; gym.make('rtw:rtw/TinyCorridor-v0').close()"
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.mark.parametrize("env_id", sorted(CONFIG_KWARGS))
def test_env_checkers_pass_on_made_envs(env_id):
    env = gym.make(env_id)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert not [w for w in caught if "render" not in str(w.message)], [str(w.message) for w in caught]
    sb3_check_env(env, warn=True)
    env.close()


@pytest.mark.parametrize("env_id", sorted(CONFIG_KWARGS))
def test_make_kwargs_reach_the_config(env_id):
    kwargs, attr = CONFIG_KWARGS[env_id]
    env = gym.make(env_id, **kwargs)
    cfg = getattr(env.unwrapped, attr)
    assert {k: getattr(cfg, k) for k in kwargs} == kwargs
    env.close()


@pytest.mark.parametrize("env_id", sorted(CONFIG_KWARGS))
def test_a_bad_kwarg_is_named_with_the_known_fields(env_id):
    known = next(iter(CONFIG_KWARGS[env_id][0]))
    with pytest.raises(TypeError, match=rf"no_such_field.*{known}"):
        gym.make(env_id, no_such_field=1)


def test_nav_kwargs_change_the_spaces_and_an_episode_reports_reward_terms():
    env = gym.make("rtw/Navigation-v0", n_beams=16)
    obs, _ = env.reset(seed=3)
    assert obs.shape == (16 + 4,) and env.observation_space.shape == (20,)
    info: dict = {}
    for _ in range(500):
        obs, reward, terminated, truncated, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
        assert {"reward_goal", "reward_collision", "reward_progress", "reward_safety"} <= set(info)
        if terminated or truncated:
            break
    assert terminated or truncated
    assert "metrics" in info and "is_success" in info
    env.close()


def test_tiny_episode_ends_on_the_goal_with_its_own_last_observation():
    env = gym.make("rtw/TinyCorridor-v0", length_min_m=1.0, length_max_m=1.0, start_noise_m=0.0)
    obs0, _ = env.reset(seed=0)
    total, steps = 0.0, 0
    while True:
        obs, reward, terminated, truncated, info = env.step(np.ones(1, dtype=np.float32))
        total, steps = total + reward, steps + 1
        if terminated or truncated:
            break
    assert terminated and not truncated and info["is_success"] and steps == 2
    assert obs[0] == pytest.approx(1.0 / 1.0) and obs[1] == pytest.approx(2 / 40)  # x / length_max_m, t / max_steps
    assert total == pytest.approx(10.0 + 1.0 - 2.0)  # goal bonus + 1 m progress - lure a^2 twice
    np.testing.assert_array_equal(env.reset(seed=0)[0], obs0)  # seeded resets repeat


def test_eval_split_differs_from_train():
    a = gym.make("rtw/TinyCorridor-v0").reset(seed=5)[0]
    b = gym.make("rtw/TinyCorridor-v0", split="eval").reset(seed=5)[0]
    assert not np.array_equal(a, b)
    with pytest.raises(ValueError, match="split"):
        gym.make("rtw/TinyCorridor-v0", split="test")
