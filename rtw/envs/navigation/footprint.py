"""Exact collision of the navigation robot's rectangular footprint with square obstacle cells."""

from __future__ import annotations

import functools
import math

import numpy as np


@functools.cache
def _window(m: int) -> tuple[np.ndarray, np.ndarray]:
    """Flat (dy, dx) cell offsets of the (2m+1) x (2m+1) window around a cell."""
    o = np.arange(-m, m + 1)
    return tuple(a.ravel() for a in np.meshgrid(o, o, indexing="ij"))


def footprint_hits(
    occ: np.ndarray,
    cell_size: float,
    origin: tuple[float, float],
    x: np.ndarray,
    y: np.ndarray,
    yaw: np.ndarray,
    half_length: float,
    half_width: float,
    safety_distance: float = 0.0,
    env_offset: np.ndarray | None = None,
    grid_shape: tuple[int, int] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Exact footprint collision and centre clearance against square obstacle cells.

    :param occ: flat or 2-D bool occupancy; with ``env_offset`` a flat stack of equally shaped grids.
    :param x: robot centre x [m], any shape (broadcast with ``y`` and ``yaw``).
    :param yaw: heading [rad].
    :param safety_distance: centre clearances are exact up to at least this distance [m] (larger
        values are reported as the search radius).
    :param env_offset: per-pose offset of its grid in the flat ``occ`` (same shape as ``x``).
    :param grid_shape: (ny, nx) of each grid when ``occ`` is flat.
    :return: ``(collides, clearance)``: bool and float64 arrays of the poses' shape; clearance is the
        distance [m] from the centre to the nearest obstacle surface (0 inside an obstacle).
    """
    if occ.ndim == 2:
        ny, nx = occ.shape
        flat = occ.ravel()
    elif grid_shape is None:
        raise ValueError("footprint_hits needs grid_shape for a flat occupancy stack")
    else:
        ny, nx = grid_shape
        flat = occ
    x, y, yaw = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float), np.asarray(yaw, float))
    shape = x.shape
    x, y, yaw = x.ravel(), y.ravel(), yaw.ravel()
    off = np.zeros(x.shape, dtype=np.int64) if env_offset is None else np.asarray(env_offset).ravel()
    h = 0.5 * cell_size
    reach = max(math.hypot(half_length, half_width), safety_distance) + h
    m = int(math.ceil(reach / cell_size))
    oy, ox = _window(m)
    ix = np.rint((x - origin[0]) * (1.0 / cell_size)).astype(np.int64)
    iy = np.rint((y - origin[1]) * (1.0 / cell_size)).astype(np.int64)
    if x.size and ix.min() >= m and iy.min() >= m and ix.max() < nx - m and iy.max() < ny - m:
        occupied = flat[(off + iy * nx + ix)[:, None] + (oy * nx + ox)]  # all windows inside the grid
    else:
        cx_all, cy_all = ix[:, None] + ox, iy[:, None] + oy
        inside = (cx_all >= 0) & (cx_all < nx) & (cy_all >= 0) & (cy_all < ny)
        idx = off[:, None] + np.clip(cy_all, 0, ny - 1) * nx + np.clip(cx_all, 0, nx - 1)
        occupied = flat[idx] | ~inside  # outside the world counts as occupied
    # only occupied cells can collide or bound the clearance: test those (pose pi, window cell ci)
    pi, ci = np.nonzero(occupied)
    dx = (ix[pi] + ox[ci]) * cell_size + (origin[0] - x[pi])  # cell centre relative to robot centre [m]
    dy = (iy[pi] + oy[ci]) * cell_size + (origin[1] - y[pi])
    c, s = np.cos(yaw), np.sin(yaw)
    ac, as_ = np.abs(c), np.abs(s)
    ex = h + half_length * ac + half_width * as_  # footprint + cell extents along the world axes
    ey = h + half_length * as_ + half_width * ac
    eh = h * (ac + as_)  # cell extent along the body axes
    adx, ady = np.abs(dx), np.abs(dy)
    c, s = c[pi], s[pi]
    # separating axis theorem: overlap on the two world axes and the two body axes
    touch = (adx <= ex[pi]) & (ady <= ey[pi])
    touch &= np.abs(dx * c + dy * s) <= half_length + eh[pi]
    touch &= np.abs(dy * c - dx * s) <= half_width + eh[pi]
    collides = np.zeros(x.shape, dtype=bool)
    collides[pi[touch]] = True
    gap = np.hypot(np.maximum(adx - h, 0.0), np.maximum(ady - h, 0.0))
    clearance = np.full(x.shape, (m - 0.5) * cell_size)
    if pi.size:  # pi is sorted (row-major nonzero): a segmented minimum, faster than np.minimum.at
        starts = np.flatnonzero(np.diff(pi, prepend=-1))
        clearance[pi[starts]] = np.minimum(clearance[pi[starts]], np.minimum.reduceat(gap, starts))
    return collides.reshape(shape), clearance.reshape(shape)
