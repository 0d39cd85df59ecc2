"""`embevo compare DIR1 DIR2 ...`: the algorithms of several experiments in one table and figure.

Each folder is an experiment, or a reproduce or sweep folder (its seeds are replicates; a
sweep's cells are compared apart). A group is one algorithm of one folder (and cell). Every
group is compared with the first one by the report's statistics (`embevo.analysis.claims`):
runs are the units, resampled within a seed, and the seeds are the replicates. Two groups
whose folders ran the same root seeds are paired seed by seed; otherwise their seeds are
paired in order (independent replicates either way), the extra seeds of the longer list
left out, and the table says so. The validated entries compared are those of the paper's
rule (the best `validation.top` of each hall of fame by score).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from embevo.analysis import claims as cl
from embevo.analysis import selection as sel
from embevo.analysis.report import _fmt, _quartiles
from embevo.errors import EmbevoError

RULE = "paper"


@dataclass
class Group:
    """One algorithm of one folder (and sweep cell): per seed its runs' data."""

    name: str
    algorithm: str
    seeds: list[int] = field(default_factory=list)
    runs: list[list[dict[str, Any]]] = field(default_factory=list)  # per seed: run_data
    top: int = 0
    fitness: str = ""

    def selected_values(self) -> np.ndarray:
        """The validation fitness of the entries the rule selects, over every seed."""
        out = []
        for runs in self.runs:
            data = sel.Runs.from_summary(runs)
            values, weights = sel.selected(
                data, RULE, np.ones((1, data.n_runs), dtype=np.int64), self.top
            )
            out.append(np.repeat(values, weights[0]))
        return np.concatenate(out) if out else np.empty(0)

    def hall_sizes(self) -> list[list[int]]:
        return [[len(run["scores"]) for run in runs] for runs in self.runs]


def gather(folders: list[str | Path], labels: list[str] | None = None) -> list[Group]:
    """The groups of every folder, in the folders' order then the config's algorithms."""
    from embevo.analysis.learning_curves import fitness_label
    from embevo.experiment.export import members
    from embevo.experiment.store import Store
    from embevo.experiment.validate import protocol

    labels = list(labels or [])
    if len(labels) > len(folders):
        raise EmbevoError(f"--label given {len(labels)} times for {len(folders)} folders")
    names = [*labels, *(Path(f).name or str(f) for f in folders[len(labels) :])]
    if len(set(names)) < len(names):
        raise EmbevoError(f"two folders have the same label {names}: give --label for each")
    groups: dict[tuple[str, Any, str], Group] = {}
    for folder, name in zip(folders, names, strict=True):
        found, _ = members(Path(folder))
        for member in found:
            cell = member.lead.get("cell")
            params = {k: v for k, v in member.lead.items() if k not in ("seed", "cell")}
            shown = name + (
                f" [{', '.join(f'{k}={v}' for k, v in params.items())}]" if params else ""
            )
            with Store(member.folder) as store:
                config = store.config()
                top = protocol(store)["validation"]["top"]
                for algorithm in config.algorithms:
                    group = groups.setdefault(
                        (name, cell, algorithm),
                        Group(shown, algorithm, top=top, fitness=fitness_label(config, "")),
                    )
                    group.seeds.append(member.lead.get("seed", config["seed"]))
                    group.runs.append(sel.run_data(store, algorithm))
    if len(groups) < 2:
        raise EmbevoError("nothing to compare: give at least two algorithms or folders")
    return list(groups.values())


def _pairs(base: Group, other: Group) -> tuple[list[tuple[int, int]], bool]:
    """(index in base, index in other) per seed pair, and whether they are the same seeds:
    the root seeds both ran, else (none in common) the seeds in order."""
    common = [s for s in base.seeds if s in other.seeds]
    if common:
        return [(base.seeds.index(s), other.seeds.index(s)) for s in common], True
    n = min(len(base.seeds), len(other.seeds))
    return [(i, i) for i in range(n)], False


def _against(
    base: Group, group: Group, pairs: list[tuple[int, int]], rng: np.random.Generator
) -> tuple[dict[str, Any], dict[str, Any]]:
    """The hall-of-fame and validation claims of `group` against `base` over the pairs."""
    hall = cl.larger_hall_of_fame(
        [(base.hall_sizes()[i], group.hall_sizes()[j]) for i, j in pairs], rng=rng
    )
    data = []
    for i, j in pairs:
        b = sel.Runs.from_summary(base.runs[i])
        c = sel.Runs.from_summary(group.runs[j])
        ok = np.isfinite(b.value).any() and np.isfinite(c.value).any()
        data.append((b, c) if ok else None)
    loss = cl.validation_claims(data, rng=rng, rules=(RULE,), top=base.top)
    return hall, loss


def compare(groups: list[Group], *, seed: int = 0) -> dict[str, Any]:
    """The table's numbers: each group's own, and each against the first."""
    base = groups[0]
    rows = []
    for k, group in enumerate(groups):
        values = group.selected_values()
        sizes = [s for one in group.hall_sizes() for s in one]
        row: dict[str, Any] = {
            "experiment": group.name,
            "algorithm": group.algorithm,
            "seeds": len(group.seeds),
            "runs": len(sizes),
            "hall_of_fame_per_run": _quartiles(sizes),
            "validated": int(values.size),
            "validation": _quartiles(values.tolist()),
        }
        if k:
            pairs, matched = _pairs(base, group)
            rng = cl.bootstrap_rng(seed, cell=k)
            with np.errstate(divide="ignore", invalid="ignore"):  # a resample without entries
                hall, loss = _against(base, group, pairs, rng)
            row["against_first"] = {
                "seeds_paired": len(pairs),
                "same_seeds": matched,
                "hall_of_fame_ratio": hall["ratio_mean"],
                "hall_of_fame_ratio_ci95": hall["ci95"],
                "validation_difference": loss["effect"],
                "validation_difference_ci95": loss["ci95"],
                "a12": loss["a12"]["estimate"],
                "a12_ci95": loss["a12"]["ci95"],
            }
        rows.append(row)
    return {
        "reference": f"{base.name} {base.algorithm}",
        "selection": sel.RULE_TEXT[RULE],
        "fitness": base.fitness.strip(),
        "method": cl.CI_METHOD,
        "groups": rows,
    }


def _num(x: Any, digits: int = 2) -> str:
    return "-" if x is None or not np.isfinite(x) else _fmt(float(x), digits)


def _ci(ci: list[float] | None) -> str:
    return "-" if ci is None else f"[{_num(ci[0])}, {_num(ci[1])}]"


def markdown(result: dict[str, Any], figure: Path | None) -> str:
    """The comparison as a Markdown table, with what its columns mean."""
    lines = [
        "# Comparison",
        "",
        f"Reference: {result['reference']} (the first). Validation fitness: {result['fitness']};"
        f" entries compared: {result['selection']}.",
        "",
        "| experiment | algorithm | seeds | runs | hall of fame per run, median [IQR] "
        "| validation, median [IQR] (entries) | hall-of-fame ratio [95% CI] "
        "| validation difference [95% CI] | A12 [95% CI] |",
        "|---|---|---:|---:|---|---|---|---|---|",
    ]
    notes = []
    for row in result["groups"]:
        h, v = row["hall_of_fame_per_run"], row["validation"]
        cells = [
            row["experiment"],
            row["algorithm"],
            str(row["seeds"]),
            str(row["runs"]),
            f"{_num(h['median'], 0)} [{_num(h['q1'], 0)}, {_num(h['q3'], 0)}]",
            f"{_num(v['median'])} [{_num(v['q1'])}, {_num(v['q3'])}] ({row['validated']})",
        ]
        a = row.get("against_first")
        if a is None:
            cells += ["reference", "reference", "reference"]
        else:
            cells += [
                f"{_num(a['hall_of_fame_ratio'])} {_ci(a['hall_of_fame_ratio_ci95'])}",
                f"{_num(a['validation_difference'])} {_ci(a['validation_difference_ci95'])}",
                f"{_num(a['a12'])} {_ci(a['a12_ci95'])}",
            ]
            if a["same_seeds"] and a["seeds_paired"] < max(
                row["seeds"], result["groups"][0]["seeds"]
            ):
                notes.append(
                    f"{row['experiment']} {row['algorithm']}: compared on the "
                    f"{a['seeds_paired']} root seed(s) it shares with the reference."
                )
            if not a["same_seeds"]:
                notes.append(
                    f"{row['experiment']} {row['algorithm']}: no root seed in common with the "
                    f"reference; {a['seeds_paired']} seed(s) paired in order."
                )
        lines.append("| " + " | ".join(cells) + " |")
    if not any(row["validated"] for row in result["groups"]):
        notes.append("No entry is validated yet: run `embevo validate DIR` on each folder.")
    lines += [
        "",
        "Ratio: hall-of-fame size against the reference's; difference: median validation "
        "fitness minus the reference's; A12: the chance that an entry of the row beats one "
        "of the reference (0.5: no difference). " + result["method"],
    ]
    lines += [""] + [f"- {note}" for note in notes] if notes else []
    if figure is not None:
        lines += ["", f"![comparison]({figure.name})"]
    return "\n".join(lines) + "\n"


def figure(groups: list[Group], result: dict[str, Any], path: Path) -> Path:
    """Two panels: each group's validation fitness (selected entries) and hall-of-fame
    size per run, as box plots side by side."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from embevo.analysis.plots import _save

    names = [f"{g.name}\n{g.algorithm}" for g in groups]
    fig, (left, right) = plt.subplots(1, 2, figsize=(max(8, 1.6 * len(groups) * 2), 4.5))
    values = [g.selected_values() for g in groups]
    left.boxplot([v if v.size else [np.nan] for v in values], tick_labels=names)
    left.set_ylabel(f"validation fitness\n{result['fitness']}")
    left.set_title("validated entries (best validation.top of each hall)")
    sizes = [[s for one in g.hall_sizes() for s in one] for g in groups]
    right.boxplot(sizes, tick_labels=names)
    right.set_ylabel("hall-of-fame size per run")
    right.set_title("hall of fame (one value per run)")
    for ax in (left, right):
        ax.tick_params(axis="x", labelsize=8)
    return _save(fig, path)
