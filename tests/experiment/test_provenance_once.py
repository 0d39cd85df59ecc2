"""The git commit an experiment records is read once per process, not once per experiment."""

import subprocess
from pathlib import Path

import pytest

from embevo.experiment import provenance


def test_the_git_commit_is_read_once_per_process(monkeypatch) -> None:
    if not (Path(provenance.__file__).resolve().parents[3] / ".git").exists():
        pytest.skip("embevo runs from a package here, not from a git checkout")
    calls = []
    real = subprocess.run

    def counted(*args, **kwargs):
        calls.append(args[0])
        return real(*args, **kwargs)

    monkeypatch.setattr(provenance.subprocess, "run", counted)
    provenance._git_commit.cache_clear()
    try:
        first = provenance._git_commit()
        assert len(calls) == 2  # its commit, whether it has changes
        assert provenance._git_commit() == first
        assert len(calls) == 2
    finally:
        provenance._git_commit.cache_clear()
