"""The package graph stays top-down: no import cycle among experiment/'s modules (imports
inside functions included) and no import from experiment/ up into analysis/ or cli/; and a
worker or `embevo run` imports only what it uses (no figures', tables' or envs' library)."""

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


# What a worker and `embevo run` must not load: figures, tables, envs (numba itself imports
# scipy.linalg's BLAS, so the check is on scipy.stats, what the report's statistics load).
HEAVY = ("matplotlib", "scipy.stats", "pandas", "gymnasium")

TINY = (
    "from embevo.experiment.config import paper_config\n"
    "config = paper_config(name='tiny', runs=1, slots=4, recovery_steps=5,"
    " evaluation_steps=5, validation={'top': 2, 'steps': 5})\n"
)


def heavy_after(code: str, tmp_path: Path) -> list[str]:
    """The HEAVY modules loaded once `code` has run in a fresh interpreter."""
    import subprocess
    import sys

    report = f"import sys\nprint('|', *(m for m in {HEAVY!r} if m in sys.modules))\n"
    done = subprocess.run(
        [sys.executable, "-c", code + report],
        capture_output=True, text=True, check=True, cwd=tmp_path,
    )  # fmt: skip
    return done.stdout.splitlines()[-1].split()[1:]  # the last line: after what `code` prints


def test_a_worker_imports_no_figures_tables_or_envs(tmp_path):
    """A worker's task (run and validate; the parent summarises), as the pool sends it."""
    code = TINY + (
        "from embevo.experiment.sweep import Task, run_unsummarised\n"
        "run_unsummarised(Task(0, 1, 'e', config.to_dict()))\n"
    )
    assert heavy_after(code, tmp_path) == []


def test_embevo_run_imports_no_figures_tables_or_envs(tmp_path):
    """`embevo run` (its summary printed) up to its exit."""
    (tmp_path / "tiny.toml").write_text(
        'name = "tiny"\nruns = 1\nslots = 4\nrecovery_steps = 5\nevaluation_steps = 5\n'
        '[algorithms.online]\ntype = "online"\n[algorithms.restart]\ntype = "restart"\n'
    )
    code = (
        "from embevo.cli.main import main\nassert main(['run', 'tiny.toml', '--out', 'r']) == 0\n"
    )
    assert heavy_after(code, tmp_path) == []


def test_the_reports_statistics_load_no_scipy_stats(tmp_path):
    """A Mann-Whitney p, the claims' quantiles and a density (`analysis.light_stats`) leave
    scipy.stats unloaded; a small sample without ties loads it (SciPy's exact test), so the
    check can fail."""
    code = (
        "from embevo.analysis import claims, light_stats\n"
        "light_stats.mann_whitney_p([float(k) for k in range(10)], [k + 0.5 for k in range(12)])\n"
        "claims.quantile(0.95, 4), claims.quantile(0.95, None), claims.spending_levels([5], 10)\n"
        "light_stats.gaussian_density([1.0, 2.0, 4.0], [1.5, 3.0])\n"
    )
    assert "scipy.stats" not in heavy_after(code, tmp_path)
    exact = "light_stats.mann_whitney_p([0.5, 1.5], [1.0, 2.0])\n"
    assert "scipy.stats" in heavy_after(code + exact, tmp_path)


def test_the_check_sees_what_is_imported(tmp_path):
    """The two checks above can fail: a figure's or an env's module brings its library."""
    code = "import embevo.analysis.plots\nimport embevo.sim\nimport gymnasium\n"
    assert heavy_after(code, tmp_path) == ["matplotlib", "gymnasium"]
