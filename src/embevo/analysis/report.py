"""The reproduction report: `report.json` (stable keys, for other tools) and `report.md`."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from embevo.analysis.reigns import longest_reign_run
from embevo.experiment.store import Store

# The paper's numbers (Montanier & Bredeche 2009, docs/algorithms.md, section 6).
PAPER = {
    "online": {
        "hall_of_fame_size": 1691,
        "longest_reign": {"slots": 538 - 180, "reevaluations": 64},
    },
    "restart": {"hall_of_fame_size": 2158},
    "hall_of_fame_ratio": 2158 / 1691,
}


def _quartiles(values: list[float]) -> dict[str, Any]:
    if not values:
        return {"median": None, "q1": None, "q3": None, "n": 0}
    q1, median, q3 = np.percentile(values, [25, 50, 75])
    return {"median": float(median), "q1": float(q1), "q3": float(q3), "n": len(values)}


def build_report(store: Store, *, wall_seconds: float | None = None) -> dict[str, Any]:
    from scipy.stats import mannwhitneyu

    config = store.config()
    algorithms: dict[str, Any] = {}
    values: dict[str, list[float]] = {}
    for label in config.algorithms:
        found = longest_reign_run(store, label)
        longest = None if found is None else found[0]
        values[label] = [v for _, v in store.validation(label)]
        algorithms[label] = {
            "hall_of_fame_size": store.hall_of_fame_size(label),
            "validation": _quartiles(values[label]),
            "longest_reign": None
            if longest is None
            else {
                "slots": longest.slots,
                "reevaluations": longest.reevaluations,
                "from_slot": longest.start,
            },
        }
    report: dict[str, Any] = {"algorithms": algorithms}
    if "online" in algorithms and "restart" in algorithms:
        online, restart = algorithms["online"], algorithms["restart"]
        report["hall_of_fame_ratio"] = (
            restart["hall_of_fame_size"] / online["hall_of_fame_size"]
            if online["hall_of_fame_size"]
            else None
        )
        if len(values["online"]) and len(values["restart"]):
            report["mann_whitney_p"] = float(
                mannwhitneyu(values["restart"], values["online"]).pvalue
            )
        else:
            report["mann_whitney_p"] = None
    report["wall_seconds"] = wall_seconds
    report["protocol"] = config.to_dict()
    return report


def _fmt(x: Any, digits: int = 2) -> str:
    if x is None:
        return "-"
    if isinstance(x, float):
        return f"{x:.{digits}f}"
    return str(x)


def _p(value: float | None) -> str:
    """A p-value in 3 significant digits: small ones stay readable (2.67e-06, not 0.0000)."""
    return "-" if value is None else f"{value:.3g}"


def markdown(report: dict[str, Any], figures: list[Path]) -> str:
    algos = report["algorithms"]
    online, restart = algos.get("online"), algos.get("restart")
    lines = ["# Reproduction of (1+1)-restart-online (Montanier & Bredeche, 2009)", ""]
    p = report["protocol"]
    lines.append(
        f"Protocol: {p['runs']} runs x {p['slots']} slots per algorithm, recovery {p['recovery_steps']}, "
        f"evaluation {p['evaluation_steps']} steps, arena `{p['arena']}`, robot `{p['robot']}`, root seed {p['seed']}; "
        f"validation of the best {p['validation']['top'] or 'all'} hall-of-fame entries from every reference pose "
        f"for {p['validation']['steps']} steps. Wall time: {_fmt(report.get('wall_seconds'), 1)} s."
    )
    lines += [
        "",
        "| quantity | online (ours) | restart (ours) | online (paper) | restart (paper) |",
        "|---|---|---|---|---|",
    ]
    if online and restart:
        lines.append(
            f"| hall-of-fame size | {online['hall_of_fame_size']} | {restart['hall_of_fame_size']} | 1691 | 2158 |"
        )
        lines.append(
            f"| ratio restart / online | | {_fmt(report.get('hall_of_fame_ratio'))} | | 1.28 |"
        )
        for key in ("median", "q1", "q3", "n"):
            lines.append(
                f"| validation fitness {key} | {_fmt(online['validation'][key])} | {_fmt(restart['validation'][key])} | | |"
            )
        lo, lr = online["longest_reign"] or {}, restart["longest_reign"] or {}
        lines.append(
            f"| longest reign (slots) | {_fmt(lo.get('slots'))} | {_fmt(lr.get('slots'))} | 358 (180 to 538) | |"
        )
        lines.append(
            f"| re-evaluations in it | {_fmt(lo.get('reevaluations'))} | {_fmt(lr.get('reevaluations'))} | 64 | at most 7 |"
        )
        lines.append(f"| Mann-Whitney p (validation) | | {_p(report.get('mann_whitney_p'))} | | |")
        lines += ["", "## What this run shows", ""]
        lines += _findings(report)
    lines += ["", "## Figures", ""]
    lines += [f"![{f.stem}]({f.name})" for f in figures]
    lines.append("")
    return "\n".join(lines)


def _findings(report: dict[str, Any]) -> list[str]:
    online, restart = report["algorithms"]["online"], report["algorithms"]["restart"]
    out = []
    ratio = report.get("hall_of_fame_ratio")
    if ratio is not None:
        verdict = "more" if ratio > 1 else "fewer"
        out.append(
            f"- Restart-online visited {verdict} champions than online: a hall-of-fame ratio of {ratio:.2f} (paper: 1.28)."
        )
    mo, mr = online["validation"]["median"], restart["validation"]["median"]
    pval = report.get("mann_whitney_p")
    if mo is not None and mr is not None and pval is not None:
        if pval < 0.05:
            better = "restart" if mr > mo else "online"
            out.append(
                f"- The validation fitness differs significantly (p = {pval:.3g}): {better} is better "
                f"(medians restart {mr:.2f}, online {mo:.2f})."
            )
        else:
            out.append(
                f"- No significant difference in validation fitness (p = {pval:.3g}; medians restart {mr:.2f}, online {mo:.2f}); the paper reported no loss."
            )
    lo, lr = online["longest_reign"], restart["longest_reign"]
    if lo and lr:
        out.append(
            f"- The longest online reign lasted {lo['slots']} slots through {lo['reevaluations']} re-evaluations; "
            f"restart-online's longest lasted {lr['slots']} slots ({lr['reevaluations']} re-evaluations)."
        )
    return out


def write_report(
    store: Store, folder: Path, figures: list[Path], *, wall_seconds: float | None
) -> dict[str, Any]:
    report = build_report(store, wall_seconds=wall_seconds)
    (folder / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    (folder / "report.md").write_text(markdown(report, figures))
    return report
