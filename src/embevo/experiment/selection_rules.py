"""The selection rules of no_validation_loss by name: which validated entries a claim
compares (`paper`, `fraction[:F]`, `all`, `final`, `best-per-run`), their parser and what a
validation must cover for them. The config's checks and the validation read them here; the
statistics on resampled runs are `embevo.analysis.selection`'s."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from embevo.errors import EmbevoError

RULES = ("paper", "fraction", "all", "final", "best-per-run")
DEFAULT_SELECTION = "paper,fraction,all,final,best-per-run"
DEFAULT_FRACTION = 0.30
RULE_TEXT = {
    "paper": "the best K entries of each hall of fame by score (the paper's rule, K = validation.top)",
    "fraction": "the same share of each hall of fame, best by score",
    "all": "every hall-of-fame entry",
    "final": "each run's final champion",
    "best-per-run": "each run's best-scored entry",
}


def parse_selection(text: Any, where: str = "validation.selection") -> list[str]:
    """The rules of `RULE[,RULE...]` (a string, or a list of rule strings), checked: each
    one of RULES, `fraction` optionally as `fraction:F` with 0 < F <= 1, none twice."""
    items = text if isinstance(text, list) else str(text).split(",")
    rules: list[str] = []
    for item in items:
        rule = str(item).strip()
        name, sep, value = rule.partition(":")
        if name not in RULES or (sep and name != "fraction"):
            raise EmbevoError(
                f"{where}: unknown selection rule {rule!r} (expected a comma-separated list of "
                f"{', '.join(RULES)}; fraction may be fraction:F, e.g. fraction:0.2)"
            )
        if sep:
            try:
                share = float(value)
            except ValueError:
                share = math.nan
            if not 0 < share <= 1:
                raise EmbevoError(
                    f"{where}: {rule!r}: expected fraction:F with 0 < F <= 1, e.g. fraction:0.2"
                )
            rule = f"fraction:{share:g}"
        if rule in rules:
            raise EmbevoError(f"{where}: selection rule {rule!r} is given twice")
        rules.append(rule)
    if not rules:
        raise EmbevoError(f"{where}: give at least one selection rule, e.g. paper")
    return rules


def rule_name(rule: str) -> str:
    """`fraction:0.2` -> `fraction`: the key of `report.json`'s `by_selection`."""
    return rule.partition(":")[0]


def rule_fraction(rule: str) -> float:
    _, sep, value = rule.partition(":")
    return float(value) if sep else DEFAULT_FRACTION


def needs(rules: Sequence[str]) -> dict[str, bool]:
    """What a validation must cover for these rules, also within resampled runs: `all`
    every entry (fraction, all); `per_run_top` each run's best K (paper: a resample's best K
    come from its runs' own best K; best-per-run); `final` each run's final champion."""
    names = {rule_name(r) for r in rules}
    return {
        "all": bool(names & {"fraction", "all"}),
        "per_run_top": bool(names & {"paper", "best-per-run"}),
        "final": "final" in names,
    }
