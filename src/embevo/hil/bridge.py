"""A TCP server for a board: serves a board command's stdin/stdout on a TCP port.

``python -m embevo.hil.bridge [--listen [HOST:]PORT] [--cwd DIR] -- COMMAND...`` listens
on 127.0.0.1 unless told otherwise (port 0: any free port; the address is printed as
``listening on HOST:PORT``); each connection starts COMMAND (e.g. the MicroPython unix port
running a bundle's main.py, or a serial-to-stdio tool) and passes bytes both ways until
either side closes. Then ``embevo hil --tcp HOST:PORT`` talks to that board.
"""

from __future__ import annotations

import argparse
import contextlib
import socket
import subprocess
import sys
import threading


def _pump_out(child: subprocess.Popen, conn: socket.socket) -> None:
    assert child.stdout is not None
    try:
        for chunk in iter(lambda: child.stdout.read1(4096), b""):  # type: ignore[union-attr]
            conn.sendall(chunk)
    except OSError:
        pass
    finally:
        with contextlib.suppress(OSError):
            conn.shutdown(socket.SHUT_WR)


def serve_connection(conn: socket.socket, command: list[str], cwd: str | None) -> None:
    child = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, cwd=cwd)
    out = threading.Thread(target=_pump_out, args=(child, conn), daemon=True)
    out.start()
    assert child.stdin is not None
    try:
        while True:
            data = conn.recv(4096)
            if not data:
                break
            child.stdin.write(data)
            child.stdin.flush()
    except OSError:
        pass
    finally:
        with contextlib.suppress(OSError):
            child.stdin.close()
        try:
            child.wait(timeout=2.0)
        except subprocess.TimeoutExpired:
            child.kill()
            child.wait()
        out.join(timeout=2.0)
        conn.close()


def parse_address(text: str) -> tuple[str, int]:
    host, _, port = text.rpartition(":")
    if not port.isdigit():
        raise SystemExit(f"--listen: expected [HOST:]PORT, got {text!r}")
    return host or "127.0.0.1", int(port)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m embevo.hil.bridge", description=__doc__)
    parser.add_argument("--listen", default="127.0.0.1:0", help="[HOST:]PORT (127.0.0.1:0)")
    parser.add_argument("--cwd", default=None, help="folder to run the board command in")
    parser.add_argument("--once", action="store_true", help="serve one connection, then exit")
    parser.add_argument("command", nargs=argparse.REMAINDER, help="-- COMMAND...")
    args = parser.parse_args(argv)
    command = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not command:
        parser.error("needs the board command after --")
    host, port = parse_address(args.listen)
    server = socket.create_server((host, port))
    address, bound = server.getsockname()[:2]
    print(f"listening on {address}:{bound}", flush=True)
    try:
        while True:
            conn, _ = server.accept()
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            serve_connection(conn, command, args.cwd)
            if args.once:
                return 0
    except KeyboardInterrupt:
        return 130
    finally:
        server.close()


if __name__ == "__main__":
    sys.exit(main())
