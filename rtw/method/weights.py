"""Sources of auxiliary-reward weights, all behind one ask/tell interface.

Every training iteration the training loop calls ``w = source.ask()`` before the rollout and
``source.tell(stats)`` after it. ``Fixed`` is the paper's ER baseline, ``Random`` its RR baseline,
``Schedule`` a plain linear annealing a user would try first, and :class:`rtw.method.teacher.Teacher` is RTW.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import Any

import numpy as np

from rtw.method.rewards import check_weights as as_weights
from rtw.method.shaping import IterationStats


class WeightSource(ABC):
    """Chooses the auxiliary weights ``w in [0, 1]^K`` for each training iteration.

    :param n_aux: number of auxiliary terms K.
    """

    def __init__(self, n_aux: int) -> None:
        if n_aux < 1:
            raise ValueError(f"n_aux must be >= 1, got {n_aux}")
        self.n_aux = n_aux
        self.iteration = 0

    @abstractmethod
    def ask(self) -> np.ndarray:
        """The weights for the coming iteration, shape (K,)."""

    def tell(self, stats: IterationStats) -> dict[str, float]:
        """Receive the statistics of the iteration that just ended; return values to log."""
        self.iteration += 1
        return {}

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue exactly where this source stands (picklable)."""
        return {"iteration": self.iteration}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.iteration = int(state["iteration"])


class Fixed(WeightSource):
    """Constant weights (ER: the expert's weights).

    :param weights: the weights, shape (K,), each in [0, 1].
    """

    def __init__(self, weights: Sequence[float] | np.ndarray) -> None:
        w = np.asarray(weights, dtype=np.float64)
        super().__init__(w.size)
        self.weights = as_weights(w, self.n_aux)

    def ask(self) -> np.ndarray:
        return self.weights.copy()


class Random(WeightSource):
    """Weights drawn uniformly from [low, high]^K, independently every iteration (RR).

    :param n_aux: number of auxiliary terms K.
    :param seed: seed of the draws.
    :param low: lower bound of the uniform draw.
    :param high: upper bound of the uniform draw.
    """

    def __init__(self, n_aux: int, seed: int = 0, low: float = 0.0, high: float = 1.0) -> None:
        super().__init__(n_aux)
        if not 0.0 <= low <= high <= 1.0:
            raise ValueError(f"need 0 <= low <= high <= 1, got low={low}, high={high}")
        self.low, self.high = low, high
        self.rng = np.random.default_rng(seed)

    def ask(self) -> np.ndarray:
        return self.rng.uniform(self.low, self.high, size=self.n_aux)

    def state_dict(self) -> dict[str, Any]:
        return {**super().state_dict(), "rng": self.rng.bit_generator.state}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        super().load_state_dict(state)
        self.rng.bit_generator.state = state["rng"]


class Schedule(WeightSource):
    """Linear annealing from ``start`` to ``end`` over ``n_iterations``, then held at ``end``.

    :param start: weights at the first iteration, shape (K,).
    :param end: weights from iteration ``n_iterations`` on, shape (K,).
    :param n_iterations: length of the ramp in iterations (>= 1).
    """

    def __init__(
        self, start: Sequence[float] | np.ndarray, end: Sequence[float] | np.ndarray, n_iterations: int
    ) -> None:
        s = np.asarray(start, dtype=np.float64)
        super().__init__(s.size)
        self.start = as_weights(s, self.n_aux, "start")
        self.end = as_weights(end, self.n_aux, "end")
        if n_iterations < 1:
            raise ValueError(f"n_iterations must be >= 1, got {n_iterations}")
        self.n_iterations = int(n_iterations)

    def ask(self) -> np.ndarray:
        frac = min(self.iteration / self.n_iterations, 1.0)
        return (1.0 - frac) * self.start + frac * self.end
