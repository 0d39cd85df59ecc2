"""Every shipped task passes the checks a config's user task gets (`load_task` builds a
shipped one without them)."""

import sys

import pytest

from embevo.experiment import contract_check
from embevo.parameters import BUILTIN_TASKS
from embevo.sim.tasks import get_task


@pytest.mark.parametrize("name", BUILTIN_TASKS)
def test_each_shipped_task_has_the_task_types_attributes_and_a_range(name) -> None:
    task = get_task(name)
    contract_check._check_task_attributes(task)
    lo, hi = contract_check._task_range(task, 60)
    assert lo <= hi
    assert type(contract_check.load_task(name)) is type(task)


def test_reading_the_paper_config_loads_no_kernels() -> None:
    import subprocess

    code = (
        "import sys; from embevo.experiment.config import paper_config; paper_config();"
        "print('embevo.sim.kernels' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
