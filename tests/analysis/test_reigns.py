from embevo.analysis.reigns import Reign, reigns


def rows(*kinds_events):
    return [(1, slot, kind, 0.0, event) for slot, (kind, event) in enumerate(kinds_events)]


def test_a_reign_ends_when_the_robot_goes_inactive():
    # mEDEA: alive in slot 0, hears nobody, stays inactive for 3 slots, then adopts;
    # every genome runs for one lifetime, none while the robot is inactive.
    run = rows(
        ("initial", "inactive"),
        ("inactive", "inactive"),
        ("inactive", "inactive"),
        ("inactive", "adopted"),
        ("lifetime", "adopted"),
    )
    assert reigns(run) == [Reign(0, 1, 0), Reign(4, 5, 0)]


def test_restart_and_replacement_end_reigns():
    run = rows(
        ("initial", "initial"),
        ("reevaluation", "reevaluated"),
        ("challenger", "adopted"),
        ("reevaluation", "restart"),
        ("initial", "initial"),
    )
    assert reigns(run) == [Reign(0, 2, 1), Reign(2, 4, 1), Reign(4, 5, 0)]
