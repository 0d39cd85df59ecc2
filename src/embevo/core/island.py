"""The island model's one hook into an on-board algorithm: a genome from another robot.

Functions rather than methods, so that a board that never migrates never loads them: the
algorithms only look at `_proposal` when they are about to make a challenger.
"""

from array import array


def propose(algorithm, genome):
    """Offer `algorithm` a genome from elsewhere (another robot's champion).

    The next slot in which it would run a mutated champion (or a new offspring) runs this
    genome instead, as a "migrant" judged like a challenger. A newer offer replaces one not
    yet used. Genes outside the algorithm's range are clipped into it.
    """
    if len(genome) != algorithm.n_genes:
        raise ValueError("a proposed genome must have n_genes=%d genes" % algorithm.n_genes)
    low = algorithm.gene_min
    high = algorithm.gene_max
    proposal = array("d", genome)
    for k in range(len(proposal)):
        x = proposal[k]
        proposal[k] = low if x < low else (high if x > high else x)
    algorithm._proposal = proposal


def take_proposal(algorithm, target):
    """Copy the pending proposal into `target` (reused storage), clear it, return `target`."""
    proposal = algorithm._proposal
    for k in range(len(target)):
        target[k] = proposal[k]
    algorithm._proposal = None
    return target
