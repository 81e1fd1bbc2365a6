"""Where the time of one raorl update goes on the CPU: XLA's own per-kernel trace, grouped by kind.

Runs :func:`raorl.train.train_chunk` exactly as ``benchmarks/throughput.py`` times it (one seed,
the unroll period ``raorl train`` uses, synthetic Hopper-shaped data), records one call with
``jax.profiler.trace`` and sums the durations of XLA's thunks (one per compiled kernel: a fused
matmul, a loop fusion of elementwise ops, a copy). Kernels are grouped by the kind in their name
(``ynn_fusion``: a matmul through XLA's YNNPACK library; ``dot``: a matmul through Eigen;
everything else: elementwise, reduction and copy fusions), and the costliest single kernels are
listed with the operation of the model they come from and their achieved GFLOP/s. What this
answers: how much of the update is matmul, and how far the rest could move it.

Usage: ``XLA_FLAGS="--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"
python benchmarks/profile_update.py --algo rebrac --batch-size 1024 [--adversary]``.
Shares and ratios are meaningful on a loaded machine; absolute milliseconds are not.
"""

from __future__ import annotations

import collections
import gzip
import json
import re
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import jax
import jax.numpy as jnp
import tyro

sys.path.insert(0, str(Path(__file__).resolve().parent))
import throughput  # noqa: E402  (same directory: the contender is built exactly as it is timed)

from raorl import algos, train  # noqa: E402


MATMUL_KINDS = ("ynn_fusion", "dot")
"""Kernel name prefixes of matmuls (YNNPACK fusions are built around one dot)."""


@dataclass(frozen=True)
class ProfileArgs:
    """Per-kernel time split of one train_chunk call (see the module docstring)."""

    algo: Literal["rebrac", "td3bc", "iql"] = "rebrac"
    """Base algorithm."""
    batch_size: int = 1024
    """Minibatch size."""
    adversary: bool = False
    """With the relaxed state adversary."""
    updates: int = 20
    """Updates in the profiled train_chunk call (a multiple of the unroll period)."""
    top: int = 12
    """Costliest single kernels to list."""
    transitions: int = 50_000
    """Size of the synthetic dataset."""


def _kernel_info(hlo: str) -> dict[str, tuple[str, str]]:
    """Kernel name -> (result shape, model operation from its metadata), from the compiled HLO text."""
    info = {}
    for m in re.finditer(r"^\s*(?:ROOT )?%([\w.\-]+) = (\S+) (.*)$", hlo, re.M):
        op = re.search(r'op_name="([^"]*)"', m.group(3))
        info[m.group(1)] = (m.group(2), op.group(1).removeprefix("jit(train_chunk)/while/body/") if op else "")
    return info


def _dot_flops(hlo: str) -> dict[str, float]:
    """FLOPs of every kernel that is a matmul (a ``dot`` or a fusion whose computation holds one)."""
    shapes: dict[str, list[int]] = {}
    for m in re.finditer(r"%([\w.\-]+) = f32\[([\d,]*)\]", hlo):
        shapes[m.group(1)] = [int(d) for d in m.group(2).split(",") if d]
    flops: dict[str, float] = {}
    computations = dict(re.findall(r"^(?:%)?([\w.\-]+) .*?\{\n(.*?)\n\}", hlo, re.M | re.S))
    for m in re.finditer(r"%([\w.\-]+) = f32\[([\d,]*)\]\{[^}]*\} (dot|fusion)\((.*?)\)(.*)", hlo):
        name, out, kind, args, rest = m.groups()
        body = f"{m.group(0)}"
        if kind == "fusion":
            called = re.search(r"calls=%([\w.\-]+)", rest)
            body = computations.get(called.group(1), "") if called else ""
        dot = re.search(r"= f32\[([\d,]*)\]\{[^}]*\} dot\(%([\w.\-]+), .*?lhs_contracting_dims=\{([\d,]*)\}", body)
        if dot is None:
            continue
        lhs = shapes.get(dot.group(2))
        if lhs is None:
            continue
        out_size = 1
        for d in dot.group(1).split(","):
            out_size *= int(d) if d else 1
        contract = 1
        for axis in dot.group(3).split(","):
            contract *= lhs[int(axis)] if axis else 1
        flops[name] = 2.0 * out_size * contract
    return flops


def main(args: ProfileArgs) -> None:
    ds = throughput.synthetic_dataset(throughput.synthetic_arrays(args.transitions))
    tcfg = train.TrainConfig(algo=args.algo, adversary=args.adversary, batch_size=args.batch_size)
    acfg = train.algo_config(tcfg, throughput.DATASET_ID)
    algo = algos.ALGOS[args.algo]
    arrays, mean, std = train.prepare_arrays(ds, acfg)
    data = {k: jnp.asarray(v) for k, v in arrays.items()}
    states, keys = train.init_states(algo, acfg, 0, 1, ds, mean, std)
    period = train.update_period(acfg, 0, args.updates)
    hlo = train.train_chunk.lower(states, keys, data, args.algo, acfg, args.updates, period).compile().as_text()
    info, flops = _kernel_info(hlo), _dot_flops(hlo)
    for _ in range(2):  # compile and warm up
        states, keys, _m = train.train_chunk(states, keys, data, args.algo, acfg, args.updates, period)
        jax.block_until_ready(states)
    with tempfile.TemporaryDirectory() as folder:
        with jax.profiler.trace(folder, create_perfetto_trace=True):
            out = train.train_chunk(states, keys, data, args.algo, acfg, args.updates, period)
            jax.block_until_ready(out)
        trace_file = next(Path(folder).rglob("*.trace.json.gz"))
        events = json.loads(gzip.decompress(trace_file.read_bytes()))
    events = events["traceEvents"] if isinstance(events, dict) else events
    per_kernel: collections.Counter[str] = collections.Counter()
    calls: collections.Counter[str] = collections.Counter()
    for e in events:
        name = e.get("name", "")
        if e.get("ph") == "X" and name in info:
            per_kernel[name] += e.get("dur", 0) / 1e3
            calls[name] += 1
    total = sum(per_kernel.values())
    kinds: collections.Counter[str] = collections.Counter()
    for name, ms in per_kernel.items():
        kinds[re.sub(r"\.\d+$", "", name)] += ms
    matmul = sum(ms for name, ms in per_kernel.items() if name.startswith(MATMUL_KINDS))
    label = f"{args.algo}{' +adv' if args.adversary else ''} b{args.batch_size}"
    print(f"## {label}: {args.updates} updates, kernels {total:.1f} ms ({total / args.updates:.2f} ms/update); "
          f"matmul kernels {100 * matmul / total:.0f}%, other {100 * (total - matmul) / total:.0f}%\n")
    print("| kernel kind | ms | share |\n|---|---|---|")
    for kind, ms in kinds.most_common():
        if ms / total >= 0.005:
            print(f"| {kind} | {ms:.1f} | {100 * ms / total:.1f}% |")
    print("\n| costliest kernels | calls | ms | share | GFLOP/s | shape | operation |\n|---|---|---|---|---|---|---|")
    for name, ms in per_kernel.most_common(args.top):
        rate = f"{flops[name] * calls[name] / ms / 1e6:.1f}" if name in flops else "-"
        shape, op = info[name]
        print(f"| {name} | {calls[name]} | {ms:.1f} | {100 * ms / total:.1f}% | {rate} | {shape} | {op[-70:]} |")


if __name__ == "__main__":
    main(tyro.cli(ProfileArgs))
