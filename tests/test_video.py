"""``rtw video``: a GIF of one episode, navigation from above with the lidar, off-road from a chase camera;
refusals before any work."""

import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from rtw.cli import main
from rtw.envs.offroad.env import OffroadEnv
from rtw.evaluation.controllers import StraightAtGoalController
from rtw.evaluation.video import HOLD_LAST_S, record_offroad, write_gif

REPO = Path(__file__).resolve().parent.parent
NAV_STUDENT = REPO / "data" / "quick" / "nav" / "er" / "seed0"


def read_gif(path: Path) -> tuple[int, tuple[int, int], int, np.ndarray]:
    """(frames, (width, height), total duration in ms, last frame as RGB) of a GIF, read back with Pillow."""
    with Image.open(path) as im:
        total = 0
        for k in range(im.n_frames):
            im.seek(k)
            total += im.info["duration"]
        return im.n_frames, im.size, total, np.asarray(im.convert("RGB"))


@pytest.mark.skipif(not (NAV_STUDENT / "policy.zip").exists(), reason="the shipped quick nav student")
def test_a_shipped_nav_student_makes_a_gif_of_its_held_out_episode(tmp_path, capsys):
    out = tmp_path / "nav.gif"
    assert main(["video", str(NAV_STUDENT), "--out", str(out), "--size", "128", "--instance", "0"]) == 0
    made = json.loads(capsys.readouterr().out)
    frames, size, total_ms, _ = read_gif(out)
    assert made["task"] == "nav" and made["frames"] >= 20
    assert frames == made["frames"]  # the robot moves on every step: no two frames merged
    assert size == (128, made["size"][1]) == tuple(made["size"])
    assert total_ms == 100 * (frames - 1) + 1000 * HOLD_LAST_S
    # the episode is the evaluation's: the shipped eval.json's first held-out map
    first = json.loads((NAV_STUDENT / "eval.json").read_text())["episodes"][0]
    assert made["metrics"]["success"] == first["success"] == 1.0


def test_an_offroad_chase_camera_gif(tmp_path):
    controller = StraightAtGoalController(2.0)
    episode = record_offroad(controller, instance=5, size=96, max_seconds=2.5)
    assert len(episode.frames) == 26 and episode.metrics["stopped_early"] == 1.0
    assert {f.shape for f in episode.frames} == {(72, 96, 3)}
    write_gif(tmp_path / "offroad.gif", episode.frames, fps=10)
    frames, size, total_ms, _ = read_gif(tmp_path / "offroad.gif")
    assert frames >= 20 and size == (96, 72)
    assert total_ms == 100 * (len(episode.frames) - 1) + 1000 * HOLD_LAST_S  # merged frames keep their time
    # the car and the terrain are drawn: the picture is not one colour
    assert np.asarray(episode.frames[10]).reshape(-1, 3).std(axis=0).min() > 5


def test_an_offroad_episode_to_its_end_with_mppi_through_the_command(tmp_path, capsys):
    out = tmp_path / "mppi.gif"
    argv = ["video", "mppi", "--task", "offroad", "--instance", "2", "--out", str(out), "--size", "64"]
    assert main([*argv, "--every", "2"]) == 0
    made = json.loads(capsys.readouterr().out)
    frames, size, _, _ = read_gif(out)
    assert made["metrics"]["success"] == 1.0 and made["metrics"]["time_s"] > 4.0  # shipped MPPI: 9.4 s
    assert frames >= 20 and size == (64, 48)


def test_the_chase_camera_leaves_the_physics_alone():
    def drive(render: bool) -> tuple[float, ...]:
        car = OffroadEnv(split="eval", instances=[5])
        controller = StraightAtGoalController(2.0)
        obs, _ = car.reset()
        for _ in range(15):
            if render:
                car.render_chase(48, 36)
            obs, *_ = car.step(controller.act(obs)[0])
        pose = car.planner_view().pose
        car.close()
        return pose

    assert drive(True) == drive(False)


def test_a_user_grid_through_the_command(tmp_path, capsys):
    free = np.zeros((30, 30), dtype=np.uint8)
    post = free.copy()
    post[13:17, 12:16] = 1
    np.savez(tmp_path / "grids.npz", free=free, post=post)
    out = tmp_path / "grid.gif"
    argv = ["video", "mppi", "--task", "nav", "--grids", str(tmp_path / "grids.npz"), "--instance", "1"]
    assert main([*argv, "--out", str(out), "--size", "96"]) == 0
    made = json.loads(capsys.readouterr().out)
    assert made["metrics"]["success"] == 1.0 and made["grids"].endswith("grids.npz")
    assert read_gif(out)[0] == made["frames"] >= 20


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["mppi", "--task", "nav", "--out", "{tmp}/run.mp4"], "writes .gif files"),
        (["mppi", "--task", "nav", "--out", "{tmp}/missing/run.gif"], "does not exist"),
        (["mppi", "--task", "nav", "--out", "{tmp}"], "is a folder"),
        (["mppi", "--out", "{tmp}/run.gif"], "needs --task nav or --task offroad"),
        (["mppi", "--task", "nav", "--instance", "100", "--out", "{tmp}/run.gif"], "held-out maps are 0 to 99"),
        (["mppi", "--task", "offroad", "--grids", "{tmp}/g.npy", "--out", "{tmp}/run.gif"], "navigation occupancy"),
        (["mppi", "--task", "nav", "--fps", "0", "--out", "{tmp}/run.gif"], "--fps must be > 0"),
        (["{tmp}/nothing", "--out", "{tmp}/run.gif"], "no trained student"),
        (["mppi", "--task", "nav", "--every", "0", "--out", "{tmp}/run.gif"], "--every: must be an integer >= 1"),
    ],
)
def test_refusals_come_first_and_write_nothing(tmp_path, capsys, argv, message):
    before = sorted(tmp_path.iterdir())
    try:
        code = main(["video", *(a.replace("{tmp}", str(tmp_path)) for a in argv)])
    except SystemExit as exc:  # argparse's own checks
        code = exc.code
    assert code == 2
    assert message in capsys.readouterr().err
    assert sorted(tmp_path.iterdir()) == before
