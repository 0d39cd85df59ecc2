"""`embevo firmware`: the folder to copy onto a MicroPython board.

Layout (copy it to the board's root, e.g. ``mpremote cp -r DIR/. :``)::

    main.py                 the board side of the HIL protocol on stdin/stdout (USB serial)
    robot.py                a template running the same adapter on a real robot, no host
    embevo/__init__.py      a one-line package stub (see PACKAGE_STUB)
    embevo/core/*.py        the on-board core (``*.mpy`` with --mpy, compiled by mpy-cross),
                            its __init__ included: ``from embevo.core import RestartOnline``
                            works on the board as on CPython

With --mpy the HIL board itself is precompiled too (``hil_board.mpy``) and ``main.py`` is a
one-line ``import hil_board``: a board then never compiles anything, which spares the heap.
mpy-cross runs with -O3, which leaves line numbers out of tracebacks: 1 KB less heap.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

from embevo.errors import EmbevoError

HERE = Path(__file__).resolve().parent
PACKAGE = HERE.parent
BOARD_MAIN = HERE / "board_main.py"
ROBOT_TEMPLATE = HERE / "robot_template.py"
# The `embevo` package's __init__ on a board: the real one (the version, the CLI's names)
# costs a board heap for names it does not need. `embevo.core`'s own __init__ (its lazy
# names) is shipped as it is, so that the README's `from embevo.core import ...` runs there.
PACKAGE_STUB = "# embevo on a board: the core is embevo.core.\n"


def mpy_cross_path() -> Path:
    path = Path(sys.executable).parent / "mpy-cross"
    if path.exists():
        return path
    found = shutil.which("mpy-cross")
    if found:
        return Path(found)
    raise EmbevoError("--mpy needs mpy-cross (pip install mpy-cross)")


def compile_mpy(source: Path, target: Path, mpy_cross: Path) -> None:
    result = subprocess.run(
        [str(mpy_cross), "-O3", "-o", str(target), str(source)], capture_output=True, text=True
    )
    if result.returncode != 0:
        raise EmbevoError(f"mpy-cross rejects {source.name}: {result.stderr.strip()}")


def core_files() -> list[Path]:
    """The core's modules, its __init__ included."""
    return sorted((PACKAGE / "core").glob("*.py"))


def write_bundle(out: str | Path, *, mpy: bool = False) -> list[Path]:
    """Write the board folder to `out`; returns the files written."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise EmbevoError(f"--out: {out} is a file, expected a folder")
    (out / "embevo" / "core").mkdir(parents=True, exist_ok=True)
    mpy_cross = mpy_cross_path() if mpy else None
    written = []
    stub = out / "embevo" / "__init__.py"
    stub.write_text(PACKAGE_STUB)
    if (out / "embevo" / "__init__.mpy").exists():
        (out / "embevo" / "__init__.mpy").unlink()
    written.append(stub)
    for source in core_files():
        target = out / source.relative_to(PACKAGE.parent)
        stale = target.with_suffix(".py" if mpy else ".mpy")
        if stale.exists():
            stale.unlink()
        if mpy_cross is not None:
            target = target.with_suffix(".mpy")
            compile_mpy(source, target, mpy_cross)
        else:
            shutil.copyfile(source, target)
        written.append(target)
    if mpy_cross is not None:
        compile_mpy(BOARD_MAIN, out / "hil_board.mpy", mpy_cross)
        (out / "main.py").write_text("import hil_board  # noqa: F401 (runs the HIL board)\n")
        written += [out / "hil_board.mpy", out / "main.py"]
    else:
        stale = out / "hil_board.mpy"
        if stale.exists():
            stale.unlink()
        shutil.copyfile(BOARD_MAIN, out / "main.py")
        written.append(out / "main.py")
    shutil.copyfile(ROBOT_TEMPLATE, out / "robot.py")
    written.append(out / "robot.py")
    return written


def bundle_size(files: list[Path]) -> int:
    return sum(p.stat().st_size for p in files)
