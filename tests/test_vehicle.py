"""The bicycle model: NumPy twin vs CasADi, physical behaviour, identification from its own data."""

import numpy as np
import pytest

from rtw.envs.offroad.terrain import Terrain
from rtw.envs.offroad.vehicle_casadi import (
    FIT_NAMES,
    DriveLog,
    VehicleParams,
    casadi_model,
    casadi_step,
    identify,
    open_loop_error,
    roll_pitch_numpy,
    rollout_numpy,
    step_numpy,
)

DT = 0.1


@pytest.fixture(scope="module")
def terrain() -> Terrain:
    return Terrain.generate("train", 5)


def random_batch(rng, n, terrain):
    half = terrain.x_max + 1.0  # some states beyond the map edge (clamped heights)
    state = np.c_[rng.uniform(-half, half, (n, 2)), rng.uniform(-6, 6, n), rng.uniform(-2, 5, n)]
    control = np.c_[rng.uniform(-0.6, 0.6, n), rng.uniform(-1, 5, n)]
    return state, control


def test_casadi_and_numpy_agree(terrain):
    rng = np.random.default_rng(0)
    state, control = random_batch(rng, 400, terrain)
    params = VehicleParams(tau_speed=0.45, speed_gain=0.9, slope_gain=6.0, steer_gain=0.85, understeer=0.2)
    ours = step_numpy(state, control, terrain, params, DT)
    f = casadi_step(terrain, params, DT)
    theirs = np.array(f.map(len(state))(state.T, control.T)).T
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-9)
    # the parametric form with theta as an input gives the same
    F = casadi_model(terrain, DT)
    np.testing.assert_allclose(np.array(F(state[0], control[0], params.fit_vector())).ravel(), ours[0], atol=1e-9)


def test_behaviour_on_flat_and_sloped_ground():
    flat = Terrain.from_function(lambda x, y: 0 * x, 20.0, 0.2)
    ramp = Terrain.from_function(lambda x, y: 0.3 * x, 20.0, 0.2)
    params = VehicleParams()
    s0 = np.zeros((1, 4))
    cmd = np.array([[0.0, 3.0]])
    traj = rollout_numpy(s0, np.repeat(cmd[None], 40, axis=1), flat, params, DT)
    assert traj[0, -1, 3] == pytest.approx(params.speed_gain * 3.0, rel=1e-3)  # steady state of the lag
    assert np.all(np.abs(traj[0, :, 1]) < 1e-12) and traj[0, -1, 0] > 5.0  # straight along +x
    up = rollout_numpy(s0, np.repeat(cmd[None], 40, axis=1), ramp, params, DT)
    assert up[0, -1, 3] < traj[0, -1, 3] - 0.2 * params.slope_gain * DT  # slower uphill
    left = step_numpy(np.array([[0, 0, 0, 2.0]]), np.array([[0.3, 2.0]]), flat, params, DT)
    assert left[0, 2] > 0 and left[0, 1] > 0  # positive steer turns left
    # roll/pitch from the footprint: on the ramp facing +x the car is nose-up
    roll, pitch = roll_pitch_numpy(np.array([[0.0, 0.0, 0.0, 0.0]]), ramp, params)
    assert pitch[0] == pytest.approx(-np.arctan(0.3)) and roll[0] == pytest.approx(0.0, abs=1e-12)


def test_bad_shapes_are_named(terrain):
    with pytest.raises(ValueError, match="state must have shape"):
        step_numpy(np.zeros((3, 3)), np.zeros((3, 2)), terrain, VehicleParams(), DT)
    with pytest.raises(ValueError, match="control must have shape"):
        step_numpy(np.zeros((3, 4)), np.zeros((2, 2)), terrain, VehicleParams(), DT)
    with pytest.raises(ValueError, match="tau_speed"):
        VehicleParams(tau_speed=0.0)


def test_identification_recovers_known_parameters():
    true = VehicleParams(tau_speed=0.5, speed_gain=0.9, slope_gain=7.0, steer_gain=0.8, understeer=0.1)
    rng = np.random.default_rng(1)
    logs = []
    for k in range(2):
        t = Terrain.generate("train", k, difficulty=0.5)
        controls = np.repeat(np.c_[rng.uniform(-0.5, 0.5, 12), rng.uniform(0.5, 4.0, 12)], 5, axis=0)
        s0 = np.array([[*t.start_xy, t.start_yaw, 0.0]])
        states = rollout_numpy(s0, controls[None], t, true, DT)[0]
        logs.append(DriveLog(t, states, controls, DT))
    fitted, info = identify(logs, init=VehicleParams(), horizon=10, stride=3)
    assert info["status"] == "Solve_Succeeded"
    np.testing.assert_allclose(fitted.fit_vector(), true.fit_vector(), rtol=1e-4)
    assert open_loop_error(logs, fitted, 20)["mean"] < 1e-6
    # a subset can be fitted with the others held at init
    part, _ = identify(logs, init=true.with_fit_vector([0.3, 0.9, 7.0, 0.8, 0.1]), fit=("tau_speed",))
    assert part.tau_speed == pytest.approx(0.5, rel=1e-4) and part.speed_gain == 0.9
    with pytest.raises(ValueError, match="unknown parameters"):
        identify(logs, fit=("mass",))
    with pytest.raises(ValueError, match="DriveLog.controls"):
        DriveLog(logs[0].terrain, logs[0].states, logs[0].controls[:-1], DT)
    assert FIT_NAMES[0] == "tau_speed"
