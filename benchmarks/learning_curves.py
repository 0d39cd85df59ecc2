"""Learning curves of a long run: wall time and peak memory of `learning-curves.png`
beside those of today's dynamics figure, on the same database.

    .venv/bin/python benchmarks/learning_curves.py DIR [--repeat 5]

DIR is an experiment folder, e.g. the 1,000,000-slot one that
`embevo run examples/paper.toml --set runs=1 --set slots=1000000 --out DIR` makes (two
runs of a million slots; `--set recovery_steps=2 --set evaluation_steps=3` makes the same
database shape quicker). Each measurement is a fresh process (imports excluded from the
time): the median over `--repeat` of the seconds to draw the figure, and the process's
peak resident memory. The two figures alternate, so that a busy machine weighs on both
alike: compare their ratio. The load average is printed with the numbers.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys

CHILD = """
import json, resource, sys, tempfile, time
from pathlib import Path
from embevo.analysis import learning_curves, plots
from embevo.experiment.store import Store
folder, which = sys.argv[1], sys.argv[2]
out = Path(tempfile.mkdtemp())
with Store(folder) as store:
    label = list(store.config().algorithms)[0]
    start = time.perf_counter()
    if which == "learning-curves":
        learning_curves.experiment_figure(store, out)
    else:
        plots.dynamics_figure(store, label, out / "dynamics.png")
    seconds = time.perf_counter() - start
    slots = store.db.execute("SELECT MAX(slots_done) FROM runs").fetchone()[0]
    runs = len(store.runs())
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps({"seconds": seconds, "peak_mb": peak, "slots": slots, "runs": runs}))
"""


def measure(folder: str, which: str) -> dict:
    result = subprocess.run(
        [sys.executable, "-c", CHILD, folder, which], capture_output=True, text=True, check=True
    )
    return json.loads(result.stdout)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dir")
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    rows: dict[str, list[dict]] = {"learning-curves": [], "dynamics": []}
    load = os.getloadavg()[0]
    for _ in range(args.repeat):
        for which in rows:
            rows[which].append(measure(args.dir, which))
    first = rows["learning-curves"][0]
    print(
        f"{first['runs']} runs of {first['slots']:,} slots; {os.cpu_count()} CPUs, load average"
        f" {load:.2f} -> {os.getloadavg()[0]:.2f}; median of {args.repeat}"
    )
    seconds = {w: statistics.median(r["seconds"] for r in v) for w, v in rows.items()}
    for which, values in rows.items():
        peak = statistics.median(r["peak_mb"] for r in values)
        print(f"  {which:<16} {seconds[which]:6.2f} s   peak {peak:6.0f} MB")
    print(
        f"  ratio learning-curves / dynamics: {seconds['learning-curves'] / seconds['dynamics']:.2f}"
    )


if __name__ == "__main__":
    main()
