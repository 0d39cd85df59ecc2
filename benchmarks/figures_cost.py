"""The CPU cost of each figure of `embevo reproduce`, redrawn from a finished reproduce folder.

Each repeat draws the reproduce's figures (the first seed's, the learning curves across the
seeds, the two claims' figures) into a temporary folder in a fresh interpreter, as a
reproduce draws them once per process, and reads each figure function's CPU time (the
trajectories' include their simulation and its kernels' loading). Prints per figure the
median CPU over the repeats, the total and matplotlib's import apart, with the load and the
core count.

`--base COMMIT` draws with that revision's `src/` too (exported as by reproduce_time.py),
the two interleaved repeat by repeat, and prints the ratio new / base per figure and each
figure's count of pixels that differ between the two revisions' PNGs (and whether the files
are byte for byte the same).
Usage: python benchmarks/figures_cost.py DIR [--repeats 5] [--base COMMIT]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from reproduce_time import export  # noqa: E402


def child(source: Path, out: Path) -> None:
    """Draw the figures of reproduce folder `source` into `out`; print each one's CPU."""
    start = time.process_time()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot  # noqa: F401

    imported = time.process_time() - start
    from embevo.analysis import claim_figures, learning_curves, plots
    from embevo.analysis.report import plan_pair
    from embevo.experiment.store import Store

    times: dict[str, float] = {}

    def timed(module, name: str) -> None:
        function = getattr(module, name)

        def wrapper(*args, **kwargs):
            began = time.process_time()
            made = function(*args, **kwargs)
            key = name if made is None else Path(made).name
            times[key] = times.get(key, 0.0) + time.process_time() - began
            return made

        setattr(module, name, wrapper)

    for name in ("dynamics_figure", "validation_density_figure", "trajectory_figure"):
        timed(plots, name)
    timed(learning_curves, "experiment_figure")
    for name in ("ratio_figure", "forest_figure"):
        timed(claim_figures, name)
    timed(learning_curves, "seeds_figure")
    report = json.loads((source / "report.json").read_text())
    plan = json.loads((source / "plan.json").read_text())
    seeds = report["seeds"]

    def claim(name: str) -> dict:
        per_seed = [s["claims"][name] for s in report["per_seed"]]
        return {**report["claims"][name], "per_seed": per_seed}

    began = time.process_time()
    with Store(source / f"seed-{seeds[0]}") as store:
        plots.all_figures(store, out)
    folders = {seed: source / f"seed-{seed}" for seed in seeds}
    learning_curves.seeds_figure(folders, out / "learning-curves-seeds.png")
    pair = plan_pair(plan)
    claim_figures.ratio_figure(
        seeds, claim("larger_hall_of_fame"), out / "ratio-per-seed.png", pair
    )
    claim_figures.forest_figure(
        seeds, claim("no_validation_loss"), out / "validation-effect-forest.png", pair
    )
    times["total"] = time.process_time() - began
    times["matplotlib import"] = imported
    print(json.dumps(times))


def once(source: Path, out: Path, src: Path | None) -> dict[str, float]:
    """One fresh interpreter's figure CPU times; `src`: the package folder to run."""
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = str(src)
    command = [sys.executable, __file__, str(source), "--child", str(out)]
    done = subprocess.run(command, capture_output=True, text=True, check=True, env=env)
    return json.loads(done.stdout.strip().splitlines()[-1])


def pixels_differing(a: Path, b: Path) -> str:
    """How many pixels differ between two PNGs (and whether the files are the same)."""
    import numpy as np
    from PIL import Image

    if not b.exists():
        return "missing"
    x, y = np.asarray(Image.open(a)), np.asarray(Image.open(b))
    if x.shape != y.shape:
        return f"sizes differ: {x.shape} and {y.shape}"
    same = "same file" if a.read_bytes() == b.read_bytes() else "files differ"
    return f"{int((x != y).any(axis=-1).sum())} pixels differ, {same}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path, help="a finished `embevo reproduce` folder")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--base", metavar="COMMIT", help="draw with this revision too")
    parser.add_argument("--child", metavar="OUT", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(args.folder, Path(args.child))
        return
    print(f"cores {len(os.sched_getaffinity(0))}; figures of {args.folder}")
    with tempfile.TemporaryDirectory() as tmp:
        sides: dict[str, Path | None] = {"new": None}
        if args.base:
            sides = {"base": export(args.base, Path(tmp)), "new": None}
        runs: dict[str, list[dict[str, float]]] = {side: [] for side in sides}
        load = os.getloadavg()[0]
        for _ in range(args.repeats):
            for side, src in sides.items():
                runs[side].append(once(args.folder, Path(tmp) / side, src))
        print(f"load {load:.1f} -> {os.getloadavg()[0]:.1f}; median CPU s over {args.repeats}")
        names = list(runs["new"][0])
        print(f"{'figure':32s}" + "".join(f"{side:>9s}" for side in sides))
        for name in names:
            medians = {s: statistics.median(r[name] for r in runs[s]) for s in sides}
            row = f"{name:32s}" + "".join(f"{medians[s]:9.3f}" for s in sides)
            if args.base:
                row += f"  new / base {medians['new'] / medians['base']:.2f}"
                png = Path(tmp) / "base" / name
                if png.suffix == ".png":
                    row += f"  ({pixels_differing(png, Path(tmp) / 'new' / name)})"
            print(row)


if __name__ == "__main__":
    main()
