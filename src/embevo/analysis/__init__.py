"""Analysis of an experiment's results: reigns, statistics, figures, reports, export."""
