"""A one-process reproduce draws its figures and writes its report in a helper process:
the same report and the same figures as two workers' reproduce."""

from run_helpers import reproduce_report

from embevo.cli import experiment_commands, report_helper
from embevo.cli.main import main


def test_the_helper_writes_the_report_and_figures_two_jobs_write(
    tmp_path, quick_reproduce, monkeypatch
):
    monkeypatch.setattr(experiment_commands, "usable_cpus", lambda: 2)
    reports = []
    real = report_helper.ReportHelper.report

    def spied(self, *args, **kwargs):
        reports.append(real(self, *args, **kwargs))
        return reports[-1]

    monkeypatch.setattr(report_helper.ReportHelper, "report", spied)
    assert quick_reproduce.args[-2:] == ["--jobs", "2"]
    out = tmp_path / "helped"
    assert main([*quick_reproduce.args[:-2], "--out", str(out), "--quiet"]) == 0
    assert len(reports) == 1  # written by the helper
    assert reproduce_report(out) == reproduce_report(quick_reproduce.out)
    files = sorted(p.relative_to(out) for p in out.rglob("*"))
    assert files == sorted(
        p.relative_to(quick_reproduce.out) for p in quick_reproduce.out.rglob("*")
    )
    pictures = [p for p in files if p.suffix == ".png"]
    assert len(pictures) >= 8
    for name in pictures:
        assert (out / name).read_bytes() == (quick_reproduce.out / name).read_bytes(), name
