"""BARN-style map generation: determinism, layout, clearance guarantee, user grids."""

import numpy as np
import pytest
from scipy import ndimage

from rtw.envs.navigation import maps

CFG = maps.MapConfig()


def test_generation_is_deterministic_and_splits_are_disjoint():
    a = maps.generate("train", 3, CFG)
    b = maps.generate("train", 3, CFG)
    c = maps.generate("eval", 3, CFG)
    assert np.array_equal(a.occupancy, b.occupancy)
    assert a.difficulty() == b.difficulty()
    assert not np.array_equal(a.occupancy, c.occupancy)
    train = {maps.generate("train", i, CFG).occupancy.tobytes() for i in range(8)}
    evals = {maps.generate("eval", i, CFG).occupancy.tobytes() for i in range(8)}
    assert len(train) == 8 and not train & evals


def test_layout_walls_start_goal():
    m = maps.generate("eval", 0, CFG)
    occ = m.occupancy
    assert occ[0].all() and occ[-1].all() and occ[:, 0].all() and occ[:, -1].all()
    assert m.start == (-2.25, 2.25, 0.0) and m.goal == (5.75, 2.25)
    # the field's lower-left cell has its centre at (0.075, 0.075)
    ix = round((0.075 - m.origin[0]) / m.cell_size)
    iy = round((0.075 - m.origin[1]) / m.cell_size)
    assert (iy, ix) == (1, 21)
    field = occ[1:31, 21:51]
    assert field.shape == (30, 30)
    # outside the field (between the walls) everything is free
    assert not occ[1:-1, 1:21].any() and not occ[1:-1, 51:-1].any()
    assert m.goal[0] > 4.5 and m.start[0] < 0.0


def test_cellular_automaton_rule():
    cfg = maps.MapConfig(smooth_range=(1, 1), fill_range=(0.4, 0.4))
    rng = np.random.default_rng(5)
    got, draw = maps.cellular_automaton(rng, cfg)
    rng = np.random.default_rng(5)
    rng.uniform(), rng.integers(1, 2)
    init = rng.random((30, 30)) < 0.4
    want = init.copy()
    for y in range(30):
        for x in range(30):
            n = init[max(0, y - 1) : y + 2, max(0, x - 1) : x + 2].sum() - init[y, x]
            if n >= 5:
                want[y, x] = True
            elif n <= 1:
                want[y, x] = False
    assert np.array_equal(got, want)
    assert draw["smooth_passes"] == 1


def test_clearance_is_guaranteed_and_recorded():
    for i in range(10):
        m = maps.get_map("train", i, CFG)
        assert m.clearance_m >= CFG.min_clearance_m
        df = m.distance_field()
        lab, _ = ndimage.label(df >= m.clearance_m)
        a = maps._fine_index(m, m.start[:2])
        b = maps._fine_index(m, m.goal)
        assert lab[a] == lab[b] != 0
        assert m.path_length_m >= 8.0 - 0.1
        assert m.metrics["tortuosity"] >= 0.98
        assert set(m.difficulty()) >= {"clearance_m", "dist_closest_obstacle_m", "tortuosity", "dispersion"}


def test_distance_field_matches_exact_square_distances():
    m = maps.generate("train", 1, CFG)
    df = m.distance_field()
    rng = np.random.default_rng(0)
    occ_cells = np.argwhere(m.occupancy)
    centres = np.asarray(m.origin) + occ_cells[:, ::-1] * m.cell_size
    for _ in range(200):
        iy, ix = rng.integers(df.shape[0]), rng.integers(df.shape[1])
        p = np.asarray(m.df_origin) + np.array([ix, iy]) * m.df_resolution
        d = np.abs(centres - p) - m.cell_size / 2
        exact = np.min(np.hypot(np.maximum(d[:, 0], 0), np.maximum(d[:, 1], 0)))
        assert df[iy, ix] == pytest.approx(exact, abs=0.01)


def test_load_grid_free_and_gap(tmp_path):
    free = np.zeros((30, 30), dtype=np.int64)
    path = tmp_path / "free.npy"
    np.save(path, free)
    m = maps.load_grid(path)
    assert m.path_length_m == pytest.approx(8.0, abs=0.05)
    assert m.clearance_m > 0.7  # limited by the goal, 0.85 m before the far wall
    # a wall across the field with a 4-cell (0.6 m) gap: clearance 0.3 m at the gap
    wall = np.zeros((30, 30), dtype=np.int64)
    wall[:, 15] = 1
    wall[13:17, 15] = 0
    m = maps.load_grid(wall)
    assert m.clearance_m == pytest.approx(0.30, abs=0.03)


def test_load_grid_rejects_bad_grids():
    blocked = np.zeros((30, 30), dtype=np.int64)
    blocked[:, 10] = 1
    with pytest.raises(ValueError, match="clearance"):
        maps.load_grid(blocked)
    slit = blocked.copy()
    slit[14:16, 10] = 0  # 0.30 m gap: narrower than the 0.33 m robot
    with pytest.raises(ValueError, match="clearance"):
        maps.load_grid(slit)
    with pytest.raises(ValueError, match="0 \\(free\\) and 1"):
        maps.load_grid(np.full((30, 30), 2))
    with pytest.raises(ValueError, match="2-D"):
        maps.load_grid(np.zeros(30))
    with pytest.raises(ValueError, match="split"):
        maps.generate("test", 0, CFG)
