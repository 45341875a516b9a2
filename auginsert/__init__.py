"""auginsert: a reproducible pipeline for robust visual-force peg-in-hole policies (AugInsert, IROS 2025).

Importing the package only sets headless-rendering defaults and checks that the installed MuJoCo
is one robosuite 1.5.2 works with; the stages import their heavy dependencies themselves.
"""

import os as _os
from importlib import metadata as _metadata

# Offscreen rendering must work on machines without a GPU or display: EGL through Mesa (llvmpipe)
# does. One llvmpipe thread per process is fastest at 84x84 (measured: docs/environment.md, Speed). Both are only
# defaults (a user's own setting wins) and must be set before MuJoCo is imported, hence here.
_os.environ.setdefault("MUJOCO_GL", "egl")
_os.environ.setdefault("PYOPENGL_PLATFORM", _os.environ["MUJOCO_GL"])
_os.environ.setdefault("LP_NUM_THREADS", "1")

__version__ = "0.1.0"

MUJOCO_RANGE = ((3, 3), (3, 10))  # robosuite 1.5.2: >=3.10 breaks its OSC (mj_fullM), 4.x its joint lookup


def _check_mujoco() -> None:
    try:
        found = _metadata.version("mujoco")
    except _metadata.PackageNotFoundError:
        return  # the light stages (aggregate, figures) run without MuJoCo
    parts = tuple(int(p) for p in found.split(".")[:2] if p.isdigit())
    low, high = MUJOCO_RANGE
    if not low <= parts < high:
        raise ImportError(
            f"auginsert needs mujoco>={low[0]}.{low[1]},<{high[0]}.{high[1]} (robosuite 1.5.2 breaks outside it), "
            f"but mujoco {found} is installed; run `make setup` or `pip install 'mujoco>=3.3,<3.10'`"
        )


_check_mujoco()
