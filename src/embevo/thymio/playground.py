"""Aseba Playground, the Thymio's official simulator, started headless from Python.

`Playground(folder, ports)` writes a world with one walled 80 x 80 cm box per port (or the
given `xml`), starts `xvfb-run -a asebaplayground WORLD` in its own process group, waits
until every robot's port listens, and `stop()` ends it with its X server. The tests and
`benchmarks/thymio_sensors.py` use it; so can anyone without a display.
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import time
from pathlib import Path

BOX = 80  # cm: each robot in a box of its own, 100 cm apart


def free_ports(n: int) -> list[int]:
    sockets = []
    for _ in range(n):
        s = socket.socket()
        s.bind(("127.0.0.1", 0))
        sockets.append(s)
    ports = [s.getsockname()[1] for s in sockets]
    for s in sockets:
        s.close()
    return ports


def listening_ports() -> set[int]:
    """The TCP ports listened on here, from /proc/net/tcp: a connection to ask would not do,
    as one made while asebaplayground is starting can crash it."""
    ports = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            fields = line.split()
            if len(fields) > 3 and fields[3] == "0A":  # LISTEN
                ports.add(int(fields[1].rsplit(":", 1)[1], 16))
    return ports


def world_xml(ports: list[int]) -> str:
    """One 80 x 80 cm box per port, the Thymio in its middle facing +x."""
    lines = [
        "<!DOCTYPE aseba-playground>",
        "<aseba-playground>",
        f'<world w="{100 * len(ports)}" h="100"/>',
    ]
    for k, port in enumerate(ports):
        x0, y0 = 100 * k + 10, 10
        c = BOX / 2
        lines += [
            f'<wall x="{x0 + c}" y="{y0 + 1}" l1="{BOX}" l2="2" h="10"/>',
            f'<wall x="{x0 + c}" y="{y0 + BOX - 1}" l1="{BOX}" l2="2" h="10"/>',
            f'<wall x="{x0 + 1}" y="{y0 + c}" l1="2" l2="{BOX}" h="10"/>',
            f'<wall x="{x0 + BOX - 1}" y="{y0 + c}" l1="2" l2="{BOX}" h="10"/>',
            f'<robot type="thymio2" x="{x0 + c}" y="{y0 + c}" angle="0" port="{port}"'
            f' name="thymio{k}"/>',
        ]
    lines.append("</aseba-playground>")
    return "\n".join(lines) + "\n"


class Playground:
    """asebaplayground serving len(ports) Thymios; `stop()` kills it and its X server."""

    def __init__(self, folder: Path, ports: list[int], xml: str | None = None) -> None:
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.ports = ports
        self.world = self.folder / "world.playground"
        self.world.write_text(xml or world_xml(ports))  # by default one box per port
        self.log = self.folder / "playground.log"
        self.proc: subprocess.Popen | None = None
        for _attempt in range(3):  # xvfb-run -a can race with another one for a display
            if self._start():
                return
            self.stop()
        raise RuntimeError(f"asebaplayground did not serve {ports}: {self.log.read_text()[-800:]}")

    def _start(self, wait: float = 20.0) -> bool:
        env = dict(os.environ, HOME=str(self.folder))  # its settings and files go there
        with open(self.log, "ab") as log:
            self.proc = subprocess.Popen(
                ["xvfb-run", "-a", "asebaplayground", str(self.world)],
                stdout=log,
                stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL,
                env=env,
                start_new_session=True,
            )
        deadline = time.monotonic() + wait
        waiting = set(self.ports)
        while waiting and time.monotonic() < deadline:
            if self.proc.poll() is not None:
                return False
            waiting -= listening_ports()
            time.sleep(0.1)
        return not waiting

    def address(self, k: int = 0) -> str:
        return f"127.0.0.1:{self.ports[k]}"

    def stop(self) -> None:
        if self.proc is None:
            return
        for sig, wait in ((signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
            try:
                os.killpg(self.proc.pid, sig)
            except ProcessLookupError:
                break
            try:
                self.proc.wait(timeout=wait)
                break
            except subprocess.TimeoutExpired:
                continue
        # xvfb-run's children (Xvfb, asebaplayground) share its process group: gone too.
        with contextlib.suppress(ProcessLookupError):
            os.killpg(self.proc.pid, signal.SIGKILL)
        self.proc = None
