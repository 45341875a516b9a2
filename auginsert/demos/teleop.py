"""Keyboard teleoperation of the peg arm (the paper's procedure), same file format.

    auginsert teleop results/demos/human.hdf5 --demos 57 [--view authors] [--no-ft]

Keys, world axes (the authors' map): ``w``/``s`` = -x/+x, ``a``/``d`` = -y/+y (the insertion
axis), ``f``/``r`` = -z/+z; ``p`` = pause, ``q`` = discard the episode, ``space`` = next episode
now, ``esc`` = save and stop. The simulation runs at the 20 Hz control rate: a held key moves the
peg target 3 mm every control step, a tap moves it exactly one step (taps faster than the rate
queue up), no key is a zero action. An episode waits for its first move key, so the 200-step
horizon only counts the operator's time. A success is saved; a force / torque limit or the horizon
ends the episode unsaved. Either way the window shows why before the next reset.

``auginsert teleop`` is its command line. :class:`TeleopSession` (``auginsert.demos.teleop_session``) holds
all the logic and takes key sets, so it runs headless in tests; the window
(``auginsert.demos.teleop_window``, GLFW) draws it. Imports go one way: this module -> the window
-> the session. The file it writes is used with ``demos: {source: import, import_path: ...}``.
"""

from __future__ import annotations

import pathlib

from auginsert.demos.teleop_session import (
    DISCARD,
    MOVES,
    NEXT,
    PAUSE,
    QUIT,
    EpisodeEnd,
    KeyState,
    TeleopSession,
    action_of,
)

# the session's names, importable from here as before (tests, users' scripts)
__all__ = [
    "DISCARD",
    "MOVES",
    "NEXT",
    "PAUSE",
    "QUIT",
    "EpisodeEnd",
    "KeyState",
    "TeleopSession",
    "action_of",
    "collect",
]


def collect(out: pathlib.Path, demos: int, valid: int, seed: int, view: str = "close",
            show_ft: bool = True) -> tuple[int, int]:  # fmt: skip  # pragma: no cover - interactive
    """Collect up to ``demos`` kept demos at the keyboard and write them to ``out`` (``valid`` of
    them in ``mask/valid``); nothing is written when none is kept. Returns (kept, discarded)."""
    from auginsert.demos.teleop_window import LAYOUTS, run_window
    from auginsert.env import make_env

    session = TeleopSession(make_env(seed=seed, step_after_done=True), seed)
    run_window(session, demos, LAYOUTS[view], show_ft=show_ft)
    if session.episodes:
        session.save(out, min(valid, len(session.episodes) - 1))
    return len(session.episodes), session.discarded


if __name__ == "__main__":  # pragma: no cover - python -m auginsert.demos.teleop: the console command's verb
    import sys

    from auginsert.cli import main

    sys.exit(main(["teleop", *sys.argv[1:]]))
