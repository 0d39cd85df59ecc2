"""A set's workers can be started before its tasks are known (`sweep.start_pool`); a pool
the tasks turn out not to need is shut down at once."""

import json

from embevo.experiment import sweep


class Pool:
    """What run_tasks does to the pool it is given."""

    def __init__(self) -> None:
        self.shut: list[tuple[bool, bool]] = []

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        self.shut.append((wait, cancel_futures))


def _finished(tmp_path, seed: int) -> sweep.Task:
    folder = tmp_path / f"seed-{seed}"
    folder.mkdir()
    (folder / sweep.SUMMARY).write_text(json.dumps({"seed": seed}))
    return sweep.Task(cell=0, seed=seed, folder=str(folder), config={})


def test_a_pool_given_for_finished_tasks_is_shut_down_without_waiting(tmp_path) -> None:
    pool = Pool()
    tasks = [_finished(tmp_path, 1), _finished(tmp_path, 2)]
    ran = list(sweep.run_tasks(tasks, dict, jobs=2, backend="local", pool=pool))
    assert ran == [(0, {"seed": 1}), (1, {"seed": 2})]
    assert pool.shut == [(False, True)]


def test_a_started_pool_runs_its_workers_first_call(tmp_path) -> None:
    pool = sweep.start_pool(1)
    try:
        assert len(pool._processes) == 1  # started now, not at the first task
        assert pool.submit(sweep.has_summary, _finished(tmp_path, 3)).result(timeout=60)
    finally:
        pool.shutdown()
