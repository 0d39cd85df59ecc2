"""What an experiment records at its creation so that it can be judged later, anywhere:
the arena's content and digest (not only its path), embevo's version and git commit (when
run from a checkout), the Python, numpy and numba versions, and the command line.

`experiment_arena` loads the arena an experiment ran on: its stored copy, whatever the
current folder; when the file at the recorded path has changed since, the stored copy is
used and a one-line notice says so (the file's new content never judges an old run).
"""

from __future__ import annotations

import functools
import hashlib
import platform
import subprocess
import sys
from pathlib import Path
from typing import Any

from embevo.errors import EmbevoError

META_KEY = "provenance"


def _arena_source(name: str) -> tuple[str | None, str, str]:
    """(absolute path or None for a shipped arena, content, suffix) of a config's arena."""
    from importlib import resources

    path = Path(name)
    if path.suffix in (".toml", ".txt") or path.exists():
        return str(path.resolve()), path.read_text(encoding="utf-8"), path.suffix
    folder = resources.files("embevo.sim") / "arenas"
    for suffix in (".toml", ".txt"):
        entry = folder / f"{name}{suffix}"
        if entry.is_file():
            return None, entry.read_text(encoding="utf-8"), suffix
    raise EmbevoError(f"arena {name!r}: not found")


@functools.cache
def _git_commit() -> str | None:
    """The commit of the checkout embevo runs from (None when installed from a package);
    read once per process (two git commands, 5 ms: each experiment records it)."""
    root = Path(__file__).resolve().parents[3]
    if not (root / ".git").exists():
        return None
    try:
        out = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        )
        dirty = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() + ("+changes" if dirty.stdout.strip() else "")


def record(config: Any) -> dict[str, Any]:
    """The provenance of an experiment about to be created from `config`."""
    import numba
    import numpy

    from embevo import __version__

    path, content, suffix = _arena_source(config["arena"])
    return {
        "arena": {
            "name": config["arena"],
            "path": path,
            "suffix": suffix,
            "content": content,
            "sha256": hashlib.sha256(content.encode("utf-8")).hexdigest(),
        },
        "embevo_version": __version__,
        "git_commit": _git_commit(),
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "numba": numba.__version__,
        "command_line": list(sys.argv),
    }


def experiment_arena(store: Any, notice: Any = None) -> Any:
    """The arena the experiment ran on: its stored copy when it has one (else the config's
    arena as found now). `notice(text)` is told when the file at the path has changed."""
    from embevo.sim.arena import _load_text, load_arena

    config = store.config()
    stored = (store.get_meta(META_KEY) or {}).get("arena")
    if not isinstance(stored, dict) or "content" not in stored:
        return load_arena(config["arena"])
    if stored.get("path") is not None and notice is not None:
        try:
            now = Path(stored["path"]).read_text(encoding="utf-8")
        except OSError:
            now = None
        if now is not None and hashlib.sha256(now.encode()).hexdigest() != stored["sha256"]:
            notice(
                f"arena {stored['path']} has changed since the run; using the copy stored in "
                f"{store.path}"
            )
    return _load_text(stored["content"], stored["suffix"], display=stored["name"])
