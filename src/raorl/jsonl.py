"""JSON-lines files (a run's metrics.jsonl, a robustness sweep's points.jsonl): rows are appended one
interval or one point at a time, so a kill can cut the last line short; readers drop such a line
instead of failing, and an atomic rewrite can remove it."""

from __future__ import annotations

import json
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from raorl.checkpoint import atomic_write_bytes


def _lines(rows: Iterable[Any]) -> str:
    return "".join(json.dumps(row) + "\n" for row in rows)


def append_rows(path: Path, rows: Iterable[Any]) -> None:
    """Append ``rows`` (JSON values), synced to disk before returning."""
    with open(path, "a", encoding="utf-8") as f:
        f.write(_lines(rows))
        f.flush()
        os.fsync(f.fileno())


def write_rows(path: Path, rows: Iterable[Any]) -> None:
    """Replace the file with ``rows``, atomically: an interruption leaves the old file or the new one."""
    atomic_write_bytes(path, _lines(rows).encode())


def read_rows(path: Path, error: type[Exception] = ValueError) -> tuple[list[tuple[int, Any]], bool]:
    """The rows of ``path`` with their line numbers (none if the file is missing), and whether a last
    line without its newline (cut by a kill while being appended) was dropped; a complete line that
    is not JSON raises ``error`` naming the file and line."""
    if not path.exists():
        return [], False
    lines = path.read_text(encoding="utf-8").split("\n")
    # a complete file ends with "\n", so its last element is empty; anything else was cut mid-write
    rows = []
    for number, line in enumerate(lines[:-1], start=1):
        if not line.strip():
            continue
        try:
            rows.append((number, json.loads(line)))
        except json.JSONDecodeError as err:
            raise error(f"{path}:{number}: not a JSON object ({err.msg})") from err
    return rows, bool(lines[-1])
