import numpy as np
import pytest

from rtw.shaping import IterationStats
from rtw.teacher import Teacher, TeacherConfig, action_to_weights
from rtw.weights import Fixed, Random, Schedule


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
    t = Teacher(2, cfg, seed=0)
    for i in range(4):
        t.ask()
        t.tell(stats(p=0.1 * i, aux=(0.1, 0.2)))
    state = t.state_dict()
    rng, np_rng = torch.get_rng_state(), np.random.get_state()  # noqa: NPY002
    a = []
    for _ in range(5):
        a.append(t.ask())
        t.tell(stats(p=0.3, aux=(0.0, 0.1)))
    t2 = Teacher(2, cfg, seed=5)
    t2.load_state_dict(state)
    torch.set_rng_state(rng)
    np.random.set_state(np_rng)  # noqa: NPY002
    b = []
    for _ in range(5):
        b.append(t2.ask())
        t2.tell(stats(p=0.3, aux=(0.0, 0.1)))
    np.testing.assert_allclose(a, b, rtol=1e-6)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"reward": "fun"}, "teacher reward"),
        ({"n_steps": 0}, "n_steps"),
        ({"reward_lag": 2}, "reward_lag"),
        ({"batch_size": 20, "n_steps": 10}, "batch_size"),
        ({"initial_weight": 1.5}, "initial_weight"),
    ],
)
def test_bad_teacher_config(kwargs, match):
    with pytest.raises(ValueError, match=match):
        TeacherConfig(**kwargs)


def test_tell_before_ask_is_an_error():
    with pytest.raises(RuntimeError, match="before ask"):
        Teacher(2).tell(stats(aux=(0, 0)))
