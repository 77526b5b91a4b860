"""Terrain: bilinear heights, normals, roll/pitch on analytic surfaces, patches, seeded generation."""

import numpy as np
import pybullet as p
import pytest

from rtw.envs.offroad.terrain import Terrain, TerrainConfig


def body_axes(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Rotation matrix (columns = body x, y, z) of ZYX Euler angles, computed by PyBullet."""
    q = p.getQuaternionFromEuler([roll, pitch, yaw])
    return np.array(p.getMatrixFromQuaternion(q)).reshape(3, 3)


def plane(a: float, b: float) -> Terrain:
    return Terrain.from_function(lambda x, y: a * x + b * y, size_m=10.0, resolution_m=0.25)


def test_height_is_bilinear_and_exact_on_planes():
    t = plane(0.3, -0.2)
    rng = np.random.default_rng(0)
    x, y = rng.uniform(-4.9, 4.9, (2, 500))
    np.testing.assert_allclose(t.height(x, y), 0.3 * x - 0.2 * y, atol=1e-12)
    gx, gy = t.gradient(x, y)
    np.testing.assert_allclose(gx, 0.3, atol=1e-12)
    np.testing.assert_allclose(gy, -0.2, atol=1e-12)
    n = t.normal(x, y)
    np.testing.assert_allclose(np.linalg.norm(n, axis=-1), 1.0)
    np.testing.assert_allclose(n[0], np.array([-0.3, 0.2, 1.0]) / np.sqrt(1.13))
    # grid nodes are exact; outside the map the height is clamped to the edge
    h = np.arange(12.0).reshape(3, 4)
    g = Terrain(h, 1.0, origin=(0.0, 0.0))
    assert g.height(2.0, 3.0) == 11.0 and g.height(0.5, 0.5) == pytest.approx((0 + 1 + 4 + 5) / 4)
    assert g.height(10.0, -5.0) == h[2, 0]


@pytest.mark.parametrize("a,b", [(0.4, 0.0), (0.0, -0.5), (0.3, 0.6), (-0.7, 0.2)])
def test_roll_pitch_on_tilted_plane_puts_body_z_on_the_normal(a, b):
    t = plane(a, b)
    normal = np.array([-a, -b, 1.0]) / np.sqrt(1 + a * a + b * b)
    for yaw in np.linspace(-np.pi, np.pi, 9):
        for footprint in ((0.0, 0.0), (0.325, 0.245)):
            roll, pitch = t.roll_pitch(np.array([0.5]), np.array([-0.3]), np.array([yaw]), *footprint)
            R = body_axes(float(roll[0]), float(pitch[0]), yaw)
            np.testing.assert_allclose(R[:, 2], normal, atol=1e-9)  # body up = surface normal
            heading = R[:2, 0] / np.linalg.norm(R[:2, 0])
            np.testing.assert_allclose(heading, [np.cos(yaw), np.sin(yaw)], atol=1e-9)


def test_roll_pitch_signs_and_bump():
    up_x = plane(0.5, 0.0)
    roll, pitch = up_x.roll_pitch(0.0, 0.0, 0.0)
    assert pitch == pytest.approx(-np.arctan(0.5)) and roll == pytest.approx(0.0)  # uphill: nose up
    roll, pitch = up_x.roll_pitch(0.0, 0.0, -np.pi / 2)  # terrain rises to the car's left
    assert roll == pytest.approx(np.arctan(0.5)) and pitch == pytest.approx(0.0, abs=1e-12)

    A, s = 0.5, 1.0
    bump = Terrain.from_function(lambda x, y: A * np.exp(-(x**2 + y**2) / (2 * s * s)), 8.0, 0.01)
    roll, pitch = bump.roll_pitch(0.0, 0.0, 0.3, length=0.325, width=0.245)
    assert abs(roll) < 1e-9 and abs(pitch) < 1e-9  # a footprint centred on the top rests level
    x, y, yaw = 0.8, 0.3, 0.4
    h = A * np.exp(-(x**2 + y**2) / 2)
    gx, gy = -x * h, -y * h
    g_f = gx * np.cos(yaw) + gy * np.sin(yaw)
    g_l = -gx * np.sin(yaw) + gy * np.cos(yaw)
    roll, pitch = bump.roll_pitch(x, y, yaw)
    assert pitch == pytest.approx(-np.arctan(g_f), abs=2e-3)
    assert roll == pytest.approx(np.arctan(g_l / np.sqrt(1 + g_f**2)), abs=2e-3)
    assert pitch > 0  # heading away from the top: downhill, nose down


def test_patch_is_in_the_vehicle_frame():
    t = plane(1.0, 0.0)  # h = x
    pt = t.patch(0.0, 0.0, 0.0, forward=(-1, 3), lateral=(-2, 2), shape=(5, 3))
    np.testing.assert_allclose(pt[:, 0], [-1, 0, 1, 2, 3], atol=1e-12)  # rows: ahead
    np.testing.assert_allclose(pt[:, 0], pt[:, 2])
    pt = t.patch(0.0, 0.0, np.pi / 2, forward=(-1, 3), lateral=(-2, 2), shape=(5, 3))  # facing +y
    np.testing.assert_allclose(pt[0], [2, 0, -2], atol=1e-12)  # columns: to the left = -x


@pytest.mark.parametrize("generator", ["rock_fields", "hills_v1"])
def test_generation_is_seeded_and_splits_are_disjoint(generator):
    cfg = TerrainConfig.preset(generator)
    a, b = Terrain.generate("train", 3, cfg), Terrain.generate("train", 3, cfg)
    np.testing.assert_array_equal(a.heights, b.heights)
    assert a.goal_xy == b.goal_xy and a.start_yaw == b.start_yaw
    assert not np.allclose(a.heights, Terrain.generate("eval", 3, cfg).heights)
    assert not np.allclose(a.heights, Terrain.generate("train", 4, cfg).heights)
    for t in (a, Terrain.generate("eval", 0, cfg)):
        d = np.hypot(t.goal_xy[0] - t.start_xy[0], t.goal_xy[1] - t.start_xy[1])
        assert cfg.goal_distance_m[0] <= d <= cfg.goal_distance_m[1]
        assert t.inside(*t.goal_xy, margin=cfg.rim_width_m)
        # flat spawn pad
        r, q = t.roll_pitch(*t.start_xy, t.start_yaw, 0.325, 0.245)
        assert abs(r) < 1e-6 and abs(q) < 1e-6
        assert t.heights[0, 0] == -cfg.pin_height_m and t.heights[-1, -1] == cfg.pin_height_m


@pytest.mark.parametrize("generator", ["rock_fields", "hills_v1"])
def test_difficulty_scales_relief(generator):
    def terrain(d: float) -> Terrain:
        return Terrain.generate("eval", 1, TerrainConfig.preset(generator, difficulty=d))

    assert terrain(0.0).slope_deg_percentiles([99])[0] < 1e-6
    med = [terrain(d).slope_deg_percentiles([50])[0] for d in (0.3, 0.6, 1.0)]
    assert med[0] < med[1] < med[2]
    if generator == "hills_v1":
        assert 20 < med[2] < 40  # steep hills everywhere
    else:
        assert med[2] < 12  # gentle ground ...
        p995 = terrain(1.0).slope_deg_percentiles([99.5])[0]
        assert p995 > 45  # ... with steep-sided boulders


def test_rock_fields_block_the_straight_line_and_leave_pads_flat():
    cfg = TerrainConfig()
    blocked = 0
    for i in range(20):
        t = Terrain.generate("eval", i, cfg)
        s, g = np.array(t.start_xy), np.array(t.goal_xy)
        line = s + np.linspace(0.1, 0.9, 400)[:, None] * (g - s)  # points ~ 5 cm apart
        blocked += np.max(np.abs(np.diff(t.height(*line.T)))) > 0.1  # a rise of 10 cm within 5 cm
        for pad in (s, g):
            r, q = t.roll_pitch(*pad, t.start_yaw, 0.325, 0.245)
            assert abs(r) < 0.02 and abs(q) < 0.02
        assert Terrain.generate("eval", i, cfg, difficulty=0.0).start_xy == t.start_xy  # layout without relief
    assert blocked >= 12  # most straight lines cross a boulder


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="split"):
        Terrain.generate("test", 0)
    with pytest.raises(ValueError, match="index"):
        Terrain.generate("train", -1)
    with pytest.raises(TypeError, match="bogus"):
        Terrain.generate("train", 0, bogus=1)
    with pytest.raises(ValueError, match="difficulty"):
        TerrainConfig(difficulty=-1)
    with pytest.raises(ValueError, match="generator"):
        TerrainConfig.preset("moon")
    with pytest.raises(ValueError, match="rock_radius_m"):
        TerrainConfig(rock_radius_m=(0.5, 0.2))
    with pytest.raises(ValueError, match="NaN"):
        Terrain(np.full((3, 3), np.nan), 0.1)
