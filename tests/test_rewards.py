import numpy as np
import pytest

from rtw import envs
from rtw.method.rewards import RewardSpec

SPEC = RewardSpec("goal", ("collision", "progress", "safety"))


def test_combine_is_primary_plus_weighted_aux():
    terms = {"goal": 20.0, "collision": -2.0, "progress": 0.3, "safety": 0.01}
    w = [0.5, 1.0, 0.0]
    assert SPEC.combine(terms, w) == pytest.approx(20.0 - 1.0 + 0.3)
    arr = np.array([[20.0, -2.0, 0.3, 0.01], [0.0, 0.0, 0.1, 0.05]])
    np.testing.assert_allclose(SPEC.combine(arr, w), [19.3, 0.1])


def test_expert_weights_default_to_ones_and_paper_sizes():
    assert SPEC.expert_weights == (1.0, 1.0, 1.0)
    assert envs.reward_spec("tiny").n_aux == 2


@pytest.mark.parametrize(
    "w, match",
    [
        ([1.0, 1.0], "shape"),
        ([0.5, 1.5, 0.0], r"\[0, 1\]"),
        ([0.5, np.nan, 0.0], "finite"),
        ([-0.1, 0, 0], r"\[0, 1\]"),
    ],
)
def test_bad_weights_are_named(w, match):
    with pytest.raises(ValueError, match=match):
        SPEC.combine({"goal": 0, "collision": 0, "progress": 0, "safety": 0}, w)


def test_unknown_and_missing_terms_are_named():
    with pytest.raises(KeyError, match="speed"):
        SPEC.combine({"goal": 0, "collision": 0, "progress": 0, "safety": 0, "speed": 1}, [1, 1, 1])
    with pytest.raises(KeyError, match="safety"):
        SPEC.combine({"goal": 0, "collision": 0, "progress": 0}, [1, 1, 1])
    with pytest.raises(KeyError, match="reward_safety"):
        SPEC.terms_from_infos([{"reward_goal": 0, "reward_collision": 0, "reward_progress": 0}])
    with pytest.raises(ValueError, match="NaN"):
        SPEC.combine(np.array([np.nan, 0, 0, 0]), [1, 1, 1])
    with pytest.raises(ValueError, match="unique"):
        RewardSpec("goal", ("goal",))
    with pytest.raises(ValueError, match="unknown terms"):
        RewardSpec("goal", ("a",), key_map={"b": "x"})


def test_key_map_reads_other_conventions():
    spec = RewardSpec("forward", ("ctrl",), key_map={"forward": "x_velocity"})
    terms = spec.terms_from_infos([{"x_velocity": 2.0, "reward_ctrl": -0.5}])
    np.testing.assert_allclose(terms, [[2.0, -0.5]])
