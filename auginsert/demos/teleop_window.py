"""The teleoperation window (GLFW): views of the insertion, the policy's wrist views, live
force / torque, step and demo readouts, the key map, and why each episode ended.

Two layouts of the views (``--view``): ``close`` (default), two free cameras close to the
insertion point that show the lateral offset the operator corrects (the front view: world z and
the insertion depth; the top view: world x) at ~3 px per mm; ``authors``, the authors' window
(the authors' code): their overhead and front cameras (``constants.TELEOP_VIEWS``, fovy 45 deg) at
640 x 640 side by side, about 1 px per mm, the views the headless keyboard operator's perception
is calibrated to (``auginsert.demos.operator``). ``show_ft=False`` (``--no-ft``) hides the force /
torque bars, as the authors' window did (their F/T display is commented out). Beside the views,
the 84 x 84 wrist views the policy sees. The frame is composed in NumPy (:func:`compose`, headless)
and drawn into the window with ``glDrawPixels``. The window's GL context uses the API of the
offscreen renderer (EGL with ``MUJOCO_GL=egl``, the package default), so one process never mixes
GLX and EGL. The window title names the session state (``auginsert teleop - running``, ``... -
ended: success``), which is what a test waits for.
"""

from __future__ import annotations

import dataclasses
import os
import time

import cv2
import mujoco
import numpy as np

from auginsert.demos.teleop_session import MOVES, NEXT, PAUSE, QUIT, KeyState, TeleopSession
from auginsert.env import constants as const
from auginsert.env.render import VISIBLE_GROUPS

TITLE = "auginsert teleop"
PANEL_W = 380
WRIST_SCALE = 2
END_HOLD_S = 2.5  # how long the end of an episode stays on screen before the next reset


@dataclasses.dataclass(frozen=True)
class Layout:
    """How the views are shown.

    Attributes:
        cameras: view name -> free camera (azimuth, elevation (deg), distance (m)) looking at the
            insertion point.
        view_size: (H, W) of each view.
        side_by_side: views in a row (else stacked).
        label: shown on each view after its name.
    """

    cameras: dict
    view_size: tuple[int, int]
    side_by_side: bool
    label: str

    @property
    def canvas(self) -> tuple[int, int]:
        """(H, W) of the whole frame."""
        h, w = self.view_size
        n = len(self.cameras)
        return (h, n * w + PANEL_W) if self.side_by_side else (n * h, w + PANEL_W)


def _authors_camera(view: str) -> tuple[float, float, float]:
    """The authors' fixed camera as a free camera on the insertion point (azimuth 180: from +x)."""
    d = const.TELEOP_VIEWS[view] - const.INSERTION_POINT
    distance = float(np.linalg.norm(d))
    elevation = -89.9 if view == "overhead" else -float(np.degrees(np.arcsin(abs(d[2]) / distance)))
    return (180.0, elevation, distance)


# Close free cameras on the insertion point: from the front (+x) and from above.
CLOSE = Layout({"front": (180.0, -8.0, 0.2), "top": (180.0, -88.0, 0.2)}, (300, 640), False, "close")
AUTHORS = Layout({v: _authors_camera(v) for v in ("overhead", "frontview")},
                 (const.TELEOP_VIEW_PX, const.TELEOP_VIEW_PX), True, "authors' 640 px")  # fmt: skip
LAYOUTS = {"close": CLOSE, "authors": AUTHORS}
VIEW_SIZE, CLOSE_CAMERAS, CANVAS = CLOSE.view_size, CLOSE.cameras, CLOSE.canvas  # the default layout's
KEY_HELP = (
    "w / s   peg -x / +x  (top view: up / down)",
    "f / r   peg -z / +z  (front view: down / up)",
    "a / d   peg back / in (insertion axis)",
    "hold = 3 mm per step at 20 Hz, tap = one step",
    "p pause   q discard   space next   esc save+quit",
)
REASONS = {
    "success": "SUCCESS - saved", "force_limit": "FORCE LIMIT (100 N) - discarded",
    "torque_limit": "TORQUE LIMIT (6 N m) - discarded", "horizon": "HORIZON (200 steps) - discarded",
    "discarded": "DISCARDED (q)", "success_not_held": "SUCCESS NOT HELD (5 steps) - discarded",
}  # fmt: skip
WHITE, GREY, GREEN, YELLOW, RED = (235, 235, 235), (140, 140, 140), (60, 200, 60), (230, 200, 40), (230, 50, 40)
FONT = cv2.FONT_HERSHEY_SIMPLEX


class CloseViews:
    """Renders the views of ``layout`` of the env's current model, (H, W, 3) uint8 each."""

    def __init__(self, env, layout: Layout = CLOSE) -> None:
        self.env, self.layout = env, layout
        self._renderer: mujoco.Renderer | None = None
        self._model = None
        self._opt = mujoco.MjvOption()
        self._opt.geomgroup[:] = 0
        for g in VISIBLE_GROUPS:  # visual meshes only, like the policy's cameras
            self._opt.geomgroup[g] = 1
        self._cams = []
        for azimuth, elevation, distance in layout.cameras.values():
            cam = mujoco.MjvCamera()
            cam.lookat[:] = const.INSERTION_POINT
            cam.azimuth, cam.elevation, cam.distance = azimuth, elevation, distance
            self._cams.append(cam)

    def render(self) -> list[np.ndarray]:
        """The views in ``layout.cameras`` order."""
        if self._model is not self.env.mj_model:  # a structure change compiles a new model
            self.close()
            self._model = self.env.mj_model
            h, w = self.layout.view_size
            buffer = self._model.vis.global_  # the offscreen buffer must hold a view
            buffer.offheight, buffer.offwidth = max(buffer.offheight, h), max(buffer.offwidth, w)
            self._renderer = mujoco.Renderer(self._model, h, w)
        out = []
        for cam in self._cams:
            self._renderer.update_scene(self.env.mj_data, cam, self._opt)
            out.append(self._renderer.render().copy())
        return out

    def close(self) -> None:
        """Free the renderer."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def _text(img: np.ndarray, s: str, xy: tuple[int, int], color=WHITE, scale: float = 0.45, thick: int = 1) -> None:
    cv2.putText(img, s, (xy[0] + 1, xy[1] + 1), FONT, scale, (0, 0, 0), thick + 1, cv2.LINE_AA)
    cv2.putText(img, s, xy, FONT, scale, color, thick, cv2.LINE_AA)


def _bar(img: np.ndarray, y: int, label: str, value: float, limit: float, unit: str) -> None:
    """A labelled bar: full width = ``limit``, yellow past half, red at the limit; a ``unit``
    starting with ``/`` prints the value as a count (``61/200``)."""
    x0, w = 150, PANEL_W - 150 - 60
    frac = min(abs(value) / limit, 1.0)
    color = RED if frac >= 1.0 else (YELLOW if frac >= 0.5 else GREEN)
    _text(img, label, (8, y + 11))
    cv2.rectangle(img, (x0, y), (x0 + w, y + 12), (50, 50, 50), -1)
    cv2.rectangle(img, (x0, y), (x0 + round(frac * w), y + 12), color, -1)
    _text(img, f"{value:.0f}{unit}" if unit.startswith("/") else f"{value:6.1f} {unit}", (x0 + w + 4, y + 11),
          scale=0.4)  # fmt: skip


def readouts(ft: np.ndarray) -> dict[str, float]:
    """Per arm, from a (12,) wrench [left F, left T, right F, right T] (sensor frames): the
    insertion force (sensor Fz, + = compression), the larger lateral force component and the
    largest torque component, the quantities the 100 N / 6 N m limits act on."""
    f = np.asarray(ft, dtype=float).reshape(4, 3)
    out = {}
    for arm, force, torque in (("peg", f[0], f[1]), ("hole", f[2], f[3])):
        out[f"{arm}_push_n"] = float(force[2])
        out[f"{arm}_lateral_n"] = float(np.abs(force[:2]).max())
        out[f"{arm}_torque_nm"] = float(np.abs(torque).max())
    return out


def _panel(session: TeleopSession, target: int, height: int, show_ft: bool) -> np.ndarray:
    panel = np.full((height, PANEL_W, 3), 28, dtype=np.uint8)
    s = 84 * WRIST_SCALE
    for i, key in enumerate(("left_wrist_rgb", "right_wrist_rgb")):
        big = np.repeat(np.repeat(session.obs[key], WRIST_SCALE, 0), WRIST_SCALE, 1)
        panel[22 : 22 + s, 14 + i * (s + 16) : 14 + i * (s + 16) + s] = big
    _text(panel, "policy views (84 px): peg wrist | hole wrist", (8, 15), GREY, 0.4)
    r, info, y = readouts(session.ft), session.info, 22 + s + 14
    if show_ft:
        for arm in ("peg", "hole"):
            _bar(panel, y, f"{arm} arm push", r[f"{arm}_push_n"], const.MAX_FORCE_N, "N")
            _bar(panel, y + 20, f"{arm} arm lateral", r[f"{arm}_lateral_n"], const.MAX_FORCE_N, "N")
            _bar(panel, y + 40, f"{arm} arm torque", r[f"{arm}_torque_nm"], const.MAX_TORQUE_NM, "Nm")
            y += 66
        _text(panel, f"episode peak {info['peak_force_n']:.0f} N / {info['peak_torque_nm']:.2f} N m   limits "
              f"{const.MAX_FORCE_N:.0f} N / {const.MAX_TORQUE_NM:.0f} N m", (8, y + 4), GREY, 0.37)  # fmt: skip
        if info["limit_crossed"]:
            _text(panel, f"limit crossed: fails at step {const.FT_CHECK_FROM_STEP} unless in", (8, y + 20), RED, 0.4)
    else:
        _text(panel, "force / torque display off (as the authors')", (8, y + 4), GREY, 0.4)
    _bar(panel, y + 32, "step", session.steps, const.HORIZON, f"/{const.HORIZON}")
    _text(panel, f"demos kept {len(session.episodes)} / {target}   discarded {session.discarded}", (8, y + 66))
    state = {"waiting": ("WAITING: a move key starts the episode", YELLOW), "running": ("RUNNING", GREEN),
             "paused": ("PAUSED (p resumes)", YELLOW), "ended": ("ENDED", WHITE)}[session.state]  # fmt: skip
    _text(panel, state[0], (8, y + 90), state[1], 0.5, 1)
    for i, line in enumerate(KEY_HELP):
        _text(panel, line, (8, y + 116 + 17 * i), GREY, 0.4)
    return panel


def compose(
    session: TeleopSession,
    views: list[np.ndarray],
    target: int,
    next_in_s: float = 0.0,
    layout: Layout = CLOSE,
    show_ft: bool = True,
) -> np.ndarray:
    """The window's (H, W, 3) uint8 frame: the layout's views (left), wrist views and readouts
    (right; F/T bars unless ``show_ft`` is off), and, once the episode ended, a banner saying why
    (``next_in_s``: seconds to the next reset)."""
    (h, w), left = layout.view_size, np.concatenate(views, axis=1 if layout.side_by_side else 0)
    for i, name in enumerate(layout.cameras):
        x, y = (i * w, 0) if layout.side_by_side else (0, i * h)
        _text(left, f"{name} view ({layout.label})", (x + 8, y + 18), WHITE, 0.5)
    frame = np.concatenate([left, _panel(session, target, left.shape[0], show_ft)], axis=1)
    end = session.end
    if end is not None:
        y0 = 30  # over the first view, below its label
        frame[y0 : y0 + 100, :w] = (0.35 * frame[y0 : y0 + 100, :w]).astype(np.uint8)
        _text(frame, REASONS[end.reason], (16, y0 + 40), GREEN if end.saved else RED, 0.9, 2)
        _text(frame, f"{end.steps} steps, peak {end.peak_force_n:.0f} N / {end.peak_torque_nm:.2f} N m. "
              f"Next episode in {next_in_s:.1f} s (space: now)", (16, y0 + 75), WHITE, 0.5)  # fmt: skip
    return frame


_GLFW_NAMES = {**{f"KEY_{k.upper()}": k for k in (*MOVES, PAUSE, "q")}, "KEY_SPACE": NEXT, "KEY_ENTER": NEXT,
               "KEY_ESCAPE": QUIT}  # fmt: skip


def run_window(
    session: TeleopSession, target: int, layout: Layout = CLOSE, show_ft: bool = True
) -> None:  # pragma: no cover - needs a display
    """Run the session in a window at the control rate until ``target`` demos are kept, ``esc``
    or the window is closed (``layout``, ``show_ft``: as :func:`compose`)."""
    import glfw
    from OpenGL import GL

    if not glfw.init():
        raise RuntimeError("GLFW could not start: is DISPLAY set (e.g. under Xvfb)?")
    if os.environ.get("MUJOCO_GL") == "egl":
        glfw.window_hint(glfw.CONTEXT_CREATION_API, glfw.EGL_CONTEXT_API)
    glfw.window_hint(glfw.RESIZABLE, glfw.FALSE)
    canvas = layout.canvas
    window = glfw.create_window(canvas[1], canvas[0], TITLE, None, None)
    if not window:
        glfw.terminate()
        raise RuntimeError("GLFW could not open the teleop window")
    names = {getattr(glfw, code): name for code, name in _GLFW_NAMES.items()}
    keys, views = KeyState(), CloseViews(session.env, layout)

    def on_key(_window, code, _scancode, action, _mods) -> None:
        name = names.get(code)
        if name in MOVES and action == glfw.PRESS:
            keys.press(name)
        elif name in MOVES and action == glfw.RELEASE:
            keys.release(name)
        elif name is not None and action == glfw.PRESS:
            session.handle_key(name)

    glfw.set_key_callback(window, on_key)
    period, title, ended_at = 1.0 / const.CONTROL_HZ, None, None
    tick = time.monotonic()
    try:
        while session.running and not glfw.window_should_close(window):
            glfw.poll_events()
            now = time.monotonic()
            if session.end is None:
                ended_at = None
                if len(session.episodes) >= target:
                    break
                end = session.step(keys.take())
                if end is not None:
                    print(f"{end.reason}: {len(session.episodes)} kept, {session.discarded} discarded", flush=True)
            elif ended_at is None:
                ended_at = now
            elif now - ended_at >= END_HOLD_S:
                if len(session.episodes) >= target:
                    break
                session.next_episode()
                keys.clear()
            hold = END_HOLD_S - (now - ended_at) if ended_at is not None else 0.0
            frame = compose(session, views.render(), target, max(hold, 0.0), layout, show_ft)
            _draw(window, frame, GL, glfw)
            state = session.state if session.end is None else f"ended: {session.end.reason}"
            if state != title:
                title = state
                glfw.set_window_title(window, f"{TITLE} - {state}")
            tick = max(tick + period, time.monotonic() - period)  # no catch-up burst after a stall
            time.sleep(max(0.0, tick - time.monotonic()))
    finally:
        views.close()
        glfw.destroy_window(window)
        glfw.terminate()


def _draw(window, frame: np.ndarray, gl, glfw) -> None:  # pragma: no cover - needs a display
    glfw.make_context_current(window)
    fb_w, fb_h = glfw.get_framebuffer_size(window)
    gl.glViewport(0, 0, fb_w, fb_h)
    gl.glPixelZoom(fb_w / frame.shape[1], fb_h / frame.shape[0])
    gl.glRasterPos2f(-1.0, -1.0)
    gl.glPixelStorei(gl.GL_UNPACK_ALIGNMENT, 1)
    gl.glDrawPixels(frame.shape[1], frame.shape[0], gl.GL_RGB, gl.GL_UNSIGNED_BYTE, np.ascontiguousarray(frame[::-1]))
    glfw.swap_buffers(window)
