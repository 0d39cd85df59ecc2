"""The Thymio tests' helpers: what they skip without, and reading the robot afterwards."""

from __future__ import annotations

import contextlib
import importlib.util
import shutil
import socket
import threading
import time

import pytest

MISSING = [
    what
    for what, there in (
        ("asebaplayground (apt-get install aseba)", shutil.which("asebaplayground")),
        ("xvfb-run (apt-get install xvfb)", shutil.which("xvfb-run")),
        ("thymiodirect (pip install 'embevo[thymio]')", importlib.util.find_spec("thymiodirect")),
    )
    if not there
]
needs_playground = pytest.mark.skipif(
    bool(MISSING), reason="the Thymio simulator tests need " + ", ".join(MISSING)
)


def read_robot(address: str):
    """The Thymio's variables as a client that only watches sees them (nothing written)."""
    from embevo.thymio.link import ThymioLink

    link = ThymioLink.tcp(address).open(control=False)
    try:
        return link.read()
    finally:
        link.close()


def wait_for(predicate, timeout: float, what: str):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.1)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


SET_VARIABLES = 0xA00C  # the Aseba message type


def _recv_exact(sock: socket.socket, n: int) -> bytes | None:
    data = b""
    while len(data) < n:
        try:
            chunk = sock.recv(n - len(data))
        except OSError:
            return None
        if not chunk:
            return None
        data += chunk
    return data


def _recv_message(sock: socket.socket) -> bytes | None:
    """One whole Aseba message (length, source, type: 3 little-endian words, then payload)."""
    header = _recv_exact(sock, 6)
    if header is None:
        return None
    payload = _recv_exact(sock, header[0] + 256 * header[1]) if header[0] or header[1] else b""
    return None if payload is None else header + payload


class AsebaRelay:
    """One lasting connection to a Playground robot, lent to clients that come and go.

    Playground 1.6.99 can crash when a client's connection is torn down (a killed host)
    and another connects (aseba-community/aseba#593): through this relay, it sees one
    client from start to end. Whole messages only, so a client killed mid-way corrupts
    nothing. When Playground goes, the relay closes its client and stops listening.
    """

    def __init__(self, address: str) -> None:
        host, _, port = address.rpartition(":")
        self.upstream = socket.create_connection((host, int(port)), timeout=10)
        self.upstream.settimeout(None)
        self.server = socket.socket()
        self.server.bind(("127.0.0.1", 0))
        self.server.listen(4)
        self.address = f"127.0.0.1:{self.server.getsockname()[1]}"
        self.client: socket.socket | None = None
        self.lock = threading.Lock()
        self.writes: list[tuple[float, int, list[int]]] = []  # (time, offset, words) set
        for target in (self._accept, self._from_playground):
            threading.Thread(target=target, daemon=True).start()

    def _accept(self) -> None:
        while True:
            try:
                client, _ = self.server.accept()
            except OSError:
                return
            with self.lock:
                if self.client is not None:
                    self.client.close()
                self.client = client
            threading.Thread(target=self._from_client, args=(client,), daemon=True).start()

    def _from_client(self, client: socket.socket) -> None:
        while (message := _recv_message(client)) is not None:
            self._note(message)
            with contextlib.suppress(OSError):
                self.upstream.sendall(message)
        with self.lock:
            if self.client is client:
                self.client = None
        client.close()

    def _note(self, message: bytes) -> None:
        """Keep what the clients write (SET_VARIABLES: node, offset, values...)."""
        if int.from_bytes(message[4:6], "little") == SET_VARIABLES:
            words = [
                int.from_bytes(message[k : k + 2], "little") for k in range(6, len(message), 2)
            ]
            self.writes.append((time.monotonic(), words[1], words[2:]))

    def set_variables(self, node: int, offset: int, values: list[int]) -> None:
        """Write the robot's variables as a client would (to press its buttons, say)."""
        payload = b"".join((w & 0xFFFF).to_bytes(2, "little") for w in [node, offset, *values])
        header = len(payload).to_bytes(2, "little") + (1).to_bytes(2, "little")
        self.upstream.sendall(header + SET_VARIABLES.to_bytes(2, "little") + payload)

    def _from_playground(self) -> None:
        while (message := _recv_message(self.upstream)) is not None:
            with self.lock:
                client = self.client
            if client is not None:
                with contextlib.suppress(OSError):
                    client.sendall(message)
        self.close()  # Playground is gone

    def close(self) -> None:
        with contextlib.suppress(OSError):
            self.server.close()
        with self.lock:
            if self.client is not None:
                with contextlib.suppress(OSError):
                    self.client.shutdown(socket.SHUT_RDWR)
                self.client.close()
                self.client = None
        with contextlib.suppress(OSError):
            self.upstream.close()


class RelayedPlayground:
    """A Playground whose robots are reached through `AsebaRelay`s (`address(k)`)."""

    def __init__(self, folder, n_robots: int) -> None:
        from embevo.thymio.playground import Playground, free_ports

        self.playground = Playground(folder, free_ports(n_robots))
        time.sleep(1.0)  # connecting while Playground starts can crash it too
        self.relays = [AsebaRelay(self.playground.address(k)) for k in range(n_robots)]

    def address(self, k: int = 0) -> str:
        return self.relays[k].address

    def stop(self) -> None:
        self.playground.stop()
        for relay in self.relays:
            relay.close()
