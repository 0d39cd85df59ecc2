"""What this machine lets this process use (read by the CLI's defaults and the install's
warm-up; imports nothing heavy, so that building the CLI's parser stays cheap)."""

from __future__ import annotations

import os


def usable_cpus() -> int:
    """The CPUs this process may run on: its affinity where the platform tells it, else the
    machine's count."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1
