import pytest

from embevo.analysis.report import agreement_sentence


@pytest.mark.parametrize(
    "hall,loss,expected",
    [
        ("holds", "holds", ["agrees with the paper, and", "it agrees with the paper."]),
        ("holds", "refuted", ["agrees with the paper, and", "it contradicts the paper."]),
        ("refuted", "inconclusive", ["contradicts", "neither confirms nor contradicts"]),
    ],
)
def test_the_report_says_whether_it_agrees_with_the_paper(hall, loss, expected):
    claims = {"larger_hall_of_fame": {"verdict": hall}, "no_validation_loss": {"verdict": loss}}
    sentence = agreement_sentence({"claims": claims})
    assert all(part in sentence for part in expected)
