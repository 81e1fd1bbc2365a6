"""A run directory's LOCK: the flock that keeps two processes from training into one run directory at once
(two `raorl train` with the same --out, or two sweeps on one output directory with overlapping trials)."""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import socket
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

LOCK_FILE = "LOCK"
"""flock-ed by the process training a run (``raorl train``, or a sweep working on a trial), so that two of them
never write one run directory at once."""


PROBE_GRACE_S = 0.5
"""How long :func:`run_lock` keeps trying before it calls a trial busy: :func:`lock_holder` (``raorl sweep
--status``) takes the flock for a moment to probe it, and a run starting in that moment must not fail."""


class RunBusy(RuntimeError):
    """Another live process holds the run directory's lock."""


def _try_flock(fd: int) -> bool:
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    return True


def lock_holder(run_dir: Path) -> dict[str, Any] | None:
    """Who holds the run directory's lock (pid, host, started_at) if a live process does, else None."""
    path = run_dir / LOCK_FILE
    try:
        fd = os.open(path, os.O_RDONLY)
    except FileNotFoundError:
        return None
    try:
        if _try_flock(fd):
            return None  # nobody holds it (ours is released when fd closes)
        try:
            return json.loads(path.read_text())
        except ValueError:
            return {"pid": "?", "host": "?"}
    finally:
        os.close(fd)


@contextlib.contextmanager
def run_lock(run_dir: Path) -> Iterator[None]:
    """Hold RUN_DIR/LOCK (an flock, so the kernel drops it when the process dies: no stale locks)
    while training into the run directory, or raise :class:`RunBusy` at once if another process holds it."""
    run_dir.mkdir(parents=True, exist_ok=True)
    path = run_dir / LOCK_FILE
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        deadline = time.monotonic() + PROBE_GRACE_S
        while not (locked := _try_flock(fd)) and time.monotonic() < deadline:
            time.sleep(0.02)
        if not locked:
            holder = lock_holder(run_dir) or {}
            raise RunBusy(f"{path}: another process (pid {holder.get('pid', '?')} on {holder.get('host', '?')}, "
                          f"since {holder.get('started_at', '?')}) is training into {run_dir}; wait for it to end "
                          "or choose another --out")
        os.ftruncate(fd, 0)
        os.write(fd, json.dumps({"pid": os.getpid(), "host": socket.gethostname(),
                                 "started_at": time.strftime("%Y-%m-%dT%H:%M:%S")}).encode())
        yield
    finally:
        os.close(fd)  # releases the flock; the file stays (unlinking it would race with a new holder)
