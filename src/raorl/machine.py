"""The processor a run or a dataset build ran on, recorded beside them: a build's rollouts, and so its episodes,
differ between CPUs (docs/datasets.md), so two runs of one dataset id may have trained on different data."""

from __future__ import annotations

import platform
from pathlib import Path

CPUINFO = Path("/proc/cpuinfo")


def cpu_model(cpuinfo: Path = CPUINFO) -> str:
    """The CPU's model name (Linux's /proc/cpuinfo), else what :func:`platform.processor` says, else "unknown"."""
    try:
        for line in cpuinfo.read_text().splitlines():
            key, _, value = line.partition(":")
            if key.strip() == "model name" and value.strip():
                return value.strip()
    except OSError:
        pass
    return platform.processor() or "unknown"
