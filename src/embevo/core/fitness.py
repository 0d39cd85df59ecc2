"""The obstacle-avoidance fitness of SPEC section 5 (after Nolfi & Floreano)."""


def _unit(x):
    """|x| clipped to [0, 1]: measured speeds can overshoot their nominal maximum with noise."""
    x = -x if x < 0.0 else x
    return 1.0 if x > 1.0 else x


def obstacle_avoidance(translational, rotational, readings):
    """The fitness of one scored step: ``V_t * (1 - V_r) * i``.

    ``translational`` and ``rotational`` are the speeds the robot actually moved, normalised
    by their maxima (signed or not: their magnitude counts). ``readings`` are the normalised
    distance readings (1 = nothing in range, 0 = touching) that the move led to; ``i`` is the
    smallest of them, the reading of the sensor closest to an obstacle.
    """
    nearest = 1.0
    for r in readings:
        if r < nearest:
            nearest = r
    if nearest < 0.0:
        nearest = 0.0
    return _unit(translational) * (1.0 - _unit(rotational)) * nearest
