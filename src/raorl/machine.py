"""The processor a run or a dataset build ran on, recorded beside them: a build's rollouts, and so its episodes,
differ between CPUs (docs/datasets.md), so two runs of one dataset id may have trained on different data.

XLA compiles for the host (its instruction set and LLVM's tuning for the CPU's family and model), so
bit-exact results hold on one CPU identity (:func:`cpu_identity`), not on every CPU of a vendor or vector width.
"""

from __future__ import annotations

import platform
from pathlib import Path

CPUINFO = Path("/proc/cpuinfo")

SINGLE_THREAD_XLA_FLAGS = "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"
"""XLA flags that keep XLA's CPU backend on one compute thread."""

XLA_THREAD_FLAGS: tuple[str, ...] = ("xla_cpu_multi_thread_eigen", "intra_op_parallelism_threads")
"""The XLA flags that set its CPU threading; a user's XLA_FLAGS naming one of them is left as it is."""

VECTOR_ISAS: tuple[str, ...] = ("avx512f", "avx2", "avx", "sse4_2")
"""x86 vector extensions from widest to narrowest; the first one a CPU has names its vector width."""


def _first_processor(cpuinfo: Path) -> dict[str, str]:
    """The key: value lines of the first processor of /proc/cpuinfo (empty when unreadable)."""
    fields: dict[str, str] = {}
    try:
        text = cpuinfo.read_text()
    except OSError:
        return fields
    for line in text.splitlines():
        if not line.strip():
            if fields:
                break
            continue
        key, _, value = line.partition(":")
        fields.setdefault(key.strip(), value.strip())
    return fields


def cpu_model(cpuinfo: Path = CPUINFO) -> str:
    """The CPU's model name (Linux's /proc/cpuinfo), else what :func:`platform.processor` says, else "unknown"."""
    return _first_processor(cpuinfo).get("model name") or platform.processor() or "unknown"


def cpu_record(cpuinfo: Path = CPUINFO) -> dict[str, str]:
    """What a run's config.json and a dataset build's metadata record of the processor: ``cpu`` (the model name)
    and ``cpu_identity`` (:func:`cpu_identity`, which tells apart CPUs that share a model name)."""
    return {"cpu": cpu_model(cpuinfo), "cpu_identity": cpu_identity(cpuinfo)}


def cpu_identity(cpuinfo: Path = CPUINFO) -> str:
    """What XLA's code generation depends on, as one string: model name, family/model/stepping and the widest
    vector extension, e.g. ``AMD EPYC | family 25 model 17 stepping 1 | avx512f``.

    Virtual machines often report a generic model name ("AMD EPYC", "Intel(R) Xeon(R) Processor") over several
    CPU generations; the family and model numbers tell them apart. Fields /proc/cpuinfo lacks read "?".
    """
    fields = _first_processor(cpuinfo)
    flags = set(fields.get("flags", "").split())
    isa = next((f for f in VECTOR_ISAS if f in flags), "?")
    numbers = " ".join(f"{k} {fields.get(f, '?')}" for k, f in (("family", "cpu family"), ("model", "model"),
                                                                  ("stepping", "stepping")))
    return f"{cpu_model(cpuinfo)} | {numbers} | {platform.machine() or '?'} {isa}"


def single_thread_xla(flags: str, keep_threading: bool = True) -> str:
    """``flags`` (an XLA_FLAGS value) with XLA's CPU backend on one compute thread; with ``keep_threading`` a value
    that already sets the threading (:data:`XLA_THREAD_FLAGS`) is left as it is, otherwise the one-thread flags
    go last and win (Ray trials, one per core, and the benchmark's one-thread setting).

    Why one thread: raorl's networks are small (256-wide layers, batch 256), so splitting each op across threads
    costs more synchronisation than it saves, and the vCPUs of small cloud machines are often SMT siblings
    (docs/performance.md, "Threads" gives the measured rates). ``raorl`` applies this to its own process at start;
    set XLA_FLAGS with either of :data:`XLA_THREAD_FLAGS` to choose otherwise.
    """
    if keep_threading and any(name in flags for name in XLA_THREAD_FLAGS):
        return flags
    return f"{flags} {SINGLE_THREAD_XLA_FLAGS}".strip()
