"""The navigation robot's 2-D lidar: exact ray casting through the square cells of a map.

Each ray jumps across the largest fully free square of cells that starts at its current cell and
extends in its direction (per-map tables, :meth:`rtw.envs.navigation.maps.NavMap.forward_squares`), landing
exactly on the square's far boundary, until it enters an occupied cell; near obstacles this is an exact
cell-by-cell (Amanatides-Woo style) traversal, in open space it skips many cells at once. The hit
distance is the ray's entry into the occupied square, exact up to float round-off.
"""

from __future__ import annotations

import numpy as np

from rtw.envs.navigation import maps

_MAX_RAY_STEPS = 10_000  # guard of the lidar loop (a ray needs at most ~2 steps per cell crossed)
_RAY_BLOCK = 16_384  # rays per block in the lidar's first iterations (cache-sized)
_TAIL_RAYS = 64  # below this many live rays, the lidar finishes them by one full boundary traversal


def cast_rays(
    squares: np.ndarray,
    quadrant_stride: int,
    nx: int,
    cell_size: float,
    corner: tuple[float, float],
    ox: np.ndarray,
    oy: np.ndarray,
    dir_x: np.ndarray,
    dir_y: np.ndarray,
    env_offset: np.ndarray,
    range_max: float,
) -> np.ndarray:
    """Exact ranges [m] of rays through square cells, clipped at ``range_max``.

    Each iteration moves every live ray to the far boundary of the largest free square of cells that
    starts at its current cell and extends in its direction (:meth:`rtw.envs.navigation.maps.NavMap.forward_squares`),
    plus a nudge of 1e-6 cell (0.15 um at 0.15 m cells). A ray therefore stops exactly where it enters
    an occupied cell: near obstacles this is a cell-by-cell (Amanatides-Woo) traversal, in open space it
    crosses many cells per step. Float64 in cell units; only a ray passing within the nudge of an
    obstacle corner may slip past it. (Float32 is not safe here: at ~60 cells from the grid corner a
    nudge along a steep ray can fall below the float32 spacing and stall the ray on a cell boundary.)

    Implementation: the ray state is one (13, R) float64 array (so that dropping finished rays is one
    ``take``), positions are recomputed from the ray parameter ``t`` each iteration, and the first
    iterations, where nearly all rays are alive, run in blocks of ``_RAY_BLOCK`` rays to stay in cache.

    :param squares: flat forward-square tables: quadrant ``q`` of the grid at ``env_offset`` starts at
        ``q * quadrant_stride + env_offset``; the world must be closed by occupied cells.
    :param quadrant_stride: offset between the quadrant tables in ``squares``.
    :param nx: grid width (cells).
    :param corner: (x, y) [m] of the lower-left corner of cell [0, 0].
    :param ox: ray origins x [m]; ``oy`` likewise.
    :param dir_x: unit ray directions, x component; ``dir_y`` likewise. (Directions, not angles: a
        float64 ``cos`` of 10 k angles costs ~0.2 ms, as much as a third of the march.)
    :param env_offset: offset of each ray's grid in its quadrant table.
    :return: ranges [m] in the broadcast shape of all the array arguments.
    """
    shape = np.broadcast_shapes(*(np.shape(a) for a in (ox, oy, dir_x, dir_y, env_offset)))
    n = int(np.prod(shape))
    out = np.full(n, float(range_max))
    inv_cs = 1.0 / cell_size
    # ray state rows: t, px0, py0, dx, dy, cx0, cy0, sx, sy, 1/dx, 1/dy, table offset, ray index;
    # positions and t in cells, the table offset kept in floats (exact below 2**53)
    st = np.empty((13, n))
    rows = st.reshape((13, *shape))  # the same memory in the rays' shape, for broadcast inputs
    rows[3], rows[4] = dir_x, dir_y
    dx, dy = st[3], st[4]
    np.copysign(1.0, st[3:5], out=st[7:9])
    sx, sy = st[7], st[8]
    for d, sd in ((dx, sx), (dy, sy)):  # axis-parallel rays: no division by zero
        tiny = np.abs(d) < 1e-9
        if tiny.any():  # (a masked copyto costs ~10x this test)
            d[tiny] = sd[tiny] * 1e-9
    # quadrant (sx > 0) + 2 (sy > 0) = 1.5 + sx / 2 + sy
    off = np.multiply(sx, 0.5, out=st[11])
    off += sy
    off += 1.5
    off *= quadrant_stride
    rows[11] += env_offset
    np.divide(1.0, st[3:5], out=st[9:11])
    np.subtract(ox, corner[0], out=rows[1])
    np.subtract(oy, corner[1], out=rows[2])
    st[1:3] *= inv_cs
    st[0] = 0.0
    # far boundary of a square of side k along x = cell index + (0.5 - 0.5 sx) + sx * k; cx0 folds in -px0
    c0 = np.multiply(st[7:9], -0.5, out=st[5:7])
    c0 += 0.5
    c0 -= st[1:3]
    st[12] = np.arange(n)
    rmax = range_max * inv_cs
    eps = 1e-6

    def march(st: np.ndarray, max_iter: int) -> np.ndarray:
        """Advance the rays in ``st`` up to ``max_iter`` times; returns the state of the live ones."""
        m = st.shape[1]
        ixy, txy, lin = np.empty((2, m)), np.empty((2, m)), np.empty(m)
        for _ in range(max_iter):
            if m == 0:
                break
            t, off, ray = st[0], st[11], st[12]
            # x and y in one (2, m) pass each: the cell of every ray ...
            np.multiply(t, st[3:5], out=ixy)
            ixy += st[1:3]
            np.floor(ixy, out=ixy)
            np.multiply(ixy[1], nx, out=lin)
            lin += ixy[0]
            lin += off
            k = squares.take(lin.astype(np.int64)).astype(np.float64)
            hit = k == 0
            # ... and its parameter at the square's far boundary, whichever axis comes first, plus the nudge
            ixy += st[5:7]
            np.multiply(st[7:9], k, out=txy)
            txy += ixy
            txy *= st[9:11]
            tx = txy[0]
            np.minimum(tx, txy[1], out=tx)
            tx += eps
            done = tx >= rmax
            done |= hit
            n_done = np.count_nonzero(done)
            if n_done:
                if hit.any():
                    out[ray[hit].astype(np.int64)] = t[hit] * cell_size  # idempotent for frozen rays
                if n_done == m:
                    return st[:, :0]
                if 4 * n_done > m or m < 256:  # drop the finished rays
                    t[:] = tx
                    keep = np.flatnonzero(~done)
                    st = st.take(keep, axis=1)
                    m = keep.size
                    if m <= _TAIL_RAYS:  # a long tail of few rays costs more in call overhead than work
                        return st
                    ixy, txy, lin = ixy[:, :m], txy[:, :m], lin[:m]
                    continue
                np.copyto(tx, t, where=done)  # else freeze them until the next compaction
            t[:] = tx
        return st

    def traverse(st: np.ndarray) -> None:
        """Finish the few rays in ``st`` at once: every cell boundary they cross up to ``rmax``, sorted."""
        t, px0, py0, dx, dy, cx0, cy0, sx, sy, isx, isy, off, ray = st[:, :, None]
        j = np.arange(1, int(np.ceil(rmax - t.min())) + 2)
        # parameters just past each x and y boundary ahead, and the current one (not yet looked up)
        tx = (np.floor(px0 + t * dx) + cx0 + sx * j) * isx + eps
        ty = (np.floor(py0 + t * dy) + cy0 + sy * j) * isy + eps
        ts = np.sort(np.concatenate([t, tx, ty], axis=1), axis=1)
        cells = np.floor(py0 + ts * dy) * nx + np.floor(px0 + ts * dx) + off
        # cells beyond the first hit may lie off the grid: clipped, they never count (world is closed)
        hit = (squares.take(cells.astype(np.int64), mode="clip") == 0) & (ts < rmax)
        first = hit.argmax(axis=1)
        found = hit[np.arange(len(first)), first]
        out[ray[found, 0].astype(np.int64)] = ts[found, first[found]] * cell_size

    if n > _RAY_BLOCK:
        st = np.concatenate([march(st[:, i : i + _RAY_BLOCK], 4) for i in range(0, n, _RAY_BLOCK)], axis=1)
    st = march(st, _MAX_RAY_STEPS)
    if st.shape[1]:
        traverse(st)
    return out.reshape(shape)


def map_ranges(m: maps.NavMap, x: np.ndarray, y: np.ndarray, ang: np.ndarray, range_max: float) -> np.ndarray:
    """Exact lidar ranges [m] on one map from points (x, y) [m] along angles ``ang`` [rad] (1-D arrays)."""
    ny, nx = m.shape
    corner = (m.origin[0] - m.cell_size / 2, m.origin[1] - m.cell_size / 2)
    ang = np.asarray(ang, float)
    sq = m.forward_squares().ravel()
    return cast_rays(sq, ny * nx, nx, m.cell_size, corner, x, y, np.cos(ang), np.sin(ang), 0, range_max)
