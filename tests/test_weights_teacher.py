import numpy as np
import pytest

from rtw.method.shaping import IterationStats
from rtw.method.teacher import Teacher, action_to_weights
from rtw.method.teacher_config import TeacherConfig
from rtw.method.weights import Fixed, Random, Schedule


def stats(p=0.1, aux=(0.0, 0.0, 0.0), succ=0.5):
    return IterationStats(p, np.asarray(aux, float), 100, 4, succ, p * 25, 1.0)


def test_fixed_random_schedule():
    assert Fixed([1, 0.5]).ask().tolist() == [1, 0.5]
    r1, r2 = Random(3, seed=7), Random(3, seed=7)
    a = [r1.ask() for _ in range(5)]
    b = [r2.ask() for _ in range(5)]
    np.testing.assert_array_equal(a, b)
    assert all(((x >= 0) & (x <= 1)).all() for x in a)
    assert not np.allclose(a[0], a[1])
    s = Schedule([1, 1], [0, 0.5], n_iterations=4)
    seen = []
    for _ in range(6):
        seen.append(s.ask().tolist())
        s.tell(stats())
    assert seen[0] == [1, 1] and seen[2] == [0.5, 0.75] and seen[4] == seen[5] == [0, 0.5]


def test_random_state_roundtrip():
    r = Random(2, seed=3)
    r.ask()
    state = r.state_dict()
    nxt = r.ask()
    r2 = Random(2, seed=99)
    r2.load_state_dict(state)
    np.testing.assert_array_equal(r2.ask(), nxt)


@pytest.mark.parametrize("k, size", [(3, 7), (4, 9)])
def test_teacher_sizes_match_table_1(k, size):
    t = Teacher(k, TeacherConfig(n_steps=10))
    assert t.observation().shape == (size,)
    assert t.model.action_space.shape == (k,)
    t2 = Teacher(k, TeacherConfig(history=3))
    assert t2.observation().shape == (3 * size,)


def test_teacher_weights_in_bounds_and_it_updates():
    t = Teacher(3, TeacherConfig(n_steps=4, log_std_init=0.5), seed=0)
    before = [p.detach().clone() for p in t.model.policy.parameters()]
    for i in range(12):
        w = t.ask()
        assert w.shape == (3,) and np.all((w >= 0) & (w <= 1))
        log = t.tell(stats(p=0.01 * i, aux=(0.1, -0.2, 0.3)))
    assert t.n_updates == 2  # 11 completed transitions with reward lag 1 -> 2 updates of 4
    assert log["reward"] == pytest.approx(0.11 * 25)
    after = list(t.model.policy.parameters())
    assert any(not np.allclose(a.numpy(), b.detach().numpy()) for a, b in zip(before, after, strict=True))
    np.testing.assert_allclose(action_to_weights(np.array([-3.0, 0.0, 1.0])), [0.0, 0.5, 1.0])


def test_teacher_initial_weights_near_half_with_small_spread():
    t = Teacher(4, TeacherConfig(), seed=1)
    ws = np.array([t.ask() for _ in range(200)])
    assert abs(ws.mean() - 0.5) < 0.05
    assert 0.12 < ws.std() < 0.25  # log_std -1 -> sigma_w ~ 0.18
    assert np.mean((ws == 0) | (ws == 1)) < 0.02


def test_teacher_initial_weight_moves_the_untrained_mean():
    t = Teacher(3, TeacherConfig(initial_weight=0.8), seed=1)
    ws = np.array([t.ask() for _ in range(200)])
    assert abs(np.median(ws) - 0.8) < 0.05 and t.observation()[:3].tolist() == pytest.approx([0.8] * 3)
    t1 = Teacher(3, TeacherConfig(initial_weight=1.0), seed=2)
    expert = np.array([t1.ask() for _ in range(200)])
    assert np.mean(expert == 1.0) > 0.3 and expert.mean() > 0.85  # half the samples clip at the expert's 1


def test_teacher_state_roundtrip_continues_identically():
    import torch

    cfg = TeacherConfig(n_steps=3)
    t = Teacher(3, cfg, seed=0)
    for i in range(4):
        t.ask()
        t.tell(stats(p=0.1 * i, aux=(0.1, 0.2, 0.0)))
    state = t.state_dict()
    rng, np_rng = torch.get_rng_state(), np.random.get_state()  # noqa: NPY002
    a = []
    for _ in range(5):
        a.append(t.ask())
        t.tell(stats(p=0.3, aux=(0.0, 0.1, 0.2)))
    t2 = Teacher(3, cfg, seed=5)
    t2.load_state_dict(state)
    torch.set_rng_state(rng)
    np.random.set_state(np_rng)  # noqa: NPY002
    b = []
    for _ in range(5):
        b.append(t2.ask())
        t2.tell(stats(p=0.3, aux=(0.0, 0.1, 0.2)))
    np.testing.assert_allclose(a, b, rtol=1e-6)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"reward": "fun"}, "teacher reward"),
        ({"n_steps": 0}, "n_steps"),
        ({"reward_lag": 2}, "reward_lag"),
        ({"batch_size": 20, "n_steps": 10}, "batch_size"),
        ({"initial_weight": 1.5}, "initial_weight"),
        ({"hold_iterations": 0}, "hold_iterations"),
        ({"hold_reward": "sum"}, "hold_reward"),
        ({"hold_iterations": 3, "reward_lag": 0}, "reward_lag = 1"),
    ],
)
def test_bad_teacher_config(kwargs, match):
    with pytest.raises(ValueError, match=match):
        TeacherConfig(**kwargs)


def test_tell_with_the_wrong_number_of_auxiliary_means_is_an_error():
    t = Teacher(3)
    t.ask()
    with pytest.raises(ValueError, match="3 auxiliary"):
        t.tell(stats(aux=(0.1, 0.2)))


def test_tell_before_ask_is_an_error():
    with pytest.raises(RuntimeError, match="before ask"):
        Teacher(2).tell(stats(aux=(0, 0)))


def _captured_updates(cfg: TeacherConfig, rewards: list[float]) -> tuple[Teacher, list, list]:
    """Drive a teacher through ``rewards`` (success rates); record, per update, the buffer's returns
    and advantages and, per ask, the state the teacher saw."""
    t = Teacher(3, cfg, seed=0)
    seen, updates = [], []

    def capture() -> None:
        buf = t.model.rollout_buffer
        updates.append((buf.returns.ravel().copy(), buf.advantages.ravel().copy(), buf.values.ravel().copy()))

    t.model.train = capture
    for r in rewards:
        t.ask()
        seen.append(t.current["obs"].copy())
        t.tell(stats(succ=r))
    return t, seen, updates


def _value(t: Teacher, obs: np.ndarray) -> float:
    import torch as th

    with th.no_grad():
        return float(t.model.policy.predict_values(th.as_tensor(obs[None])).item())


@pytest.mark.parametrize("lag", [0, 1])
def test_teacher_bootstraps_from_the_stored_transitions_successor(lag):
    """GAE with lambda = 1: returns are r_0 + gamma r_1 + gamma^2 V(successor of the last transition).
    With lag 1 the transition of iteration t is rewarded at t + 1 and its successor is the state seen
    at the ask of t + 1, not the state after iteration t + 1 (the bug this guards)."""
    g = 0.9
    cfg = TeacherConfig(n_steps=2, gamma=g, gae_lambda=1.0, reward="success_rate", reward_scale=1.0, reward_lag=lag)
    rewards = [0.2, 0.7, 0.4, 0.9]
    t, seen, updates = _captured_updates(cfg, rewards)
    assert len(updates) == 2 if lag == 0 else len(updates) == 1
    returns, advantages, values = updates[0]
    # lag 0: transitions (s0, r0), (s1, r1), successor s2; lag 1: (s0, r1), (s1, r2), successor s2
    r = rewards[lag : lag + 2]
    successor = seen[2]
    expected = np.array([r[0] + g * r[1] + g * g * _value(t, successor), r[1] + g * _value(t, successor)])
    np.testing.assert_allclose(returns, expected, rtol=1e-5)
    v = np.array([_value(t, seen[0]), _value(t, seen[1])])  # the critic never trains here (train is captured)
    np.testing.assert_allclose(values, v, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(advantages, expected - v, rtol=1e-5, atol=1e-6)
    if lag == 1:  # the state after the current iteration would give another bootstrap: not used
        assert not np.allclose(t.observation(), successor)


@pytest.mark.parametrize("lag", [0, 1])
def test_teacher_does_not_bootstrap_across_an_episode_boundary(lag):
    g = 0.9
    cfg = TeacherConfig(
        n_steps=2, gamma=g, gae_lambda=1.0, reward="success_rate", reward_scale=1.0, reward_lag=lag, episode_length=2
    )
    rewards = [0.2, 0.7, 0.4, 0.9, 0.3]
    t, seen, updates = _captured_updates(cfg, rewards)
    returns, advantages, values = updates[0]
    # the first update holds one whole teacher episode of 2 transitions: no bootstrap at its end
    r = rewards[lag : lag + 2]
    np.testing.assert_allclose(returns, [r[0] + g * r[1], r[1]], rtol=1e-5)
    v = np.array([_value(t, seen[0]), _value(t, seen[1])])
    np.testing.assert_allclose(advantages, [r[0] + g * r[1] - v[0], r[1] - v[1]], rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("reward", ["constant", "rising"])
def test_centred_weights_bound_the_teachers_drift_on_a_reward_that_ignores_them(reward):
    """With ``w`` in the state the critic uses it as a positive input while it learns a positive
    return, so V rises with w and the bootstrap credits larger weights: every weight drifts up on a
    w-independent reward (measured, 16 seeds x 400 decisions: +0.15, +0.10, +0.12 on a constant success,
    +0.19, +0.15, +0.14 on one rising 0.3 -> 0.9). Held centred (w - 0.5) the drift is bounded (+0.04,
    -0.00, -0.03; rising +0.03, -0.02, -0.03); benchmarks/teacher_drift.py has the rest."""
    from rtw.method.teacher import teacher_drift

    centred = np.array([teacher_drift(3, seed=s, decisions=300, reward=reward, center_weights=True) for s in range(6)])
    paper = np.array([teacher_drift(3, seed=s, decisions=300, reward=reward) for s in range(6)])
    assert np.all(np.abs(centred.mean(0)) < 0.07), centred.mean(0)
    assert paper.mean() > centred.mean() + 0.04, (paper.mean(0), centred.mean(0))


@pytest.mark.parametrize("hold_reward", ["level", "change"])
def test_a_held_decision_keeps_its_weights_and_is_rewarded_after_its_hold(hold_reward):
    """hold_iterations = 3 (beyond the paper): one decision per 3 iterations, its weights unchanged within
    the hold; decision d is rewarded at the first iteration after its hold with that iteration's success
    ("level") or with it minus the success of the hold's own first iteration ("change")."""
    cfg = TeacherConfig(n_steps=10, reward="success_rate", hold_iterations=3, hold_reward=hold_reward)
    t = Teacher(3, cfg, seed=0)
    success = [0.1, 0.2, 0.3, 0.5, 0.6, 0.7, 0.4, 0.4, 0.4, 0.9]
    weights = []
    for s in success:
        weights.append(t.ask())
        t.tell(stats(succ=s))
    for block in range(3):
        held = weights[3 * block : 3 * block + 3]
        assert all(np.array_equal(held[0], w) for w in held)
    assert not np.array_equal(weights[0], weights[3]) and not np.array_equal(weights[3], weights[6])
    buf = t.model.rollout_buffer
    assert buf.pos == 3  # decisions at iterations 0, 3 and 6 rewarded at 3, 6 and 9
    expected = [0.5, 0.4, 0.9] if hold_reward == "level" else [0.5 - 0.1, 0.4 - 0.5, 0.9 - 0.4]
    np.testing.assert_allclose(buf.rewards[:3, 0], expected, rtol=1e-6)
    assert t.teacher_reward(stats(succ=0.9)) == pytest.approx(0.9)


def test_one_iteration_holds_are_the_papers_teacher():
    """hold_iterations = 1 with the level reward changes nothing: the same weights, step for step."""
    import torch

    runs = []
    for cfg in (TeacherConfig(n_steps=3), TeacherConfig(n_steps=3, hold_iterations=1, hold_reward="level")):
        torch.manual_seed(0)
        t, ws = Teacher(3, cfg, seed=1), []
        for i in range(8):
            ws.append(t.ask())
            t.tell(stats(succ=0.1 * i))
        runs.append(np.array(ws))
    np.testing.assert_array_equal(runs[0], runs[1])


def test_a_teacher_resumes_in_the_middle_of_a_hold():
    import torch

    cfg = TeacherConfig(n_steps=2, hold_iterations=3, hold_reward="change", reward="success_rate")
    t = Teacher(3, cfg, seed=0)
    for i in range(5):  # the second decision's second iteration is told: one iteration of its hold is left
        t.ask()
        t.tell(stats(succ=0.1 * i))
    state = t.state_dict()
    rng = torch.get_rng_state()
    a = []
    for i in range(7):
        a.append(t.ask())
        t.tell(stats(succ=0.5 + 0.05 * i))
    t2 = Teacher(3, cfg, seed=9)
    t2.load_state_dict(state)
    torch.set_rng_state(rng)
    b = []
    for i in range(7):
        b.append(t2.ask())
        t2.tell(stats(succ=0.5 + 0.05 * i))
    np.testing.assert_allclose(a, b, rtol=1e-6)
    assert np.array_equal(a[0], b[0])  # the held weights of the interrupted decision, not a new decision


def test_a_checkpoint_from_before_holds_loads_and_decides_at_the_next_ask():
    t = Teacher(3, TeacherConfig(n_steps=3), seed=0)
    t.ask()
    t.tell(stats(succ=0.2))
    state = t.state_dict()
    for key in ("held", "hold_left", "pending_start_reward"):
        state.pop(key)
    t2 = Teacher(3, TeacherConfig(n_steps=3), seed=0)
    t2.load_state_dict(state)
    assert t2.hold_left == 0 and t2.ask().shape == (3,) and t2.current is not None
