"""The figures: one colour per algorithm, honest axes, and what is skipped is said."""

from embevo.analysis.plots import active_share, all_figures, colours, downward_count
from embevo.experiment.config import validate
from embevo.experiment.runner import execute, new_experiment

SWARM = {
    "name": "plots",
    "seed": 3,
    "arena": "field",
    "runs": 1,
    "robots": 4,
    "slots": 6,
    "recovery_steps": 3,
    "evaluation_steps": 3,
    "radio_range": 0.5,
    "validation": {"top": 2, "steps": 5},
    "algorithms": {"isolated": {"type": "restart"}, "medea": {"type": "medea"}},
}


def test_each_algorithm_keeps_its_colour_and_none_is_shared():
    paper = colours(["online", "restart"])
    more = colours(["online", "restart", "mu", "medea"])
    assert paper == {"online": "C0", "restart": "C3"}
    assert {k: more[k] for k in paper} == paper
    assert len(set(more.values())) == 4
    assert len(set(colours(["a", "b", "c", "d", "e"]).values())) == 5


def test_counts_drawn_downward_have_no_sign():
    assert [downward_count(v) for v in (-0.0, 0.0, -3.0, -12.0)] == ["0", "0", "3", "12"]


def test_figures_of_a_swarm_and_what_they_skip(tmp_path):
    with new_experiment(tmp_path / "x", validate(SWARM)) as store:
        execute(store)
        skipped = {}
        made = all_figures(store, tmp_path / "f", on_skip=skipped.__setitem__)
        names = {p.name for p in made}
        assert "dynamics-isolated.png" in names and "active-robots.png" in names
        assert "learning-curves.png" in names
        assert "dynamics-medea.png" not in names and "mEDEA" in skipped["dynamics-medea.png"]
        assert "not validated" in skipped["validation-density.png"]
        slots, isolated = active_share(store, "isolated")
        assert list(slots) == list(range(6)) and set(isolated) == {1.0}
        _, medea = active_share(store, "medea")
        assert ((medea >= 0) & (medea <= 1)).all()
