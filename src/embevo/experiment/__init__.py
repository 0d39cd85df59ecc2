"""Experiments: configs, seeding, running (locally or on Ray), results in SQLite, validation."""
