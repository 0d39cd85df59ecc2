"""The reproduction report: `report.json` (stable keys, for other tools) and `report.md`."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from embevo.analysis.reigns import longest_reign_run
from embevo.experiment.comparison import DEFAULT, compared_or_reason
from embevo.experiment.store import Store
from embevo.text import plural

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
    """One experiment's numbers: the validation quartiles are of the paper's selection (the
    best `top` of the current validation)."""
    from embevo.experiment.validate import current_validation, protocol, stored_task

    config = store.config()
    algorithms: dict[str, Any] = {}
    values: dict[str, list[float]] = {}
    for label in config.algorithms:
        found = longest_reign_run(store, label)
        longest = None if found is None else found[0]
        values[label] = current_validation(store, label)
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
    compared, why = compared_or_reason(config)
    report["compared"] = None
    if compared is None:
        report["no_claims"] = why
    else:
        base, chal = compared
        report["compared"] = {"baseline": base, "challenger": chal}
        baseline, challenger = algorithms[base], algorithms[chal]
        report["hall_of_fame_ratio"] = (
            challenger["hall_of_fame_size"] / baseline["hall_of_fame_size"]
            if baseline["hall_of_fame_size"]
            else None
        )
        if len(values[base]) and len(values[chal]):
            from embevo.analysis.light_stats import mann_whitney_p  # SciPy's p, no scipy.stats

            report["mann_whitney_p"] = mann_whitney_p(values[chal], values[base])
        else:
            report["mann_whitney_p"] = None
    report["wall_seconds"] = wall_seconds
    report["protocol"] = protocol(store)
    report["task"] = stored_task(store)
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
    """The report of one experiment (one root seed)."""
    lines = ["# Reproduction of (1+1)-restart-online (Montanier & Bredeche, 2009)", ""]
    lines.append(_protocol(report["protocol"], f"root seed {report['protocol']['seed']}"))
    lines[-1] += f" Wall time: {_fmt(report.get('wall_seconds'), 1)} s."
    lines += task_lines(report)
    lines += _seed_table(report)
    lines += ["", "## Figures", ""]
    lines += [f"![{f.stem}]({f.name})" for f in figures]
    lines.append("")
    return "\n".join(lines)


def _protocol(p: dict[str, Any], seeds: str) -> str:
    return (
        f"Protocol: {p['runs']} runs x {p['slots']} slots per algorithm, recovery {p['recovery_steps']}, "
        f"evaluation {p['evaluation_steps']} steps, arena `{p['arena']}`, robot `{p['robot']}`, {seeds}; "
        f"validation of the best {p['validation']['top'] or 'all'} hall-of-fame entries from every reference pose "
        f"for {p['validation']['steps']} steps."
    )


def task_lines(report: dict[str, Any]) -> list[str]:
    """The report's sentence on its task: what it scores and the range of its fitness
    (none for a report written before tasks)."""
    task = report.get("task")
    if not task:
        return []
    text = f"Task: `{task['name']}`"
    if task.get("fitness"):
        text += f"; fitness: {task['fitness']}"
    p = report.get("protocol", {})
    if task.get("slot_range") and task.get("validation_range") and p:
        (slot_lo, slot_hi), (lo, hi) = task["slot_range"], task["validation_range"]
        text += (
            f"; a slot's fitness lies in [{slot_lo:g}, {slot_hi:g}] over its"
            f" {p['evaluation_steps']} evaluation steps, a validation fitness in"
            f" [{lo:g}, {hi:g}] over {p['validation']['steps']} steps"
        )
    return ["", text + "."]


def pair(report: dict[str, Any]) -> tuple[str, str] | None:
    """(baseline, challenger) a report compares, None if it compares none (a report written
    before `compared` was recorded compared the default pair)."""
    if "compared" not in report:
        return DEFAULT["baseline"], DEFAULT["challenger"]
    compared = report["compared"]
    return None if compared is None else (compared["baseline"], compared["challenger"])


def _seed_table(report: dict[str, Any]) -> list[str]:
    """One seed's numbers beside the paper's, and what they show."""
    algos = report["algorithms"]
    labels = pair(report)
    base, chal = labels or (None, None)
    online, restart = algos.get(base), algos.get(chal)
    lines = [
        "",
        f"| quantity | {base} (ours) | {chal} (ours) | online (paper) | restart (paper) |",
        "|---|---|---|---|---|",
    ]
    if labels is None:
        return ["", f"No claims: {report.get('no_claims')}."]
    if online and restart:
        lines.append(
            f"| hall-of-fame size | {online['hall_of_fame_size']} | {restart['hall_of_fame_size']} | 1691 | 2158 |"
        )
        lines.append(
            f"| ratio {chal} / {base} | | {_fmt(report.get('hall_of_fame_ratio'))} | | 1.28 |"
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
        lines.append(
            f"| Mann-Whitney p, entry-level (descriptive) | | {_p(report.get('mann_whitney_p'))} | | |"
        )
        lines += ["", "### What this seed shows", ""]
        lines += _findings(report)
    return lines


def _findings(report: dict[str, Any]) -> list[str]:
    base, chal = pair(report) or (None, None)
    online, restart = report["algorithms"][base], report["algorithms"][chal]
    out = []
    ratio = report.get("hall_of_fame_ratio")
    if ratio is not None:
        verdict = "more" if ratio > 1 else "fewer"
        out.append(
            f"- {_name(chal, True)} visited {verdict} champions than {_name(base)}: a hall-of-fame ratio of {ratio:.2f} (paper: 1.28)."
        )
    mo, mr = online["validation"]["median"], restart["validation"]["median"]
    pval = report.get("mann_whitney_p")
    if mo is not None and mr is not None:
        out.append(
            f"- Median validation fitness of the best entries: {chal} {mr:.2f}, {base} {mo:.2f}."
            + (
                f" The entry-level Mann-Whitney p ({pval:.3g}) is descriptive only: it treats "
                "the entries as independent, but one run's entries descend from each other, so "
                "it overstates the evidence; the claims are judged on resampled runs."
                if pval is not None
                else ""
            )
        )
    lo, lr = online["longest_reign"], restart["longest_reign"]
    if lo and lr:
        out.append(
            f"- The longest {base} reign lasted {lo['slots']} slots through {lo['reevaluations']} re-evaluations; "
            f"{_name(chal)}'s longest lasted {lr['slots']} slots ({lr['reevaluations']} re-evaluations)."
        )
    return out


def _name(label: str, capital: bool = False) -> str:
    """A label in a sentence: the paper's restart as "restart-online", as the reports say."""
    name = "restart-online" if label == DEFAULT["challenger"] else label
    return name[:1].upper() + name[1:] if capital else name


def write_report(
    store: Store, folder: Path, figures: list[Path], *, wall_seconds: float | None
) -> dict[str, Any]:
    report = build_report(store, wall_seconds=wall_seconds)
    (folder / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    (folder / "report.md").write_text(markdown(report, figures))
    return report


# -- the paper's protocol over several root seeds ---------------------------------------

PAPER_CLAIMS = {
    "larger_hall_of_fame": "a larger hall of fame with restart (2158 / 1691 = 1.28)",
    "no_validation_loss": 'no loss in validation fitness ("no loss of efficiency")',
}


def build_seeds_report(
    summaries: list[dict[str, Any]],
    claims: dict[str, dict[str, Any]],
    *,
    wall_seconds: float | None,
    partial: bool = False,
) -> dict[str, Any]:
    """`report.json` of `embevo reproduce --seeds N`: the first seed's keys at the top (as
    a single-seed report), then every seed's, and the claims across them."""
    from embevo.analysis import claims as claim_rules
    from embevo.analysis.selection import RULE_TEXT

    per_seed = []
    for k, summary in enumerate(summaries):
        hall = claims["larger_hall_of_fame"]["per_seed"][k]
        validation = claims["no_validation_loss"]["per_seed"][k]
        per_seed.append(
            {
                "seed": summary["seed"],
                **summary["report"],
                "wall_seconds": summary.get("wall_seconds"),
                "claims": {"larger_hall_of_fame": hall, "no_validation_loss": validation},
            }
        )
    first = {k: v for k, v in per_seed[0].items() if k not in ("seed", "claims")}
    labels = pair(first) or (DEFAULT["baseline"], DEFAULT["challenger"])
    return {
        **first,
        "wall_seconds": wall_seconds,
        "partial": partial,
        "seeds": [s["seed"] for s in summaries],
        "per_seed": per_seed,
        "claims": claim_rules.public(claims),
        "methods": {
            "ci95": claim_rules.CI_METHOD,
            "effect": claim_rules.effect_method(*labels),
            "rules": claim_rules.rules_text(*labels),
            "selection": RULE_TEXT,
            "power": claim_rules.POWER_METHOD,
        },
    }


def _ci(ci: list[float] | None, digits: int = 2) -> str:
    return "-" if ci is None else f"[{ci[0]:.{digits}f}, {ci[1]:.{digits}f}]"


def _a12(a12: dict[str, Any] | None) -> str:
    if not a12 or a12.get("estimate") is None:
        return "-"
    return f"{a12['estimate']:.2f} {_ci(a12['ci95'])}"


def _verdicts(report: dict[str, Any]) -> list[str]:
    hall, loss = report["claims"]["larger_hall_of_fame"], report["claims"]["no_validation_loss"]
    base, chal = pair(report) or (None, None)
    return [
        "| claim | the paper | ours: estimate [95% CI] | holds in | verdict |",
        "|---|---|---|---|---|",
        f"| larger_hall_of_fame | {PAPER_CLAIMS['larger_hall_of_fame']} | mean ratio {chal}/{base} "
        f"{_fmt(hall['ratio_mean'])} {_ci(hall['ci95'])} | {hall['holds_in']} of {hall['of']} seeds | **{hall['verdict']}** |",
        f"| no_validation_loss | {PAPER_CLAIMS['no_validation_loss']} | effect {chal} - {base} "
        f"{_fmt(loss['effect'])} {_ci(loss['ci95'])}, margin {_fmt(loss['margin'])}; "
        f"A12 {_a12(loss.get('a12'))} | "
        f"{loss['holds_in']} of {loss['of']} seeds | **{loss['verdict']}** |",
    ]


def selection_table(loss: dict[str, Any], labels: tuple[str, str] | None = None) -> list[str]:
    """no_validation_loss under each selection rule, and whether its verdict depends on it."""
    rules = loss.get("by_selection") or {}
    if not rules:
        return []
    base, chal = labels or (DEFAULT["baseline"], DEFAULT["challenger"])
    lines = [
        f"| selection | effect {chal} - {base} [95% CI] | A12 [95% CI] | holds in | verdict |",
        "|---|---|---|---|---|",
    ]
    for name, c in rules.items():
        lines.append(
            f"| `{name}` | {_fmt(c['effect'])} {_ci(c['ci95'])} | {_a12(c.get('a12'))} | "
            f"{c['holds_in']} of {c['of']} seeds | {c['verdict']} |"
        )
    verdicts = {c["verdict"] for c in rules.values()}
    head = loss.get("selection", next(iter(rules)))
    if len(rules) == 1:
        sentence = "Only one selection rule was judged."
    elif len(verdicts) == 1:
        sentence = (
            f"The verdict does not depend on the selection rule: {verdicts.pop()} under every one."
        )
    else:
        others = ", ".join(f"`{n}` {c['verdict']}" for n, c in rules.items() if n != head)
        sentence = (
            f"The verdict depends on the selection rule: `{head}` (the headline) gives "
            f"{rules[head]['verdict']}, {others}."
        )
    return lines + ["", sentence]


def margin_lines(loss: dict[str, Any], baseline: str | None = None) -> list[str]:
    """The headline verdict at other margins, and the margin at which it would hold."""
    baseline = baseline or DEFAULT["baseline"]
    out = []
    sens = loss.get("margin_sensitivity")
    if sens:
        shown = ", ".join(
            f"{float(k):.0%} ({v['margin']:.2f}): {v['verdict']}" for k, v in sens.items()
        )
        out.append(f"- The margin as a sensitivity (share of {baseline}'s median): {shown}.")
    if loss.get("margin_to_hold") is not None:
        out.append(
            f"- No-loss would hold at a margin above {loss['margin_to_hold']:.1%} of {baseline}'s "
            "median (the smallest relative margin the CI clears)."
        )
    return out


def power_line(name: str, claim: dict[str, Any], what: str) -> str:
    p = claim.get("power") or {}
    if p.get("between_seed_sd") is None:
        return f"- Power ({name}): needs two seeds or more."
    needed = p["seeds_needed"]
    about = "-" if needed is None else f"about {needed}"
    return (
        f"- Power ({name}): from the between-seed spread (sd {p['between_seed_sd']:.2f} of the "
        f"seeds' {what}; the estimate is {p['distance']:.2f} from its threshold), {about} seeds "
        f"would decide it{' at this margin' if name == 'no_validation_loss' else ''} (80% power)."
    )


_AGREEMENT = {
    "holds": "agrees with the paper",
    "refuted": "contradicts the paper",
    "inconclusive": "neither confirms nor contradicts the paper",
}


def agreement_sentence(report: dict[str, Any]) -> str:
    """Whether our verdicts agree with the paper's two claims, in one sentence."""
    hall = report["claims"]["larger_hall_of_fame"]["verdict"]
    loss = report["claims"]["no_validation_loss"]["verdict"]
    return (
        f"In one sentence: on the larger hall of fame with restarts this reproduction "
        f"{_AGREEMENT[hall]}, and on no loss in validation fitness it {_AGREEMENT[loss]}."
    )


def _per_seed_table(report: dict[str, Any]) -> list[str]:
    base, chal = pair(report) or (None, None)
    lines = [
        f"| seed | hall of fame {base} | {chal} | ratio [95% CI] | validation {base}: median (q1-q3) | {chal} | "
        f"effect [95% CI] | A12 [95% CI] | Mann-Whitney p (entry-level, descriptive) | longest reign {base} / {chal} (slots) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]

    def quart(v: dict[str, Any]) -> str:
        return f"{_fmt(v['median'])} ({_fmt(v['q1'])}-{_fmt(v['q3'])})"

    for s in report["per_seed"]:
        online, restart = s["algorithms"][base], s["algorithms"][chal]
        hall, loss = s["claims"]["larger_hall_of_fame"], s["claims"]["no_validation_loss"] or {}
        reigns = " / ".join(
            _fmt((a["longest_reign"] or {}).get("slots")) for a in (online, restart)
        )
        a12 = {"estimate": loss.get("a12"), "ci95": loss.get("a12_ci95")}
        lines.append(
            f"| {s['seed']} | {online['hall_of_fame_size']} | {restart['hall_of_fame_size']} | "
            f"{_fmt(hall['ratio'])} {_ci(hall['ci95'])} | {quart(online['validation'])} | "
            f"{quart(restart['validation'])} | {_fmt(loss.get('effect'))} {_ci(loss.get('ci95'))} | "
            f"{_a12(a12)} | {_p(s.get('mann_whitney_p'))} | {reigns} |"
        )
    return lines


def _sequential_lines(report: dict[str, Any]) -> list[str]:
    seq = report.get("sequential")
    if not seq:
        return []
    looks = "; ".join(
        f"{look['seeds']} seeds at {look['level']:.4%}: "
        + ", ".join(f"{k} {v}" for k, v in look["verdicts"].items())
        for look in seq["looks"]
    )
    return [
        "",
        f"Seeds chosen by the data (`--seeds auto`, batches of {seq['batch']}, at most "
        f"{seq['max_seeds']}): {seq['seeds_used']} seeds used; stopped because {seq['stopped']}. "
        f"{seq['method']} Looks: {looks}. The verdicts above are the last look's.",
    ]


def seeds_markdown(report: dict[str, Any], figures: list[Path]) -> str:
    """`report.md`: the verdicts beside the paper's, the rules and margins, the per-seed
    table, the first seed."""
    seeds = report["seeds"]
    lines = ["# Reproduction of (1+1)-restart-online (Montanier & Bredeche, 2009)", ""]
    if report.get("partial"):
        lines += [
            f"**Partial**: only {plural(len(seeds), 'seed')} "
            f"{'has' if len(seeds) == 1 else 'have'} finished; go on with "
            "`embevo reproduce --resume DIR`.",
            "",
        ]
    lines.append(
        _protocol(
            report["protocol"],
            f"{plural(len(seeds), 'root seed')}: {', '.join(str(s) for s in seeds)}",
        )
    )
    lines[-1] += f" Wall time: {_fmt(report.get('wall_seconds'), 1)} s."
    lines += task_lines(report)
    lines += ["", f"## Verdicts across {plural(len(seeds), 'seed')}", ""] + _verdicts(report)
    lines += ["", agreement_sentence(report)]
    lines += _sequential_lines(report)
    methods = report["methods"]
    claims = report["claims"]
    loss = claims["no_validation_loss"]
    lines += [
        "",
        f"- larger_hall_of_fame {methods['rules']['larger_hall_of_fame']}",
        f"- no_validation_loss {methods['rules']['no_validation_loss']} The margin is "
        f"{report['protocol_margin_text']}.",
        f"- {methods['effect']}",
        f"- {methods['ci95']} A seed counts in 'holds in' when its own CI passes the same rule.",
        power_line("larger_hall_of_fame", claims["larger_hall_of_fame"], "ratios"),
        power_line("no_validation_loss", loss, "effects"),
        *margin_lines(loss, (pair(report) or (None,))[0]),
    ]
    table = selection_table(loss, pair(report))
    if table:
        rules = methods.get("selection", {})
        lines += ["", "## no_validation_loss under each selection rule", ""] + table
        lines += [""] + [f"- `{n}`: {rules.get(n, '')}." for n in loss["by_selection"]]
        lines.append(
            "- Every rule is judged against the same margin, on the same resampled runs; "
            "the headline is the first rule."
        )
    lines += ["", "## Per seed", ""] + _per_seed_table(report)
    lines += ["", f"## The first seed ({seeds[0]})"] + _seed_table(report)
    lines += ["", "## Figures", ""]
    lines += [f"![{f.stem}]({f.name})" for f in figures]
    lines.append("")
    return "\n".join(lines)


def margin_text(plan: dict[str, Any]) -> str:
    """The margin of a plan in words."""
    if plan.get("margin_abs") is not None:
        return f"{plan['margin_abs']:g} fitness units (`--margin-abs {plan['margin_abs']:g}`)"
    return (
        f"{plan['margin']:.0%} of {plan_pair(plan)[0]}'s pooled median validation fitness "
        f"(`--margin {plan['margin']:g}`)"
    )


def write_seeds_report(
    folder: Path, report: dict[str, Any], figures: list[Path], *, plan: dict[str, Any]
) -> None:
    (folder / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    (folder / "report.md").write_text(
        seeds_markdown({**report, "protocol_margin_text": margin_text(plan)}, figures)
    )


def plan_rules(plan: dict[str, Any], cell: int = 0) -> list[str]:
    """The selection rules a plan judges: its own, else its cell's config's."""
    from embevo.analysis.selection import parse_selection
    from embevo.experiment.config import validate

    config = validate(plan["cells"][cell]["config"], where="plan.json")  # fills the defaults
    return parse_selection(plan.get("selection") or config["validation"]["selection"])


def plan_pair(plan: dict[str, Any], cell: int = 0) -> tuple[str, str]:
    """(baseline, challenger) of a plan: its own `compared`, else its cell's config's."""
    from embevo.experiment.comparison import compared_labels

    compared = plan.get("compared")
    return tuple(compared) if compared else compared_labels(plan["cells"][cell]["config"])


def judge_plan(
    plan: dict[str, Any], summaries: list[dict[str, Any]], *, cell: int = 0, level: float = 0.95
) -> dict[str, dict[str, Any]]:
    """The claims of a plan's cell over these seeds, with the plan's rules and margin."""
    from embevo.analysis.claims import bootstrap_rng, judge

    baseline, challenger = plan_pair(plan, cell)
    return judge(
        summaries,
        baseline,
        challenger,
        rng=bootstrap_rng(plan["seeds"][0], cell=cell),
        margin=plan["margin"],
        margin_abs=plan.get("margin_abs"),
        rules=plan_rules(plan, cell),
        level=level,
    )


class SeedDrafts:
    """What a reproduce's report takes from one seed alone, made as each seed ends while
    the workers run the others (`seed_ended`): the first seed's figures and every seed's
    learning curves. `write_reproduce_report` then draws only what needs every seed; the
    files are the same as when it draws everything at the end."""

    def __init__(self, folder: Path, plan: dict[str, Any]) -> None:
        self.folder = folder
        self.first_seed = plan["seeds"][0]
        self.first_figures: list[Path] | None = None
        self.curves: dict[int, dict[str, Any]] = {}

    def seed_ended(self, seed: int) -> None:
        """Draw what seed `seed`'s finished experiment alone decides (once per seed). Its
        summary is brought up to date first (`current_summary`: a seed validated again
        since is summarised anew), so that what is drawn is what the report reports."""
        from embevo.analysis.learning_curves import experiment_curves
        from embevo.analysis.plots import all_figures
        from embevo.analysis.summary import summarise
        from embevo.experiment.sweep import current_summary

        if seed in self.curves:
            return
        where = self.folder / f"seed-{seed}"
        if current_summary(where, summarise) is None:
            return
        with Store(where) as store:
            curves = experiment_curves(store)
            if seed == self.first_seed:  # its learning curves: those just read
                self.first_figures = all_figures(store, self.folder, curves=curves)
            self.curves[seed] = curves

    def figures_of(self, seed: int) -> list[Path] | None:
        """The figures drawn of `seed` alone (None if none were)."""
        return self.first_figures if seed == self.first_seed else None


def write_reproduce_report(
    folder: Path,
    plan: dict[str, Any],
    summaries: list[dict[str, Any]],
    *,
    wall_seconds: float | None = None,
    started: float | None = None,
    sequential: dict[str, Any] | None = None,
    drafts: SeedDrafts | None = None,
) -> dict[str, Any]:
    """Judge the claims over the finished seeds of a reproduce folder, draw the figures
    (the first seed's and the two across seeds) and write `report.json` and `report.md`;
    `drafts`: what was drawn as the seeds ended (the rest is drawn here)."""
    from embevo.analysis import claim_figures
    from embevo.analysis.plots import all_figures

    if not summaries:
        from embevo.errors import EmbevoError

        raise EmbevoError(f"{folder}: no seed has finished yet (go on with --resume {folder})")
    from concurrent.futures import ThreadPoolExecutor

    from embevo.analysis.learning_curves import seeds_figure

    seeds = [s["seed"] for s in summaries]
    # The claims' resampling (NumPy, which leaves the interpreter's lock to other threads
    # in its loops) runs beside the drawing of the figures that do not show them.
    with ThreadPoolExecutor(1) as judging:
        judged = judging.submit(judge_plan, plan, summaries)
        own = drafts.figures_of(seeds[0]) if drafts is not None else None
        if own is None:
            with Store(folder / f"seed-{seeds[0]}") as store:
                own = all_figures(store, folder)
        across = {seed: folder / f"seed-{seed}" for seed in seeds}
        known = drafts.curves if drafts is not None else None
        every_seed = seeds_figure(across, folder / "learning-curves-seeds.png", known=known)
        claims = judged.result()
    if sequential is not None:
        apply_level(claims, sequential["looks"][-1]["level"])
    partial = len(summaries) < len(plan["seeds"])
    report = build_seeds_report(summaries, claims, wall_seconds=wall_seconds, partial=partial)
    if sequential is not None:
        report["sequential"] = sequential
    figures = [
        claim_figures.ratio_figure(
            seeds, claims["larger_hall_of_fame"], folder / "ratio-per-seed.png", plan_pair(plan)
        ),
        claim_figures.forest_figure(
            seeds,
            claims["no_validation_loss"],
            folder / "validation-effect-forest.png",
            plan_pair(plan),
        ),
        *own,
        every_seed,
    ]
    if started is not None:  # the wall time of the whole command, figures included
        import time

        report["wall_seconds"] = time.perf_counter() - started
    write_seeds_report(folder, report, [f for f in figures if f is not None], plan=plan)
    return report


def apply_level(claims: dict[str, dict[str, Any]], level: float) -> None:
    """The verdicts of `claims` at a sequential look's confidence level (the same pooled
    estimate and standard error, a wider interval): `ci95` stays the 95% interval, the
    verdict and `ci_level` are the look's."""
    from embevo.analysis.claims import pooled_half, verdict

    hall = claims["larger_hall_of_fame"]
    loss = claims["no_validation_loss"]
    targets = [(hall, hall, 1.0)]
    if loss["margin"] is not None:
        targets += [(c, c, -loss["margin"]) for c in loss["by_rule"].values()]
    for claim, source, threshold in targets:
        mean = source.get("ratio_mean", source.get("effect"))
        if mean is None or source.get("_se") is None:
            continue
        half = pooled_half(source["_se"], level)
        ci = [mean - half, mean + half]
        claim["ci_level"] = {"level": level, "ci": ci}
        claim["verdict"] = verdict(ci, threshold)
    head = next(iter(loss["by_rule"].values()))
    if "ci_level" in head:
        loss["verdict"], loss["ci_level"] = head["verdict"], head["ci_level"]
