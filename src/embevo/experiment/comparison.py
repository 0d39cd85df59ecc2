"""Which two algorithms the paper's claims compare, by label: the config's `[compare]`.

`baseline` and `challenger` name two `[algorithms.LABEL]` tables (the paper's `online`
and `restart` by default). Every report, figure and sweep asks here, so that a config
comparing, say, `cma` against `restart` gets its claims, and one whose labels do not match
gets a message saying so instead of claims about the wrong pair.
"""

from __future__ import annotations

from typing import Any

from embevo.errors import EmbevoError

DEFAULT = {"baseline": "online", "challenger": "restart"}  # the paper's pair


def compare_table(config: Any) -> dict[str, str]:
    """The config's `[compare]` table (an ExperimentConfig or its plain data), with the
    default pair when it has none."""
    data = getattr(config, "data", config)
    # Configs written before `[compare]` existed have no such key: the paper's pair.
    return data.get("compare") or DEFAULT


def compared_labels(config: Any) -> tuple[str, str]:
    """(baseline, challenger) of the claims; an EmbevoError naming what is missing when the
    config has no algorithm of that label."""
    table = compare_table(config)
    baseline, challenger = table["baseline"], table["challenger"]
    labels = list(getattr(config, "data", config)["algorithms"])
    given = table != DEFAULT  # a checked config always holds [compare], the default pair too
    if baseline == challenger:
        raise EmbevoError(
            f"[compare] baseline and challenger are both {baseline!r}; the claims compare two"
            " different algorithms"
        )
    missing = [label for label in (baseline, challenger) if label not in labels]
    if missing:
        which = " and ".join(f"[algorithms.{label}]" for label in missing)
        pair = f"baseline = {baseline!r}, challenger = {challenger!r}"
        how = (
            f"[compare] {pair} names no {which} table"
            if given
            else f"the claims compare {pair} by default, and the config has no {which} table"
        )
        raise EmbevoError(
            f"{how} (its algorithms: {', '.join(labels) or 'none'}); set [compare] baseline ="
            " and challenger = to two of its labels"
        )
    return baseline, challenger


def compared_or_reason(config: Any) -> tuple[tuple[str, str] | None, str | None]:
    """((baseline, challenger), None), or (None, why there are no claims)."""
    try:
        return compared_labels(config), None
    except EmbevoError as error:
        return None, str(error)
