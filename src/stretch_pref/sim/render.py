"""Offscreen PNG snapshots of a run: the kitchen from above and a close-up of the robot.

Rendering happens after the run, from physics states the runner copied at each phase start,
so the physics loop itself never touches OpenGL or the disk. It needs an offscreen GL
context: set ``MUJOCO_GL=egl`` before mujoco is first imported (``stretch-pref simulate``
does); on CPU, Mesa's EGL renders a 640x480 frame in about 15 ms with shadows off.
"""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np

from stretch_pref.sim.world import World

WIDTH, HEIGHT = 640, 480


class RenderUnavailable(RuntimeError):
    """No offscreen OpenGL context (no EGL, or mujoco imported without MUJOCO_GL=egl)."""


def _renderer(model: mujoco.MjModel) -> mujoco.Renderer:
    try:
        return mujoco.Renderer(model, HEIGHT, WIDTH)
    except Exception as exc:  # mujoco raises several types when no GL context can be made
        raise RenderUnavailable(
            f"offscreen rendering unavailable ({type(exc).__name__}: {exc}); "
            "set MUJOCO_GL=egl before mujoco is imported"
        ) from None


def _close_up(world: World) -> mujoco.MjvCamera:
    """A free camera at the robot's front right, where its arm and the held object show."""
    x, y, yaw = world.base_pose()
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = (x + 0.35 * math.sin(yaw), y - 0.35 * math.cos(yaw), 0.75)
    cam.distance = 2.6
    cam.elevation = -22.0
    # A free camera looks along its azimuth: here from the robot's front right toward it.
    cam.azimuth = math.degrees(yaw - 0.9 + math.pi)
    return cam


def _caption(image: np.ndarray, text: str) -> np.ndarray:
    from PIL import Image, ImageDraw

    pil = Image.fromarray(image)
    draw = ImageDraw.Draw(pil)
    draw.rectangle((0, 0, pil.width, 22), fill=(20, 20, 24))
    draw.text((8, 5), text, fill=(235, 235, 235))
    return np.asarray(pil)


def render_frame(world: World, renderer: mujoco.Renderer, caption: str = "") -> np.ndarray:
    """The overview and the close-up side by side, for the world's current state."""
    renderer.update_scene(world.data, camera="overview")
    left = renderer.render().copy()
    renderer.update_scene(world.data, camera=_close_up(world))
    right = renderer.render().copy()
    frame = np.concatenate([left, right], axis=1)
    return _caption(frame, caption) if caption else frame


def render_snapshots(
    world: World, snapshots: list[tuple[str, np.ndarray]], out_dir: str | Path
) -> list[Path]:
    """Write one PNG per snapshot (phase start) into ``out_dir``; returns the paths."""
    from PIL import Image

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    model = world.model
    saved = model.light_castshadow.copy()
    model.light_castshadow[:] = 0
    data = world.data
    keep = np.empty(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_INTEGRATION))
    mujoco.mj_getState(model, data, keep, mujoco.mjtState.mjSTATE_INTEGRATION)
    renderer = _renderer(model)
    paths: list[Path] = []
    try:
        for i, (phase, state) in enumerate(snapshots):
            mujoco.mj_setState(model, data, state, mujoco.mjtState.mjSTATE_INTEGRATION)
            mujoco.mj_forward(model, data)
            text = f"{i + 1}. {phase}   t = {data.time:.1f} s"
            frame = render_frame(world, renderer, text)
            path = out / f"{i + 1:02d}_{phase}.png"
            Image.fromarray(frame).save(path)
            paths.append(path)
    finally:
        renderer.close()
        model.light_castshadow[:] = saved
        mujoco.mj_setState(model, data, keep, mujoco.mjtState.mjSTATE_INTEGRATION)
        mujoco.mj_forward(model, data)
    return paths


__all__ = ["RenderUnavailable", "render_frame", "render_snapshots"]
