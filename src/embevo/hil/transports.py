"""Line links from the host to a board: a child process's stdin and stdout (the MicroPython
unix port, an emulator), a TCP connection (a board on the network, `embevo hil-serve`'s
bridge) and a serial port (pyserial). Each says a board that closed or is silent with the
protocol's `BoardClosed` and `BoardTimeout`."""

from __future__ import annotations

import queue
import shlex
import subprocess
import threading
import time
from typing import Any

from embevo.hil import protocol as P
from embevo.hil.protocol import BoardClosed, BoardTimeout


class Transport:
    """A line link to a board: `write(bytes)`, `readline(timeout) -> bytes`, `close()`."""

    description = "board"

    def write(self, data: bytes) -> None:
        raise NotImplementedError

    def readline(self, timeout: float) -> bytes:
        raise NotImplementedError

    def close(self) -> None:
        pass


class SpawnTransport(Transport):
    """A child process's stdin and stdout (e.g. the MicroPython unix port running main.py)."""

    def __init__(self, command: str | list[str], cwd: str | None = None, **popen: Any) -> None:
        argv = shlex.split(command) if isinstance(command, str) else list(command)
        if not argv:
            raise P.ProtocolError("--spawn: empty command")
        self.description = f"board process {argv[0]!r}"
        try:
            self.proc = subprocess.Popen(
                argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE, cwd=cwd, bufsize=0, **popen
            )
        except OSError as error:
            raise P.ProtocolError(f"--spawn: cannot start {argv[0]!r}: {error}") from None
        self.lines: queue.Queue[bytes | None] = queue.Queue()
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()

    def _read(self) -> None:
        stream = self.proc.stdout
        assert stream is not None
        try:
            while True:
                line = stream.readline(P.MAX_LINE + 2)
                if not line:
                    break
                self.lines.put(line)
        except (OSError, ValueError):
            pass
        self.lines.put(None)

    def write(self, data: bytes) -> None:
        try:
            assert self.proc.stdin is not None
            self.proc.stdin.write(data)
            self.proc.stdin.flush()
        except (BrokenPipeError, OSError, ValueError):
            raise BoardClosed(f"{self.description} closed its input ({self._status()})") from None

    def readline(self, timeout: float) -> bytes:
        try:
            line = self.lines.get(timeout=timeout)
        except queue.Empty:
            raise BoardTimeout(f"no line from {self.description} within {timeout:g} s") from None
        if line is None:
            self.lines.put(None)
            raise BoardClosed(f"{self.description} closed its output ({self._status()})")
        return line

    def _status(self) -> str:
        try:
            code = self.proc.wait(timeout=1.0)
        except subprocess.TimeoutExpired:
            return "still running"
        return f"exit status {code}"

    def close(self) -> None:
        for stream in (self.proc.stdin,):
            try:
                if stream:
                    stream.close()
            except OSError:
                pass
        try:
            self.proc.wait(timeout=2.0)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


class _BufferedTransport(Transport):
    """Lines out of a byte stream read in chunks (`_read(timeout) -> bytes`, b"" on timeout)."""

    def __init__(self) -> None:
        self.buffer = bytearray()

    def _read(self, timeout: float) -> bytes | None:  # None: closed
        raise NotImplementedError

    def readline(self, timeout: float) -> bytes:
        deadline = time.monotonic() + timeout
        while True:
            end = self.buffer.find(b"\n")
            if end >= 0:
                line = bytes(self.buffer[: end + 1])
                del self.buffer[: end + 1]
                return line
            if len(self.buffer) > P.MAX_LINE + 2:  # no newline in sight: hand it on as it is
                line = bytes(self.buffer)
                self.buffer.clear()
                return line
            left = deadline - time.monotonic()
            if left <= 0:
                raise BoardTimeout(f"no line from {self.description} within {timeout:g} s")
            chunk = self._read(left)
            if chunk is None:
                raise BoardClosed(f"{self.description} closed the connection")
            self.buffer.extend(chunk)


class TcpTransport(_BufferedTransport):
    """A TCP connection to a board (or to `embevo hil-serve`'s bridge to one)."""

    def __init__(self, address: str, connect_timeout: float = 5.0) -> None:
        import socket

        super().__init__()
        host, _, port = address.rpartition(":")
        if not host or not port.isdigit():
            raise P.ProtocolError(f"--tcp: expected HOST:PORT, got {address!r}")
        self.description = f"board at tcp {address}"
        try:
            self.sock = socket.create_connection((host, int(port)), timeout=connect_timeout)
            self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        except OSError as error:
            raise BoardClosed(f"--tcp: cannot connect to {address}: {error}") from None

    def _read(self, timeout: float) -> bytes | None:

        self.sock.settimeout(max(timeout, 1e-3))
        try:
            data = self.sock.recv(4096)
        except TimeoutError:
            return b""
        except OSError:
            return None
        return data or None

    def write(self, data: bytes) -> None:
        try:
            self.sock.sendall(data)
        except OSError as error:
            raise BoardClosed(f"{self.description}: {error}") from None

    def close(self) -> None:
        self.sock.close()


class SerialTransport(_BufferedTransport):
    """A serial port through pyserial (a MicroPython board's USB serial line)."""

    def __init__(self, port: str, baud: int = 115200) -> None:
        super().__init__()
        try:
            import serial
        except ImportError:
            raise P.ProtocolError("--port needs pyserial (pip install pyserial)") from None
        self.description = f"board on {port}"
        try:
            self.serial = serial.serial_for_url(port, baudrate=baud, timeout=0.05)
        except (serial.SerialException, ValueError) as error:
            raise BoardClosed(f"--port: cannot open {port}: {error}") from None
        self._error = serial.SerialException

    def _read(self, timeout: float) -> bytes | None:
        self.serial.timeout = max(min(timeout, 0.2), 1e-3)
        try:
            waiting = max(1, self.serial.in_waiting)
            return self.serial.read(waiting)
        except self._error:
            return None

    def write(self, data: bytes) -> None:
        try:
            self.serial.write(data)
            self.serial.flush()
        except self._error as error:
            raise BoardClosed(f"{self.description}: {error}") from None

    def close(self) -> None:
        self.serial.close()
