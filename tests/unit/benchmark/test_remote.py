"""A policy in its own process (``--policy-cmd``): served by policy_server.py run by path, so the
policy's process never imports auginsert; the same tables as in process; a policy process that
raises, exits, hangs or never connects is named in one line and is gone afterwards."""

import json
import os
import pathlib
import shlex
import sys
import textwrap
import time

import pytest
import yaml

from auginsert import benchmark
from auginsert.benchmark.__main__ import main

ROOT = pathlib.Path(__file__).resolve().parents[3]
CONFIG = yaml.safe_load((ROOT / "config/config.yaml").read_text())
SERVER = ROOT / "auginsert" / "benchmark" / "policy_server.py"
POLICY = """
import os
import pathlib
import sys
import time

import numpy as np


class Pusher:
    modalities = "no_vision"

    def __init__(self, mode="ok", pid_file=""):
        self.mode = mode
        if pid_file:
            pathlib.Path(pid_file).write_text(f"{os.getpid()} {int('auginsert' in sys.modules)}")

    def reset(self, episode, seed):
        self.seed = seed

    def act(self, observations, episodes):
        if self.mode == "raise":
            raise RuntimeError("remote policy broke")
        if self.mode == "exit":
            os._exit(3)
        if self.mode == "hang":
            time.sleep(60)
        return np.tile([0.0, 1.0, 0.0], (len(episodes), 1))


def make(**kwargs):
    return Pusher(**kwargs)
"""


@pytest.fixture()
def lab(tmp_path):
    (tmp_path / "remote_lab.py").write_text(textwrap.dedent(POLICY))
    return tmp_path


def _command(lab: pathlib.Path, **kwargs) -> str:
    """The policy served from a fresh interpreter whose path holds the lab only (auginsert is not
    imported by the server, which is run by its path)."""
    return (f"PYTHONPATH={shlex.quote(str(lab))} {shlex.quote(sys.executable)} {shlex.quote(str(SERVER))} "
            f"--policy remote_lab:make --kwargs {shlex.quote(json.dumps(kwargs))}")  # fmt: skip


def _cfg(**over):
    base = {"policy": "", "modalities": "no_vision", "conditions": ("canonical",), "episodes": 3, "envs": 2,
            "seed": CONFIG["evaluate"]["seed"]}  # fmt: skip
    return benchmark.BenchmarkConfig(**{**base, **over})


def _gone(pid_file: pathlib.Path, wait_s: float = 10.0) -> bool:
    """Whether the policy's process has ended (a zombie has; the kernel may take a moment under load
    to finish a SIGKILLed child of the killed shell)."""
    pid = int(pid_file.read_text().split()[0])
    deadline = time.monotonic() + wait_s
    while True:
        try:
            os.kill(pid, 0)
            state = pathlib.Path(f"/proc/{pid}/stat").read_text().split()[2]
        except (ProcessLookupError, FileNotFoundError):
            return True
        if state == "Z":
            return True
        if time.monotonic() > deadline:
            return False
        time.sleep(0.1)


def test_a_policy_in_its_own_process_gives_the_in_process_tables(lab, tmp_path, monkeypatch):
    pid_file = tmp_path / "pid"
    remote = tmp_path / "remote"
    benchmark.run(_cfg(policy_cmd=_command(lab, pid_file=str(pid_file)), name="pusher"), CONFIG["variations"], remote)
    assert pid_file.read_text().split()[1] == "0"  # the policy's process never imported auginsert
    assert _gone(pid_file)
    monkeypatch.syspath_prepend(str(lab))
    local = tmp_path / "local"
    benchmark.run(_cfg(policy="remote_lab:make", name="pusher"), CONFIG["variations"], local)
    assert (remote / "canonical.csv").read_bytes() == (local / "canonical.csv").read_bytes()


@pytest.mark.parametrize(("mode", "message"), [
    ("raise", r"policy process \(.*\) raised in act\(\): RuntimeError: remote policy broke"),
    ("exit", r"policy process \(.*\) ended during act\(\): exit code 3"),
    ("hang", r"policy process \(.*\): no reply to act\(\) within 2 s"),
])  # fmt: skip
def test_a_policy_process_that_raises_exits_or_hangs_is_named_and_gone(lab, tmp_path, mode, message):
    pid_file = tmp_path / "pid"
    cfg = _cfg(policy_cmd=_command(lab, mode=mode, pid_file=str(pid_file)), timeout_s=2.0)
    with pytest.raises(benchmark.PolicyError, match=message):
        benchmark.run(cfg, CONFIG["variations"], tmp_path / "out")
    assert _gone(pid_file) and not (tmp_path / "out").exists()


def test_the_command_names_a_policy_command_that_never_connects(tmp_path, capsys):
    config = tmp_path / "config.yaml"
    config.write_text(yaml.safe_dump(CONFIG))
    code = main(["--policy-cmd", f"{shlex.quote(sys.executable)} -c 'import sys; sys.exit(4)'", "--modalities",
                 "no_vision", "--conditions", "canonical", "--episodes", "1", "--config", str(config),
                 "--out", str(tmp_path / "out")])  # fmt: skip
    assert code == 2
    assert "exited with code 4 before connecting" in capsys.readouterr().err
