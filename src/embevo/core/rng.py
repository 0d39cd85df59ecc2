"""A small deterministic random generator for the on-board core (and its reign helper).

xoshiro128** (Blackman & Vigna) on 32-bit integer arithmetic, seeded through splitmix32,
with uniform floats of 53 bits and Gaussians by the Marsaglia polar method. It exists
because MicroPython's `random` has no `gauss`, no independent instances, and another
stream than CPython's for the same seed: this one gives the same numbers, bit for bit,
on both (floats only go through +, -, *, /, `math.log` and `math.sqrt`).
"""

import math
from collections import namedtuple

# The masks and scales are literals, not module constants: on MicroPython each global name
# costs heap (its interned name and its globals entry) for as long as the module is loaded.


# The hall of fame's entry and the reign that makes one live here rather than in `online`
# (whose compilation, as a `.py` source, is a board's peak of heap) or in a module of their
# own (which would cost a board's heap): `online` gives them their public name.
#
# One reign in the hall of fame: `genome` (an array('d'): treat it as read-only), `score`
# (the sum of its fitnesses as champion), `evaluations` (how many), `adopted_at` (the slot
# of its first evaluation) and `ended_by` ("replaced", "restart", "end", or None while it
# reigns). A named tuple rather than a class: it costs a board about 64 bytes instead of
# 150, and an entry never changes.
HallOfFameEntry = namedtuple("HallOfFameEntry", "genome score evaluations adopted_at ended_by")


def next_reign(reign, event, genome, fitness, slot):
    # (the reign after a slot whose `tell` returned `event`, the entry it closed or None).
    # The one definition of a champion's reign, for the core's algorithms, External (a
    # user's class) and the analysis (`genome` None there): "initial" and "adopted" open a
    # reign on `genome` and close the one before ("replaced"); "reevaluated" and "restart"
    # add `fitness` to the reign's score, and "restart" closes it; "end" (the run's, not an
    # event of `tell`) closes it. Other events change nothing. Entries are immutable: an
    # update is a new entry.
    if event == "reevaluated" or event == "restart":
        if reign is None:
            return None, None
        reign = HallOfFameEntry(
            reign.genome, reign.score + fitness, reign.evaluations + 1, reign.adopted_at, None
        )
        if event == "reevaluated":
            return reign, None
    elif event != "initial" and event != "adopted" and event != "end":
        return reign, None
    if reign is not None:  # it ends
        ended = event if event == "restart" or event == "end" else "replaced"
        reign = HallOfFameEntry(
            reign.genome, reign.score, reign.evaluations, reign.adopted_at, ended
        )
    if event == "initial" or event == "adopted":
        return HallOfFameEntry(genome, fitness, 1, slot, None), reign
    return None, reign


def reflect(x, low, high):
    # (Here rather than in a module of its own, which would cost a board's heap.)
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


def _splitmix32(state):
    """One splitmix32 step: returns (new_state, output)."""
    state = (state + 0x9E3779B9) & 0xFFFFFFFF
    z = state
    z = ((z ^ (z >> 16)) * 0x85EBCA6B) & 0xFFFFFFFF
    z = ((z ^ (z >> 13)) * 0xC2B2AE35) & 0xFFFFFFFF
    return state, z ^ (z >> 16)


class Rng:
    """xoshiro128** generator; `seed` is any int >= 0 (all of its bits count)."""

    def __init__(self, seed=0):
        if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
            raise ValueError("seed must be an int >= 0, got %r" % (seed,))
        # Fold every 32-bit word of the seed into the splitmix32 state.
        mix = 0
        word = seed
        while True:
            mix, out = _splitmix32(mix ^ (word & 0xFFFFFFFF))
            word >>= 32
            if word == 0:
                break
        state = [0, 0, 0, 0]
        for k in range(4):
            mix, state[k] = _splitmix32(mix ^ out)
            out = state[k]
        if state == [0, 0, 0, 0]:  # the one state xoshiro cannot leave
            state[0] = 1
        # The four words, then the second Gaussian of the last polar pair (or None): one
        # list, which is also the exported state.
        state.append(None)
        self._s = state

    def next_u32(self):
        """The next 32-bit unsigned integer."""
        s = self._s
        x = (s[1] * 5) & 0xFFFFFFFF
        result = ((((x << 7) | (x >> 25)) & 0xFFFFFFFF) * 9) & 0xFFFFFFFF  # rotl(x, 7) * 9
        t = (s[1] << 9) & 0xFFFFFFFF
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        x = s[3]
        s[3] = ((x << 11) | (x >> 21)) & 0xFFFFFFFF  # rotl(x, 11)
        return result

    def random(self):
        """A uniform float in [0, 1) with 53 random bits."""
        high = self.next_u32() >> 6  # 26 bits
        low = self.next_u32() >> 5  # 27 bits
        return (high * 134217728.0 + low) / 9007199254740992.0  # (high * 2**27 + low) / 2**53

    def uniform(self, low, high):
        """A uniform float in [low, high)."""
        return low + (high - low) * self.random()

    def gauss(self, mu=0.0, sigma=1.0):
        """A normal deviate N(mu, sigma^2), by the polar method (pairs, the second one cached)."""
        spare = self._s[4]
        if spare is not None:
            self._s[4] = None
            return mu + sigma * spare
        while True:
            u = 2.0 * self.random() - 1.0
            v = 2.0 * self.random() - 1.0
            s = u * u + v * v
            if 0.0 < s < 1.0:
                break
        factor = math.sqrt(-2.0 * math.log(s) / s)
        self._s[4] = v * factor
        return mu + sigma * (u * factor)

    def get_state(self):
        """The state as plain data: ``[s0, s1, s2, s3, spare]`` (spare a float or None)."""
        return list(self._s)

    def set_state(self, state):
        """Restore a state from `get_state` (checked by `checkpoint`)."""
        self._s = [state[0], state[1], state[2], state[3], state[4]]
