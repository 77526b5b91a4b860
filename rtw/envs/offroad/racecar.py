"""The car of the off-road task: PyBullet's ``racecar/racecar.urdf`` (a 1/10-scale car, wheelbase
0.325 m, wheel radius 0.05 m), its joint names, the copy of it whose body collides, and a guard for
the C output PyBullet prints when a client connects."""

from __future__ import annotations

import contextlib
import hashlib
import os
import sys
import tempfile
from collections.abc import Iterator

import pybullet_data

WHEELS = ("left_rear_wheel_joint", "right_rear_wheel_joint", "left_front_wheel_joint", "right_front_wheel_joint")
STEERING = ("left_steering_hinge_joint", "right_steering_hinge_joint")
"""Joint names of the racecar URDF (their indices depend on ``merge_fixed_links``)."""
WHEEL_RADIUS = 0.05
CHASSIS_BOX = ((0.1625, 0.0, 0.0), (0.405, 0.20, 0.06))
"""Collision box of the chassis link (centre and size, metres, chassis frame): the bounds of
``racecar/meshes/chassis.STL`` (x -0.04 to 0.365, y ±0.10, z ±0.03); the chassis frame is at the
wheel axles (5 cm above flat ground), so the box's underside is ~2 cm above it."""


def racecar_urdf(body_collision: bool) -> str:
    """Path of the racecar URDF: ``pybullet_data``'s, or a copy whose chassis link has a collision
    box (:data:`CHASSIS_BOX`) and whose mesh paths are absolute, written once per machine."""
    src = os.path.join(pybullet_data.getDataPath(), "racecar", "racecar.urdf")
    if not body_collision:
        return "racecar/racecar.urdf"
    with open(src) as fh:
        text = fh.read()
    (cx, cy, cz), (sx, sy, sz) = CHASSIS_BOX
    box = (
        f'    <collision>\n      <origin rpy="0 0 0" xyz="{cx} {cy} {cz}"/>\n'
        f'      <geometry>\n        <box size="{sx} {sy} {sz}"/>\n      </geometry>\n    </collision>\n'
    )
    visual_end = text.index("</visual>", text.index('<link name="chassis">')) + len("</visual>\n")
    text = text[:visual_end] + box + text[visual_end:]
    text = text.replace('filename="meshes/', f'filename="{os.path.dirname(src)}/meshes/')
    digest = hashlib.sha256(text.encode()).hexdigest()[:12]
    path = os.path.join(tempfile.gettempdir(), f"rtw-racecar-body-{digest}.urdf")
    if not os.path.exists(path):
        tmp = f"{path}.{os.getpid()}.tmp"
        with open(tmp, "w") as fh:
            fh.write(text)
        os.replace(tmp, path)
    return path


@contextlib.contextmanager
def c_stdout_silenced() -> Iterator[None]:
    """Send file descriptor 1 to /dev/null for the block (output of C extensions, not Python's)."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # no real stdout (e.g. captured): nothing to silence
        yield
        return
    sys.stdout.flush()
    saved = os.dup(fd)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), fd)
            yield
    finally:
        os.dup2(saved, fd)
        os.close(saved)
