"""The floor of a robot-step across SIMD lanes: how far vectorising the kernels could go.

    .venv/bin/python benchmarks/vector_floor.py --repeats 7

``embevo.sim.floor.scalar_floor`` does the work a robot-step cannot do without, one step
after the other, with the standard maths library. :func:`lane_floor` does the same work on
8 robot-steps at once, each loop over the lanes without branches (selected values), the
sines, cosines and tanh by branch-free polynomials (as a vector maths library computes
them: their last bits differ from the standard library's, so a kernel built on them would
no longer give bit-identical results). Printed: ns per robot-step of each (CPU time, median
of the repeats, interleaved), the load average, how many of the lane kernel's divisions
the compiler made vector instructions (``vdivpd``) rather than scalar ones (``vdivsd``), and
the transcendentals alone: a sin/cos pair and a tanh of the standard library against the
polynomials in a loop that LLVM does make vector code of (how many results differ, by how
much), and what the floor would cost with the lanes' ones.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import time

import numpy as np
from numba import njit

from embevo.sim.bench import floor_inputs
from embevo.sim.floor import scalar_floor
from embevo.sim.kernels import borrow

LANES = 8  # robots per vector: an AVX-512 register of doubles (two AVX2 ones)
_PIO2_HI = 1.5707963267341256  # pi / 2 in two parts (Cody-Waite reduction)
_PIO2_LO = 6.077100506506192e-11
_LN2 = 0.6931471805599453
_HALVINGS = (0.5, 0.25, 2.0**-4, 2.0**-8, 2.0**-16, 2.0**-32)  # 2^-(2^bit)


@njit(inline="always", error_model="numpy", fastmath=True)
def _sincos(a: float) -> tuple[float, float]:
    """sin and cos without branches (a vector library's way: quadrant, polynomials of the
    reduced angle, selections), good to about 1e-16 for the angles of a robot-step."""
    q = math.floor(a * (2.0 / math.pi) + 0.5)
    r = (a - q * _PIO2_HI) - q * _PIO2_LO
    z = r * r
    sin_r = r + r * z * (
        -1.66666666666666324348e-01
        + z
        * (
            8.33333333332248946124e-03
            + z
            * (
                -1.98412698298579493134e-04
                + z
                * (
                    2.75573137070700676789e-06
                    + z * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10)
                )
            )
        )
    )
    cos_r = (
        1.0
        - 0.5 * z
        + z
        * z
        * (
            4.16666666666666019037e-02
            + z
            * (
                -1.38888888888741095749e-03
                + z
                * (
                    2.48015872894767294178e-05
                    + z
                    * (
                        -2.75573143513906633035e-07
                        + z * (2.08757232129817482790e-09 - z * 1.13596475577881948265e-11)
                    )
                )
            )
        )
    )
    quadrant = q - 4.0 * math.floor(q * 0.25)  # 0, 1, 2 or 3, as a float: no integer lanes
    odd = (quadrant == 1.0) | (quadrant == 3.0)
    sin_a = cos_r if odd else sin_r
    cos_a = sin_r if odd else cos_r
    sin_a = -sin_a if quadrant >= 2.0 else sin_a
    cos_a = -cos_a if (quadrant == 1.0) | (quadrant == 2.0) else cos_a
    return sin_a, cos_a


@njit(inline="always", error_model="numpy", fastmath=True)
def _tanh(x: float) -> float:
    """tanh without branches: (1 - e) / (1 + e) with e = exp(-2|x|) (2^k by six selected
    factors, a degree-11 polynomial), an odd polynomial near 0, the sign put back."""
    a = min(abs(x), 20.0)
    y = -2.0 * a
    k = math.floor(y / _LN2 + 0.5)  # in -58..0
    r = y - k * _LN2
    p = 1.0 + r * (1.0 + r * (0.5 + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0 + r * (
        1.0 / 720.0 + r * (1.0 / 5040.0 + r * (1.0 / 40320.0 + r * (1.0 / 362880.0 + r * (
            1.0 / 3628800.0 + r * (1.0 / 39916800.0)))))))))))  # fmt: skip
    m = -int(k)
    scale = 1.0
    for bit in range(6):
        scale *= _HALVINGS[bit] if (m >> bit) & 1 else 1.0
    e = p * scale
    big = (1.0 - e) / (1.0 + e)
    z = a * a
    small = a + a * z * (-1.0 / 3.0 + z * (2.0 / 15.0 + z * (-17.0 / 315.0 + z * (
        62.0 / 2835.0 + z * (-1382.0 / 155925.0)))))  # fmt: skip
    t = small if a < 0.1 else big
    return math.copysign(t, x)


@njit(error_model="numpy", fastmath=True)
def lane_floor(
    poses: np.ndarray, walls: np.ndarray, sensors: np.ndarray, genome: np.ndarray,
    radius: float, v_max: float, w_max: float, dt: float,
) -> float:  # fmt: skip
    """``scalar_floor``'s work on :data:`LANES` robot-steps at once, every loop over
    the lanes without branches (which LLVM makes vector code of), the sines, cosines and
    tanh by polynomials. ``poses (R, 3)`` with ``R`` a multiple of the lanes; ``walls
    (R / LANES, M, 6, LANES)``: each lane's walls (start, direction, normal), padded to the
    most a block lists with walls far out of reach."""
    n_sensors = sensors.shape[0]
    poses, walls, sensors, genome = borrow(poses), borrow(walls), borrow(sensors), borrow(genome)
    kept_best = np.empty((n_sensors, LANES))  # kept alive here, borrowed below
    kept = np.empty((10, LANES))
    best, lanes = borrow(kept_best), borrow(kept)  # arrays whose references no one counts
    total = 0.0
    for b in range(poses.shape[0] // LANES):
        base = b * LANES
        for lane in range(LANES):
            lanes[0, lane] = poses[base + lane, 0]
            lanes[1, lane] = poses[base + lane, 1]
            lanes[3, lane], lanes[2, lane] = _sincos(poses[base + lane, 2])
        for k in range(n_sensors):
            for lane in range(LANES):
                best[k, lane] = radius + sensors[k, 2]
        for m in range(walls.shape[1]):
            for k in range(n_sensors):
                for lane in range(LANES):
                    qx = walls[b, m, 0, lane] - lanes[0, lane]
                    qy = walls[b, m, 1, lane] - lanes[1, lane]
                    ex = walls[b, m, 2, lane]
                    ey = walls[b, m, 3, lane]
                    dx = lanes[2, lane] * sensors[k, 0] - lanes[3, lane] * sensors[k, 1]
                    dy = lanes[3, lane] * sensors[k, 0] + lanes[2, lane] * sensors[k, 1]
                    den = dx * ey - dy * ex
                    t = (qx * ey - qy * ex) / den
                    u = (qx * dy - qy * dx) / den
                    hit = (not t < 0.0) & (t < best[k, lane]) & (u >= 0.0) & (u <= 1.0)
                    best[k, lane] = t if hit else best[k, lane]
        for lane in range(LANES):
            lanes[4, lane] = genome[n_sensors]
            lanes[5, lane] = genome[2 * n_sensors + 1]
            lanes[6, lane] = 1.0
        for k in range(n_sensors):
            for lane in range(LANES):
                value = (best[k, lane] - radius) / sensors[k, 2]
                value = 0.0 if value < 0.0 else (1.0 if value > 1.0 else value)
                lanes[6, lane] = value if value < lanes[6, lane] else lanes[6, lane]
                lanes[4, lane] += genome[k] * value
                lanes[5, lane] += genome[n_sensors + 1 + k] * value
        for lane in range(LANES):
            v = _tanh(lanes[4, lane]) * v_max
            turn = _tanh(lanes[5, lane]) * w_max
            sin_mid, cos_mid = _sincos(poses[base + lane, 2] + 0.5 * turn * dt)
            lanes[8, lane] = v * dt * cos_mid
            lanes[9, lane] = v * dt * sin_mid
            lanes[4, lane] = abs(v) / v_max * (1.0 - abs(turn) / w_max) * lanes[6, lane]
            lanes[7, lane] = math.inf
        for m in range(walls.shape[1]):
            for lane in range(LANES):
                s = (lanes[0, lane] + lanes[8, lane] - walls[b, m, 0, lane]) * walls[b, m, 4, lane]
                s += (lanes[1, lane] + lanes[9, lane] - walls[b, m, 1, lane]) * walls[b, m, 5, lane]
                lanes[7, lane] = min(lanes[7, lane], abs(s))
        for lane in range(LANES):
            total += lanes[7, lane] + lanes[4, lane]
    return total


@njit(error_model="numpy")
def _libm_sincos(x: np.ndarray, s: np.ndarray, c: np.ndarray) -> None:
    for i in range(x.shape[0]):
        s[i] = math.sin(x[i])
        c[i] = math.cos(x[i])  # with the sine: one sincos call


@njit(error_model="numpy")
def _libm_tanh(x: np.ndarray, out: np.ndarray) -> None:
    for i in range(x.shape[0]):
        out[i] = math.tanh(x[i])


@njit(error_model="numpy", fastmath=True)
def _lane_sincos(x: np.ndarray, s: np.ndarray, c: np.ndarray) -> None:
    for i in range(x.shape[0]):
        s[i], c[i] = _sincos(x[i])


@njit(error_model="numpy", fastmath=True)
def _lane_tanh(x: np.ndarray, out: np.ndarray) -> None:
    for i in range(x.shape[0]):
        out[i] = _tanh(x[i])


def transcendentals(repeats: int) -> dict[str, float]:
    """CPU ns per call of a sin/cos pair and of tanh, the standard library's (one at a
    time) and the polynomials' (a loop over an array, which LLVM makes vector code of), at
    a robot-step's headings (uniform in (-pi, pi]) and perceptron sums (normal, sd 7); and
    how many results differ from the standard library's in any bit, and by how much at most."""
    rng = np.random.default_rng(0)
    angles = rng.uniform(-math.pi, math.pi, 4096)
    sums = rng.normal(0.0, 7.0, 4096)
    s, c, t = np.empty(4096), np.empty(4096), np.empty(4096)
    s2, c2, t2 = np.empty(4096), np.empty(4096), np.empty(4096)
    runs = {
        "sincos.libm": lambda: _libm_sincos(angles, s, c),
        "sincos.lanes": lambda: _lane_sincos(angles, s2, c2),
        "tanh.libm": lambda: _libm_tanh(sums, t),
        "tanh.lanes": lambda: _lane_tanh(sums, t2),
    }
    times: dict[str, list[float]] = {key: [] for key in runs}
    for run in runs.values():
        run()
    for _ in range(max(1, repeats)):
        for key, run in runs.items():
            start = time.process_time()
            for _ in range(200):
                run()
            times[key].append((time.process_time() - start) / (200 * 4096) * 1e9)
    out = {key: float(np.median(value)) for key, value in times.items()}
    for name, (a, b) in {"sin": (s, s2), "cos": (c, c2), "tanh": (t, t2)}.items():
        out[f"{name}.differ"] = float(np.mean(a != b))
        out[f"{name}.error"] = float(np.max(np.abs(a - b)))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    inputs = floor_inputs()
    poses, lo, hi, segs, seg_idx = (inputs[k] for k in ("poses", "lo", "hi", "segs", "seg_idx"))
    blocks = len(poses) // LANES
    counts = (hi - lo)[: blocks * LANES].reshape(blocks, LANES)
    walls = np.zeros((blocks, max(1, int(counts.max())), 6, LANES))
    walls[:, :, 0:2] = 1e9  # padding: a wall far out of every ray's reach
    walls[:, :, 2] = walls[:, :, 4] = 1.0
    for r in range(blocks * LANES):
        listed = segs[seg_idx[lo[r] : hi[r]], :6]
        walls[r // LANES, : len(listed), :, r % LANES] = listed
    model = tuple(inputs[k] for k in ("radius", "v_max", "w_max", "dt"))
    lanes = np.ascontiguousarray(poses[: blocks * LANES])
    runs = {
        "scalar (standard maths library)": (lambda: scalar_floor(**inputs), len(poses)),
        f"{LANES} lanes (polynomials)": (
            lambda: lane_floor(lanes, walls, inputs["sensors"], inputs["genome"], *model),
            len(lanes),
        ),
    }
    times: dict[str, list[float]] = {key: [] for key in runs}
    for run, _ in runs.values():
        run()  # compile
    load = os.getloadavg()[0]
    for _ in range(max(1, args.repeats)):
        for key, (run, steps) in runs.items():
            start = time.process_time()
            for _ in range(50):
                run()
            times[key].append((time.process_time() - start) / (50 * steps) * 1e9)
    print(
        f"cores {os.cpu_count()}, load average {load:.1f} -> {os.getloadavg()[0]:.1f};"
        f" {len(poses)} robot-steps at real poses, {np.mean(hi - lo):.2f} walls a step"
    )
    for key, value in times.items():
        print(f"  {key:34s} {np.median(value):7.1f} CPU ns per robot-step")
    asm = "".join(lane_floor.inspect_asm().values())
    packed, scalar = len(re.findall(r"vdivpd", asm)), len(re.findall(r"vdivsd", asm))
    print(f"lane kernel's divisions in its machine code: {packed} vector, {scalar} scalar")
    calls = transcendentals(args.repeats)
    print("transcendentals, CPU ns per call (median; lanes: a vectorised loop over 4096):")
    for name in ("sincos", "tanh"):
        libm, lanes_ns = calls[f"{name}.libm"], calls[f"{name}.lanes"]
        print(
            f"  {name:7s} standard library {libm:6.2f}  lanes {lanes_ns:5.2f}  ({libm / lanes_ns:.0f}x)"
        )
    for name in ("sin", "cos", "tanh"):
        print(
            f"  {name:5s} lanes differ from the standard library in {100 * calls[f'{name}.differ']:.0f}%"
            f" of results, by at most {calls[f'{name}.error']:.1e}"
        )
    scalar_ns = float(np.median(times["scalar (standard maths library)"]))
    libm = 2 * calls["sincos.libm"] + 2 * calls["tanh.libm"]
    lanes_ns = 2 * calls["sincos.lanes"] + 2 * calls["tanh.lanes"]
    print(
        f"the scalar floor's 2 sin/cos pairs and 2 tanh cost {libm:.1f} ns of its {scalar_ns:.1f};"
        f" in lanes {lanes_ns:.1f}: with the rest unchanged, {scalar_ns - libm + lanes_ns:.1f} ns"
        f" a robot-step ({scalar_ns / (scalar_ns - libm + lanes_ns):.1f}x less)"
    )


if __name__ == "__main__":
    main()
