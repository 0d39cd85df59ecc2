"""Where the code a config names comes from: installed packages and folders the user names.

A config may name code of its own as "module:attribute" (an algorithm `type`, a
`fitness`); importing a module runs it. So that opening someone else's config or results
folder never runs code unasked, embevo imports such a module only

- from the interpreter's path *without the working folder* (installed packages,
  `PYTHONPATH`, and the folder of a script run as `python my_script.py`, whose code the user
  runs already), or
- from the folders the user names: `--plugins DIR` (repeatable) or the environment
  variable `EMBEVO_PLUGINS` (folders separated by `os.pathsep`).

Never from the working folder, a config's folder or a results folder unless they are
named so. `--plugins` sets the variable, so that worker processes (and a local Ray) that
the command starts follow the same rule. The commands that only read results import
nothing (`embevo.experiment.config.validate(..., load_code=False)`); those that must run the
code (validating with a fitness of one's own) refuse, naming the module and how to allow it.
"""

from __future__ import annotations

import importlib
import os
import sys
import traceback
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from embevo.errors import EmbevoError

ENV = "EMBEVO_PLUGINS"
HOW = f"--plugins DIR or {ENV}=DIR"  # how to allow a folder, as the messages say it


def allowed_folders() -> list[str]:
    """The folders named with --plugins or EMBEVO_PLUGINS, absolute, in their order."""
    return [os.path.abspath(p) for p in os.environ.get(ENV, "").split(os.pathsep) if p]


def allow(folders: list[str]) -> None:
    """Allow `folders` (from --plugins) for this process and the ones it starts; a folder
    that does not exist is refused."""
    for folder in folders:
        if not Path(folder).is_dir():
            raise EmbevoError(f"--plugins {folder}: no such folder")
    named = [os.path.abspath(f) for f in folders]
    joined = [*named, *(f for f in allowed_folders() if f not in named)]
    if joined:
        os.environ[ENV] = os.pathsep.join(joined)


def _same(a: str, b: str) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def _script_folder() -> list[str]:
    """The folder of the script Python runs (`python my_script.py`), whose code already runs
    by the user's choice; none for embevo's own command and `python -c`."""
    path = getattr(sys.modules.get("__main__"), "__file__", None)
    if not path or Path(path).resolve().is_relative_to(Path(__file__).resolve().parent):
        return []
    return [os.path.dirname(os.path.abspath(path))]


def _search_path() -> list[str]:
    """sys.path without the working folder (unless it is named, or a script run from it),
    then the named folders."""
    allowed = allowed_folders()
    chosen = allowed + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
    chosen += _script_folder()
    here = os.getcwd()

    def unasked(entry: str) -> bool:
        if entry in ("", "."):
            entry = here
        return _same(entry, here) and not any(_same(entry, c) for c in chosen)

    kept = [p for p in sys.path if not unasked(p)]
    return kept + [p for p in allowed if p not in kept]


@contextmanager
def _plugin_path() -> Iterator[None]:
    saved = list(sys.path)
    sys.path[:] = _search_path()
    importlib.invalidate_caches()
    try:
        yield
    finally:
        sys.path[:] = saved


def where_raised(error: BaseException) -> str:
    """` (file.py:line)` of the innermost frame of `error`, to point at the user's code."""
    frames = traceback.extract_tb(error.__traceback__)
    if not frames:
        return ""
    last = frames[-1]
    return f" (at {os.path.basename(last.filename)}:{last.lineno})"


def _found_unallowed(module_name: str, places: list[str]) -> str | None:
    """The first folder of `places` that holds the module's file or package, if any."""
    top = module_name.split(".")[0]
    for place in places:
        folder = Path(place)
        if (folder / f"{top}.py").is_file() or (folder / top / "__init__.py").is_file():
            return str(folder)
    return None


_near: list[str] = []  # folders a command read (a config's, a results folder)


def look_near(folder: str | Path) -> None:
    """Remember a folder this command reads: a module found there but not allowed is named
    with it in the refusal (it is not imported)."""
    if str(folder) not in _near:
        _near.append(str(folder))


def import_object(spec: str, what: str, expected: str) -> Any:
    """The attribute that `spec` ("module:attribute") names, imported under the rule above
    (None if the module lacks it). `what` starts the messages (e.g. "type 'x:Y'");
    `expected` says what a malformed spec should be."""
    module_name, _, attribute = spec.partition(":")
    if not module_name or not attribute:
        raise EmbevoError(f"{what}: expected {expected}")
    try:
        with _plugin_path():
            module = importlib.import_module(module_name)
    except ModuleNotFoundError as error:
        if error.name is not None and module_name.startswith(error.name):
            folder = _found_unallowed(module_name, [os.getcwd(), *_near])
            if folder is not None:
                raise EmbevoError(
                    f"{what}: module {module_name!r} is in {folder}, a folder embevo imports"
                    f" code from only when named (it runs the module): if you trust it, give"
                    f" --plugins {folder} or set {ENV}={folder}"
                ) from None
            raise EmbevoError(
                f"{what}: no module named {module_name!r} (it must be installed, on"
                f" PYTHONPATH, or in a folder named with {HOW})"
            ) from None
        raise EmbevoError(
            f"{what}: importing {module_name!r} failed: {error}{where_raised(error)}"
        ) from None
    except Exception as error:  # the user's module itself is broken: say where
        raise EmbevoError(
            f"{what}: importing {module_name!r} raised"
            f" {type(error).__name__}: {error}{where_raised(error)}"
        ) from None
    return getattr(module, attribute, None)
