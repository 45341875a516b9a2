"""The policy side of the benchmark's process protocol: numpy and the standard library only.

A policy that cannot be imported into this project's environment (another Python, another torch,
LeRobot, JAX) serves itself from its own process. Copy this file anywhere, or run it where it is:

    python policy_server.py --policy my_lab.policies:make_policy --kwargs '{"checkpoint": "w.pt"}'

or, from your own script, ``serve(policy)`` with an object that has ``act(observations, episodes)``
(and optionally ``reset(episode[, seed])``, ``modalities``, ``privileged``) as in the in-process
protocol (docs/benchmark.md). The benchmark starts the command
(``python -m auginsert.benchmark --policy-cmd "..."``) with ``AUGINSERT_POLICY_ADDRESS`` (host:port
on the loopback) and ``AUGINSERT_POLICY_TOKEN`` in its environment; ``serve`` connects there and
answers until told to close or the connection ends.

Wire format, both ways: a message is a 4-byte big-endian length and a UTF-8 JSON header, then an
8-byte big-endian length and an ``.npz`` archive of the message's arrays (``np.savez``, no
pickles; length 0: no arrays). Requests and replies:

* on connect the policy sends ``{"op": "hello", "token", "protocol": 1, "name", "modalities",
  "privileged"}``;
* ``{"op": "reset", "episode": i, "seed": s}`` -> ``{"ok": true}``;
* ``{"op": "act", "episodes": [...]}`` with the observation arrays (key -> (B, ...)) ->
  ``{"ok": true}`` with ``actions`` (B, 3);
* ``{"op": "close"}`` -> ``{"ok": true}``, then the policy process exits;
* a request that raises -> ``{"error": "<Type>: <message>"}`` (the process goes on serving).
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import io
import json
import os
import socket
import struct
import sys
import traceback

import numpy as np

PROTOCOL = 1
ADDRESS_ENV, TOKEN_ENV = "AUGINSERT_POLICY_ADDRESS", "AUGINSERT_POLICY_TOKEN"


def _recv_exact(sock: socket.socket, n: int) -> bytes:
    chunks, got = [], 0
    while got < n:
        chunk = sock.recv(min(n - got, 1 << 20))
        if not chunk:
            raise EOFError("the connection closed")
        chunks.append(chunk)
        got += len(chunk)
    return b"".join(chunks)


def send_message(sock: socket.socket, header: dict, arrays: dict | None = None) -> None:
    """One message: the JSON ``header`` and the ``arrays`` (name -> array) as an npz archive."""
    body = json.dumps(header).encode()
    blob = b""
    if arrays:
        buffer = io.BytesIO()
        np.savez(buffer, **{k: np.asarray(v) for k, v in arrays.items()})
        blob = buffer.getvalue()
    sock.sendall(struct.pack(">I", len(body)) + body + struct.pack(">Q", len(blob)) + blob)


def recv_message(sock: socket.socket) -> tuple[dict, dict[str, np.ndarray]]:
    """The next message: its header and its arrays."""
    (n,) = struct.unpack(">I", _recv_exact(sock, 4))
    header = json.loads(_recv_exact(sock, n).decode())
    (m,) = struct.unpack(">Q", _recv_exact(sock, 8))
    arrays = {}
    if m:
        with np.load(io.BytesIO(_recv_exact(sock, m)), allow_pickle=False) as archive:
            arrays = {k: archive[k] for k in archive.files}
    return header, arrays


def accepts(fn, name: str) -> bool:
    """Whether ``fn`` takes a keyword argument ``name`` (by name or ``**kwargs``)."""
    try:
        params = inspect.signature(fn).parameters
    except (TypeError, ValueError):
        return False
    return name in params or any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values())


def serve(policy, name: str = "", address: str | None = None, token: str | None = None) -> None:
    """Answer the benchmark's requests with ``policy`` until it says close (module docstring)."""
    address = address or os.environ.get(ADDRESS_ENV)
    token = token if token is not None else os.environ.get(TOKEN_ENV, "")
    if not address:
        raise SystemExit(f"policy_server: no {ADDRESS_ENV} in the environment (the benchmark sets it)")
    host, _, port = address.rpartition(":")
    sock = socket.create_connection((host, int(port)))
    reset = getattr(policy, "reset", None)
    seeded = reset is not None and accepts(reset, "seed")
    hello = {"op": "hello", "token": token, "protocol": PROTOCOL, "name": name or type(policy).__name__,
             "modalities": getattr(policy, "modalities", None),
             "privileged": bool(getattr(policy, "privileged", False))}  # fmt: skip
    send_message(sock, hello)
    try:
        while True:
            try:
                header, arrays = recv_message(sock)
            except EOFError:
                return
            op = header.get("op")
            try:
                if op == "close":
                    send_message(sock, {"ok": True})
                    return
                if op == "reset":
                    if reset is not None:
                        episode = int(header["episode"])
                        reset(episode, seed=int(header["seed"])) if seeded else reset(episode)
                    send_message(sock, {"ok": True})
                elif op == "act":
                    actions = policy.act(arrays, [int(e) for e in header["episodes"]])
                    send_message(sock, {"ok": True}, {"actions": np.asarray(actions)})
                else:
                    send_message(sock, {"error": f"ValueError: unknown op {op!r}"})
            except Exception as err:  # the policy's own error: reported, the process goes on
                traceback.print_exc(file=sys.stderr)
                send_message(sock, {"error": f"{type(err).__name__}: {err}"})
    finally:
        sock.close()


def _load(spec: str):
    module_name, _, attr = spec.partition(":")
    target = importlib.import_module(module_name)
    for part in attr.split("."):
        target = getattr(target, part)
    return target


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="Serve a benchmark policy from this process (module docstring).")
    parser.add_argument("--policy", required=True, help="package.module:factory")
    parser.add_argument("--kwargs", default="{}", help="the factory's keyword arguments, as JSON")
    parser.add_argument("--name", default="")
    args = parser.parse_args(argv)
    policy = _load(args.policy)(**json.loads(args.kwargs))
    serve(policy, name=args.name or args.policy.rpartition(":")[2])


if __name__ == "__main__":
    main()
