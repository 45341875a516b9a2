#!/usr/bin/env bash
# The opt-in LeRobot environment: .venv-lerobot with lerobot[dataset,training] 0.6.1 (Python >= 3.12, torch < 2.12:
# it cannot share .venv, which is Python 3.11 / torch 2.13) and h5py, from pinned versions. Used by the
# export_lerobot rule (auginsert/export/lerobot_dataset.py), lerobot-train and a LeRobot policy served to the
# benchmark (auginsert/benchmark/policy_server.py). About 1 min and 5.4 GB (LeRobot pulls torch's CUDA
# build, which runs on the CPU).
set -euo pipefail
cd "$(dirname "$0")/.."

find_python() {
  local candidates=()
  [ -n "${LEROBOT_PYTHON:-}" ] && candidates+=("$LEROBOT_PYTHON")
  if command -v pyenv >/dev/null 2>&1; then
    for v in $(pyenv versions --bare 2>/dev/null | grep -E '^3\.1[2-3]\.[0-9]+$' | sort -V); do
      candidates+=("$(pyenv root)/versions/$v/bin/python")
    done
  fi
  for name in python3.12 python3.13; do
    command -v "$name" >/dev/null 2>&1 && candidates+=("$(command -v "$name")")
  done
  [ -n "${CONDA_PREFIX:-}" ] && candidates+=("$CONDA_PREFIX/bin/python")
  for py in "${candidates[@]}"; do
    if [ -x "$py" ] && "$py" -c 'import sys; assert (3, 12) <= sys.version_info[:2] < (3, 14)' 2>/dev/null; then
      echo "$py"
      return 0
    fi
  done
  return 1
}

if ! PY=$(find_python); then
  cat >&2 <<'MSG'
setup-lerobot: no Python 3.12 or 3.13 found (LeRobot 0.6.1 needs >= 3.12; this project's .venv is 3.11).
Get one, then rerun `make setup-lerobot` (or point LEROBOT_PYTHON at its interpreter):
  pyenv install 3.12            # pyenv
  conda create -n py312 python=3.12 && conda activate py312   # conda
  sudo apt-get install python3.12 python3.12-venv             # Debian/Ubuntu with 3.12 packaged
MSG
  exit 1
fi
echo "setup-lerobot: $PY ($("$PY" --version))"
[ -x .venv-lerobot/bin/python ] || "$PY" -m venv .venv-lerobot
.venv-lerobot/bin/python -m pip install -q --upgrade pip
.venv-lerobot/bin/python -m pip install -q -c requirements/lerobot-lock.txt 'lerobot[dataset,training]==0.6.1' h5py
.venv-lerobot/bin/python -c "import lerobot, h5py; from lerobot.datasets.lerobot_dataset import LeRobotDataset; print('lerobot', lerobot.__version__, '| h5py', h5py.__version__)"
