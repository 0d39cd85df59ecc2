"""The paper's two claims judged across root seeds, each with a 95% CI and a verdict.

- `larger_hall_of_fame`: restart-online's hall of fame is larger than online's. The
  estimate is the mean over seeds of the ratio of hall-of-fame sizes (challenger over
  baseline).
- `no_validation_loss`: restart-online's validated entries are not worse than online's by
  more than a margin (a non-inferiority test). The effect of a seed is the difference of
  the median validation fitness (challenger minus baseline); the pooled effect is the mean
  of the seeds' effects; the margin is a fraction of the baseline's pooled median.

Both CIs come from one two-level percentile bootstrap: resample the seeds, then within
each resampled seed its runs (hall of fame) or its validated entries (validation). The
same bootstrap within one seed gives that seed's own CI, by which `holds_in` counts the
seeds where the claim holds alone. The random stream is passed in.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

RESAMPLES = 2000
DEFAULT_MARGIN = 0.10  # of the baseline's pooled median validation fitness

EFFECT_NAME = "difference of medians"
CI_METHOD = (
    f"95% CIs are percentile bootstraps ({RESAMPLES} resamples, seeded): the seeds are "
    "resampled, then within each resampled seed its runs (hall of fame) or its validated "
    "entries (validation); a seed's own CI resamples only within it."
)
EFFECT_METHOD = (
    "The validation effect of a seed is the difference of medians (restart minus online) of "
    "its validated entries' fitness; the pooled effect is the mean of the seeds' effects."
)
RULES = {
    "larger_hall_of_fame": (
        "holds when the CI of the mean hall-of-fame ratio restart/online lies wholly above 1, "
        "refuted when it lies wholly below 1, inconclusive otherwise."
    ),
    "no_validation_loss": (
        "holds when the CI of the pooled effect lies wholly above minus the margin "
        "(non-inferior), refuted when it lies wholly below minus the margin, inconclusive otherwise."
    ),
}


def verdict(ci95: Sequence[float], threshold: float) -> str:
    """`holds` if the CI is wholly above `threshold`, `refuted` if wholly below, else
    `inconclusive` (also for a CI touching it)."""
    low, high = ci95
    if low > threshold:
        return "holds"
    if high < threshold:
        return "refuted"
    return "inconclusive"


def bootstrap_rng(seed: int, *, cell: int = 0) -> np.random.Generator:
    """The bootstrap's own stream (of a sweep's cell), apart from every stream of the runs."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(0xB007, cell)))


def _within(
    samples: Sequence[tuple[np.ndarray, np.ndarray]],
    statistic: Callable[[np.ndarray, np.ndarray], np.ndarray],
    rng: np.random.Generator,
    resamples: int,
) -> tuple[np.ndarray, np.ndarray]:
    """Per seed: the statistic on its data, and `resamples` bootstrap replicates of it
    (baseline and challenger resampled independently, each with replacement)."""
    estimates = np.empty(len(samples))
    replicates = np.empty((len(samples), resamples))
    for s, (base, chal) in enumerate(samples):
        estimates[s] = statistic(base[None, :], chal[None, :])[0]
        base_draw = base[rng.integers(len(base), size=(resamples, len(base)))]
        chal_draw = chal[rng.integers(len(chal), size=(resamples, len(chal)))]
        replicates[s] = statistic(base_draw, chal_draw)
    return estimates, replicates


def _pooled(replicates: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Two-level replicates of the mean over seeds: resample the seeds, and for each one
    picked take one of its within-seed replicates at random."""
    n_seeds, resamples = replicates.shape
    picked = rng.integers(n_seeds, size=(resamples, n_seeds))
    column = rng.integers(resamples, size=(resamples, n_seeds))
    return replicates[picked, column].mean(axis=1)


def _ci(values: np.ndarray) -> list[float]:
    low, high = np.percentile(values, [2.5, 97.5])
    return [float(low), float(high)]


def _ratio(base: np.ndarray, chal: np.ndarray) -> np.ndarray:
    total = base.sum(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(total > 0, chal.sum(axis=1) / np.where(total > 0, total, 1), np.nan)


def _median_difference(base: np.ndarray, chal: np.ndarray) -> np.ndarray:
    return np.median(chal, axis=1) - np.median(base, axis=1)


def larger_hall_of_fame(
    sizes: Sequence[tuple[Sequence[int], Sequence[int]]],
    *,
    rng: np.random.Generator,
    resamples: int = RESAMPLES,
) -> dict[str, Any]:
    """The claim from each seed's hall-of-fame sizes per run: (baseline runs, challenger runs)."""
    samples = [(np.asarray(b, dtype=float), np.asarray(c, dtype=float)) for b, c in sizes]
    estimates, replicates = _within(samples, _ratio, rng, resamples)
    ci95 = _ci(_pooled(replicates, rng))
    per_seed = [
        {"ratio": float(estimates[s]), "ci95": _ci(replicates[s])} for s in range(len(samples))
    ]
    for seed in per_seed:
        seed["holds"] = verdict(seed["ci95"], 1.0) == "holds"
    return {
        "ratio_mean": float(estimates.mean()),
        "ci95": ci95,
        "holds_in": sum(s["holds"] for s in per_seed),
        "of": len(per_seed),
        "verdict": verdict(ci95, 1.0),
        "per_seed": per_seed,
    }


def no_validation_loss(
    values: Sequence[tuple[Sequence[float], Sequence[float]]],
    *,
    rng: np.random.Generator,
    margin: float = DEFAULT_MARGIN,
    resamples: int = RESAMPLES,
) -> dict[str, Any]:
    """The non-inferiority claim from each seed's validation fitness: (baseline, challenger).
    `margin` is a fraction of the baseline's pooled median; the result holds it absolute.
    Seeds without validated entries on either side are left out (`of` counts the rest;
    their `per_seed` item is None)."""
    present = [i for i, (b, c) in enumerate(values) if len(b) and len(c)]
    samples = [
        (np.asarray(values[i][0], dtype=float), np.asarray(values[i][1], dtype=float))
        for i in present
    ]
    if not samples:
        return {
            "effect": None,
            "ci95": None,
            "margin": None,
            "holds_in": 0,
            "of": 0,
            "verdict": "inconclusive",
            "per_seed": [None] * len(values),
        }
    absolute = margin * float(np.median(np.concatenate([b for b, _ in samples])))
    estimates, replicates = _within(samples, _median_difference, rng, resamples)
    ci95 = _ci(_pooled(replicates, rng))
    per_seed: list[dict[str, Any] | None] = [None] * len(values)
    for s, i in enumerate(present):
        seed_ci = _ci(replicates[s])
        per_seed[i] = {
            "effect": float(estimates[s]),
            "ci95": seed_ci,
            "holds": verdict(seed_ci, -absolute) == "holds",
        }
    return {
        "effect": float(estimates.mean()),
        "ci95": ci95,
        "margin": absolute,
        "holds_in": sum(1 for s in per_seed if s and s["holds"]),
        "of": len(samples),
        "verdict": verdict(ci95, -absolute),
        "per_seed": per_seed,
    }


def judge(
    summaries: Sequence[dict[str, Any]],
    baseline: str,
    challenger: str,
    *,
    rng: np.random.Generator,
    margin: float = DEFAULT_MARGIN,
) -> dict[str, dict[str, Any]]:
    """Both claims from the per-seed summaries of `embevo.experiment.sweep.summarise`."""
    return {
        "larger_hall_of_fame": larger_hall_of_fame(
            [
                (s["hall_of_fame_per_run"][baseline], s["hall_of_fame_per_run"][challenger])
                for s in summaries
            ],
            rng=rng,
        ),
        "no_validation_loss": no_validation_loss(
            [(s["validation"][baseline], s["validation"][challenger]) for s in summaries],
            rng=rng,
            margin=margin,
        ),
    }


def public(claims: dict[str, dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """The claims without their per-seed parts: the keys `report.json` promises."""
    return {name: {k: v for k, v in c.items() if k != "per_seed"} for name, c in claims.items()}
