"""What the population-based algorithms ((mu+1) and mEDEA) share: their parameter checks
and variation operators.

(1+1)-online keeps its own inline copies of these: it is the one on a small board's hot
path, where every extra function costs heap.) The operators write into an array given to
them, so that a caller can reuse its arrays and a board's heap does not fragment.
"""

from array import array

from embevo.core.online import check_choice, check_int, check_number
from embevo.core.rng import reflect


def set_genome_space(algo, n_genes, seed, gene_min, gene_max, bounds, hall_of_fame_size):
    """Check and set the parameters every algorithm has: genome length, seed, gene range,
    out-of-range rule ("bounce" or "clip") and hall-of-fame bound (None or K >= 1)."""
    algo.n_genes = check_int("n_genes", n_genes, 1)
    algo.seed = check_int("seed", seed, 0)
    algo.gene_min = check_number("gene_min", gene_min, -1e300, 1e300)
    algo.gene_max = check_number("gene_max", gene_max, -1e300, 1e300)
    if not algo.gene_max > algo.gene_min:
        raise ValueError("gene_max must be > gene_min, got %r <= %r" % (gene_max, gene_min))
    algo.bounds = check_choice("bounds", bounds, ("bounce", "clip"))
    if hall_of_fame_size is not None:
        check_int("hall_of_fame_size", hall_of_fame_size, 1)
    algo.hall_of_fame_size = hall_of_fame_size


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
    `bounce` (as often as needed: `reflect`), clipped otherwise; returns `target`."""
    for k in range(len(source)):
        x = source[k] + rng.gauss(0.0, sigma)
        if bounce:
            if x < low or x > high:
                x = reflect(x, low, high)
        else:
            x = low if x < low else (high if x > high else x)
        target[k] = x
    return target
