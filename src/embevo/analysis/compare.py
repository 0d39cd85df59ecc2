"""A report comparing any number of algorithms of one experiment (`embevo report DIR`).

For each algorithm: its hall-of-fame size, the quartiles of the validation fitness of its
validated entries, and the mean champion fitness of its active robots over its last 10% of
slots; with several robots per run, the share of robots still active and the swarms that
went extinct (mEDEA robots that hear nobody stop); then a Kruskal-Wallis test across all of
them and a Mann-Whitney test of each against the first.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from embevo.analysis.report import _fmt, _p, _quartiles, task_lines
from embevo.experiment.store import Store
from embevo.text import plural


def build_comparison(store: Store) -> dict[str, Any]:
    from scipy.stats import kruskal, mannwhitneyu

    config = store.config()
    labels = list(config.algorithms)
    tail = max(1, config["slots"] // 10)
    from embevo.experiment.validate import current_validation, protocol, stored_task

    values = {label: current_validation(store, label) for label in labels}
    algorithms = {}
    for label in labels:
        final, active = store.db.execute(
            "SELECT AVG(CASE WHEN s.kind != 'inactive' THEN COALESCE(s.champion_fitness, 0) END),"
            " AVG(s.kind != 'inactive') FROM slots s JOIN runs r USING (run_id)"
            " WHERE r.algorithm = ? AND s.slot >= ?",
            (label, config["slots"] - tail),
        ).fetchone()
        algorithms[label] = {
            "type": config.algorithms[label]["type"],
            "hall_of_fame_size": store.hall_of_fame_size(label),
            "validation": _quartiles(values[label]),
            "final_mean_champion_fitness": final,
            "final_active_share": active,
            "extinct_swarms": _extinct_swarms(store, label) if config["robots"] > 1 else 0,
        }
    runs = store.runs()
    finished = sum(1 for r in runs if r["finished"])
    for label in labels:  # counted in the database: a HIL folder may hold several runs
        algorithms[label]["runs"] = sum(
            1 for r in runs if r["algorithm"] == label and r["robot"] in (None, 0)
        )
    report: dict[str, Any] = {
        "algorithms": algorithms,
        "partial": finished < len(runs),
        "runs_finished": finished,
        "runs_total": len(runs),
        "slots_done": sum(r["slots_done"] for r in runs),
    }
    filled = [values[label] for label in labels if len(values[label]) > 0]
    report["kruskal_p"] = float(kruskal(*filled).pvalue) if len(filled) >= 2 else None
    first = labels[0]
    report["mann_whitney_p_vs_" + first] = {
        label: float(mannwhitneyu(values[label], values[first]).pvalue)
        for label in labels[1:]
        if values[label] and values[first]
    }
    report["protocol"] = protocol(store)
    report["task"] = stored_task(store)
    report["named_validations"] = named_summary(store, labels)
    return report


def named_summary(store: Store, labels: list[str]) -> dict[str, Any]:
    """Each named validation (`embevo validate --arena/--robot/--poses`): its description,
    whether it is of the hall of fame held now, and each algorithm's quartiles."""
    from embevo.experiment.validate import (
        hall_of_fame_fingerprint,
        named_validation,
        named_validations,
    )

    out = {}
    for name, meta in named_validations(store).items():
        values = {label: [v for _, v in named_validation(store, name, label)] for label in labels}
        out[name] = {
            **{k: meta.get(k) for k in ("arena", "robot", "poses", "pose_count", "top", "steps")},
            "current": meta.get("hall_of_fame") == hall_of_fame_fingerprint(store, meta["top"]),
            "algorithms": {label: _quartiles(values[label]) for label in labels},
        }
    return out


def named_markdown(report: dict[str, Any]) -> list[str]:
    """The paper's validation and the named ones side by side: median [q1, q3] (n)."""
    named = report.get("named_validations") or {}
    if not named:
        return []
    p = report["protocol"]
    heads = [f"paper: `{p['arena']}`, `{p['robot']}`, reference poses"] + [
        f"{name}: `{v['arena']}`, `{v['robot']}`, "
        + (f"{v['pose_count']} random poses" if v["poses"] != "reference" else "reference poses")
        for name, v in named.items()
    ]
    lines = [
        "## Validations elsewhere",
        "",
        "The same entries (the best validation.top of each hall of fame) validated in each "
        "place: median validation fitness [q1, q3] (entries).",
        "",
        "| algorithm | " + " | ".join(heads) + " |",
        "|---|" + "---|" * len(heads),
    ]

    def cell(q: dict[str, Any]) -> str:
        return f"{_fmt(q['median'])} [{_fmt(q['q1'])}, {_fmt(q['q3'])}] ({q['n']})"

    for label, a in report["algorithms"].items():
        cells = [cell(a["validation"])] + [cell(v["algorithms"][label]) for v in named.values()]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    stale = [name for name, v in named.items() if not v["current"]]
    if stale:
        lines += [
            "",
            f"Of an earlier hall of fame (validate them again): {', '.join(stale)}.",
        ]
    return lines


def _extinct_swarms(store: Store, label: str) -> int:
    """How many of `label`'s swarms have no active robot in their last slot done."""
    return store.db.execute(
        "SELECT COUNT(*) FROM (SELECT r.swarm FROM slots s JOIN runs r USING (run_id)"
        " WHERE r.algorithm = ? AND s.slot = r.slots_done - 1 GROUP BY r.swarm"
        " HAVING SUM(s.kind != 'inactive') = 0)",
        (label,),
    ).fetchone()[0]


def comparison_markdown(report: dict[str, Any], figures: list[Path]) -> str:
    p = report["protocol"]
    labels = list(report["algorithms"])
    first = labels[0]
    lines = [f"# {p['name']}: {', '.join(labels)}", ""]
    if report.get("partial"):
        total_slots = report["runs_total"] * p["slots"]
        lines += [
            f"**Partial**: {report['runs_finished']} of {report['runs_total']} runs have ended "
            f"({report['slots_done']:,} of {total_slots:,} slots); the hall of fame is made and "
            "validated when every run has ended. Go on with `embevo run --resume DIR`, then "
            "`embevo report DIR` again.",
            "",
        ]
    counts = {label: a.get("runs", p["runs"]) for label, a in report["algorithms"].items()}
    runs_text = (
        plural(next(iter(counts.values())), "run")
        if len(set(counts.values())) == 1
        else "runs (" + ", ".join(f"{label} {n}" for label, n in counts.items()) + ")"
    )
    lines += [
        f"Protocol: {runs_text} x {plural(p['slots'], 'slot')} per algorithm, "
        f"{plural(p['robots'], 'robot')} per run"
        f"{' sharing an arena' if p['robots'] > 1 else ''}, arena `{p['arena']}`, radio range "
        f"{p['radio_range']} m, root seed {p['seed']}; validation of the best "
        f"{p['validation']['top'] or 'all'} hall-of-fame entries of each from every reference pose.",
        *task_lines(report),
        "",
        "| algorithm | type | hall of fame | validation median | q1 | q3 | n | final mean champion fitness |"
        f" p vs {first} |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    pvals = report["mann_whitney_p_vs_" + first]
    for label, a in report["algorithms"].items():
        v = a["validation"]
        lines.append(
            f"| {label} | {a['type']} | {a['hall_of_fame_size']} | {_fmt(v['median'])} | {_fmt(v['q1'])} | "
            f"{_fmt(v['q3'])} | {v['n']} | {_fmt(a['final_mean_champion_fitness'])} | {_p(pvals.get(label))} |"
        )
    lines += [
        "",
        f"Kruskal-Wallis p across all: {_p(report['kruskal_p'])}. These p-values are entry-level"
        " and descriptive: they treat the validated entries as independent, but one run's"
        " entries descend from each other; `embevo reproduce` judges the claims on resampled"
        " runs across seeds.",
        "",
    ]
    if p["robots"] > 1:
        for label, a in report["algorithms"].items():
            share = a["final_active_share"]
            if a["extinct_swarms"] or (share is not None and share < 0.5):
                lines += [
                    f"**Warning: {label}'s swarms are dying out**: "
                    f"{a['extinct_swarms']} of {a.get('runs', p['runs'])} extinct at their last slot, "
                    f"{_fmt(100 * (share or 0.0))}% of robot-slots active over the last 10% "
                    "(active-robots.png). Its numbers describe the few robots still running; "
                    "a larger radio_range or more robots keep a swarm alive.",
                    "",
                ]
    medians = {k: report["algorithms"][k]["validation"]["median"] for k in labels}
    if report.get("partial") or all(m is None for m in medians.values()):
        lines.append(  # no winner named from what was not validated
            "No highest validation median: "
            + ("the runs have not all ended." if report.get("partial") else "nothing validated.")
        )
    else:
        best = max(labels, key=lambda k: -np.inf if medians[k] is None else medians[k])
        lines.append(f"Highest validation median: **{best}**.")
    lines += [""] + named_markdown(report) if report.get("named_validations") else []
    lines += ["", "## Figures", ""] + [f"![{f.stem}]({f.name})" for f in figures] + [""]
    return "\n".join(lines)


def write_comparison(store: Store, folder: Path, figures: list[Path]) -> dict[str, Any]:
    report = build_comparison(store)
    (folder / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    (folder / "report.md").write_text(comparison_markdown(report, figures))
    return report
