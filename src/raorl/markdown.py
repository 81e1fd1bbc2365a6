"""Markdown pieces shared by the generated documents: table rows, counts, and splicing a block into a host file."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path

from raorl.checkpoint import atomic_write_bytes

DASH = "–"
"""An empty cell."""


def fmt(mean: float, std: float | None) -> str:
    """A table cell: ``102.3 ± 0.4`` (or ``102.3`` without a std)."""
    return f"{mean:.1f}" if std is None else f"{mean:.1f} ± {std:.1f}"


def count(n: int, noun: str) -> str:
    """``1 seed``, ``3 seeds``."""
    return f"{n} {noun}{'' if n == 1 else 's'}"


def updates(n: int) -> str:
    """An update count as the reports write it: ``300k``, or ``1,234`` when not a whole thousand."""
    return f"{n // 1000}k" if n % 1000 == 0 else f"{n:,}"


def table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> list[str]:
    """The lines of a markdown table; a ``|`` inside a cell (a CPU identity's separators) is escaped, so it
    stays in its cell."""
    def line(cells: Sequence[str]) -> str:
        return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"

    return [line(header), "|" + "|".join("---" for _ in header) + "|", *(line(row) for row in rows)]


def splice_block(path: Path, block: Sequence[str], start: str, end: str) -> None:
    """Replace the lines strictly between the lines ``start`` and ``end`` in ``path`` with ``block``."""
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such file")
    lines = path.read_text().splitlines()
    starts = [i for i, ln in enumerate(lines) if ln.strip() == start]
    ends = [i for i, ln in enumerate(lines) if ln.strip() == end]
    if len(starts) != 1 or len(ends) != 1 or ends[0] < starts[0]:
        raise ValueError(f"{path}: needs one line {start!r} followed by one line {end!r} "
                         f"(found {len(starts)} and {len(ends)})")
    new = [*lines[:starts[0] + 1], *block, *lines[ends[0]:]]
    atomic_write_bytes(path, ("\n".join(new) + "\n").encode())


def demote(lines: Iterable[str]) -> list[str]:
    """Headings one level down, so the block sits under a section of the host file."""
    return [f"#{ln}" if ln.startswith("#") else ln for ln in lines]
