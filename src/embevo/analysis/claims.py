"""The paper's two claims judged across root seeds, each with a 95% CI and a verdict.

- `larger_hall_of_fame`: restart-online's hall of fame is larger than online's. A seed's
  estimate is the ratio of hall-of-fame sizes (challenger over baseline); the pooled one is
  the mean over seeds.
- `no_validation_loss`: restart-online's validated entries are not worse than online's by
  more than a margin (a non-inferiority test). A seed's effect is the difference of the
  median validation fitness of the selected entries (challenger minus baseline); the
  pooled effect is the mean of the seeds' effects; the margin is a fraction of the
  baseline's pooled median (or an absolute number). Judged under every selection rule
  asked for (`embevo.analysis.selection`), the first (the paper's) being the headline.

The data are hierarchical: seeds (independent replicates of the whole experiment), runs
within a seed (independent given the seed), entries within a run (correlated: one run's
entries descend from each other). So a seed's own CI resamples its runs (per algorithm),
and recomputes the whole statistic from them: the hall of fame of the resampled runs, the
selection, the medians. The pooled CI is a t interval of the mean of the seeds'
estimates (`pooled_half` says why its width is what it is). The random stream is
passed in.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from embevo.analysis import selection as sel
from embevo.experiment.comparison import DEFAULT

RESAMPLES = 2000
DEFAULT_MARGIN = 0.10  # of the baseline's pooled median validation fitness
SENSITIVITY_MARGINS = (0.05, 0.10, 0.20, 0.30)
CHUNK = 250  # resamples computed at once (memory: CHUNK x entries per array)
ALPHA = 0.05

EFFECT_NAME = "difference of medians"
CI_METHOD = (
    "A seed's 95% CI resamples its runs (per algorithm, with replacement; "
    f"{RESAMPLES} resamples, seeded) and recomputes the whole statistic from them: the hall of "
    "fame of those runs, the selection, the medians, the ratio (a percentile interval, "
    "expanded for resampling few runs and for a t tail). The "
    "pooled 95% CI is a t interval (n - 1 degrees of freedom) around the mean of the seeds' "
    "estimates: the seeds are the replicates; their variance is the spread between them, "
    "never less than the mean variance their own resampled runs give."
)


def _a(label: str) -> str:
    return f"{'an' if label[:1].lower() in 'aeiou' else 'a'} {label}"


def effect_method(baseline: str, challenger: str) -> str:
    """How the validation effect of `challenger` against `baseline` is computed, in words."""
    return (
        f"The validation effect of a seed is the difference of medians ({challenger} minus"
        f" {baseline}) of its selected entries' validation fitness; the pooled effect is the"
        f" mean of the seeds' effects. A12 (Vargha-Delaney) is the chance that {_a(challenger)}"
        f" entry beats {_a(baseline)} one (0.5: no difference), on the same resampled runs."
    )


def rules_text(baseline: str, challenger: str) -> dict[str, str]:
    """Each claim's rule, in words, for `challenger` against `baseline`."""
    return {
        "larger_hall_of_fame": (
            f"holds when the CI of the mean hall-of-fame ratio {challenger}/{baseline} lies"
            " wholly above 1, refuted when it lies wholly below 1, inconclusive otherwise."
        ),
        "no_validation_loss": (
            "holds when the CI of the pooled effect lies wholly above minus the margin "
            "(non-inferior), refuted when it lies wholly below minus the margin, inconclusive otherwise."
        ),
    }


EFFECT_METHOD = effect_method(DEFAULT["baseline"], DEFAULT["challenger"])  # the paper's pair
RULES = rules_text(DEFAULT["baseline"], DEFAULT["challenger"])
POWER_METHOD = (
    "seeds needed: n = ((z(0.975) + z(0.8)) s / d)^2, s the between-seed standard deviation "
    "of the seeds' estimates, d the distance of the pooled estimate from the verdict's "
    "threshold (80% power at the two-sided 5% level, the spread taken as known)"
)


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


# -- intervals ------------------------------------------------------------------------


def percentile_ci(values: np.ndarray, level: float = 0.95) -> list[float]:
    """The percentile interval of bootstrap replicates (NaN replicates left out)."""
    tail = 50 * (1 - level)
    low, high = np.nanpercentile(values, [tail, 100 - tail])
    return [float(low), float(high)]


def pooled_se(estimates: np.ndarray, variances: np.ndarray) -> tuple[float | None, float, int]:
    """The two standard errors of the mean of the seeds' estimates: from the spread between
    the seeds (None for one seed; n - 1 degrees of freedom, returned third) and from the
    seeds' own variances (their resampled runs; many degrees of freedom)."""
    n = len(estimates)
    within = math.sqrt(float(np.mean(variances)) / n)
    if n < 2:
        return None, within, 0
    return math.sqrt(float(np.var(estimates, ddof=1)) / n), within, n - 1


def pooled_half(spread: tuple[float | None, float, int], level: float = 0.95) -> float:
    """The half-width of the pooled interval: the wider of the t interval of the seeds'
    spread and the normal interval of their own variances. The seeds are the replicates,
    so their spread decides; but resampling runs within a seed is the lower bound: a few
    seeds that agree by chance must not give a narrower interval than one seed's runs
    allow. (Resampling runs underestimates the spread for the rules that rank entries
    across runs, `paper` and `fraction`, so it cannot stand alone.)"""
    between, within, df = spread
    half = quantile(level, None) * within
    return half if between is None else max(half, quantile(level, df) * between)


def pooled_ci(estimates: np.ndarray, variances: np.ndarray, *, level: float = 0.95) -> list[float]:
    """The pooled interval of the mean of the seeds' estimates (`pooled_half`)."""
    mean = float(estimates.mean())
    half = pooled_half(pooled_se(estimates, variances), level)
    return [mean - half, mean + half]


def quantile(level: float, df: int | None) -> float:
    """The two-sided `level` quantile of Student's t with `df` degrees of freedom (None: normal)."""
    from embevo.analysis.light_stats import normal_ppf, t_ppf

    return normal_ppf(0.5 + level / 2) if df is None else t_ppf(0.5 + level / 2, df)


def spending_levels(
    seeds_at_looks: Sequence[int], max_seeds: int, alpha: float = ALPHA
) -> list[float]:
    """The confidence level of each look of a sequential design (O'Brien-Fleming-type
    alpha spending, Lan & DeMets 1983): alpha(t) = 2 - 2 Phi(z(1 - alpha/2) / sqrt(t)) at
    information t = seeds / max_seeds; look k spends alpha(t_k) - alpha(t_k-1). The spent
    alphas add up to at most `alpha`, so (union bound) the chance that any look's interval
    misses is at most `alpha` whatever look the design stops at."""
    from embevo.analysis.light_stats import normal_cdf, normal_ppf

    z = normal_ppf(1 - alpha / 2)
    spent, levels = 0.0, []
    for n in seeds_at_looks:
        t = min(n / max_seeds, 1.0)
        total = 2 - 2 * normal_cdf(z / math.sqrt(t))
        levels.append(1 - max(total - spent, 1e-12))
        spent = max(spent, total)
    return levels


def power(estimates: np.ndarray, threshold: float) -> dict[str, Any]:
    """About how many seeds would decide the claim, from the observed between-seed spread."""
    if len(estimates) < 2:
        return {"between_seed_sd": None, "distance": None, "seeds_needed": None}
    s = float(estimates.std(ddof=1))
    d = abs(float(estimates.mean()) - threshold)
    needed = None if d == 0 else max(2, math.ceil(((1.959964 + 0.841621) * s / d) ** 2))
    return {"between_seed_sd": s, "distance": d, "seeds_needed": needed}


# -- the resampling units ---------------------------------------------------------------


def _counts(rng: np.random.Generator, n_units: int, resamples: int) -> np.ndarray:
    """(1 + resamples, n): how often each unit is drawn; row 0 the data themselves."""
    draws = rng.multinomial(n_units, np.full(n_units, 1 / n_units), size=resamples)
    return np.vstack([np.ones((1, n_units), dtype=np.int64), draws])


def _statistics(
    base: sel.Runs,
    chal: sel.Runs,
    rules: Sequence[str],
    top: int,
    rng: np.random.Generator,
    resamples: int,
) -> dict[str, dict[str, np.ndarray]]:
    """Per rule, the effect and A12 of the data (index 0) and of `resamples` resamples of
    the runs (the same resampled runs for every rule)."""
    cb = _counts(rng, base.n_runs, resamples)
    cc = _counts(rng, chal.n_runs, resamples)
    out = {r: {"effect": np.empty(len(cb)), "a12": np.empty(len(cb))} for r in rules}
    if "all" in rules:  # in run space, every resample at once
        everything_b, everything_c = sel.AllRule(base), sel.AllRule(chal)
        median_b = everything_b.median(cb)
        out["all"]["effect"][:] = everything_c.median(cc) - median_b
        out["all"]["a12"][:] = everything_b.a12(cb, everything_c, cc)
    cutoffs = [r for r in rules if sel.rule_name(r) in ("paper", "fraction")]
    if cutoffs:  # compiled, every resample at once
        from embevo.analysis.resampled_rules import cutoff_statistics

        for rule in cutoffs:
            cut_b = sel.rule_cutoff(base, rule, cb, top)
            cut_c = sel.rule_cutoff(chal, rule, cc, top)
            effect, a12 = cutoff_statistics(base, chal, cut_b, cut_c, cb, cc)
            out[rule]["effect"][:], out[rule]["a12"][:] = effect, a12
    for lo in range(0, len(cb), CHUNK):
        hi = min(lo + CHUNK, len(cb))
        for rule in rules:
            if rule == "all" or rule in cutoffs:
                continue
            b = sel.select(base, rule, cb[lo:hi], top)
            c = sel.select(chal, rule, cc[lo:hi], top)
            out[rule]["effect"][lo:hi] = c.median() - b.median()
            out[rule]["a12"][lo:hi] = b.a12(c)
    return out


def _baseline_values(runs: sel.Runs, rule: str, top: int) -> np.ndarray:
    """The baseline's selected values of one seed (for the pooled median of the margin)."""
    values, weights = sel.selected(runs, rule, np.ones((1, runs.n_runs), dtype=np.int64), top)
    return np.repeat(values, weights[0].astype(np.intp))


# -- the claims -------------------------------------------------------------------------


def larger_hall_of_fame(
    sizes: Sequence[tuple[Sequence[int], Sequence[int]]],
    *,
    rng: np.random.Generator,
    resamples: int = RESAMPLES,
    level: float = 0.95,
) -> dict[str, Any]:
    """The claim from each seed's hall-of-fame sizes per run: (baseline runs, challenger runs)."""
    estimates, variances = np.empty(len(sizes)), np.empty(len(sizes))
    per_seed = []
    for s, (b, c) in enumerate(sizes):
        b, c = np.asarray(b, dtype=float), np.asarray(c, dtype=float)
        tb, tc = _counts(rng, len(b), resamples) @ b, _counts(rng, len(c), resamples) @ c
        with np.errstate(divide="ignore", invalid="ignore"):
            ratios = np.where(tb > 0, tc / np.where(tb > 0, tb, 1), np.nan)
        estimates[s] = ratios[0]
        variances[s] = _variance(ratios[1:], (len(b) + len(c)) / 2)
        ci = seed_ci(float(ratios[0]), ratios[1:], len(b), len(c))
        per_seed.append(
            {"ratio": float(ratios[0]), "ci95": ci, "holds": verdict(ci, 1.0) == "holds"}
        )
    ci95 = pooled_ci(estimates, variances, level=level)
    return {
        "ratio_mean": float(estimates.mean()),
        "ci95": ci95,
        "holds_in": sum(s["holds"] for s in per_seed),
        "of": len(per_seed),
        "verdict": verdict(ci95, 1.0),
        "_se": pooled_se(estimates, variances),
        "per_seed": per_seed,
    }


def seed_ci(estimate: float, replicates: np.ndarray, n_base: int, n_chal: int) -> list[float]:
    """A seed's 95% CI from its resampled runs: the percentile interval, expanded about the
    estimate for resampling few runs (by sqrt(n / (n - 1)), n the mean runs per algorithm)
    and for a t rather than a normal tail (t with n_base + n_chal - 2 degrees of freedom):
    a plain percentile interval of 14 runs covers about 91% of the time."""
    low, high = percentile_ci(replicates)
    n = (n_base + n_chal) / 2
    if n <= 1 or not math.isfinite(estimate):
        return [low, high]
    grow = (
        math.sqrt(n / (n - 1)) * quantile(0.95, max(n_base + n_chal - 2, 1)) / quantile(0.95, None)
    )
    return [estimate - grow * (estimate - low), estimate + grow * (high - estimate)]


def _variance(replicates: np.ndarray, n_runs: float) -> float:
    """A seed's variance from its resampled runs, corrected for resampling few of them
    (a bootstrap of n units underestimates the variance by (n - 1) / n)."""
    var = float(np.nanvar(replicates, ddof=1))
    return var * n_runs / (n_runs - 1) if n_runs > 1 else var


def validation_claims(
    data: Sequence[tuple[sel.Runs, sel.Runs] | None],
    *,
    rng: np.random.Generator,
    rules: Sequence[str] = ("paper",),
    top: int = 0,
    margin: float = DEFAULT_MARGIN,
    margin_abs: float | None = None,
    resamples: int = RESAMPLES,
    level: float = 0.95,
) -> dict[str, Any]:
    """The non-inferiority claim under each rule from each seed's runs (baseline,
    challenger; None for a seed without validation): the first rule is the headline.
    The margin (the same for every rule) is `margin_abs` if given, else `margin` times the
    baseline's pooled median under the headline rule."""
    present = [i for i, d in enumerate(data) if d is not None]
    stats = [_statistics(*data[i], rules, top, rng, resamples) for i in present]
    headline = rules[0]
    base_pool = [_baseline_values(data[i][0], headline, top) for i in present]
    pooled_median = float(np.median(np.concatenate(base_pool))) if present else math.nan
    absolute = margin_abs if margin_abs is not None else margin * pooled_median
    by_rule: dict[str, dict[str, Any]] = {}
    per_seed: list[dict[str, Any] | None] = [None] * len(data)
    for rule in rules:
        effects = np.array([st[rule]["effect"][0] for st in stats])
        a12s = np.array([st[rule]["a12"][0] for st in stats])
        ok = np.isfinite(effects)
        units = [(data[i][0].n_runs + data[i][1].n_runs) / 2 for i in present]
        sizes = [(data[i][0].n_runs, data[i][1].n_runs) for i in present]
        seed_cis = [
            seed_ci(st[rule]["effect"][0], st[rule]["effect"][1:], *n) if e else None
            for st, e, n in zip(stats, ok, sizes, strict=True)
        ]
        a12_cis = [
            seed_ci(st[rule]["a12"][0], st[rule]["a12"][1:], *n) if e else None
            for st, e, n in zip(stats, ok, sizes, strict=True)
        ]
        effect_var = np.array(
            [_variance(st[rule]["effect"][1:], u) for st, u in zip(stats, units, strict=True)]
        )[ok]
        a12_var = np.array(
            [_variance(st[rule]["a12"][1:], u) for st, u in zip(stats, units, strict=True)]
        )[ok]
        if ok.any():
            ci95 = pooled_ci(effects[ok], effect_var, level=level)
            a12_ci = pooled_ci(a12s[ok], a12_var, level=level)
        else:
            ci95 = a12_ci = None
        holds = [ci is not None and verdict(ci, -absolute) == "holds" for ci in seed_cis]
        by_rule[rule] = {
            "effect": float(effects[ok].mean()) if ok.any() else None,
            "ci95": ci95,
            "verdict": "inconclusive" if ci95 is None else verdict(ci95, -absolute),
            "holds_in": sum(holds),
            "of": int(ok.sum()),
            "a12": {"estimate": float(a12s[ok].mean()) if ok.any() else None, "ci95": a12_ci},
            "power": power(effects[ok], -absolute),
            "_se": pooled_se(effects[ok], effect_var) if ok.any() else None,
        }
        for k, i in enumerate(present):
            if not ok[k]:
                continue
            item = per_seed[i] if per_seed[i] is not None else {"by_selection": {}}
            item["by_selection"][sel.rule_name(rule)] = {
                "effect": float(effects[k]),
                "ci95": seed_cis[k],
                "holds": holds[k],
                "a12": float(a12s[k]),
                "a12_ci95": a12_cis[k],
            }
            per_seed[i] = item
    head = by_rule[headline]
    for item in per_seed:
        if item is not None and sel.rule_name(headline) in item["by_selection"]:
            first = item["by_selection"][sel.rule_name(headline)]
            item.update({k: first[k] for k in ("effect", "ci95", "holds", "a12", "a12_ci95")})
    return {
        "effect": head["effect"],
        "ci95": head["ci95"],
        "margin": None if not present else absolute,
        "holds_in": head["holds_in"],
        "of": head["of"],
        "verdict": head["verdict"],
        "selection": sel.rule_name(headline),
        "a12": head["a12"],
        "power": head["power"],
        "baseline_median": pooled_median if present else None,
        "by_rule": by_rule,
        "per_seed": per_seed,
    }


def margins(
    claim: dict[str, Any], relative: Sequence[float] = SENSITIVITY_MARGINS
) -> dict[str, Any]:
    """The headline verdict at other relative margins, and the smallest relative margin at
    which no-loss would hold (None when the baseline's median is not positive)."""
    median, ci = claim["baseline_median"], claim["ci95"]
    if ci is None or median is None or not median > 0:
        return {"margin_sensitivity": None, "margin_to_hold": None}
    return {
        "margin_sensitivity": {
            f"{m:g}": {"margin": m * median, "verdict": verdict(ci, -m * median)} for m in relative
        },
        "margin_to_hold": max(0.0, -ci[0] / median),
    }


def no_validation_loss(
    values: Sequence[tuple[Sequence[float], Sequence[float]]],
    *,
    rng: np.random.Generator,
    margin: float = DEFAULT_MARGIN,
    resamples: int = RESAMPLES,
) -> dict[str, Any]:
    """The non-inferiority claim from values without run structure (each value its own
    unit): (baseline, challenger) per seed. `margin` is a fraction of the baseline's pooled
    median; the result holds it absolute. Seeds without values on either side are left out
    (`of` counts the rest; their `per_seed` item is None)."""
    data = [
        (sel.Runs.of_values(b), sel.Runs.of_values(c)) if len(b) and len(c) else None
        for b, c in values
    ]
    claim = validation_claims(data, rng=rng, rules=("all",), margin=margin, resamples=resamples)
    keys = ("effect", "ci95", "margin", "holds_in", "of", "verdict")
    per_seed = [
        None if s is None else {"effect": s["effect"], "ci95": s["ci95"], "holds": s["holds"]}
        for s in claim["per_seed"]
    ]
    return {**{k: claim[k] for k in keys}, "per_seed": per_seed}


def seed_runs(summary: dict[str, Any], label: str) -> sel.Runs:
    return sel.Runs.from_summary(summary["runs"][label])


def judge(
    summaries: Sequence[dict[str, Any]],
    baseline: str,
    challenger: str,
    *,
    rng: np.random.Generator,
    margin: float = DEFAULT_MARGIN,
    margin_abs: float | None = None,
    rules: Sequence[str] = ("paper",),
    level: float = 0.95,
) -> dict[str, dict[str, Any]]:
    """Both claims from the per-seed summaries of `embevo.analysis.summary.summarise`."""
    hall = larger_hall_of_fame(
        [
            (s["hall_of_fame_per_run"][baseline], s["hall_of_fame_per_run"][challenger])
            for s in summaries
        ],
        rng=rng,
        level=level,
    )
    hall["power"] = power(np.array([s["ratio"] for s in hall["per_seed"]]), 1.0)
    data = []
    for s in summaries:
        b, c = seed_runs(s, baseline), seed_runs(s, challenger)
        data.append(
            None if not (np.isfinite(b.value).any() and np.isfinite(c.value).any()) else (b, c)
        )
    top = summaries[0]["validation_top"] if summaries else 0
    loss = validation_claims(
        data, rng=rng, rules=rules, top=top, margin=margin, margin_abs=margin_abs, level=level
    )
    return {"larger_hall_of_fame": hall, "no_validation_loss": loss}


def public(claims: dict[str, dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """The claims without their per-seed and working parts: the keys `report.json`
    promises (`no_validation_loss` gains `by_selection`, `margin_sensitivity` and
    `margin_to_hold` when judged by `judge`)."""
    out = {}
    for name, claim in claims.items():
        item = {
            k: v
            for k, v in claim.items()
            if k not in ("per_seed", "by_rule", "baseline_median") and not k.startswith("_")
        }
        if "by_rule" in claim:
            item["by_selection"] = {
                sel.rule_name(rule): {k: v for k, v in c.items() if not k.startswith("_")}
                for rule, c in claim["by_rule"].items()
            }
            item.update(margins(claim))
        out[name] = item
    return out
