from pathlib import Path

import pytest


@pytest.fixture(autouse=True)
def plugin_folder(monkeypatch):
    """tests/contract on the import path, for `plugin_algos`."""
    monkeypatch.syspath_prepend(str(Path(__file__).parent))
