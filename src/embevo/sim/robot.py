"""Round differential-drive robots with ray-cast distance sensors, and the shipped presets.

A sensor is a ray from the robot's centre at ``sensor_angles[k]`` (radians, relative to the
heading, counter-clockwise) that sees up to ``sensor_ranges[k]`` metres beyond the robot's
rim; its reading is the free distance divided by the range: 1 = nothing in range, 0 = touching.

Two drives: ``"vw"`` (outputs are the translational and rotational velocity in [-1, 1] times
``v_max`` and ``w_max``; the paper's simulated robot) and ``"wheels"`` (outputs are the left and
right wheel speeds in [-1, 1] times ``v_max``, the top wheel speed; then ``v = (l + r) / 2`` and
``w = (r - l) / axle``, so ``w_max = 2 v_max / axle``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from embevo.errors import EmbevoError

N_OUTPUTS = 2


@dataclass(frozen=True)
class RobotSpec:
    """A robot's body, sensors and drive; all lengths in metres, angles in radians, dt in s."""

    name: str
    radius: float
    sensor_angles: tuple[float, ...]
    sensor_ranges: tuple[float, ...]
    v_max: float
    w_max: float
    dt: float
    drive: str = "vw"
    axle: float = 0.0
    description: str = ""
    item_rays: bool = False
    light_angles: tuple[float, ...] = ()
    energy_sense: bool = False
    ground_sense: bool = False

    def __post_init__(self) -> None:
        if self.drive not in ("vw", "wheels"):
            raise EmbevoError(
                f"robot {self.name!r}: drive must be 'vw' or 'wheels', got {self.drive!r}"
            )
        if len(self.sensor_angles) != len(self.sensor_ranges) or not self.sensor_angles:
            raise EmbevoError(
                f"robot {self.name!r}: expected one range per sensor angle, got"
                f" {len(self.sensor_angles)} angles and {len(self.sensor_ranges)} ranges"
            )
        for label, value in (("radius", self.radius), ("v_max", self.v_max), ("dt", self.dt)):
            if not (value > 0 and math.isfinite(value)):
                raise EmbevoError(f"robot {self.name!r}: {label} must be positive, got {value!r}")
        if not (self.w_max > 0) or any(not (r > 0) for r in self.sensor_ranges):
            raise EmbevoError(f"robot {self.name!r}: w_max and sensor ranges must be positive")
        if self.drive == "wheels" and not (self.axle > 0):
            raise EmbevoError(f"robot {self.name!r}: a wheel drive needs a positive axle")

    @property
    def n_rays(self) -> int:
        """The number of distance sensors (rays)."""
        return len(self.sensor_angles)

    @property
    def n_sensors(self) -> int:
        """The number of readings (= the controller's inputs, without the bias): the
        distance rays, then the item rays (one per ray), the light sensors, the energy
        level and the ground sensor, those the robot has, in that order."""
        return (
            self.n_rays * (2 if self.item_rays else 1)
            + len(self.light_angles)
            + int(self.energy_sense)
            + int(self.ground_sense)
        )

    @property
    def columns(self) -> dict[str, int]:
        """Where each sense's readings begin in a row of readings: ``rays``, and those of
        ``items``, ``light``, ``energy``, ``ground`` that the robot has."""
        at = {"rays": 0}
        k = self.n_rays
        for name, width in (
            ("items", self.n_rays if self.item_rays else 0),
            ("light", len(self.light_angles)),
            ("energy", int(self.energy_sense)),
            ("ground", int(self.ground_sense)),
        ):
            if width:
                at[name] = k
                k += width
        return at

    @property
    def senses(self) -> tuple[str, ...]:
        """The senses beyond the distance rays this robot has (names of `embevo.sim.tasks.SENSES`)."""
        return tuple(name for name in self.columns if name != "rays")

    @property
    def n_outputs(self) -> int:
        """The number of perceptron outputs: always 2 (v, w or left, right)."""
        return N_OUTPUTS

    @property
    def n_genes(self) -> int:
        """The genome length ``(n_sensors + 1) * n_outputs`` (a bias weight per output)."""
        return (self.n_sensors + 1) * self.n_outputs


def _deg(*angles: float) -> tuple[float, ...]:
    return tuple(math.radians(a) for a in angles)


def _wheels(name: str, *, radius: float, angles: tuple[float, ...], sensor_range: float,
            wheel_max: float, axle: float, dt: float, description: str) -> RobotSpec:  # fmt: skip
    return RobotSpec(
        name=name,
        radius=radius,
        sensor_angles=angles,
        sensor_ranges=(sensor_range,) * len(angles),
        v_max=wheel_max,
        w_max=2.0 * wheel_max / axle,
        dt=dt,
        drive="wheels",
        axle=axle,
        description=description,
    )


PAPER_SIM = RobotSpec(
    name="paper-sim",
    radius=0.05,
    # Two per side, counter-clockwise from front-right: front -20/+20, left 70/110,
    # back 160/-160, right -110/-70 degrees.
    sensor_angles=_deg(-20, 20, 70, 110, 160, -160, -110, -70),
    sensor_ranges=(0.20,) * 8,
    v_max=0.20,
    w_max=math.pi / 2,
    dt=0.1,
    drive="vw",
    axle=0.08,  # informative only: the vw drive commands v and w directly
    description=(
        "The paper's simulated robot (section 3.1): radius 5 cm, 8 sensors (two per side) seeing"
        " 20 cm beyond the rim, outputs translational (v_max 0.2 m/s) and rotational (w_max"
        " pi/2 rad/s) velocity, dt 0.1 s: a 60-step evaluation covers up to 1.2 m."
    ),
)

BIOLOID = _wheels(
    "bioloid",
    radius=0.10,
    angles=_deg(-90, -60, -30, 0, 30, 60, 90),
    sensor_range=0.30,
    wheel_max=0.25,
    axle=0.16,
    dt=7.0 / 60.0,
    description=(
        "The paper's real robot (section 3.5): a four-wheel Bioloid car, radius 10 cm, 7 front"
        " sensors (-90..90 degrees every 30) of 30 cm range, left and right wheel speeds up to"
        " 0.25 m/s, axle 16 cm, dt 7/60 s (60 steps = 7 s as in the paper)."
    ),
)

EPUCK = _wheels(
    "epuck",
    radius=0.037,
    # ps0..ps7 as on the e-puck: front-right first, clockwise then back up the left side.
    angles=_deg(-17, -50, -90, -148, 148, 90, 50, 17),
    sensor_range=0.07,
    wheel_max=0.128,
    axle=0.053,
    dt=0.1,
    description=(
        "e-puck: radius 3.7 cm, 8 IR sensors ps0..ps7 at -17, -50, -90, -148, 148, 90, 50, 17"
        " degrees with 7 cm range, wheel speed up to 0.128 m/s, axle 5.3 cm, dt 0.1 s."
    ),
)

THYMIO = _wheels(
    "thymio",
    radius=0.056,
    # prox.horizontal[0..4] front, left to right; [5], [6] rear left and rear right.
    angles=_deg(40, 20, 0, -20, -40, 165, -165),
    sensor_range=0.14,
    wheel_max=0.166,
    axle=0.094,
    dt=0.1,
    description=(
        "Thymio II as Aseba Playground models it (embevo.thymio drives the real one with the"
        " same numbers): radius 5.6 cm, 5 front sensors (40, 20, 0, -20, -40 degrees) and 2"
        " rear (165, -165), 14 cm range, wheel speed up to 0.166 m/s (motor target 500),"
        " axle 9.4 cm, dt 0.1 s (10 Hz)."
    ),
)


def _with_senses(base: RobotSpec, name: str, description: str, **senses: object) -> RobotSpec:
    """``base`` with extra senses, under another name."""
    return replace(base, name=name, description=f"{base.description} {description}", **senses)


PAPER_SIM_FORAGE = _with_senses(
    PAPER_SIM,
    "paper-sim-forage",
    "Plus item rays (the same 8 rays reporting the nearest energy item, walls hiding it)"
    " and its energy level: 17 inputs, 36 genes.",
    item_rays=True,
    energy_sense=True,
)
PAPER_SIM_LIGHT = _with_senses(
    PAPER_SIM,
    "paper-sim-light",
    "Plus 4 light sensors on the rim at 45, -45, 135, -135 degrees (brightness, walls"
    " shadowing): 12 inputs, 26 genes.",
    light_angles=_deg(45, -45, 135, -135),
)
PAPER_SIM_EXPLORE = _with_senses(
    PAPER_SIM,
    "paper-sim-explore",
    "Plus a ground sensor (1 on a coverage cell it has visited in this evaluation, else 0):"
    " 9 inputs, 20 genes.",
    ground_sense=True,
)

# The robots of the paper and of the boards, distance rays only; then those with more senses
# (for the tasks of `embevo.sim.tasks`); `get_robot` knows both.
PRESETS: dict[str, RobotSpec] = {r.name: r for r in (PAPER_SIM, BIOLOID, EPUCK, THYMIO)}
SENSING_PRESETS: dict[str, RobotSpec] = {
    r.name: r for r in (PAPER_SIM_FORAGE, PAPER_SIM_LIGHT, PAPER_SIM_EXPLORE)
}
ROBOTS: dict[str, RobotSpec] = {**PRESETS, **SENSING_PRESETS}
DEFAULT_ROBOT = "paper-sim"


def list_robots() -> list[str]:
    """The preset names, in a fixed order."""
    return list(ROBOTS)


def get_robot(name: str | RobotSpec = DEFAULT_ROBOT) -> RobotSpec:
    """A preset by name (:func:`list_robots`); a spec passes through."""
    if isinstance(name, RobotSpec):
        return name
    if name not in ROBOTS:
        raise EmbevoError(f"unknown robot {name!r} (expected one of: {', '.join(ROBOTS)})")
    return ROBOTS[name]
