"""The docs stand alone: help() explains every parameter, and nothing cites a file users lack."""

import pydoc
import re
from pathlib import Path

import pytest

from embevo.core import MEDEA, MuPlusOneOnline, OnePlusOneOnline, RestartOnline

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("cls", [OnePlusOneOnline, RestartOnline, MuPlusOneOnline, MEDEA])
def test_help_explains_every_parameter(cls):
    text = pydoc.render_doc(cls, renderer=pydoc.plaintext)
    missing = [name for name in cls.param_names if not re.search(rf"\b{name}\b.*:", text)]
    assert not missing, f"help({cls.__name__}) does not explain {missing}"


def test_user_docs_do_not_cite_the_spec():
    files = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
    citing = [str(f.relative_to(ROOT)) for f in files if "SPEC" in f.read_text()]
    assert not citing, f"these cite the SPEC, which users do not have: {citing}"
    assert (ROOT / "docs" / "algorithms.md").is_file()
