"""`embevo thymio`'s bad input and dead links: one clear line, exit status 2, nothing made."""

import socket
import threading

import pytest

from embevo.cli.main import main
from embevo.thymio.link import ThymioLink, ThymioLinkError


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--tcp", "h:1", "--rate", "0"], "--rate must be a finite number > 0"),
        (["--tcp", "h:1", "--watchdog", "nan"], "--watchdog must be a finite number > 0"),
        (["--tcp", "h:1", "--slots", "0"], "--slots must be >= 1"),
        (["--tcp", "h:1", "--recovery-steps", "-1"], "--recovery-steps must be >= 0"),
        (["--tcp", "h:1", "--timeout", "0"], "--timeout must be > 0"),
        (["--tcp", "nonsense"], "--tcp: expected HOST:PORT, got 'nonsense'"),
    ],
)
def test_bad_options_are_one_clear_line(argv, message, tmp_path, capsys):
    assert main(["thymio", *argv, "--out", str(tmp_path / "x"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert not (tmp_path / "x").exists()


def test_a_config_of_another_robot_is_refused(tmp_path, capsys):
    config = tmp_path / "exp.toml"
    config.write_text("slots = 5\n[algorithms.a]\ntype = 'restart'\n")
    assert main(["thymio", str(config), "--tcp", "h:1", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert "key 'robot' is 'paper-sim': `embevo thymio` drives a Thymio II" in err
    assert err.count("\n") == 1 and not (tmp_path / "x").exists()


def test_resume_refuses_run_options_and_folders_without_a_thymio_run(tmp_path, capsys):
    assert main(["thymio", "--tcp", "h:1", "--resume", str(tmp_path), "--slots", "3"]) == 2
    assert "drop --slots" in capsys.readouterr().err
    assert main(["thymio", "--tcp", "h:1", "--resume", str(tmp_path)]) == 2
    assert "no experiment here" in capsys.readouterr().err


def test_a_refused_connection_leaves_no_folder(tmp_path, capsys):
    pytest.importorskip("thymiodirect")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # closed again: nobody listens there
    out = tmp_path / "never"
    assert main(["thymio", "--tcp", f"127.0.0.1:{port}", "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert f"cannot connect to 127.0.0.1:{port}" in err and "Traceback" not in err
    assert not out.exists()


def test_a_silent_peer_is_no_thymio():
    pytest.importorskip("thymiodirect")
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(1)
    accepted = []
    threading.Thread(target=lambda: accepted.append(server.accept()), daemon=True).start()
    link = ThymioLink.tcp(f"127.0.0.1:{server.getsockname()[1]}", connect_timeout=0.5)
    try:
        with pytest.raises(ThymioLinkError, match="no Thymio answered at tcp 127.0.0.1"):
            link.open()
    finally:
        link.close()
        server.close()
