"""`modbot view`: a robot in MuJoCo's interactive viewer, its wave controller in real time.

The viewer runs passive (`mujoco.viewer.launch_passive`): this module's loop steps the
physics through `LiveSession` (the same steps as the evaluation, paced to the wall clock),
draws the root's path and where the fitness window opened, and shows the window's state
as overlay text. Without a display it stops with one line before MuJoCo's viewer (and GLFW)
is imported: a viewer that cannot open its window would otherwise hang or crash.
"""

from __future__ import annotations

import math
import os
import sys
import threading
import time
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any

from modbot.errors import ModbotError

if TYPE_CHECKING:
    from modbot.simulation.evaluate import EvalSettings
    from modbot.simulation.phenotype import Phenotype
    from modbot.viewing.stepping import LiveSession

FRAME_S = 1.0 / 60.0
#: Capsules per part of the root's path: each one is drawn in every viewer frame (twice,
#: with shadows), which software OpenGL feels; a long path is thinned evenly instead.
PATH_SEGMENTS = 150
#: The overlay text is refreshed at most this often (s).
TEXT_INTERVAL_S = 0.2


class NoDisplayError(ModbotError):
    """There is no display for the viewer's window (or GLFW cannot open one)."""


def check_display(env: Mapping[str, str] | None = None, platform: str | None = None) -> None:
    """On Linux a window needs DISPLAY (X11) or WAYLAND_DISPLAY; say so in one line."""
    env = os.environ if env is None else env
    platform = sys.platform if platform is None else platform
    if platform.startswith("linux") and not env.get("DISPLAY") and not env.get("WAYLAND_DISPLAY"):
        raise NoDisplayError(
            "no display for the viewer (DISPLAY and WAYLAND_DISPLAY are not set); "
            "record a video instead: modbot video ROBOT -o robot.mp4"
        )


def _check_glfw() -> None:
    """Initialise GLFW once here, where a failure can become one line (in the viewer's own
    thread it would leave the caller waiting for a window that never comes)."""
    try:
        import glfw
    except ImportError:
        raise NoDisplayError("the viewer needs the glfw package: pip install glfw") from None
    previous = glfw.ERROR_REPORTING
    glfw.ERROR_REPORTING = "ignore"
    try:
        ok = glfw.init()
    except Exception as exc:  # noqa: BLE001 - any GLFW failure means no window
        raise NoDisplayError(f"cannot open a window (GLFW: {exc})") from None
    finally:
        glfw.ERROR_REPORTING = previous
    if not ok:
        where = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY") or "the display"
        raise NoDisplayError(f"cannot open a window on {where} (GLFW failed to initialise)")
    glfw.terminate()  # the viewer initialises GLFW again in its own thread


def view(
    robot: Phenotype,
    settings: EvalSettings,
    *,
    title: str,
    speed: float = 1.0,
    clock: Callable[[], float] = time.monotonic,
    sleep: Callable[[float], None] = time.sleep,
) -> float | None:
    """Open the viewer on a realised robot (a Phenotype) until its window is closed.

    Returns the fitness measured in the viewer's last full window (None if it never closed).
    """
    check_display()
    _check_glfw()
    import mujoco
    import mujoco.viewer

    from modbot.simulation.builder import build_model
    from modbot.viewing.scene import decorate_spec
    from modbot.viewing.stepping import LiveSession, RobotSim

    robot_model = build_model(
        robot, settings.resolved_physics(), decorate=decorate_spec, servo=settings.servo, world=settings.world
    )
    sim = RobotSim(robot_model, settings)
    session = LiveSession(sim, clock=clock, speed=speed)
    before = set(threading.enumerate())
    try:
        handle = mujoco.viewer.launch_passive(robot_model.model, sim.data, key_callback=session.on_key)
    except Exception as exc:  # noqa: BLE001 - a viewer that cannot start is one line
        raise NoDisplayError(f"cannot open MuJoCo's viewer ({exc})") from None
    viewer_threads = [t for t in threading.enumerate() if t not in before]
    try:
        fitness = _loop(handle, session, robot_model.root_body, title, clock, sleep)
    finally:
        handle.close()
        # let the viewer's thread take its window and GL context down before the
        # interpreter exits under it (it is a daemon thread; exiting first can crash)
        for thread in viewer_threads:
            thread.join(timeout=5.0)
    return fitness


def _loop(
    handle: Any,
    session: LiveSession,
    root_body: int,
    title: str,
    clock: Callable[[], float],
    sleep: Callable[[float], None],
) -> float | None:
    """Step, draw and sync until the viewer's window is closed; the last window's fitness."""
    import mujoco

    from modbot.viewing.scene import (
        PATH_HEIGHT,
        PATH_RGBA,
        START_RGBA,
        WARMUP_PATH_RGBA,
        add_marker,
        add_path,
        on_ground,
    )
    from modbot.viewing.stepping import DONE, WARMUP

    sim = session.sim
    fitness: float | None = None
    with handle.lock():
        handle.cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        handle.cam.trackbodyid = root_body
        handle.cam.distance = 1.2
        handle.cam.azimuth = 135.0
        handle.cam.elevation = -25.0
    shown, shown_at, text_every = "", -math.inf, TEXT_INTERVAL_S
    while handle.is_running():
        t0 = clock()
        with handle.lock():
            session.advance(t0)
            before, inside = sim.path_split()
            status = sim.status()
            start = sim.window_start
        scn = handle.user_scn
        scn.ngeom = 0
        add_path(scn, on_ground(before), WARMUP_PATH_RGBA, 0.004, PATH_SEGMENTS)
        if status.phase != WARMUP:
            add_path(scn, on_ground(inside), PATH_RGBA, 0.005, PATH_SEGMENTS)
        if start is not None:
            add_marker(scn, [start[0], start[1], PATH_HEIGHT], START_RGBA, 0.012)
        if status.phase == DONE:
            fitness = status.distance
        text = "\n".join([title, *session.lines()])
        if text != shown and t0 - shown_at >= text_every:
            # set_texts waits for the viewer's next frame, which software OpenGL on a busy
            # machine makes slow: refresh so that it takes at most a fifth of the loop
            handle.set_texts((mujoco.mjtFontScale.mjFONTSCALE_150, mujoco.mjtGridPos.mjGRID_TOPLEFT, text, ""))
            shown, shown_at = text, t0
            text_every = max(TEXT_INTERVAL_S, 5.0 * (clock() - t0))
        handle.sync()
        sleep(max(0.0, FRAME_S - (clock() - t0)))
    return fitness
