"""The parameter table (`embevo.parameters`) is the one declaration of every default and range:
the core's constructors, the config schema, the docs and the micro:bit link agree with it."""

from __future__ import annotations

import inspect

import pytest

from embevo import parameters as P
from embevo.core.adapter import OnlineAdapter
from embevo.core.controller import Perceptron
from embevo.core.registry import ALGORITHMS
from embevo.errors import EmbevoError
from embevo.experiment.config import validate

BASE = {"algorithms": {"online": {"type": "online"}, "restart": {"type": "restart"}}}


def _signature_defaults(cls: type) -> dict:
    """Every keyword default of `cls`'s constructor, its bases' included (RestartOnline
    passes `**params` on to OnePlusOneOnline)."""
    out: dict = {}
    for klass in reversed(cls.__mro__):
        if "__init__" not in vars(klass) or klass is object:
            continue
        for name, p in inspect.signature(klass.__init__).parameters.items():
            if p.default is not inspect.Parameter.empty:
                out[name] = p.default
    return out


def _same(a: object, b: object) -> bool:
    return type(a) is type(b) and a == b


@pytest.mark.parametrize("kind", sorted(ALGORITHMS))
def test_each_core_algorithm_has_the_table_s_parameters_and_defaults(kind: str) -> None:
    cls = ALGORITHMS[kind]
    assert set(cls.param_names) <= set(P.PARAMETERS)  # the table declares every one
    signature = _signature_defaults(cls)
    table = P.defaults(kind)
    assert set(signature) == set(table)
    differ = {n: (signature[n], table[n]) for n in table if not _same(signature[n], table[n])}
    assert differ == {}, f"core default != table default: {differ}"
    assert cls().get_params() == table


def test_the_paper_s_task_and_fitness_are_the_simulator_s_names() -> None:
    from embevo.sim.tasks import DEFAULT_TASK, list_tasks
    from embevo.sim.user_fitness import DEFAULT

    assert (P.DEFAULT_TASK, P.PAPER_FITNESS) == (DEFAULT_TASK, DEFAULT)
    assert set(P.BUILTIN_TASKS) == set(list_tasks())
    # a stored config without the keys (an older database's) reads as the paper's
    assert (P.setting({}, "task"), P.setting({}, "fitness")) == (DEFAULT_TASK, DEFAULT)
    assert P.setting({"task": "forage"}, "task") == "forage"


def test_the_peers_gene_range_defaults_are_the_table_s() -> None:
    from embevo.peers.cma_es import CMAES
    from embevo.peers.nevergrad_opt import Nevergrad

    for cls in (CMAES, Nevergrad):
        signature = _signature_defaults(cls)
        for name in ("gene_min", "gene_max"):
            assert _same(signature[name], P.PARAMETERS[name].default), (cls, name)


def _below(key: P.Key) -> float | int:
    return key.minimum - 1 if key.kind is int else key.minimum - abs(key.minimum) * 1e-9 - 1e-12


@pytest.mark.parametrize("kind", sorted(ALGORITHMS))
def test_the_core_refuses_what_the_table_s_ranges_refuse(kind: str) -> None:
    """The core's lower bounds and choices are the table's (its upper bounds are the
    config's documented limits only: a board has no use for them)."""
    cls = ALGORITHMS[kind]
    for name, key in P.algorithm_parameters(kind).items():
        if key.choices:
            for choice in key.choices:
                cls(**{name: choice})
            with pytest.raises(ValueError, match=name):
                cls(**{name: "not-" + key.choices[0]})
        if key.minimum is not None and name not in ("gene_min", "gene_max", "sigma_init"):
            # sigma_init's bound is sigma_min; the genes' is the config's overflow limit
            low = {"sigma_max": {"sigma_min": key.minimum, "sigma_init": key.minimum}}.get(name, {})
            cls(**low, **{name: key.minimum})
            with pytest.raises(ValueError, match=name):
                cls(**{name: _below(key)})
        if key.maximum == 1:  # probabilities
            cls(**{name: 1.0})
            with pytest.raises(ValueError, match=name):
                cls(**{name: 1.0 + 1e-9})


def test_the_adapter_and_the_perceptron_have_the_table_s_defaults() -> None:
    adapter = _signature_defaults(OnlineAdapter)
    assert {k.name: k.default for k in P.ADAPTER_KEYS} == adapter
    assert {k.name: k.default for k in P.PERCEPTRON_KEYS} == _signature_defaults(Perceptron)
    top = {k.name: k.default for k in P.TOP_LEVEL}
    assert (top["recovery_steps"], top["evaluation_steps"]) == (
        adapter["recovery_steps"],
        adapter["evaluation_steps"],
    )


def test_a_config_s_algorithm_gets_the_table_s_defaults_and_ranges() -> None:
    config = validate(BASE)
    restart = P.algorithm_parameters("restart")["restart_after"]
    with pytest.raises(EmbevoError, match=r"key 'algorithms.restart.restart_after' must be >= 1"):
        validate({"algorithms": {"restart": {"type": "restart", "restart_after": 0}}})
    assert restart.default == 7 and restart.minimum == 1
    assert config["compare"] == {"baseline": "online", "challenger": "restart"}


def test_the_micro_bit_link_s_defaults_are_the_table_s() -> None:
    from embevo.hil.microbit import link

    table = {**P.defaults("restart"), "recovery": P.RECOVERY.default}
    for name, value in link.DEFAULTS.items():
        if name == "controller":
            assert value == P.CONTROLLER_KEYS[0].default
        else:
            assert _same(value, table[name]), name
    board_runs_at_default = set(P.defaults("restart")) - set(link.TAKES)
    assert board_runs_at_default <= set(link.DEFAULTS)


def test_the_robot_template_s_parameters_are_the_table_s_defaults() -> None:
    """robot.py runs on a board, which has no table: its literals must be the table's."""
    from embevo.hil import robot_template

    table = P.defaults("restart")
    top = {k.name: k.default for k in P.TOP_LEVEL}
    assert robot_template.PARAMS["restart_after"] == table["restart_after"]
    assert robot_template.PARAMS["n_genes"] == table["n_genes"]
    assert robot_template.PARAMS["seed"] == top["seed"]
    assert top["slots"] == robot_template.SLOTS
    text = inspect.getsource(robot_template)
    steps = f"recovery_steps={top['recovery_steps']}, evaluation_steps={top['evaluation_steps']}"
    assert steps in text


def test_the_api_docs_state_the_table_s_defaults() -> None:
    from embevo import api_docs

    for name, key in P.algorithm_parameters("restart").items():
        assert f"{name} : " in api_docs._RESTART
        shown = "None" if key.default is None else repr(key.default)
        line = next(x for x in api_docs._RESTART.splitlines() if x.startswith(f"{name} : "))
        assert line.endswith(f"default {shown}"), line
        assert key.doc in " ".join(api_docs._RESTART.split())  # wrapped there


@pytest.mark.parametrize(
    ("compare", "message"),
    [
        ({"baseline": "cma"}, r"key 'compare.baseline' must name a label of \[algorithms\]"),
        (
            {"baseline": "online", "challenger": "online"},
            r"keys 'compare.baseline' and 'compare.challenger' must name two different labels",
        ),
        ({"baseline": 3}, r"key 'compare.baseline' must be str"),
        ({"judge": "online"}, r"unknown key 'compare.judge'"),
        ("online", r"\[compare\] must be a table"),
    ],
)
def test_compare_refuses_labels_that_are_not_the_config_s(compare: object, message: str) -> None:
    with pytest.raises(EmbevoError, match=r"^my.toml: " + message):
        validate({**BASE, "compare": compare}, where="my.toml")


def test_compare_names_any_two_labels_and_keeps_the_defaults_without_the_paper_s() -> None:
    two = {"algorithms": {"cma": {"type": "restart"}, "mine": {"type": "online"}}}
    assert validate(two)["compare"] == {"baseline": "online", "challenger": "restart"}
    chosen = validate({**two, "compare": {"baseline": "mine", "challenger": "cma"}})
    assert chosen["compare"] == {"baseline": "mine", "challenger": "cma"}
    assert validate(chosen.to_dict())["compare"] == chosen["compare"]  # the database's copy
    with pytest.raises(EmbevoError, match=r"'compare.challenger' .* got 'restart' \(its default\)"):
        validate({**two, "compare": {"baseline": "mine"}})


def test_embevo_new_writes_the_table_s_defaults() -> None:
    from embevo.experiment.templates import render, toml_value

    text = render("quick")
    for kind in ("online", "restart"):
        block = text[text.index(f"[algorithms.{kind}]") :]
        for name, key in P.algorithm_parameters(kind).items():
            if name in P.SET_BY_EXPERIMENT or name == "restart_after":  # the paper's, written
                continue
            shown = "(unset)" if key.default is None else toml_value(key.default)
            assert f"# {name} = {shown}\n" in block, name
    paper = P.PARAMETERS["restart_after"].default  # the paper's protocol writes it out
    assert f"restart_after = {paper}\n" in text[text.index("[algorithms.restart]") :]


def test_the_hil_help_states_the_table_s_defaults(capsys: pytest.CaptureFixture[str]) -> None:
    from embevo.cli.main import main

    with pytest.raises(SystemExit):
        main(["hil", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    top = {k.name: k.default for k in P.TOP_LEVEL}
    for option, name in (("--slots", "slots"), ("--seed", "seed"), ("--arena", "arena")):
        at = text.index(f"{option} {name.upper()} ")
        assert f"({top[name]}" in text[at : at + 80], option


def test_the_micro_bit_board_s_constants_are_the_table_s_defaults() -> None:
    """The board's code (micro:bit, no table, no core) writes the defaults it runs as
    literals where they are used: they must be the table's."""
    from pathlib import Path

    import embevo.hil.microbit as microbit

    board = Path(microbit.__file__).parent / "board"
    d = P.defaults("restart")
    span = d["gene_max"] - d["gene_min"]
    expected = {
        "make.py": [
            f"p_reevaluate = {d['p_reevaluate']!r}\n",
            f"sigma = {d['sigma_init']!r}  # sigma_init\n",
            f"champion[g] = {d['gene_min']!r} + {span!r} * rnd()",
        ],
        "tell.py": [
            f"sigma = {d['sigma_min']!r}  # sigma_min\n",
            f"min(2.0 * sigma, {d['sigma_max']!r})  # sigma_max\n",
            f"champion[g] = {d['gene_min']!r} + {span!r} * rnd()",
        ],
        "ask.py": [f'x < {d["gene_min"]!r} or x > {d["gene_max"]!r}:  # bounds "bounce"'],
    }
    assert (d["restart_sigma"], d["reevaluation"], d["bounds"]) == ("init", "overwrite", "bounce")
    for name, lines in expected.items():
        text = (board / name).read_text()
        missing = [line for line in lines if line not in text]
        assert missing == [], f"board/{name} lacks {missing}"
