import os

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import torch  # noqa: E402

torch.set_num_threads(1)


@pytest.fixture
def walker_candidate_returns() -> tuple[float, ...]:
    """Hand-built ER forward returns, one per declared Walker2d wrong-expert candidate in declared order,
    for a correct expert at 1000: the first does not hurt (0.9), the second is chosen (0.5), the third
    does not hurt, and every later one kills learning (< 0.25), so a new round keeps the same choice."""
    from rtw.analysis.wrong_expert import STUDIES

    head = (900.0, 500.0, 800.0, 100.0)
    return head + (0.0,) * (len(STUDIES["walker"].candidates) - len(head))
