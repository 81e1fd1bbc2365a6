"""The training loop: many updates fused in one jitted ``lax.scan``, seeds batched with ``jax.vmap``.

Per evaluation interval the loop makes exactly one call into XLA, which samples minibatches from
the dataset held on the device and runs ``eval_every`` updates of every seed. Between calls it
evaluates each seed in the Gymnasium task, logs, and checkpoints. Because the chunk boundaries
are the evaluation steps and all randomness lives in the checkpointed state, a resumed run
reproduces an uninterrupted one bit for bit.

The run directory's files are raorl.runs's, one module per part (what config.json records, the resume check,
the agent files, the lock, reading a run back); this module writes them as it trains.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from types import ModuleType
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from raorl import adversary, algos
from raorl.checkpoint import atomic_write_bytes, load_state, save_state
from raorl.commands.train import TrainConfig
from raorl.curves import plot_score_curves
from raorl.data import Batch, TransitionDataset, load
from raorl.data.spec import DatasetSpec
from raorl.data.task import evaluable, with_task
from raorl.data.spec import parse as parse_spec
from raorl.jsonl import append_rows, write_rows
from raorl.runs.evaluate import eval_seed, evaluate_states
from raorl.runs.files import agent_files, save_agents, slice_seed, stored_actors
from raorl.runs.load import STATE_FILE, read_metrics
from raorl.runs.lock import run_lock
from raorl.runs.record import run_record
from raorl.runs.resume import check_resume


@dataclass
class TrainResult:
    run_dir: Path
    step: int
    scores: np.ndarray
    """Last normalised score of each seed (mean over episodes)."""
    history: list[dict[str, Any]] = field(default_factory=list)
    data_level: float | None = None
    """The training data's own level in the same units (TransitionDataset.data_level)."""
    timing: dict[str, float] = field(default_factory=dict)
    """Where this process's time went, in seconds: data (loading, and building on first use), compile (XLA, once
    per chunk shape), updates, evaluation, and total (the rest: setup, checkpoints, logs)."""

    def timing_line(self) -> str:
        """``time: 4 min 30 s = data 21 s + compilation 19 s + updates 3 min 42 s (90 updates/s) + ...``."""
        t = self.timing
        rest = t["total"] - t["data"] - t["compile"] - t["updates"] - t["evaluation"]
        rate = f" ({t['update_count'] / t['updates']:.0f} updates/s)" if t["updates"] > 0 else ""
        return (f"time: {_duration(t['total'])} = data {_duration(t['data'])} + compilation {_duration(t['compile'])}"
                f" + updates {_duration(t['updates'])}{rate} + evaluation {_duration(t['evaluation'])}"
                f" + other {_duration(rest)}")


def _duration(seconds: float) -> str:
    minutes, rest = divmod(max(seconds, 0.0), 60)
    return f"{int(minutes)} min {rest:.0f} s" if minutes else f"{rest:.1f} s"


class TrainingDiverged(RuntimeError):
    """A loss became NaN or inf; the last good checkpoint is kept."""


def parse_overrides(pairs: tuple[str, ...]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for pair in pairs:
        if "=" not in pair:
            raise ValueError(f"--set expects key=value, got {pair!r}")
        key, raw = pair.split("=", 1)
        try:
            value: Any = json.loads(raw)
        except json.JSONDecodeError:
            value = raw
        out[key.strip()] = value
    return out


def algo_config(cfg: TrainConfig, dataset: DatasetSpec | str) -> Any:
    """The algorithm Config of a run: configs/ under the resolved profile, then the flags."""
    spec = parse_spec(dataset) if isinstance(dataset, str) else dataset
    overrides = parse_overrides(cfg.set)
    if cfg.batch_size is not None:
        overrides["batch_size"] = cfg.batch_size
    if cfg.alpha is not None:
        overrides["alpha"] = cfg.alpha
    if cfg.eps is not None:
        overrides["eps_scale"] = cfg.eps
    if cfg.eps_unit is not None:
        overrides["radius_unit"] = cfg.eps_unit
    overrides["adversary"] = cfg.adversary
    overrides["total_steps"] = cfg.steps
    return algos.get_config(cfg.algo, spec, algos.resolve_profile(cfg.profile, spec, cfg.steps), **overrides)


def prepare_arrays(ds: TransitionDataset, acfg: Any) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray]:
    """Dataset as the networks see it: normalised states and transformed rewards (once, on the host)."""
    stats = ds.stats
    if acfg.normalize_states:
        mean, std = stats.obs_mean.astype(np.float32), stats.obs_std.astype(np.float32)
    else:
        mean = np.zeros_like(stats.obs_mean, dtype=np.float32)
        std = np.ones_like(stats.obs_std, dtype=np.float32)
    rewards = ds.rewards.astype(np.float32)
    if acfg.normalize_reward:
        rewards = rewards * (1000.0 / max(stats.return_max - stats.return_min, 1e-6))
    rewards = rewards * acfg.reward_scale + acfg.reward_bias
    arrays = {
        "observations": (ds.observations - mean) / std,
        "actions": ds.actions,
        "rewards": rewards,
        "next_observations": (ds.next_observations - mean) / std,
        "next_actions": ds.next_actions,
        "dones": ds.terminals.astype(np.float32),
    }
    return {k: np.asarray(v, np.float32) for k, v in arrays.items()}, mean, std


def sample_batch(key: jax.Array, data: dict[str, jax.Array], batch_size: int) -> Batch:
    n = data["rewards"].shape[0]
    idx = jax.random.randint(key, (batch_size,), 0, n)
    return Batch(**{k: jnp.take(v, idx, axis=0) for k, v in data.items()})


@partial(jax.jit, static_argnames=("algo_name", "acfg", "n_updates", "period"))
def train_chunk(
    states: Any, keys: jax.Array, data: dict[str, jax.Array], algo_name: str, acfg: Any, n_updates: int,
    period: int = 1,
) -> tuple[Any, jax.Array, dict[str, jax.Array]]:
    """``n_updates`` updates of every seed: vmap over the seed axis of a scan over updates.

    ``period`` > 1 (the TD3 family's delayed actor update, when the chunk starts on an actor step)
    unrolls one actor+critic update and ``period - 1`` critic-only updates per scan iteration, so the
    actor's work is skipped statically instead of computed and discarded; the result equals the
    step-by-step schedule (actor on ``step % period == 0``).
    """
    algo = algos.ALGOS[algo_name]

    def one_seed(state: Any, key: jax.Array) -> tuple[Any, jax.Array, dict[str, jax.Array]]:
        def block(carry, _):
            state, key = carry
            merged: dict[str, list[jax.Array]] = {}
            for i in range(period):
                key, k_batch = jax.random.split(key)
                kwargs = {} if period == 1 else {"actor_step": i == 0}
                state, metrics = algo.update(state, sample_batch(k_batch, data, acfg.batch_size), acfg, **kwargs)
                for name, value in metrics.items():
                    merged.setdefault(name, []).append(value)
            return (state, key), {name: jnp.mean(jnp.stack(v)) for name, v in merged.items()}

        (state, key), metrics = jax.lax.scan(block, (state, key), None, length=n_updates // period)
        return state, key, jax.tree_util.tree_map(jnp.mean, metrics)

    if keys.shape[0] == 1:
        # a size-1 seed axis makes XLA's CPU backend run LayerNorm-backward reductions ~1.5x slower
        # (benchmarks/throughput.py, docs/performance.md), so one seed skips the vmap
        out = one_seed(slice_seed(states, 0), keys[0])
        return jax.tree_util.tree_map(lambda x: x[None], out)
    return jax.vmap(one_seed)(states, keys)


def compile_chunk(states: Any, keys: jax.Array, data: dict[str, jax.Array], algo_name: str, acfg: Any, n_updates: int,
                  period: int) -> Any:
    """:func:`train_chunk` compiled ahead of its first call for these shapes: a callable (states, keys, data) ->
    its output. The train loop compiles each chunk shape once this way, so that it can tell compilation time apart
    from the updates' (the same XLA program as a plain call, so the same results)."""
    return train_chunk.lower(states, keys, data, algo_name, acfg, n_updates, period).compile()


def update_period(acfg: Any, chunk_start: int, n_updates: int) -> int:
    """The unroll period train_chunk may use: policy_freq when the chunk is aligned to it, else 1."""
    period = int(getattr(acfg, "policy_freq", 1))
    return period if chunk_start % period == 0 and n_updates % period == 0 else 1


def init_states(algo: ModuleType, acfg: Any, seed: int, n_seeds: int, ds: TransitionDataset,
                mean: np.ndarray, std: np.ndarray) -> tuple[Any, jax.Array]:
    """Algorithm states of seeds seed..seed+n_seeds-1 (leading seed axis) and their sampling keys."""
    obs_dim, act_dim = ds.observations.shape[1], ds.actions.shape[1]
    keys = jax.vmap(jax.random.PRNGKey)(jnp.arange(seed, seed + n_seeds))
    init_keys, loop_keys = jax.vmap(jax.random.split, out_axes=1)(keys)
    # jitted: an op-by-op vmapped flax init costs tens of seconds on the CPU
    # the raw observation range bounds adv(s') when the adversary's clip_to_data is on
    bounds = (np.minimum(ds.observations.min(0), ds.next_observations.min(0)),
              np.maximum(ds.observations.max(0), ds.next_observations.max(0)))
    radius = adversary.radius_scale(acfg.adversary.radius_unit, ds.stats.state_diff, ds.stats.obs_std)
    init = jax.jit(jax.vmap(lambda k: algo.init(k, obs_dim, act_dim, acfg, mean, std, radius, bounds)))
    return init(init_keys), loop_keys


def default_run_dir(cfg: TrainConfig) -> Path:
    name = parse_spec(cfg.dataset).slug
    tag = f"{cfg.algo}{'-raorl' if cfg.adversary else ''}"
    return Path("runs") / f"{name}-{tag}-{time.strftime('%Y%m%d-%H%M%S')}"


def check_until(until: int | None, eval_every: int) -> None:
    """Refuse a stop (``train``'s ``until``) that is not a positive multiple of ``eval_every``: only there are the
    chunks those of an uninterrupted run."""
    if until is not None and (until < 1 or until % eval_every):
        raise ValueError(f"until={until}: give a positive multiple of eval_every ({eval_every}), so that the "
                         "chunks are those of an uninterrupted run")


def train(cfg: TrainConfig, log: Any = print, progress: bool = True, hold_lock: bool = True,
          until: int | None = None) -> TrainResult:
    """Run (or resume) training; see the module docstring for the structure.

    The run directory's lock (:func:`raorl.runs.lock.run_lock`) is held throughout, so a second process training
    into it fails at once with :class:`raorl.runs.lock.RunBusy`; ``hold_lock=False`` is for a caller that holds it
    already (a sweep's trial). ``until`` (a multiple of ``cfg.eval_every``) stops the run once that many updates
    are done, resumable, its record unchanged: a resume goes on to ``cfg.steps`` exactly as an uninterrupted run
    (a budget fixed in stages, such as a pilot's, without a run extended after the fact).
    """
    if cfg.resume and not cfg.out:
        raise ValueError("--resume: give the run directory to continue with --out")
    check_until(until, cfg.eval_every)
    run_dir = Path(cfg.out) if cfg.out else default_run_dir(cfg)
    if not hold_lock:
        return _train_locked(cfg, run_dir, log, progress, until)
    with run_lock(run_dir):
        return _train_locked(cfg, run_dir, log, progress, until)


def _train_locked(cfg: TrainConfig, run_dir: Path, log: Any, progress: bool, until: int | None) -> TrainResult:
    from tqdm.auto import tqdm

    ckpt_dir = run_dir / "checkpoint"
    if cfg.resume and not (ckpt_dir / STATE_FILE).exists():
        raise FileNotFoundError(f"--resume: no checkpoint in {ckpt_dir}")
    if not cfg.resume and (ckpt_dir / STATE_FILE).exists():
        raise FileExistsError(f"{run_dir} already holds a run; pass --resume to continue it or choose another --out")
    if not cfg.resume:
        # a finished run may travel without checkpoint/ (committed results do): never train over its agents
        trained = agent_files(run_dir)
        if trained:
            raise FileExistsError(f"{trained[0]}: {run_dir} already holds trained agents; choose another --out")

    started = time.perf_counter()
    named = with_task(load(cfg.dataset), cfg.task)
    timing = {"data": time.perf_counter() - started, "compile": 0.0, "updates": 0.0, "evaluation": 0.0,
              "update_count": 0.0}
    ds = evaluable(named)
    if ds is not named:
        log(f"{cfg.dataset}: no reference returns (--ref-min-score/--ref-max-score): scores are undiscounted returns")
    algo = algos.ALGOS[cfg.algo]
    acfg = algo_config(cfg, ds.spec)
    arrays, mean, std = prepare_arrays(ds, acfg)
    data = {k: jnp.asarray(v) for k, v in arrays.items()}
    states, keys = init_states(algo, acfg, cfg.seed, cfg.seeds, ds, mean, std)
    ref = (ds.ref_min_score, ds.ref_max_score)

    run_dir.mkdir(parents=True, exist_ok=True)
    step = 0
    history: list[dict[str, Any]] = []
    if cfg.resume:
        record = json.loads((run_dir / "config.json").read_text())
        extended_from = check_resume(record, cfg, acfg, ds, algo, run_dir)
        if extended_from is not None:
            # the longer run is this run continued: config.json says so, and what it was before
            record = {**record, "train": {**record["train"], "steps": cfg.steps, "profile": cfg.profile},
                      "algo": {**record["algo"], "total_steps": cfg.steps},
                      "extended": [*record.get("extended", []), {"steps_before": extended_from, "steps": cfg.steps}]}
            atomic_write_bytes(run_dir / "config.json", json.dumps(record, indent=1).encode())
            log(f"extending {run_dir} from {extended_from} to {cfg.steps} updates")
        states, keys, saved_step = load_state(ckpt_dir / STATE_FILE, (states, keys, np.int64(0)))
        step = int(saved_step)
        history = [r for r in read_metrics(run_dir / "metrics.jsonl") if r["step"] <= step]
        write_rows(run_dir / "metrics.jsonl", history)
        log(f"resuming {run_dir} at step {step}")
    else:
        atomic_write_bytes(run_dir / "config.json", json.dumps(run_record(cfg, acfg, ds), indent=1).encode())
        # rows an interrupted start wrote before its first checkpoint would otherwise be duplicated
        write_rows(run_dir / "metrics.jsonl", [])

    from tensorboardX import SummaryWriter

    # purge_step: an interrupted start's events (fresh start) or those after the checkpoint (resume) are dropped
    writer = SummaryWriter(str(run_dir / "tb"), purge_step=step)
    scores = np.array([r["score_mean"] for r in history[-cfg.seeds:]]) if history else np.full(cfg.seeds, np.nan)
    bar = tqdm(total=cfg.steps, initial=step, disable=not progress, unit="upd", dynamic_ncols=True)
    executables: dict[tuple[int, int], Any] = {}
    stop = cfg.steps if until is None else min(until, cfg.steps)
    try:
        while step < stop:
            n = min(cfg.eval_every, cfg.steps - step)
            t0 = time.perf_counter()
            period = update_period(acfg, step, n)
            if (n, period) not in executables:  # compiled ahead, so that its time is told apart from the updates'
                executables[(n, period)] = compile_chunk(states, keys, data, cfg.algo, acfg, n, period)
            t_compiled = time.perf_counter()
            timing["compile"] += t_compiled - t0
            new_states, new_keys, metrics = executables[(n, period)](states, keys, data)
            metrics = jax.device_get(metrics)
            elapsed = time.perf_counter() - t_compiled
            timing["updates"] += elapsed
            timing["update_count"] += n
            bad = [k for k, v in metrics.items() if not np.all(np.isfinite(v))]
            if bad:
                raise TrainingDiverged(
                    f"non-finite {', '.join(bad)} between steps {step} and {step + n}; "
                    f"the last good checkpoint (step {step}) is in {ckpt_dir}")
            states, keys, step = new_states, new_keys, step + n
            # scored as the agent files will store them, so the committed files reproduce these numbers
            t_eval = time.perf_counter()
            means, stds = evaluate_states(cfg.algo, acfg, stored_actors(states, cfg.weights_dtype), cfg.seeds,
                                          ds.env_id, cfg.eval_episodes,
                                          seed=eval_seed(cfg.seed, step), ref=ref)
            timing["evaluation"] += time.perf_counter() - t_eval
            scores = means
            # the interval's whole cost (updates and evaluation, all seeds): what raorl.report.compute adds up
            wall_s = time.perf_counter() - t0
            rows = []
            for k in range(cfg.seeds):
                row = {"step": step, "seed": cfg.seed + k, "score_mean": float(means[k]), "score_std": float(stds[k]),
                       "updates_per_s": n / elapsed, "wall_s": wall_s, **{m: float(v[k]) for m, v in metrics.items()}}
                rows.append(row)
                for m, v in row.items():
                    if m not in ("step", "seed"):
                        writer.add_scalar(f"seed{cfg.seed + k}/{m}", v, step)
            history.extend(rows)
            append_rows(run_dir / "metrics.jsonl", rows)
            # one atomic file holds states, keys and step, so a kill at any point leaves a consistent checkpoint
            save_state(ckpt_dir / STATE_FILE, (states, keys, np.int64(step)))
            # for humans and `raorl sweep --status`
            atomic_write_bytes(ckpt_dir / "meta.json", json.dumps({"step": step}).encode())
            bar.update(n)
            bar.set_postfix(upd_s=f"{n / elapsed:.0f}", score=f"{np.mean(means):.1f}")
    finally:
        bar.close()
        writer.close()
    save_agents(run_dir, states, cfg.seed, cfg.weights_dtype, cfg.save_critic)
    label = f"{cfg.algo}{' + RAORL' if cfg.adversary else ''}"
    plot_score_curves({label: history}, run_dir / "learning_curve.png", title=f"{label} on {ds.name}",
                      data_level=ds.data_level)
    timing["total"] = time.perf_counter() - started
    return TrainResult(run_dir=run_dir, step=step, scores=np.asarray(scores), history=history,
                       data_level=ds.data_level, timing=timing)
