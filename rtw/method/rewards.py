"""Decomposed reward structure of RTW: ``R = R_primary + sum_k w_k R_aux,k`` (paper, eq. 1).

Environments report every reward term on every step as a flat ``info`` entry ``reward_<term>``
(the convention of Gymnasium's MuJoCo v5 environments: ``reward_forward``, ``reward_ctrl``, ...).
Each term already carries its coefficient from the paper (e.g. ``reward_goal`` is +20 at the goal),
so the expert-designed reward (ER) is the sum with all weights equal to one.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np


def check_weights(w: Sequence[float] | np.ndarray, k: int, name: str = "weights") -> np.ndarray:
    """``w`` as a float64 array of shape (k,) with finite entries in [0, 1], or a ``ValueError`` naming ``name``."""
    arr = np.asarray(w, dtype=np.float64)
    if arr.shape != (k,):
        raise ValueError(f"{name} must have shape ({k},), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    if np.any(arr < 0.0) or np.any(arr > 1.0):
        raise ValueError(f"{name} must lie in [0, 1], got {arr.tolist()}")
    return arr


@dataclass(frozen=True)
class RewardSpec:
    """Names the primary and auxiliary reward terms of a task and their expert weights.

    :param primary: name of the primary term (read from ``info["reward_<primary>"]``).
    :param auxiliary: names of the auxiliary terms; their order is the order of the weight vector.
    :param expert_weights: the expert's fixed weights (ER), one per auxiliary term, each in [0, 1].
        Defaults to all ones (the terms already carry the paper's coefficients).
    :param key_map: optional map from term name to the ``info`` key that holds it, for environments
        that do not follow the ``reward_<term>`` convention (e.g. ``{"forward": "x_velocity"}``).
    """

    primary: str
    auxiliary: tuple[str, ...]
    expert_weights: tuple[float, ...] | None = None
    key_map: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "auxiliary", tuple(self.auxiliary))
        if not self.auxiliary:
            raise ValueError("RewardSpec needs at least one auxiliary term")
        names = (self.primary, *self.auxiliary)
        if len(set(names)) != len(names):
            raise ValueError(f"RewardSpec term names must be unique, got {names}")
        unknown = set(self.key_map) - set(names)
        if unknown:
            raise ValueError(f"key_map names unknown terms {sorted(unknown)}; terms are {names}")
        expert = (1.0,) * self.n_aux if self.expert_weights is None else tuple(self.expert_weights)
        object.__setattr__(self, "expert_weights", tuple(float(x) for x in self.validate_weights(expert)))

    @property
    def n_aux(self) -> int:
        """Number of auxiliary terms K (the teacher's action size)."""
        return len(self.auxiliary)

    @property
    def terms(self) -> tuple[str, ...]:
        """All term names, primary first."""
        return (self.primary, *self.auxiliary)

    def info_key(self, term: str) -> str:
        """The ``info`` key that carries ``term`` (``reward_<term>`` unless remapped)."""
        if term not in self.terms:
            raise KeyError(f"unknown reward term {term!r}; terms are {self.terms}")
        return self.key_map.get(term, f"reward_{term}")

    def validate_weights(self, w: Sequence[float] | np.ndarray) -> np.ndarray:
        """Return ``w`` as a float64 array of shape (K,), or raise a ``ValueError`` naming the problem."""
        return check_weights(w, self.n_aux, f"weights for auxiliary terms {self.auxiliary}")

    def terms_from_infos(self, infos: Sequence[Mapping]) -> np.ndarray:
        """Stack the terms of a batch of ``info`` dicts into an array of shape (n_envs, 1 + K).

        Column 0 is the primary term, columns 1..K the auxiliary terms in weight order.
        """
        keys = [self.info_key(t) for t in self.terms]
        out = np.empty((len(infos), len(keys)), dtype=np.float64)
        for i, info in enumerate(infos):
            for j, key in enumerate(keys):
                try:
                    out[i, j] = info[key]
                except KeyError:
                    raise KeyError(
                        f"env {i} did not report reward term {self.terms[j]!r} as info[{key!r}]; "
                        f"info keys are {sorted(info)}"
                    ) from None
        return out

    def combine(self, terms: Mapping[str, float] | np.ndarray, w: Sequence[float] | np.ndarray) -> np.ndarray:
        """Shaped reward ``p + sum_k w_k r_k``.

        :param terms: either a mapping ``term -> value`` (scalars or arrays) or an array whose last
            axis is (primary, aux_1, ..., aux_K) as returned by :meth:`terms_from_infos`.
        :param w: auxiliary weights, shape (K,), each in [0, 1].
        """
        weights = self.validate_weights(w)
        if isinstance(terms, Mapping):
            missing = [t for t in self.terms if t not in terms]
            if missing:
                raise KeyError(f"missing reward terms {missing}; got {sorted(terms)}")
            extra = [t for t in terms if t not in self.terms]
            if extra:
                raise KeyError(f"unknown reward terms {extra}; terms are {self.terms}")
            arr = np.stack([np.asarray(terms[t], dtype=np.float64) for t in self.terms], axis=-1)
        else:
            arr = np.asarray(terms, dtype=np.float64)
            if arr.shape[-1] != 1 + self.n_aux:
                raise ValueError(f"terms array must end in {1 + self.n_aux} columns, got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError("reward terms contain NaN or inf")
        return arr[..., 0] + arr[..., 1:] @ weights
