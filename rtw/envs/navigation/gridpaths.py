"""Shortest paths on occupancy grids: the 8-connected graph of free cells, for SciPy's Dijkstra.

Used by the navigation maps (shortest start-goal path, BARN's difficulty metrics) and by the
navigation MPPI (geodesic cost-to-go). Node ``iy * nx + ix`` is cell ``[iy, ix]``; run
``scipy.sparse.csgraph.dijkstra(graph, indices=...)`` on the graph and read paths back with
:func:`trace_path`.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse import coo_matrix, csr_matrix

NEIGHBOURS = ((0, 1), (1, 0), (1, 1), (1, -1))
"""The four (dy, dx) steps that, with their reverses, make the 8-neighbourhood."""


def grid_graph(
    free: np.ndarray,
    step_m: float,
    *,
    cut_corners: bool = True,
    hub: tuple[np.ndarray, np.ndarray] | None = None,
) -> csr_matrix:
    """The undirected 8-connected graph of the True cells of ``free`` (ny, nx), as a symmetric matrix.

    :param step_m: length of a straight step (cell size, m); a diagonal step is ``step_m * sqrt(2)``.
    :param cut_corners: with ``False`` a diagonal step also needs both cells it passes between to be free
        (no squeezing between two occupied cells that touch at a corner).
    :param hub: ``(cells, lengths)``: one extra node ``ny * nx`` joined to the flat cell indices ``cells``
        by edges of ``lengths`` (e.g. a goal region as a single source).
    """
    free = np.asarray(free, dtype=bool)
    ny, nx = free.shape
    ids = np.arange(ny * nx).reshape(ny, nx)
    src, dst, length = [], [], []
    for dy, dx in NEIGHBOURS:
        y1, x0, x1 = ny - dy, max(0, -dx), nx - max(0, dx)
        ok = free[:y1, x0:x1] & free[dy:, x0 + dx : x1 + dx]
        if dy and dx and not cut_corners:
            ok &= free[dy:, x0:x1] & free[:y1, x0 + dx : x1 + dx]
        src.append(ids[:y1, x0:x1][ok])
        dst.append(ids[dy:, x0 + dx : x1 + dx][ok])
        length.append(np.full(int(ok.sum()), step_m * math.hypot(dy, dx)))
    n = ny * nx
    if hub is not None:
        cells, lengths = hub
        src.append(np.asarray(cells, dtype=np.int64))
        dst.append(np.full(len(cells), n, dtype=np.int64))
        length.append(np.asarray(lengths, dtype=np.float64))
        n += 1
    a, b, w = np.concatenate(src), np.concatenate(dst), np.concatenate(length)
    return coo_matrix((np.concatenate([w, w]), (np.concatenate([a, b]), np.concatenate([b, a]))), shape=(n, n)).tocsr()


def trace_path(predecessors: np.ndarray, source: int, target: int) -> np.ndarray:
    """The node indices from ``source`` to ``target`` along Dijkstra's ``predecessors`` (empty if
    ``target`` was not reached)."""
    if target != source and predecessors[target] < 0:
        return np.zeros(0, dtype=np.int64)
    path = [target]
    while path[-1] != source:
        path.append(predecessors[path[-1]])
    return np.array(path[::-1], dtype=np.int64)
