"""One Thymio II over its own Aseba protocol (PyPI `thymiodirect`), by USB serial or TCP.

`ThymioLink.tcp("127.0.0.1:33333")` (Aseba Playground, asebaswitch) or
`ThymioLink.serial("/dev/ttyACM0")` (the USB cable or the wireless dongle), then `open()`:
the handshake, and a small Aseba program loaded into the robot, a watchdog: every 100 ms
the robot counts down a number the host writes with each motor command, and stops its
motors when it reaches 0. So the motors stop `watchdog` seconds after the last command
whatever happened to the host (killed, stalled, unplugged), not only when it exits cleanly.

`read()` asks for the variables the controller needs and waits for the answer (so each
control step sees fresh values, and the round trip is measured); `set_motors(l, r)` writes
the targets; `stop()` writes zeros. A link that does not answer within `timeout` seconds
`retries + 1` times in a row, or that closes, raises `ThymioLinkError`.
"""

from __future__ import annotations

import asyncio
import contextlib
import math
import socket
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from embevo.errors import EmbevoError

WATCHDOG_TICK = 0.1  # seconds: the robot's timer0 period
READ_VARIABLES = ("prox.horizontal", "motor.left.speed", "motor.right.speed", "button.center")
NEEDED_VARIABLES = (*READ_VARIABLES, "motor.left.target", "motor.right.target", "timer.period")

# The watchdog: `_userdata` (the first word after the firmware's variables) counts down on
# each timer0 event; at 0 the motor targets are set to 0 (at every tick from then on).
WATCHDOG_ASM = """
    dc end_toc
    dc _ev.init, init
    dc _ev.timer0, tick
end_toc:
init:
    push.s 100
    store timer.period
    stop
tick:
    load _userdata
    push.s 0
    jump.if.not gt, expired
    load _userdata
    push.s 1
    sub
    store _userdata
    stop
expired:
    push.s 0
    store motor.left.target
    push.s 0
    store motor.right.target
    stop
"""


class ThymioLinkError(EmbevoError):
    """The Thymio cannot be reached, stopped answering, or is not a Thymio II."""


@dataclass
class ThymioState:
    """The raw variables of one read (Aseba words, unsigned: see `model.signed16`)."""

    prox: list[int]
    left_speed: int
    right_speed: int
    button_center: int


class _StreamIO:
    """The byte stream `thymiodirect` reads messages from: whole reads, a clean stop.

    `thymiodirect` reads a message in pieces and expects each read of n bytes to return n
    bytes; a read that returns nothing means "no message yet". So a read blocks until its n
    bytes are there, and returns b"" only when the link is closing or lost.
    """

    closed = False

    def __init__(self, recv: Callable[[int], bytes | None], send: Callable[[bytes], None]) -> None:
        self._recv = recv  # b"" on a timeout, None when the link closed
        self._send = send
        self.stopping = False
        self.lost: str | None = None
        self.reader: Any = None  # thymiodirect's reader thread, told to end with the link

    def read(self, n: int) -> bytes:
        data = b""
        while len(data) < n:
            if self.stopping or self.lost:
                if self.reader is not None:
                    self.reader.running = False
                time.sleep(0.01)
                return b""
            try:
                chunk = self._recv(n - len(data))
            except OSError as error:
                chunk = None
                self.lost = self.lost or str(error)
            if chunk is None:
                self.lost = self.lost or "the connection closed"
                return b""
            data += chunk
        return data

    def write(self, data: bytes) -> None:
        if self.lost:
            raise OSError(self.lost)
        try:
            self._send(data)
        except OSError as error:
            self.lost = self.lost or str(error)
            raise

    def close(self) -> None:
        self.stopping = True


class _ThreadSafeLoop:
    """`thymiodirect`'s reader thread hands each message to the asyncio loop with
    `loop.create_task`, which is not thread-safe (the loop would not wake up): this does it
    with `call_soon_threadsafe`."""

    def __init__(self, loop: asyncio.AbstractEventLoop) -> None:
        self.loop = loop

    def create_task(self, coro: Any) -> None:
        self.loop.call_soon_threadsafe(self.loop.create_task, coro)


class ThymioLink:
    """A Thymio over `thymiodirect`; see the module docstring."""

    def __init__(
        self,
        opener: Callable[[], _StreamIO],
        description: str,
        *,
        timeout: float = 1.0,
        retries: int = 2,
        watchdog: float = 0.5,
        connect_timeout: float = 10.0,
    ) -> None:
        self._opener = opener
        self.description = description
        self.timeout = float(timeout)
        self.retries = int(retries)
        self.watchdog_ticks = max(1, math.ceil(float(watchdog) / WATCHDOG_TICK - 1e-9))
        self.connect_timeout = float(connect_timeout)
        self.round_trips: list[float] = []  # seconds, one per successful read
        self.node_name = ""
        self._io: _StreamIO | None = None
        self._connection: Any = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._received = threading.Event()
        self._control = False

    # -- opening ------------------------------------------------------------------

    @classmethod
    def tcp(cls, address: str, **options: Any) -> ThymioLink:
        """A Thymio served on TCP `HOST:PORT` (Aseba Playground, asebaswitch)."""
        host, _, port = address.rpartition(":")
        if not host or not port.isdigit():
            raise ThymioLinkError(f"--tcp: expected HOST:PORT, got {address!r}")

        def opener() -> _StreamIO:
            try:
                sock = socket.create_connection((host, int(port)), timeout=5.0)
            except OSError as error:
                raise ThymioLinkError(f"--tcp: cannot connect to {address}: {error}") from None
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            sock.settimeout(0.2)

            def recv(n: int) -> bytes | None:
                try:
                    return sock.recv(n) or None
                except TimeoutError:
                    return b""

            def close() -> None:
                # Our last messages (the motors' zeros) first, then the end: a socket
                # closed with unread data resets the connection, losing what it carried.
                io.stopping = True
                with contextlib.suppress(OSError):
                    sock.shutdown(socket.SHUT_WR)
                    deadline = time.monotonic() + 0.5
                    while time.monotonic() < deadline and sock.recv(4096) != b"":
                        pass
                sock.close()

            io = _StreamIO(recv, sock.sendall)
            io.close = close  # type: ignore[method-assign]
            return io

        return cls(opener, f"Thymio at tcp {address}", **options)

    @classmethod
    def serial(cls, port: str, **options: Any) -> ThymioLink:
        """A Thymio on a serial port (its USB cable, or the wireless dongle)."""

        def opener() -> _StreamIO:
            import serial

            try:
                line = serial.serial_for_url(port, baudrate=115200, timeout=0.2)
            except (serial.SerialException, ValueError) as error:
                raise ThymioLinkError(f"--port: cannot open {port}: {error}") from None

            def recv(n: int) -> bytes | None:
                try:
                    return line.read(n)
                except serial.SerialException as error:
                    raise OSError(str(error)) from None

            io = _StreamIO(recv, line.write)
            io.close = lambda: (setattr(io, "stopping", True), line.close())  # type: ignore[method-assign]
            return io

        return cls(opener, f"Thymio on {port}", **options)

    def open(self, *, control: bool = True) -> ThymioLink:
        """Connect, find the Thymio, load the watchdog and stop the motors.

        `control=False` only watches: no program loaded, no variable written (`read` only).
        """
        try:
            from thymiodirect.assembler import Assembler
            from thymiodirect.connection import Connection
        except ImportError:
            raise ThymioLinkError(
                "embevo thymio needs thymiodirect: pip install 'embevo[thymio]'"
            ) from None
        self._io = self._opener()
        loop = asyncio.new_event_loop()
        loop.set_exception_handler(lambda _loop, _context: None)  # a closing link's leftovers
        threading.Thread(target=loop.run_forever, daemon=True, name="thymio-link").start()
        self._loop = loop
        connection = Connection(self._io, loop=loop)
        connection.input_thread.loop = _ThreadSafeLoop(loop)
        self._io.reader = connection.input_thread
        connection.timeout = math.inf  # liveness is ours to judge (read's timeout)
        self._connection = connection

        async def received(_node: int) -> None:
            self._received.set()

        connection.on_variables_received = received
        deadline = time.monotonic() + self.connect_timeout
        while not connection.remote_node_set:
            if self._io.lost:
                raise ThymioLinkError(f"{self.description}: {self._io.lost}")
            if time.monotonic() > deadline:
                raise ThymioLinkError(
                    f"no Thymio answered {self.description[len('Thymio ') :]} within"
                    f" {self.connect_timeout:g} s (switched on? the right port?)"
                )
            self._send(connection.handshake)
            for _ in range(10):
                if connection.remote_node_set:
                    break
                time.sleep(0.05)
        self.node = connection.one_remote_node_id()
        remote = connection.remote_nodes[self.node]
        self.node_name = str(remote.name)
        missing = [name for name in NEEDED_VARIABLES if name not in remote.var_offset]
        if missing or "timer0" not in remote.local_events:
            raise ThymioLinkError(
                f"{self.description}: node {self.node_name!r} is not a Thymio II"
                f" (no {', '.join(missing) or 'timer0 event'})"
            )
        self._offset = remote.var_offset
        self._span = remote.data_span_for_variables(set(READ_VARIABLES))
        self._heartbeat = remote.var_total_size  # `_userdata`, the watchdog's counter
        self._control = control
        if not control:
            return self
        bytecode = Assembler(remote, WATCHDOG_ASM).assemble()
        self._send(connection.set_bytecode, self.node, bytecode)
        self._send(connection.run, self.node)
        self._send(connection.set_variables, self.node, self._offset["timer.period"], [100])
        self.stop()
        return self

    # -- the control step -----------------------------------------------------------

    def _send(self, function: Callable[..., Any], *args: Any) -> None:
        try:
            function(*args)
        except OSError as error:
            raise ThymioLinkError(f"{self.description}: the link is lost ({error})") from None

    def read(self) -> ThymioState:
        """The robot's variables now (one round trip); raises ThymioLinkError on a lost link."""
        connection = self._connection
        for _ in range(self.retries + 1):
            if self._io is not None and self._io.lost:
                break
            self._received.clear()
            start = time.perf_counter()
            self._send(connection.get_variables, self.node, *self._span)
            if self._received.wait(self.timeout):
                self.round_trips.append(time.perf_counter() - start)
                get = connection.get_var_array
                return ThymioState(
                    prox=list(get(self.node, "prox.horizontal")),
                    left_speed=get(self.node, "motor.left.speed")[0],
                    right_speed=get(self.node, "motor.right.speed")[0],
                    button_center=get(self.node, "button.center")[0],
                )
        why = self._io.lost if self._io is not None and self._io.lost else None
        raise ThymioLinkError(
            f"{self.description}: the link is lost ("
            + (why or f"no answer within {self.timeout:g} s, {self.retries + 1} times")
            + ")"
        )

    def set_motors(self, left: int, right: int) -> None:
        """Motor targets (Thymio units), and the watchdog's count renewed first."""
        self._send(
            self._connection.set_variables, self.node, self._heartbeat, [self.watchdog_ticks]
        )
        self._send(
            self._connection.set_variables,
            self.node,
            self._offset["motor.left.target"],
            [int(left), int(right)],
        )

    def stop(self) -> None:
        """Motors to 0 (and the watchdog left to keep them there)."""
        self._send(self._connection.set_variables, self.node, self._heartbeat, [0])
        self._send(
            self._connection.set_variables, self.node, self._offset["motor.left.target"], [0, 0]
        )

    def close(self) -> None:
        """Stop the motors if the link still works, then close it."""
        if self._connection is not None:
            try:
                if self._io is not None and not self._io.lost and self._control:
                    self.stop()
            except ThymioLinkError:
                pass
            self._connection.shutdown()
        if self._io is not None:
            self._io.close()
        if self._loop is not None:
            self._loop.call_soon_threadsafe(self._loop.stop)
        self._connection = None

    def __enter__(self) -> ThymioLink:
        return self.open()

    def __exit__(self, *exc: object) -> None:
        self.close()
