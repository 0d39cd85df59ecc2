"""The report of a sweep: `sweep.json` (each cell's claims) and `report.md` (the table, the
figures across the grid, and what a cell cost)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from embevo.analysis import claims as claim_rules
from embevo.analysis.report import _a12, _ci, _fmt, judge_plan, margin_lines
from embevo.text import plural


def build_sweep(folder: Path, plan: dict[str, Any]) -> dict[str, Any]:
    """`sweep.json`: the grid, then each cell whose seeds have all finished with its params,
    seeds and claims; `partial` when some have not; `cost` (timings vary from run to run,
    everything else is the same for the same plan)."""
    from embevo.analysis.summary import summarise
    from embevo.experiment.sweep import finished_summaries

    baseline, challenger = plan["compared"]
    cells, seconds, sizes = [], [], []
    for index, summaries in finished_summaries(folder, plan, summarise):
        seconds.append(sum(s.get("wall_seconds") or 0.0 for s in summaries))
        sizes.append(sum(s.get("disk_bytes") or 0 for s in summaries))
        if len(summaries) < len(plan["seeds"]):
            continue
        claims = judge_plan(plan, summaries, cell=index)
        cell = plan["cells"][index]
        cells.append(
            {
                "params": cell["params"],
                "folder": cell["folder"],
                "seeds": plan["seeds"],
                "claims": claim_rules.public(claims),
            }
        )
    return {
        "grid": plan["grid"],
        "seeds": plan["seeds"],
        "compared": {"baseline": baseline, "challenger": challenger},
        "margin_fraction": plan["margin"],
        "margin_abs": plan.get("margin_abs"),
        "partial": len(cells) < len(plan["cells"]),
        "cells": cells,
        "cost": {
            "cells_begun": len(seconds),
            "seconds_per_cell_median": float(np.median(seconds)) if seconds else None,
            "bytes_per_cell_median": float(np.median(sizes)) if sizes else None,
            "seconds_total": float(sum(seconds)),
            "bytes_total": int(sum(sizes)),
        },
    }


def sweep_markdown(sweep: dict[str, Any], plan: dict[str, Any], figures: list[Path]) -> str:
    keys = list(sweep["grid"])
    base, chal = sweep["compared"]["baseline"], sweep["compared"]["challenger"]
    seeds = sweep["seeds"]
    config = plan["cells"][0]["config"]
    n_cells = len(plan["cells"])
    lines = [f"# Sweep of {config['name']}: {' x '.join(keys)}", ""]
    if sweep["partial"]:
        lines += [
            f"**Partial**: {len(sweep['cells'])} of {n_cells} cells have finished; go on with "
            "`embevo sweep --resume DIR`.",
            "",
        ]
    grid = "; ".join(
        f"`{k}` = {', '.join(str(v) for v in vals)}" for k, vals in sweep["grid"].items()
    )
    lines += [
        f"{n_cells} cells ({grid}), each over {plural(len(seeds), 'root seed')} ({', '.join(map(str, seeds))}); "
        f"{config['runs']} runs x {config['slots']} slots per algorithm. The claims compare "
        f"`{chal}` with `{base}`: larger_hall_of_fame (ratio {chal}/{base}) and no_validation_loss "
        f"(effect {chal} - {base}, margin {sweep['margin_fraction']:.0%} of {base}'s pooled median).",
        "",
        f"- larger_hall_of_fame {claim_rules.rules_text(base, chal)['larger_hall_of_fame']}",
        f"- no_validation_loss {claim_rules.rules_text(base, chal)['no_validation_loss']}",
        f"- {claim_rules.effect_method(base, chal)}",
        f"- {claim_rules.CI_METHOD}",
        "",
        "| "
        + " | ".join(keys)
        + " | hall-of-fame ratio [95% CI] | holds in | verdict | validation effect [95% CI] | margin | holds in | verdict |",
        "|" + "---|" * (len(keys) + 7),
    ]
    for cell in sweep["cells"]:
        hall = cell["claims"]["larger_hall_of_fame"]
        loss = cell["claims"]["no_validation_loss"]
        lines.append(
            "| "
            + " | ".join(str(cell["params"][k]) for k in keys)
            + f" | {_fmt(hall['ratio_mean'])} {_ci(hall['ci95'])} | {hall['holds_in']}/{hall['of']} | {hall['verdict']}"
            f" | {_fmt(loss['effect'])} {_ci(loss['ci95'])} | {_fmt(loss['margin'])} | {loss['holds_in']}/{loss['of']}"
            f" | {loss['verdict']} |"
        )
    lines += _by_selection(sweep, keys)
    cost = sweep["cost"]
    if cost["seconds_per_cell_median"] is not None:
        lines += [
            "",
            f"Cost: a cell ({plural(len(seeds), 'seed')}) took {cost['seconds_per_cell_median']:.1f} s of one worker "
            f"(median) and {cost['bytes_per_cell_median'] / 1e6:.1f} MB of disk; all {cost['cells_begun']} "
            f"cells begun: {cost['seconds_total']:.0f} worker-seconds, {cost['bytes_total'] / 1e6:.1f} MB.",
        ]
    if not figures and len(keys) > 2:
        lines += [
            "",
            "(Figures are drawn for sweeps of one or two keys; the table has every cell.)",
        ]
    lines += ["", "## Figures", ""] + [f"![{f.stem}]({f.name})" for f in figures] + [""]
    return "\n".join(lines)


def write_sweep_report(folder: Path, plan: dict[str, Any]) -> dict[str, Any]:
    """`sweep.json`, the figures across the grid and `report.md` of a sweep folder."""
    from embevo.analysis.claim_figures import sweep_figures
    from embevo.experiment.sweep import write_json

    sweep = build_sweep(folder, plan)
    write_json(folder / "sweep.json", sweep)
    figures = sweep_figures(sweep, folder) if sweep["cells"] else []
    (folder / "report.md").write_text(sweep_markdown(sweep, plan, figures))
    return sweep


def _by_selection(sweep: dict[str, Any], keys: list[str]) -> list[str]:
    """Each cell's no_validation_loss under every selection rule (effect, A12, verdict),
    and its headline verdict at the other margins."""
    cells = [c for c in sweep["cells"] if c["claims"]["no_validation_loss"].get("by_selection")]
    if not cells:
        return []
    rules = list(cells[0]["claims"]["no_validation_loss"]["by_selection"])
    lines = [
        "",
        "## no_validation_loss under each selection rule",
        "",
        "| " + " | ".join(keys) + " | " + " | ".join(f"`{r}`" for r in rules) + " |",
        "|" + "---|" * (len(keys) + len(rules)),
    ]
    for cell in cells:
        loss = cell["claims"]["no_validation_loss"]
        shown = [
            f"{_fmt(c['effect'])} {_ci(c['ci95'])}, A12 {_a12(c.get('a12'))}: {c['verdict']}"
            for c in (loss["by_selection"][r] for r in rules)
        ]
        lines.append(
            "| "
            + " | ".join(str(cell["params"][k]) for k in keys)
            + " | "
            + " | ".join(shown)
            + " |"
        )
    lines += ["", "Margins, cell by cell (the headline rule):", ""]
    for cell in cells:
        params = ", ".join(f"{k}={cell['params'][k]}" for k in keys)
        lines += [f"- {params}:"] + [
            "  " + line
            for line in margin_lines(
                cell["claims"]["no_validation_loss"], sweep["compared"]["baseline"]
            )
        ]
    return lines
