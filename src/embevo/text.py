"""Words for people: counts said right in console output and reports."""

from __future__ import annotations


def plural(n: int, word: str, plural_form: str | None = None) -> str:
    """A count with its noun: 1 run, 3 runs (or the given plural: 2 entries)."""
    return f"{n} {word}" if n == 1 else f"{n} {plural_form or word + 's'}"
