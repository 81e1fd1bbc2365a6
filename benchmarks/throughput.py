"""Training throughput of raorl against d3rlpy 2.8.1, measured as shared/design/benchmarking.md asks.

What is timed is the real hot path, :func:`raorl.train.train_chunk` (jit of a ``lax.scan`` of
``algo.update`` with on-device ``sample_batch``; one seed by default, so no seed vmap, or
``--seeds`` seeds vmapped in one call, counted as seed-updates per second), called with the unroll
period ``raorl train`` passes (:func:`raorl.train.update_period`: the TD3 family's actor step is
skipped statically on its critic-only steps), for every algorithm with the relaxed state adversary
on and off, at each batch size, on a synthetic Hopper-shaped dataset (obs 11, act 3, random
values; content does not change the work done). d3rlpy's ReBRAC, TD3+BC and
IQL run in the same process on the same data and batch size, each step being one
``ReplayBuffer.sample_transition_batch`` plus one ``update`` (what its ``fit`` loop does per step, so
its Python batch construction is counted, as a user pays it).

Method: every contender is called once untimed (that call compiles; its extra time over a steady
run is reported as compile time), then ``repeats`` rounds each run every contender once, the order
rotated per round (A B C, B C A, ...); figures are medians over rounds, ratios are medians of the
per-round ratios (the two sides of a ratio ran seconds apart). FLOPs per update are XLA's own count
(``cost_analysis`` of one lowered ``algo.update``, averaged over the unroll period), set against an
fp32 1024x256x256 matmul measured in the same rounds. Each thread setting runs in its own
subprocess, because XLA reads XLA_FLAGS once at import.

Run ``python benchmarks/throughput.py --help``; docs/performance.md holds a full run.
"""

from __future__ import annotations

import dataclasses
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

import jax
import jax.numpy as jnp
import numpy as np

from raorl import algos, train
from raorl.data import TransitionDataset
from raorl.machine import single_thread_xla
from raorl.runs.files import slice_seed
from raorl.validation import RULES, AtLeastOne, NonEmpty, check_fields

OBS_DIM, ACT_DIM = 11, 3
"""Hopper's observation and action sizes."""
DATASET_ID = "raorl/hopper/medium-v0"
"""Id whose configs/ hyperparameters the raorl contenders use (the data itself is synthetic)."""
EPISODE_LEN = 1000
"""Length of the synthetic episodes (Hopper's time limit)."""
ROOFLINE_SHAPE = (1024, 256, 256)
"""(M, K, N) of the fp32 reference matmul: a batch-1024 pass through one 256-wide hidden layer."""
ROOFLINE_MATMULS = 200
"""Chained matmuls per timed roofline run."""
Threads = Literal["all", "1"]
ENSEMBLE_ALGOS = ("sac_n", "rorl")
"""Algorithms measured at each critic ensemble size of --ensembles."""
D3RLPY_ALGOS = ("rebrac", "td3bc", "iql")
"""Algorithms d3rlpy has a counterpart of (it has no SAC-N or RORL)."""


@dataclass(frozen=True)
class BenchConfig:
    """Updates per second of raorl's train_chunk against d3rlpy, interleaved, medians (docs/performance.md)."""

    __pydantic_config__ = RULES

    algos: Annotated[tuple[Literal["rebrac", "td3bc", "iql", "sac_n", "rorl"], ...], NonEmpty] = (
        "rebrac", "td3bc", "iql", "sac_n", "rorl")
    """Algorithms to measure (each with the adversary on and off; sac_n and rorl at every size of --ensembles)."""
    ensembles: Annotated[tuple[AtLeastOne, ...], NonEmpty] = (2, 10)
    """Critic ensemble sizes of sac_n and rorl (the RAORL paper's RORL-2 and RORL-10)."""
    batch_sizes: Annotated[tuple[AtLeastOne, ...], NonEmpty] = (256, 1024)
    """Minibatch sizes to measure."""
    seeds: Annotated[tuple[AtLeastOne, ...], NonEmpty] = (1,)
    """Seeds trained together in one train_chunk call (vmapped), one raorl contender per count; its rate is seed-updates per second."""
    repeats: AtLeastOne = 5
    """Timed rounds; each runs every contender once, in an order rotated per round. Figures are medians."""
    updates: AtLeastOne = 50
    """raorl updates per timed run, one train_chunk call; keep it a multiple of policy_freq (2) so the delayed actor is unrolled as in raorl train."""
    d3rlpy_updates: AtLeastOne = 20
    """d3rlpy steps per timed run (each one sample_transition_batch + update, timed as a whole run)."""
    d3rlpy: bool = True
    """Also run d3rlpy's ReBRAC / TD3+BC / IQL in the same process (needs torch and d3rlpy, see docs/performance.md)."""
    threads: Annotated[tuple[Threads, ...], NonEmpty] = ("all", "1")
    """Thread settings, one subprocess each: all = every core for XLA and torch (their defaults); 1 = one thread for both."""
    transitions: AtLeastOne = 200_000
    """Transitions in the synthetic Hopper-shaped dataset."""
    quick: bool = False
    """Smoke-sized run: 2 rounds of 6 updates at batch 256, all cores only (overrides the fields it names)."""
    json: Path | None = None
    """Also write every measurement, per-round times included, to this JSON file."""

    def __post_init__(self) -> None:
        check_fields(self)

    def effective(self) -> BenchConfig:
        """The configuration actually run (``--quick`` shrinks it)."""
        if not self.quick:
            return self
        return dataclasses.replace(self, repeats=2, updates=6, d3rlpy_updates=5, batch_sizes=(256,), threads=("all",))


@dataclass
class Contender:
    """One thing to time: ``run()`` does ``work`` updates (or matmuls) and returns once they are done."""

    label: str
    library: str
    """raorl, d3rlpy, or the roofline's backend (xla, torch)."""
    algo: str
    batch_size: int
    adversary: bool
    seeds: int
    """Seeds vmapped in one call (raorl); 1 for everything else."""
    network: str
    """Network shape in words, e.g. 'actor 3x256, critic 3x256+LN'."""
    run: Callable[[], float | None]
    """Runs ``work`` updates; returns the seconds spent building batches in Python, where that is separate."""
    work: int
    flops: float | None = None
    """FLOPs of one unit of work (XLA's count for raorl, 2MKN for the matmul), None where unknown."""
    period: int = 1
    """raorl's unroll period (train.update_period): updates per scan iteration, the actor in the first only."""


@dataclass
class Measurement:
    """Timings of one contender: the untimed first call and one (wall, CPU, batch-build) triple per round."""

    contender: Contender
    first_s: float
    wall_s: list[float] = field(default_factory=list)
    cpu_s: list[float] = field(default_factory=list)
    batch_s: list[float] = field(default_factory=list)

    @property
    def rate(self) -> float:
        """Median updates (or matmuls) per second over the rounds."""
        return self.contender.work / statistics.median(self.wall_s)

    @property
    def compile_s(self) -> float:
        """First call minus a steady run: tracing, compilation and first-touch allocation."""
        return max(self.first_s - statistics.median(self.wall_s), 0.0)

    def summary(self) -> dict[str, Any]:
        c = self.contender
        out = {k: getattr(c, k) for k in ("label", "library", "algo", "batch_size", "adversary", "seeds", "network", "work",
                                               "flops", "period")}
        out.update(first_s=self.first_s, wall_s=self.wall_s, cpu_s=self.cpu_s, batch_s=self.batch_s,
                   rate=self.rate, compile_s=self.compile_s,
                   cores_busy=statistics.median(cpu / wall for cpu, wall in zip(self.cpu_s, self.wall_s)))
        if self.batch_s:
            out["batch_share"] = statistics.median(b / w for b, w in zip(self.batch_s, self.wall_s))
        if c.flops is not None:
            out["gflops"] = c.flops * self.rate / 1e9
        return out


def measure(contenders: Sequence[Contender], repeats: int, log: Callable[[str], None] = lambda s: None) -> list[Measurement]:
    """Warm up every contender once, then ``repeats`` interleaved rounds (order rotated per round)."""
    results = []
    for c in contenders:
        t0 = time.perf_counter()
        c.run()
        results.append(Measurement(c, time.perf_counter() - t0))
        log(f"  first call {c.label}: {results[-1].first_s:.1f} s")
    for r in range(repeats):
        k = r % len(results)
        for m in results[k:] + results[:k]:
            w0, c0 = time.perf_counter(), time.process_time()
            batch = m.contender.run()
            m.wall_s.append(time.perf_counter() - w0)
            m.cpu_s.append(time.process_time() - c0)
            if batch is not None:
                m.batch_s.append(batch)
        log(f"  round {r + 1}/{repeats} done")
    return results


def synthetic_arrays(n: int, seed: int = 0) -> dict[str, np.ndarray]:
    """Random Hopper-shaped transitions in episodes of EPISODE_LEN (the last one shorter), s' = next s."""
    rng = np.random.default_rng(seed)
    obs = rng.standard_normal((n + 1, OBS_DIM), dtype=np.float32)
    actions = rng.uniform(-1.0, 1.0, (n, ACT_DIM)).astype(np.float32)
    ends = np.append(np.arange(EPISODE_LEN, n, EPISODE_LEN), n)
    timeouts = np.zeros(n, np.float32)
    timeouts[ends - 1] = 1.0
    next_actions = np.concatenate([actions[1:], actions[-1:]])
    next_actions[ends - 1] = actions[ends - 1]
    return {"observations": obs[:-1], "actions": actions, "rewards": rng.standard_normal(n, dtype=np.float32),
            "next_observations": obs[1:], "next_actions": next_actions, "terminals": np.zeros(n, np.float32),
            "timeouts": timeouts, "episode_ends": ends}


def synthetic_dataset(arrays: dict[str, np.ndarray]) -> TransitionDataset:
    ends = arrays["episode_ends"]
    fields_ = {k: v.copy() for k, v in arrays.items() if k != "episode_ends"}
    return TransitionDataset(**fields_, episode_starts=np.concatenate([[0], ends[:-1]]), episode_ends=ends,
                             env_id=None, ref_min_score=None, ref_max_score=None, name="synthetic-hopper",
                             source="<synthetic>")


def update_flops(algo_name: str, acfg: Any, states: Any, data: dict[str, jax.Array], period: int) -> float:
    """XLA's FLOP count of one ``algo.update`` (one seed, one batch; sampling excluded), averaged
    over train_chunk's unroll period: one actor+critic update and ``period - 1`` critic-only ones.

    Counted on the update alone because XLA's cost analysis counts a while loop's body once,
    whatever its trip count, so train_chunk's own count would not scale with its length. The
    lowered module is analysed, which saves a compile per contender; for ReBRAC at batch 256 its
    count was within 1% of the compiled module's.
    """
    algo = algos.ALGOS[algo_name]
    state = slice_seed(states, 0)
    batch = train.sample_batch(jax.random.PRNGKey(0), data, acfg.batch_size)

    def count(**kwargs: bool) -> float:
        update = jax.jit(algo.update, static_argnames=("cfg", *kwargs))
        cost = update.lower(state, batch, cfg=acfg, **kwargs).cost_analysis()
        return float((cost[0] if isinstance(cost, list) else cost)["flops"])

    if period == 1:
        return count()
    return (count(actor_step=True) + (period - 1) * count(actor_step=False)) / period


def _network(hidden: Sequence[int], critic_ln: bool, value: bool = False) -> str:
    shape = f"{len(hidden)}x{hidden[0]}" if len(set(hidden)) == 1 else "-".join(map(str, hidden))
    return f"actor {shape}, critic {shape}{'+LN' if critic_ln else ''}{f', value {shape}' if value else ''}"


def raorl_contender(ds: TransitionDataset, algo_name: str, batch_size: int, adversary: bool, updates: int,
                    count_flops: bool = True, seeds: int = 1, num_critics: int | None = None) -> Contender:
    """``train_chunk`` of ``seeds`` seeds, configured and called exactly as ``raorl train --seeds`` would for DATASET_ID
    (with ``--set num_critics=N`` where given, named e.g. rorl-10).

    Its work is ``updates * seeds`` seed-updates, so rates compare per seed across seed counts.
    """
    overrides = () if num_critics is None else (f"num_critics={num_critics}",)
    tcfg = train.TrainConfig(algo=algo_name, adversary=adversary, batch_size=batch_size, set=overrides)
    acfg = train.algo_config(tcfg, DATASET_ID)
    algo = algos.ALGOS[algo_name]
    arrays, mean, std = train.prepare_arrays(ds, acfg)
    data = {k: jnp.asarray(v) for k, v in arrays.items()}
    carry = list(train.init_states(algo, acfg, 0, seeds, ds, mean, std))
    # the chunk starts at step 0 of a chunk of `updates`, as raorl train's first one does
    period = train.update_period(acfg, 0, updates)
    flops = update_flops(algo_name, acfg, carry[0], data, period) if count_flops else None

    def run() -> None:
        # feed the returned states back, as raorl train does from chunk to chunk
        states, keys, metrics = train.train_chunk(carry[0], carry[1], data, algo_name, acfg, updates, period)
        jax.block_until_ready((states, keys, metrics))
        carry[:] = [states, keys]

    network = _network(acfg.hidden_dims, getattr(acfg, "critic_layer_norm", False), value=algo_name == "iql")
    if num_critics is not None:
        network += f" x{num_critics} critics"
    name = algo_name if num_critics is None else f"{algo_name}-{num_critics}"
    label = f"raorl {name}{' +adv' if adversary else ''} b{batch_size}{f' x{seeds} seeds' if seeds > 1 else ''}"
    return Contender(label, "raorl", name, batch_size, adversary, seeds, network, run, updates * seeds, flops, period)


def d3rlpy_contender(buffer: Any, algo_name: str, batch_size: int, hidden: Sequence[int] | None, critic_ln: bool,
                     updates: int) -> Contender:
    """d3rlpy's algorithm; ``hidden=None`` keeps d3rlpy's default encoders, else every network gets ``hidden``."""
    import d3rlpy
    from d3rlpy.models.encoders import VectorEncoderFactory

    config_cls = {"rebrac": d3rlpy.algos.ReBRACConfig, "td3bc": d3rlpy.algos.TD3PlusBCConfig,
                  "iql": d3rlpy.algos.IQLConfig}[algo_name]
    kwargs: dict[str, Any] = {"batch_size": batch_size}
    if hidden is not None:
        kwargs["actor_encoder_factory"] = VectorEncoderFactory(list(hidden))
        kwargs["critic_encoder_factory"] = VectorEncoderFactory(list(hidden), use_layer_norm=critic_ln)
        if algo_name == "iql":
            kwargs["value_encoder_factory"] = VectorEncoderFactory(list(hidden))
    algo = config_cls(**kwargs).create(device="cpu:0")
    algo.build_with_dataset(buffer)

    def run() -> float:
        # one fit() step: sample a TransitionMiniBatch from the ReplayBuffer, then update on it
        sampling = 0.0
        for _ in range(updates):
            t0 = time.perf_counter()
            batch = buffer.sample_transition_batch(batch_size)
            sampling += time.perf_counter() - t0
            algo.update(batch)
        return sampling

    network = _torch_network(algo.impl.modules) + ("" if hidden is not None else " (d3rlpy defaults)")
    label = f"d3rlpy {algo_name}{'' if hidden is not None else ' defaults'} b{batch_size}"
    return Contender(label, "d3rlpy", algo_name, batch_size, False, 1, network, run, updates)


def _torch_network(modules: Any) -> str:
    """The shapes d3rlpy actually built, read off its torch modules (hidden Linear widths, LayerNorm)."""
    import torch

    def describe(module: torch.nn.Module) -> tuple[list[int], bool]:
        linears = [m.out_features for m in module.modules() if isinstance(m, torch.nn.Linear)]
        return linears[:-1], any(isinstance(m, torch.nn.LayerNorm) for m in module.modules())

    actor, _ = describe(modules.policy)
    critic, ln = describe(modules.q_funcs[0])
    text = _network(actor, False).split(",")[0] + "," + _network(critic, ln).split(",")[1]
    if hasattr(modules, "value_func"):
        text += ", value " + _network(describe(modules.value_func)[0], False).split(",")[0].removeprefix("actor ")
    return text


def xla_matmul_contender() -> Contender:
    """ROOFLINE_MATMULS chained fp32 matmuls in one jitted loop (no dispatch between them)."""
    m, k, n = ROOFLINE_SHAPE
    kx, kw = jax.random.split(jax.random.PRNGKey(0))
    x = jax.random.normal(kx, (m, k))
    # an orthogonal w keeps the chain's norm fixed, so no overflow or denormals change the speed
    w = jnp.linalg.qr(jax.random.normal(kw, (k, n)))[0]
    chain = jax.jit(lambda x, w: jax.lax.fori_loop(0, ROOFLINE_MATMULS, lambda _, y: y @ w, x))

    def run() -> None:
        chain(x, w).block_until_ready()

    return Contender("xla matmul 1024x256x256", "xla", "matmul", m, False, 1, "-", run, ROOFLINE_MATMULS, 2.0 * m * k * n)


def torch_matmul_contender() -> Contender:
    """The same chain in torch (oneDNN / MKL), one call per matmul as a torch training step makes them."""
    import torch

    m, k, n = ROOFLINE_SHAPE
    gen = torch.Generator().manual_seed(0)
    x = torch.randn(m, k, generator=gen)
    w = torch.linalg.qr(torch.randn(k, n, generator=gen))[0]

    def run() -> None:
        with torch.no_grad():
            y = x
            for _ in range(ROOFLINE_MATMULS):
                y = y @ w

    return Contender("torch matmul 1024x256x256", "torch", "matmul", m, False, 1, "-", run, ROOFLINE_MATMULS, 2.0 * m * k * n)


def machine_info() -> dict[str, Any]:
    cpuinfo = Path("/proc/cpuinfo")
    lines = cpuinfo.read_text().splitlines() if cpuinfo.exists() else []
    cpu = next((line.split(":", 1)[1].strip() for line in lines if line.startswith("model name")), platform.processor())
    import flax
    import jaxlib
    import optax

    return {"cpu": cpu, "cores": os.cpu_count(), "platform": platform.platform(), "python": platform.python_version(),
            "jax": jax.__version__, "jaxlib": jaxlib.__version__, "flax": flax.__version__, "optax": optax.__version__,
            "numpy": np.__version__}


def worker(cfg: BenchConfig, threads: Threads, log: Callable[[str], None]) -> dict[str, Any]:
    """Every contender of one thread setting in this process; XLA_FLAGS must already be set (see main)."""
    info = machine_info() | {"threads": threads, "xla_flags": os.environ.get("XLA_FLAGS", ""),
                             "loadavg_start": os.getloadavg()}
    arrays = synthetic_arrays(cfg.transitions)
    ds = synthetic_dataset(arrays)
    contenders = [xla_matmul_contender()]
    buffer = None
    if cfg.d3rlpy:
        import d3rlpy
        import torch

        if threads == "1":
            torch.set_num_threads(1)
        info |= {"torch": torch.__version__, "d3rlpy": d3rlpy.__version__, "torch_threads": torch.get_num_threads(),
                 "torch_interop_threads": torch.get_num_interop_threads()}
        contenders.append(torch_matmul_contender())
        buffer = d3rlpy.dataset.MDPDataset(arrays["observations"], arrays["actions"], arrays["rewards"],
                                           arrays["terminals"], arrays["timeouts"],
                                           action_space=d3rlpy.ActionSpace.CONTINUOUS)
    for batch_size in cfg.batch_sizes:
        for algo_name in cfg.algos:
            for num_critics in cfg.ensembles if algo_name in ENSEMBLE_ALGOS else (None,):
                for adversary in (False, True):
                    for seeds in cfg.seeds:
                        log(f"[threads={threads}] building raorl {algo_name} critics={num_critics} "
                            f"adversary={adversary} b{batch_size} seeds={seeds}")
                        contenders.append(raorl_contender(ds, algo_name, batch_size, adversary, cfg.updates, seeds=seeds,
                                                          num_critics=num_critics))
            if buffer is not None and algo_name in D3RLPY_ALGOS:
                acfg = train.algo_config(train.TrainConfig(algo=algo_name, batch_size=batch_size), DATASET_ID)
                ln = getattr(acfg, "critic_layer_norm", False)
                contenders.append(d3rlpy_contender(buffer, algo_name, batch_size, acfg.hidden_dims, ln, cfg.d3rlpy_updates))
                if algo_name == "rebrac":
                    contenders.append(d3rlpy_contender(buffer, algo_name, batch_size, None, False, cfg.d3rlpy_updates))
    log(f"[threads={threads}] {len(contenders)} contenders, {cfg.repeats} rounds")
    results = measure(contenders, cfg.repeats, log)
    return {"info": info | {"loadavg_end": os.getloadavg()}, "results": [m.summary() for m in results]}


def thread_env(threads: Threads) -> dict[str, str]:
    env = dict(os.environ, JAX_PLATFORMS="cpu")
    if threads == "1":
        env["XLA_FLAGS"] = single_thread_xla(env.get("XLA_FLAGS", ""), keep_threading=False)
        env["OMP_NUM_THREADS"] = env["MKL_NUM_THREADS"] = "1"
    return env


def run_setting(cfg: BenchConfig, threads: Threads) -> dict[str, Any]:
    """One thread setting in a fresh interpreter (XLA reads XLA_FLAGS once, at import)."""
    with tempfile.TemporaryDirectory() as tmp:
        spec, out = Path(tmp) / "spec.json", Path(tmp) / "out.json"
        spec.write_text(json.dumps({"cfg": _jsonable(cfg), "threads": threads, "out": str(out)}))
        subprocess.run([sys.executable, __file__, "--worker", str(spec)], env=thread_env(threads), check=True)
        return json.loads(out.read_text())


def _worker_main(spec_path: str) -> None:
    spec = json.loads(Path(spec_path).read_text())
    raw = spec["cfg"]
    cfg = BenchConfig(**{**raw, "json": None,
                         **{k: tuple(raw[k]) for k in ("algos", "ensembles", "batch_sizes", "seeds", "threads")}})
    result = worker(cfg, spec["threads"], log=lambda s: print(s, file=sys.stderr, flush=True))
    Path(spec["out"]).write_text(json.dumps(result))


def _jsonable(obj: Any) -> Any:
    if dataclasses.is_dataclass(obj):
        return {f.name: _jsonable(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, (tuple, list)):
        return [_jsonable(v) for v in obj]
    return str(obj) if isinstance(obj, Path) else obj


def paired_ratio(a: dict[str, Any], b: dict[str, Any]) -> tuple[float, float, float]:
    """(median, min, max) over rounds of rate_a / rate_b, each round's two runs taken seconds apart."""
    ratios = [(a["work"] / ta) / (b["work"] / tb) for ta, tb in zip(a["wall_s"], b["wall_s"])]
    return statistics.median(ratios), min(ratios), max(ratios)


def report(setting: dict[str, Any], threads: Threads) -> tuple[str, list[dict[str, Any]]]:
    """Markdown tables of one thread setting and the targets evaluated on it."""
    res = setting["results"]
    info = setting["info"]
    by_label = {r["label"]: r for r in res}
    roof = by_label["xla matmul 1024x256x256"]["gflops"]
    lines = [f"### Threads: {threads}", "",
             f"XLA_FLAGS=`{info['xla_flags'] or '(unset)'}`"
             + (f", torch threads {info['torch_threads']} (interop {info['torch_interop_threads']})" if "torch" in info else "")
             + f"; load average {info['loadavg_start'][0]:.2f} at start, {info['loadavg_end'][0]:.2f} at end.", "",
             "| contender | network | unroll period | updates/s (median) | min-max | compile s | GFLOP/update | GFLOP/s | % of XLA matmul | cores busy | batch build |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in res:
        rates = [r["work"] / t for t in r["wall_s"]]
        gf = f"{r['flops'] / 1e9:.3f}" if r["flops"] is not None and r["library"] == "raorl" else "-"
        gfs = f"{r['gflops']:.1f}" if "gflops" in r else "-"
        pct = f"{100 * r['gflops'] / roof:.0f}%" if "gflops" in r and r["library"] == "raorl" else "-"
        share = f"{100 * r['batch_share']:.0f}%" if "batch_share" in r else "on device"
        if r["library"] in ("xla", "torch"):
            share = "-"
        unit = " matmuls/s" if r["library"] in ("xla", "torch") else ""
        period = r["period"] if r["library"] == "raorl" else "-"
        lines.append(f"| {r['label']} | {r['network']} | {period} | {r['rate']:.1f}{unit} | {min(rates):.1f}-{max(rates):.1f} | "
                     f"{r['compile_s']:.1f} | {gf} | {gfs} | {pct} | {r['cores_busy']:.2f} | {share} |")
    torch_roof = by_label.get("torch matmul 1024x256x256", {}).get("gflops")
    if torch_roof is not None and torch_roof < 0.5 * roof:
        # seen on an oversubscribed machine: torch's OpenMP threads stall, which is not d3rlpy's code
        lines += ["", f"Warning: torch's matmul ran at {100 * torch_roof / roof:.0f}% of XLA's here, so the d3rlpy "
                      "ratios of this setting measure thread contention more than the libraries."]
    lines += ["", "| ratio (median of per-round ratios) | median | min-max |", "|---|---|---|"]
    targets: list[dict[str, Any]] = []
    for r in res:
        if r["library"] != "raorl":
            continue
        b, algo = r["batch_size"], r["algo"]
        if r["seeds"] > 1:
            single = by_label.get(r["label"].removesuffix(f" x{r['seeds']} seeds"))
            if single is not None:
                med, lo, hi = paired_ratio(r, single)
                lines.append(f"| {r['label'].removeprefix('raorl ')}: seed-updates/s against 1 seed | {med:.2f} | {lo:.2f}-{hi:.2f} |")
            continue
        rebrac = by_label.get(f"raorl rebrac b{b}")
        if algo.split("-")[0] in ENSEMBLE_ALGOS and not r["adversary"] and rebrac is not None:
            med, lo, hi = paired_ratio(r, rebrac)
            lines.append(f"| {algo} b{b}: updates/s / ReBRAC's | {med:.2f} | {lo:.2f}-{hi:.2f} |")
        if r["adversary"]:
            med, lo, hi = paired_ratio(by_label[f"raorl {algo} b{b}"], r)
            lines.append(f"| {algo} b{b}: time with adversary / without | {med:.2f} | {lo:.2f}-{hi:.2f} |")
            targets.append({"target": f"adversary adds <= 30% to {algo}'s update time, batch {b}, threads {threads}",
                            "value": f"{100 * (med - 1):+.0f}%", "met": med <= 1.30})
            continue
        for variant in ("", " defaults"):
            other = by_label.get(f"d3rlpy {algo}{variant} b{b}")
            if other is None:
                continue
            med, lo, hi = paired_ratio(r, other)
            lines.append(f"| raorl {algo} / d3rlpy {algo}{variant or ' (same networks)'}, b{b}: updates/s | {med:.2f} | {lo:.2f}-{hi:.2f} |")
            if algo == "rebrac" and b == 1024:
                targets.append({"target": f"raorl ReBRAC >= 1.3x d3rlpy ReBRAC{variant or ' (same networks)'}, batch 1024, threads {threads}",
                                "value": f"{med:.2f}x", "met": med >= 1.3})
    return "\n".join(lines), targets


def main(cfg: BenchConfig) -> dict[str, Any]:
    """Run every thread setting, print the markdown report, optionally write JSON; returns the raw results."""
    cfg = cfg.effective()
    if cfg.d3rlpy:
        try:
            import d3rlpy  # noqa: F401
        except ImportError as e:
            raise SystemExit(f"d3rlpy is not installed ({e}): see docs/performance.md to install it, "
                             "or pass --no-d3rlpy") from e
    settings = {t: run_setting(cfg, t) for t in cfg.threads}
    first = next(iter(settings.values()))["info"]
    out = [f"## raorl training throughput ({'quick' if cfg.quick else 'full'} run)", "",
           f"Machine: {first['cpu']}, {first['cores']} cores, {first['platform']}. Python {first['python']}, "
           f"jax {first['jax']}, jaxlib {first['jaxlib']}, flax {first['flax']}, optax {first['optax']}, numpy {first['numpy']}"
           + (f", torch {first['torch']}, d3rlpy {first['d3rlpy']}" if "torch" in first else "") + ".", "",
           f"Data: synthetic Hopper-shaped ({OBS_DIM} obs, {ACT_DIM} act), {cfg.transitions:,} transitions. "
           f"{cfg.repeats} interleaved rounds; per round and contender one train_chunk of {cfg.updates} updates "
           f"(raorl, {' / '.join(map(str, cfg.seeds))} seed{'s' if cfg.seeds != (1,) else ''} vmapped), "
           f"{cfg.d3rlpy_updates} d3rlpy steps, {ROOFLINE_MATMULS} chained matmuls.", ""]
    targets = []
    for threads, setting in settings.items():
        text, t = report(setting, threads)
        out += [text, ""]
        targets += t
    if len(settings) == 2:
        out += _thread_scaling(settings)
    out += ["### Targets", "", "| target | measured | met |", "|---|---|---|"]
    out += [f"| {t['target']} | {t['value']} | {'yes' if t['met'] else 'NO'} |" for t in targets]
    print("\n".join(out))
    payload = {"config": _jsonable(cfg), "settings": settings, "targets": targets}
    if cfg.json is not None:
        cfg.json.write_text(json.dumps(payload, indent=1))
    return payload


def _thread_scaling(settings: dict[str, dict[str, Any]]) -> list[str]:
    """All cores against one thread, per contender. Two processes run one after the other: indicative only."""
    many = {r["label"]: r for r in settings["all"]["results"]}
    one = {r["label"]: r for r in settings["1"]["results"]}
    lines = ["### All cores against one thread (separate processes, not interleaved: indicative only)", "",
             "| contender | all cores | 1 thread | speed-up |", "|---|---|---|---|"]
    for label, r in many.items():
        if label in one:
            lines.append(f"| {label} | {r['rate']:.1f} | {one[label]['rate']:.1f} | {r['rate'] / one[label]['rate']:.2f}x |")
    return lines + [""]


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--worker":
        _worker_main(sys.argv[2])
    else:
        import tyro

        main(tyro.cli(BenchConfig))
