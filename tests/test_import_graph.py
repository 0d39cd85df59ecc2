"""The package graph stays top-down: no import cycle among experiment/'s modules (imports
inside functions included) and no import from experiment/ up into analysis/ or cli/."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parent.parent / "benchmarks" / "import_graph.py"


@pytest.fixture(scope="module")
def graph_module():
    spec = importlib.util.spec_from_file_location("import_graph", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_experiment_has_no_import_cycle(graph_module):
    assert graph_module.cycles(graph_module.graph("experiment")) == []


def test_experiment_imports_nothing_above_it(graph_module):
    edges = graph_module.graph("experiment")
    up = graph_module.upward(edges, ("embevo.analysis", "embevo.cli"))
    assert list(up) == []


def test_a_cycle_and_an_upward_import_are_found(graph_module):
    """The checks above can fail: a cycle hidden in a function-local import is seen."""
    edges = {"a": {"b"}, "b": {"c"}, "c": {"a", "embevo.analysis.report"}, "d": {"a"}}
    assert graph_module.cycles(edges) == [["a", "b", "c"]]
    assert graph_module.upward(edges, ("embevo.analysis",)) == [("c", "embevo.analysis.report")]


def test_function_local_imports_count(graph_module, tmp_path):
    source = tmp_path / "m.py"
    source.write_text("def f():\n    from embevo.experiment import runner\n    import embevo.sim\n")
    found = graph_module.module_imports(source, "experiment")
    assert {"embevo.experiment.runner", "embevo.sim"} <= found
