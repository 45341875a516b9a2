#!/usr/bin/env bash
# One-command setup on a fresh Debian machine with Python 3.11: system libraries for headless
# rendering, then a virtualenv at .venv/ with the pinned Python dependencies and the package.
set -euo pipefail
cd "$(dirname "$0")/.."

# EGL through Mesa (llvmpipe) renders without a GPU or display; OSMesa is the fallback backend.
# The teleop window (GLFW) needs the X client libraries; its test runs it on Xvfb, keyed by xdotool.
DEB_PACKAGES="libegl1 libegl-mesa0 libgl1 libgl1-mesa-dri libosmesa6 git
  libx11-6 libxrandr2 libxinerama1 libxcursor1 libxi6 xvfb xdotool"
missing=$(for p in $DEB_PACKAGES; do dpkg -s "$p" >/dev/null 2>&1 || echo "$p"; done)
if [ -n "$missing" ]; then
  echo "installing Debian packages: $missing"
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  # shellcheck disable=SC2086
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends $missing
fi

PYTHON=${PYTHON:-$(command -v python3.11 || command -v python3)}
"$PYTHON" -c 'import sys; assert sys.version_info[:2] == (3, 11), f"Python 3.11 needed, found {sys.version}"'
[ -x .venv/bin/python ] || "$PYTHON" -m venv .venv
.venv/bin/python -m pip install -q --upgrade pip
# torch is pinned exactly (2.13.0, the CPU wheel): an open range would pull a multi-GB CUDA build.
.venv/bin/python -m pip install -q -c requirements/lock.txt -e ".[dev]"
# robomimic (tests read our datasets with its SequenceDataset): --no-deps, since its dependency list
# pulls torchvision and a multi-GB torch; its dataset module needs only torch, h5py, numpy, tqdm.
.venv/bin/python -m pip install -q --no-deps robomimic==0.3.0
# robomimic's training (the benchmark's robomimic_bc) also imports torchvision and imageio. The only
# torchvision reachable for torch 2.13 is PyPI's CUDA build, whose import breaks diffusers' beside the
# CPU torch; so it lives apart, on sys.path only in auginsert.benchmark.robomimic's jobs.
.venv/bin/python -m pip install -q --no-deps --upgrade --target .venv/robomimic-extras torchvision==0.28.0 imageio==2.38.2
.venv/bin/python -c "import auginsert.env, mujoco, robosuite, torch; import auginsert; print('auginsert', auginsert.__version__, '| mujoco', mujoco.__version__, '| robosuite', robosuite.__version__, '| torch', torch.__version__)"
