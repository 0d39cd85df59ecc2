"""The Thymio's sensors in Aseba Playground and in embevo's simulator, at known distances.

Places Thymios in Aseba Playground facing a wall (and backing onto one) at known distances,
reads their `prox.horizontal` (median of `--reads` reads each), maps them to readings with
`embevo.thymio.model.ThymioModel`, and sets the simulator's `thymio` preset at the same
distances from a wall. Writes `thymio-sensors.json` (every number) and `thymio-sensors.png`
(readings against distance, per sensor, both simulators), and prints a table. Then times
the link: the round trip of a read, and the control rate `embevo thymio` reaches at a few
asked rates.

    python benchmarks/thymio_sensors.py --out runs/thymio-bench

Needs asebaplayground and xvfb-run (Debian: apt-get install aseba xvfb) and thymiodirect.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from embevo.sim import BatchWorld, get_robot
from embevo.sim.arena import parse_toml_arena
from embevo.thymio.link import ThymioLink
from embevo.thymio.model import ThymioModel
from embevo.thymio.playground import Playground, free_ports

DISTANCES_CM = [0.5, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 13.5, 14, 15, 16]
FRONT_EDGE_CM = 8.0  # Playground's Thymio: the body's front 8 cm ahead of the wheel axis
REAR_EDGE_CM = 3.0  # and its back 3 cm behind it
WALL_X_CM = 200.0  # the wall's face
SPACING_CM = 30.0


def playground_world(facing: str, ports: list[int]) -> str:
    height = SPACING_CM * (len(ports) + 1)
    lines = [
        "<!DOCTYPE aseba-playground>",
        "<aseba-playground>",
        f'<world w="{WALL_X_CM + 20}" h="{height}"/>',
        f'<wall x="{WALL_X_CM + 1}" y="{height / 2}" l1="2" l2="{height - 4}" h="10"/>',
    ]
    for k, (d, port) in enumerate(zip(DISTANCES_CM, ports, strict=True)):
        if facing == "front":
            x, angle = WALL_X_CM - FRONT_EDGE_CM - d, 0.0
        else:
            x, angle = WALL_X_CM - REAR_EDGE_CM - d, math.pi
        lines.append(
            f'<robot type="thymio2" x="{x}" y="{SPACING_CM * (k + 1)}" angle="{angle}"'
            f' port="{port}" name="d{k}"/>'
        )
    lines.append("</aseba-playground>")
    return "\n".join(lines) + "\n"


def measure_playground(folder: Path, reads: int) -> dict[str, list[list[float]]]:
    """Median prox.horizontal per distance, facing the wall and backing onto it."""
    out: dict[str, list[list[float]]] = {}
    for facing in ("front", "rear"):
        ports = free_ports(len(DISTANCES_CM))
        sim = Playground(folder / facing, ports, xml=playground_world(facing, ports))
        try:
            time.sleep(2.0)
            rows = []
            for k in range(len(DISTANCES_CM)):
                link = ThymioLink.tcp(sim.address(k)).open(control=False)
                try:
                    values = [link.read().prox for _ in range(reads)]
                finally:
                    link.close()
                rows.append([statistics.median(v[j] for v in values) for j in range(7)])
                time.sleep(0.2)
            out[facing] = rows
        finally:
            sim.stop()
    return out


def simulate(facing: str) -> list[list[float]]:
    """embevo's thymio preset at the same distances (from its disc's rim) from a wall."""
    robot = get_robot("thymio")
    arena = parse_toml_arena(
        "boundary = [[-1, -1], [3, -1], [3, 1], [-1, 1], [-1, -1]]\n"
        f"walls = [[[{WALL_X_CM / 100}, -0.9], [{WALL_X_CM / 100}, 0.9]]]\n"
        "[poses]\nstart = [0, 0, 0]\n",
        "<thymio benchmark arena>",
    )
    poses = []
    for d in DISTANCES_CM:
        x = WALL_X_CM / 100 - robot.radius - d / 100
        poses.append([x, 0.0, 0.0 if facing == "front" else math.pi])
    world = BatchWorld(arena, robot, len(poses))
    return world.reset(np.array(poses)).tolist()


def time_link(folder: Path, rates: list[float], steps: int) -> dict[str, object]:
    """Reads back to back, then a 1-slot run at each asked rate: the rate it reaches and
    its median round trip."""
    import subprocess

    ports = free_ports(1)
    sim = Playground(folder / "rate", ports)
    try:
        time.sleep(2.0)
        link = ThymioLink.tcp(sim.address()).open(control=False)
        try:
            for _ in range(100):
                link.read()
            rtt = link.round_trips
        finally:
            link.close()
        reached = {}
        for rate in rates:
            time.sleep(1.0)
            half = steps // 2
            done = subprocess.run(
                [sys.executable, "-m", "embevo.cli.main", "thymio", "--tcp", sim.address(),
                 "--slots", "1", "--recovery-steps", str(half), "--evaluation-steps",
                 str(steps - half), "--rate", str(rate), "--quiet"],
                capture_output=True, text=True, check=True,
            )  # fmt: skip
            line = next(x for x in done.stdout.splitlines() if "control steps in" in x)
            reached[str(rate)] = {
                "steps_per_second": float(line.split("(")[1].split(" steps/s")[0]),
                "round_trip_ms_median": float(line.split("round trip ")[1].split(" ms")[0]),
            }
        return {
            # Reads back to back: Playground answers at once while busy; in a control loop
            # (idle between steps) a read waits for its next tick: see reached[...].
            "back_to_back_round_trip_ms": {
                "median": 1000 * statistics.median(rtt),
                "p90": 1000 * float(np.percentile(rtt, 90)),
                "max": 1000 * max(rtt),
            },
            "control_loop": reached,
        }
    finally:
        sim.stop()


def figure(data: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    names = ["0 (40°)", "1 (20°)", "2 (0°)", "3 (-20°)", "4 (-40°)", "5 (rear L)", "6 (rear R)"]
    colours = plt.cm.viridis(np.linspace(0, 0.9, 5))
    for ax, facing, sensors in ((axes[0], "front", range(5)), (axes[1], "rear", (5, 6))):
        for n, j in enumerate(sensors):
            colour = colours[n % 5] if facing == "front" else ("tab:red", "tab:blue")[n]
            sim = [row[j] for row in data["simulator"][facing]]
            pg = [row[j] for row in data["playground_readings"][facing]]
            ax.plot(DISTANCES_CM, sim, "-", color=colour, label=f"embevo {names[j]}")
            ax.plot(DISTANCES_CM, pg, "o", color=colour, ms=4, label=f"Playground {names[j]}")
        ax.set_title(f"wall {'ahead' if facing == 'front' else 'behind'}")
        ax.set_xlabel("distance from the body to the wall (cm)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    axes[0].set_ylabel("reading (1 = nothing in range)")
    fig.suptitle("Thymio: embevo's thymio preset (lines) vs Aseba Playground mapped (dots)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default="runs/thymio-bench")
    parser.add_argument("--reads", type=int, default=40)
    parser.add_argument("--rates", default="10,20,30,40")
    parser.add_argument("--steps", type=int, default=100, help="steps per timed run")
    parser.add_argument(
        "--reuse", action="store_true", help="take Playground's readings from --out's JSON"
    )
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    model = ThymioModel()
    simulated = {f: simulate(f) for f in ("front", "rear")}
    saved = out / "thymio-sensors.json"
    if args.reuse and saved.exists():  # Playground's readings of an earlier measurement
        prox = json.loads(saved.read_text())["playground_prox"]
    else:
        prox = measure_playground(out / "playground", args.reads)
        saved.write_text(json.dumps({"playground_prox": prox}))
    data = {
        "distances_cm": DISTANCES_CM,
        "playground_prox": prox,
        "playground_readings": {f: [model.readings(r) for r in rows] for f, rows in prox.items()},
        "simulator": simulated,
    }
    data["link"] = time_link(
        out / "playground", [float(r) for r in args.rates.split(",")], args.steps
    )
    (out / "thymio-sensors.json").write_text(json.dumps(data, indent=1))
    figure(data, out / "thymio-sensors.png")
    print("distance cm | front sensors 0..4: embevo / Playground | rear 5, 6")
    for i, d in enumerate(DISTANCES_CM):
        sim, pg = data["simulator"]["front"][i], data["playground_readings"]["front"][i]
        rsim, rpg = data["simulator"]["rear"][i], data["playground_readings"]["rear"][i]
        front = "  ".join(f"{sim[j]:.2f}/{pg[j]:.2f}" for j in range(5))
        rear = "  ".join(f"{rsim[j]:.2f}/{rpg[j]:.2f}" for j in (5, 6))
        print(f"{d:5.1f} | {front} | {rear}")
    print(json.dumps(data["link"], indent=1))
    print(f"wrote {out / 'thymio-sensors.json'} and {out / 'thymio-sensors.png'}")


if __name__ == "__main__":
    main()
