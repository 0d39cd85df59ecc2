"""Variation operators shared by the population-based algorithms (mu+1 and mEDEA).

They write into an array given to them, so that a caller can reuse its arrays and a
board's heap does not fragment.
"""

from array import array


def new_genome(n):
    """An array('d') of `n` zeros, made at its final size."""
    return array("d", range(n))


def fill_uniform(target, rng, low, high):
    """Fill `target` with genes uniform in [low, high); returns it."""
    for k in range(len(target)):
        target[k] = rng.uniform(low, high)
    return target


def mutate_into(target, source, rng, sigma, low, high, bounce):
    """`target` = `source` + N(0, sigma) on every gene, reflected into [low, high] when
    `bounce` (as often as needed), clipped otherwise; returns `target`."""
    for k in range(len(source)):
        x = source[k] + rng.gauss(0.0, sigma)
        if bounce:
            while x < low or x > high:
                x = 2.0 * high - x if x > high else 2.0 * low - x
        else:
            x = low if x < low else (high if x > high else x)
        target[k] = x
    return target
