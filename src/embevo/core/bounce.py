"""Reflection of a mutated gene back into its range (the `bounds = "bounce"` rule)."""


def reflect(x, low, high):
    # `x`, out of [low, high], reflected back in. The first 1000 reflections are computed
    # as they always were, so that every run gives the results it gave; beyond (a step size
    # hundreds of times the range) the closed form, so that no step size loops for ever
    # (1e300 with a range of 8 did: 2*4 - 1e300 rounds to -1e300).
    n = 0
    while x < low or x > high:
        if n == 1000:
            w = high - low
            t = (x - low) % (2.0 * w)  # folded distance from low, in [0, 2w]
            x = low + (2.0 * w - t if t > w else t)
            return high if x > high else (x if x >= low else low)
        x = 2.0 * high - x if x > high else 2.0 * low - x
        n += 1
    return x
