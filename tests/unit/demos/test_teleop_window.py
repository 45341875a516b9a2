"""The teleop window for real: ``python -m auginsert.demos.teleop`` on a virtual display (Xvfb),
driven by real X key events (xdotool, XTEST) along a path that succeeds on a fixed seed; the saved
file imports and replays to success.

Xvfb and xdotool are Debian packages that ``scripts/setup.sh`` installs; run as root on a machine
without them, the test installs them itself (apt-get), else it skips. The key path comes from the
episode's true start (the test resets its own env to the same initial condition), but the window
is driven blind, as a person would drive it: back off (a held key), tap the lateral offset away,
wait for the arm to settle, tap in. Taps queue in the window, so the path does not depend on how
fast this machine runs. With ``AUGINSERT_TELEOP_SCREENSHOT=docs/teleop.png`` it also writes the
README's screenshot (the window as the episode ends)."""

import os
import pathlib
import shutil
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

from auginsert import dataset as io
from auginsert import demos
from auginsert.config import DemosConfig
from auginsert.demos.collect import SUCCESS_HOLD_STEPS
from auginsert.demos.teleop import TeleopSession
from auginsert.env import InitialCondition

SEED = 3
APT_PACKAGES = ["xvfb", "xdotool"]
STEP_M = 0.003


def _tools() -> None:
    if shutil.which("Xvfb") and shutil.which("xdotool"):
        return
    if os.geteuid() != 0 or not shutil.which("apt-get"):
        pytest.skip("needs Xvfb and xdotool (scripts/setup.sh installs them)")
    env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    subprocess.run(["apt-get", "update", "-qq"], env=env, check=True, timeout=600)
    subprocess.run(["apt-get", "install", "-y", "-qq", "--no-install-recommends", *APT_PACKAGES], env=env,
                   check=True, timeout=600)  # fmt: skip


@pytest.fixture
def display():
    """A fresh Xvfb display (its number chosen by Xvfb); yields the DISPLAY string."""
    _tools()
    read, write = os.pipe()
    xvfb = subprocess.Popen(["Xvfb", "-displayfd", str(write), "-screen", "0", "1280x800x24", "-nolisten", "tcp"],
                            pass_fds=(write,), stderr=subprocess.DEVNULL)  # fmt: skip
    os.close(write)
    with os.fdopen(read) as f:
        number = f.readline().strip()
    yield f":{number}"
    xvfb.terminate()
    xvfb.wait(timeout=10)


def _xdotool(disp: str, *args: str, timeout: float = 120) -> str:
    out = subprocess.run(["xdotool", *args], env={**os.environ, "DISPLAY": disp}, capture_output=True, text=True,
                         timeout=timeout, check=True)  # fmt: skip
    return out.stdout.strip()


def _lateral_taps(env) -> list[str]:
    """The keys that tap the peg over the hole: one per 3 mm of world x and z error."""
    rel = env.peg_in_hole()
    world = env.object_rotation("hole") @ np.array([-rel[0], 0.0, -rel[2]])
    taps = []
    for axis, keys in ((0, "ws"), (2, "fr")):
        taps += [keys[int(world[axis] > 0)]] * round(abs(world[axis]) / STEP_M)
    return taps


def _screenshot(disp: str, window: int, path: pathlib.Path) -> np.ndarray:
    from PIL import Image
    from Xlib import X
    from Xlib import display as xdisplay

    d = xdisplay.Display(disp)
    win = d.create_resource_object("window", window)
    geom = win.get_geometry()
    raw = win.get_image(0, 0, geom.width, geom.height, X.ZPixmap, 0xFFFFFFFF)
    d.close()
    rgb = np.frombuffer(raw.data, np.uint8).reshape(geom.height, geom.width, 4)[..., 2::-1]
    Image.fromarray(rgb).save(path)
    return rgb


def test_a_keyboard_demo_in_the_real_window_imports_and_replays(display, env_noimg, tmp_path):
    TeleopSession(env_noimg, SEED)  # resets env_noimg to the window's first episode
    taps = _lateral_taps(env_noimg)
    out = tmp_path / "human.hdf5"
    env = {**os.environ, "DISPLAY": display}
    cmd = [sys.executable, "-m", "auginsert.demos.teleop", str(out), "--demos", "1", "--valid", "0"]
    cmd += ["--seed", str(SEED)]
    teleop = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    pusher = None
    try:
        window = int(_xdotool(display, "search", "--sync", "--name", "^auginsert teleop - waiting"))
        _xdotool(display, "windowfocus", "--sync", str(window))
        _xdotool(display, "keydown", "a", "sleep", "0.3", "keyup", "a")  # held: backs off ~6 steps
        _xdotool(display, "key", "--delay", "100", *taps)
        time.sleep(1.5)  # let the arm catch up with its target (it lags ~0.7 s)
        pusher = subprocess.Popen(["xdotool", "key", "--delay", "100", *["d"] * 40], env=env)
        _xdotool(display, "search", "--sync", "--name", "^auginsert teleop - ended", timeout=60)
        shot = _screenshot(display, window, tmp_path / "teleop.png")
        title = _xdotool(display, "getwindowname", str(window))
        log, _ = teleop.communicate(timeout=60)
    finally:
        for proc in (pusher, teleop):
            if proc is not None and proc.poll() is None:
                proc.kill()
    assert title == "auginsert teleop - ended: success", log
    assert teleop.returncode == 0 and "wrote 1 demos" in log, log
    assert shot.shape[:2] == (600, 1020) and shot.std() > 20  # the window drew the frame, not black
    if os.environ.get("AUGINSERT_TELEOP_SCREENSHOT"):
        shutil.copy(tmp_path / "teleop.png", os.environ["AUGINSERT_TELEOP_SCREENSHOT"])

    imported = tmp_path / "imported.hdf5"
    demos.run(DemosConfig(source="import", import_path=str(out), seed=SEED, n_train=1, n_valid=0), imported)
    with h5py.File(imported, "r") as f:
        actions = f["data/demo_0/actions"][()]
        spec = io.read_attrs(f["data/demo_0"])["episode"]
    assert set(np.abs(actions).ravel()) <= {0.0, 1.0} and (actions[:, 1] < 0).sum() >= 2  # a held key: steps
    assert len(actions) == spec["steps"] == spec["success_step"] + SUCCESS_HOLD_STEPS  # held 5 more steps
    env_noimg.clear_variations()
    env_noimg.reset(InitialCondition(**{k: tuple(v) for k, v in spec["initial"].items()}))
    for action in actions:
        _, _, done, info = env_noimg.step(action)
        if done:
            break
    assert done and info["success"] and env_noimg.timestep == spec["success_step"]  # it ends at the first success
