"""A policy in its own process: the benchmark's side of :mod:`auginsert.benchmark.policy_server`.

:class:`RemotePolicy` starts a shell command (the user's, in any Python environment) with the
loopback address and a one-time token in its environment, waits for it to connect, and then is a
protocol policy like any other (``act``, ``reset``, ``modalities``, ``privileged``). Every reply
is bounded by the timeout; a process that exits, crashes or hangs is a :class:`PolicyError` named
in one line, and :meth:`RemotePolicy.close` ends the process group (SIGTERM, then SIGKILL).
"""

from __future__ import annotations

import contextlib
import os
import secrets
import signal
import socket
import subprocess
import time
from collections.abc import Mapping, Sequence

import numpy as np

from auginsert.benchmark.errors import PolicyError, PolicyTimeoutError
from auginsert.benchmark.policy_server import ADDRESS_ENV, PROTOCOL, TOKEN_ENV, recv_message, send_message

STARTUP_TIMEOUT_S = 300.0  # importing torch and loading weights in the policy's environment
CLOSE_GRACE_S = 5.0


class RemotePolicy:
    """The policy served by ``command`` (a shell command line).

    Args:
        command: started with ``AUGINSERT_POLICY_ADDRESS`` and ``AUGINSERT_POLICY_TOKEN`` set; it
            runs ``policy_server.py`` or calls its ``serve(policy)``.
        timeout_s: the longest a reply may take (None: no limit).
        startup_timeout_s: the longest the command may take to connect.
    """

    def __init__(self, command: str, timeout_s: float | None = 60.0,
                 startup_timeout_s: float = STARTUP_TIMEOUT_S) -> None:  # fmt: skip
        self.command, self.timeout_s = command, timeout_s
        self.sock: socket.socket | None = None
        token = secrets.token_hex(16)
        listener = socket.create_server(("127.0.0.1", 0))
        listener.settimeout(0.5)
        host, port = listener.getsockname()[:2]
        env = {**os.environ, ADDRESS_ENV: f"{host}:{port}", TOKEN_ENV: token}
        self.proc = subprocess.Popen(command, shell=True, env=env, start_new_session=True)
        try:
            self.sock = self._accept(listener, startup_timeout_s)
            self.sock.settimeout(timeout_s)
            hello, _ = self._recv("hello")
        except BaseException:
            self.close()
            raise
        finally:
            listener.close()
        if hello.get("op") != "hello" or hello.get("token") != token:
            self.close()
            raise PolicyError(f"policy command {command!r}: the process that connected did not send its token")
        if hello.get("protocol") != PROTOCOL:
            self.close()
            raise PolicyError(f"policy command {command!r}: protocol {hello.get('protocol')!r}, expected {PROTOCOL}")
        self.name = str(hello.get("name") or "remote")
        if hello.get("modalities"):
            self.modalities = str(hello["modalities"])
        self.privileged = bool(hello.get("privileged"))

    def _accept(self, listener: socket.socket, startup_timeout_s: float) -> socket.socket:
        deadline = time.monotonic() + startup_timeout_s
        while True:
            try:
                sock, _ = listener.accept()
                return sock
            except TimeoutError:
                code = self.proc.poll()
                if code is not None:
                    raise PolicyError(f"policy command {self.command!r} exited with code {code} before connecting "
                                      "(its output is above)") from None  # fmt: skip
                if time.monotonic() > deadline:
                    raise PolicyTimeoutError(f"policy command {self.command!r} did not connect within "
                                             f"{startup_timeout_s:g} s") from None  # fmt: skip

    def _recv(self, what: str) -> tuple[dict, dict]:
        try:
            header, arrays = recv_message(self.sock)
        except TimeoutError:
            raise PolicyTimeoutError(f"policy process ({self.command!r}): no reply to {what}() within "
                                     f"{self.timeout_s:g} s (--timeout-s)") from None  # fmt: skip
        except (EOFError, OSError) as err:
            code = self._exit_code()
            raise PolicyError(f"policy process ({self.command!r}) ended during {what}(): exit code {code} "
                              f"({type(err).__name__})") from None  # fmt: skip
        if "error" in header:
            raise PolicyError(f"policy process ({self.command!r}) raised in {what}(): {header['error']}")
        return header, arrays

    def _request(self, what: str, header: dict, arrays: Mapping | None = None) -> dict:
        try:
            send_message(self.sock, header, dict(arrays) if arrays else None)
        except OSError as err:
            code = self._exit_code()
            raise PolicyError(f"policy process ({self.command!r}) ended before {what}(): exit code {code} "
                              f"({type(err).__name__})") from None  # fmt: skip
        return self._recv(what)[1]

    def _exit_code(self) -> object:
        try:
            return self.proc.wait(timeout=2)
        except subprocess.TimeoutExpired:
            return "none (still running)"

    def reset(self, episode: int, seed: int | None = None) -> None:
        self._request("reset", {"op": "reset", "episode": int(episode), "seed": None if seed is None else int(seed)})

    def act(self, observations: Mapping[str, np.ndarray], episodes: Sequence[int]) -> np.ndarray:
        arrays = self._request("act", {"op": "act", "episodes": [int(e) for e in episodes]}, observations)
        if "actions" not in arrays:
            raise PolicyError(f"policy process ({self.command!r}): its act() reply holds no actions")
        return arrays["actions"]

    def close(self) -> None:
        """Ask the process to close, then end its process group if it has not."""
        if self.sock is not None:
            with contextlib.suppress(OSError, EOFError, ValueError):
                self.sock.settimeout(CLOSE_GRACE_S)
                send_message(self.sock, {"op": "close"})
                recv_message(self.sock)
            self.sock.close()
            self.sock = None
        for sig in (None, signal.SIGTERM):
            if self.proc.poll() is not None:
                break
            if sig is not None:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(self.proc.pid, sig)
            with contextlib.suppress(subprocess.TimeoutExpired):
                self.proc.wait(timeout=CLOSE_GRACE_S)
        with contextlib.suppress(ProcessLookupError):  # anything the command left in its group, or itself
            os.killpg(self.proc.pid, signal.SIGKILL)
        self.proc.wait()  # SIGKILL cannot be ignored: gone, and reaped
