"""Where one AntMaze trial's time goes: updates, sampling from the 1M-transition buffer, evaluation, checkpoints.

Each part is timed on the real thing ``raorl sweep`` runs for one interval of a trial (a locally built
``raorl/antmaze/<level>-v0``, the algorithm configured as ``raorl train --profile d4rl-1m`` configures it):

* ``updates (1M buffer)``: :func:`raorl.train.train_chunk` of ``--updates`` updates over the whole dataset, as
  training calls it (minibatches gathered on the device from the 1M transitions);
* ``updates (10k buffer)``: the same over the dataset's first 10,000 transitions, which stay in the CPU's
  caches: the difference is what sampling from the large buffer costs;
* ``updates (Hopper-shaped)``: the same config on 1M random transitions of Hopper's sizes (obs 11, act 3), for
  what AntMaze's 29-number states and 8 actions cost over MuJoCo's;
* ``evaluation``: :func:`raorl.runs.evaluate.evaluate_states` on ``--episodes`` episodes of the level's evaluation task
  (the agent as trained for ``--updates`` updates; an agent that never reaches the goal runs every episode to
  the time limit, the dearest case), with the part of it spent in the policy's calls;
* ``checkpoint and logs``: what the loop writes after each interval (state.msgpack, meta.json, metrics.jsonl
  rows, TensorBoard scalars).

Contenders are interleaved round by round (shared/design/benchmarking.md) and medians reported, together with
the per-interval total at ``--eval-every`` updates and each part's share of it. Usage (one pinned core):
``taskset -c 0 python benchmarks/antmaze_trial_split.py --level medium-play --repeats 5``; docs/performance.md
holds a run.
"""

from __future__ import annotations

import json
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import jax
import jax.numpy as jnp
import numpy as np
import tyro

sys.path.insert(0, str(Path(__file__).resolve().parent))
import throughput  # noqa: E402  (the same interleaved measurement as the throughput benchmark)

from raorl import algos, train  # noqa: E402
from raorl.checkpoint import atomic_write_bytes, save_state  # noqa: E402
from raorl.data import load  # noqa: E402
from raorl.jsonl import append_rows  # noqa: E402
from raorl.machine import cpu_identity, single_thread_xla  # noqa: E402
from raorl.runs.evaluate import act_batch, eval_seed  # noqa: E402
from raorl.runs.files import slice_seed, stored_actors  # noqa: E402
from raorl.runs.load import STATE_FILE  # noqa: E402

SMALL_ROWS = 10_000
"""Rows of the cache-resident buffer the 1M one is compared with."""


@dataclass(frozen=True)
class SplitConfig:
    """Time the parts of one AntMaze trial interval, interleaved (module docstring)."""

    level: Literal["umaze", "umaze-diverse", "medium-play", "medium-diverse", "large-play", "large-diverse"] = \
        "medium-play"
    """AntMaze level of raorl/antmaze/<level>-v0 (built beforehand with `raorl data build`)."""
    algo: Literal["rebrac", "iql"] = "rebrac"
    """Base algorithm."""
    adversary: bool = False
    """With the relaxed state adversary (RAORL)."""
    updates: int = 2000
    """Updates per timed call of train_chunk."""
    episodes: int = 50
    """Evaluation episodes per timed evaluation."""
    eval_every: int = 25_000
    """Updates per interval of the trial the shares are computed for."""
    repeats: int = 5
    """Interleaved rounds."""
    out: Path | None = None
    """Also write the figures as JSON here."""


def main(cfg: SplitConfig) -> dict:
    dataset_id = f"raorl/antmaze/{cfg.level}-v0"
    ds = load(dataset_id)
    tcfg = train.TrainConfig(dataset=dataset_id, algo=cfg.algo, adversary=cfg.adversary, profile="d4rl-1m",
                             steps=cfg.eval_every)
    acfg = train.algo_config(tcfg, ds.spec)
    algo = algos.ALGOS[cfg.algo]
    arrays, mean, std = train.prepare_arrays(ds, acfg)
    period = train.update_period(acfg, 0, cfg.updates)
    carry = list(train.init_states(algo, acfg, 0, 1, ds, mean, std))

    def chunk(data: dict[str, jax.Array]) -> Callable[[], None]:
        def run() -> None:
            states, keys, metrics = train.train_chunk(carry[0], carry[1], data, cfg.algo, acfg, cfg.updates, period)
            jax.block_until_ready((states, keys, metrics))
            carry[:] = [states, keys]
        return run

    full = {k: jnp.asarray(v) for k, v in arrays.items()}
    small = {k: jnp.asarray(v[:SMALL_ROWS]) for k, v in arrays.items()}
    hop = throughput.synthetic_arrays(len(ds.rewards))
    hop_ds = throughput.synthetic_dataset(hop)
    hop_arrays, hop_mean, hop_std = train.prepare_arrays(hop_ds, acfg)
    hop_data = {k: jnp.asarray(v) for k, v in hop_arrays.items()}
    hop_carry = list(train.init_states(algo, acfg, 0, 1, hop_ds, hop_mean, hop_std))

    def hop_run() -> None:
        states, keys, metrics = train.train_chunk(hop_carry[0], hop_carry[1], hop_data, cfg.algo, acfg, cfg.updates,
                                                  period)
        jax.block_until_ready((states, keys, metrics))
        hop_carry[:] = [states, keys]

    policy_s = [0.0]

    def evaluation() -> None:
        states = stored_actors(carry[0], "float16")
        state = slice_seed(states, 0)

        def policy(obs: np.ndarray) -> np.ndarray:
            t0 = time.perf_counter()
            out = np.asarray(act_batch(state, obs, cfg.algo, acfg))
            policy_s[0] += time.perf_counter() - t0
            return out

        from raorl.evaluation import make_env, run_episodes
        run_episodes(lambda: make_env(ds.env_id), policy, cfg.episodes, seed=eval_seed(0, cfg.eval_every))

    scratch = Path(tempfile.mkdtemp(prefix="antmaze_split_"))

    def checkpoint() -> None:
        from tensorboardX import SummaryWriter

        writer = SummaryWriter(str(scratch / "tb"))
        row = {"step": cfg.eval_every, "seed": 0, "score_mean": 0.0, "score_std": 0.0, "updates_per_s": 100.0,
               "wall_s": 250.0, **{f"metric_{i}": 0.0 for i in range(8)}}
        for m, v in row.items():
            if m not in ("step", "seed"):
                writer.add_scalar(f"seed0/{m}", v, cfg.eval_every)
        append_rows(scratch / "metrics.jsonl", [row])
        save_state(scratch / "checkpoint" / STATE_FILE, (carry[0], carry[1], np.int64(cfg.eval_every)))
        atomic_write_bytes(scratch / "checkpoint" / "meta.json", json.dumps({"step": cfg.eval_every}).encode())
        writer.close()

    def contender(label: str, run: Callable[[], None], work: int) -> throughput.Contender:
        return throughput.Contender(label, "raorl", cfg.algo, acfg.batch_size, cfg.adversary, 1, "", run, work)

    contenders = [
        contender("updates (1M buffer)", chunk(full), cfg.updates),
        contender(f"updates ({SMALL_ROWS // 1000}k buffer)", chunk(small), cfg.updates),
        contender("updates (Hopper-shaped, 1M)", hop_run, cfg.updates),
        contender(f"evaluation ({cfg.episodes} episodes)", evaluation, 1),
        contender("checkpoint and logs", checkpoint, 1),
    ]
    policy_s[0] = 0.0
    results = throughput.measure(contenders, cfg.repeats, log=lambda s: print(s, flush=True))
    eval_calls = cfg.repeats + 1
    med = {m.contender.label: statistics.median(m.wall_s) for m in results}
    ups = cfg.updates / med["updates (1M buffer)"]
    interval = {"updates": cfg.eval_every / ups, "evaluation": med[f"evaluation ({cfg.episodes} episodes)"],
                "checkpoint and logs": med["checkpoint and logs"]}
    total = sum(interval.values())
    summary = {
        "dataset": dataset_id, "algo": cfg.algo, "adversary": cfg.adversary, "batch_size": acfg.batch_size,
        "cpu": cpu_identity(), "repeats": cfg.repeats,
        "updates_per_s": {m.contender.label: cfg.updates / statistics.median(m.wall_s)
                          for m in results if m.contender.label.startswith("updates")},
        "ratio_1M_over_10k": statistics.median(
            a / b for a, b in zip(results[0].wall_s, results[1].wall_s)),
        "ratio_antmaze_over_hopper": statistics.median(
            a / b for a, b in zip(results[0].wall_s, results[2].wall_s)),
        "evaluation_s": interval["evaluation"], "policy_share_of_evaluation": policy_s[0] / eval_calls / max(
            statistics.mean(results[3].wall_s + [results[3].first_s]), 1e-9),
        "checkpoint_s": interval["checkpoint and logs"],
        "interval_s": interval, "interval_share": {k: v / total for k, v in interval.items()},
    }
    print(f"\n{dataset_id}, {cfg.algo}{' + RAORL' if cfg.adversary else ''}, batch {acfg.batch_size}, "
          f"{cfg.repeats} interleaved rounds, CPU {cpu_identity()}")
    for m in results:
        per = statistics.median(m.wall_s)
        rate = f"{m.contender.work / per:7.1f} updates/s" if m.contender.label.startswith("updates") else f"{per:7.2f} s"
        print(f"  {m.contender.label:32s} {rate}  (rounds {min(m.wall_s):.2f}-{max(m.wall_s):.2f} s)")
    print(f"  1M buffer / 10k buffer time per update: {summary['ratio_1M_over_10k']:.3f}; "
          f"AntMaze / Hopper-shaped: {summary['ratio_antmaze_over_hopper']:.3f}")
    print(f"  policy calls: {100 * summary['policy_share_of_evaluation']:.0f}% of the evaluation's time")
    print(f"  one {cfg.eval_every}-update interval: {total:.0f} s = " + " + ".join(
        f"{k} {v:.1f} s ({100 * v / total:.1f}%)" for k, v in interval.items()))
    if cfg.out is not None:
        cfg.out.parent.mkdir(parents=True, exist_ok=True)
        cfg.out.write_text(json.dumps(summary, indent=1))
    return summary


if __name__ == "__main__":
    import os

    os.environ["XLA_FLAGS"] = single_thread_xla(os.environ.get("XLA_FLAGS", ""))
    main(tyro.cli(SplitConfig))
