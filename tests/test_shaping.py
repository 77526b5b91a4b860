import numpy as np
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecMonitor

from rtw import envs
from rtw.method.shaping import RewardWeighting


def test_shaped_reward_is_what_the_rollout_buffer_holds():
    spec = envs.reward_spec("tiny")
    raw = envs.make("tiny", 4, seed=0)
    wrapper = RewardWeighting(VecMonitor(raw), spec, weights=np.array([0.25, 0.75]))
    seen = []

    orig = wrapper.step_wait

    def spy():
        obs, rew, dones, infos = orig()
        terms = spec.terms_from_infos(infos)
        np.testing.assert_allclose(rew, terms[:, 0] + terms[:, 1:] @ [0.25, 0.75], rtol=1e-6)
        seen.append(rew.copy())
        return obs, rew, dones, infos

    wrapper.step_wait = spy
    model = PPO("MlpPolicy", wrapper, n_steps=16, batch_size=32, n_epochs=1, seed=0, device="cpu")
    model.learn(64)
    # the last rollout in the buffer holds exactly the shaped rewards of the last 16 steps
    np.testing.assert_allclose(model.rollout_buffer.rewards, np.stack(seen[-16:]), rtol=1e-6)


def test_monitor_inside_keeps_expert_return_and_stats_accumulate():
    spec = envs.reward_spec("tiny")
    wrapper = RewardWeighting(VecMonitor(envs.make("tiny", 2, seed=1)), spec, weights=np.zeros(2))
    wrapper.reset()
    expert = np.zeros(2)
    terms_sum = np.zeros(3)
    returns = []
    for _ in range(45):
        _, rew, dones, infos = wrapper.step(np.full((2, 1), 0.3))
        t = spec.terms_from_infos(infos)
        terms_sum += t.sum(0)
        expert += t.sum(1)
        np.testing.assert_allclose(rew, t[:, 0])  # weights 0 -> primary only
        for i in np.flatnonzero(dones):
            assert abs(infos[i]["episode"]["r"] - expert[i]) < 1e-4
            returns.append(expert[i])
            expert[i] = 0.0
    stats = wrapper.pop_stats()
    assert stats.n_steps == 90
    np.testing.assert_allclose(stats.aux_means, terms_sum[1:] / 90)
    assert stats.n_episodes == len(returns) > 0
    assert 0.0 <= stats.success_rate <= 1.0
    np.testing.assert_allclose(stats.expert_return_mean, np.mean(returns), rtol=1e-4)
    assert wrapper.pop_stats().n_steps == 0
