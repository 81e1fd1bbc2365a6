"""Behaviour policies for the locally built datasets: online SAC in JAX, D4RL's recipe.

D4RL's MuJoCo datasets were collected with policies from one SAC run per task (rlkit: 2x256
MLPs, batch 256, Adam 3e-4, automatic entropy temperature, one gradient update per environment
step). This module reproduces that run on Gymnasium's v5 tasks and saves the actor at fixed
intervals, with its evaluation return, so that :mod:`raorl.data.build` can pick the expert
(best) and medium (closest to a third of the expert's return) checkpoints and replay the
training history for medium-replay.

Speed: the update ratio is one update per environment step, but updates are executed
``update_every`` at a time in one jitted ``lax.scan`` (SpinningUp's scheme) so the Python and
dispatch overhead is paid once per chunk rather than once per step.

Resumption: the full training state (networks, optimisers, temperature, replay buffer, step,
both RNGs, episode counters) is written to ``state_dir`` every ``state_every`` steps; a restarted
run continues from it. The environment itself cannot be serialised, so a resumed run starts a
fresh episode at the saved step (the only difference from an uninterrupted run). The replay
buffer is far larger than the rest (1M transitions of the ant: ~270 MB), so it may stay behind on
the machine that trained: a state without it resumes on a buffer rebuilt from the actor
checkpoints (:func:`rebuild_buffer`), and the manifest records that it did.
"""

from __future__ import annotations

import dataclasses
import io
import json
import time
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import optax

from raorl import losses
from raorl.checkpoint import atomic_write_bytes, load_params, load_state, save_params, save_state
from raorl.commands.behaviour import SACConfig
from raorl.data.registry import BEHAVIOUR_TASKS, REF_SCORES
from raorl.data.spec import family_of
from raorl.env_ids import adroit_task
from raorl.envs.adroit import GOAL_STEPS, goal_reached
from raorl.evaluation import make_env, normalized_score, run_episodes
from raorl.networks import CriticEnsemble, TanhGaussianActor, tanh_gaussian_sample


class SACState(NamedTuple):
    actor: Any
    critic: Any
    target_critic: Any
    log_alpha: jax.Array
    actor_opt: Any
    critic_opt: Any
    alpha_opt: Any
    key: jax.Array


@dataclass(frozen=True)
class TaskInfo:
    """The task a family's behaviour policy trains on, and the reference returns its checkpoints are scored on."""

    family: str
    env_id: str
    ref_min: float
    ref_max: float


def task_info(name: str) -> TaskInfo:
    """Resolve a family ('hopper', 'antmaze'), a Gymnasium id ('Hopper-v5') or a dataset id to the
    task its behaviour policy trains on."""
    low = name.lower()
    for family, (env_id, scale) in BEHAVIOUR_TASKS.items():
        if low == family or low == env_id.lower():
            return TaskInfo(family, env_id, *REF_SCORES[scale])
    family = family_of(name)
    if family is None or family not in BEHAVIOUR_TASKS:
        known = ", ".join(sorted(BEHAVIOUR_TASKS) + sorted(env_id for env_id, _ in BEHAVIOUR_TASKS.values()))
        raise KeyError(f"unknown task {name!r}; known: {known}")
    env_id, scale = BEHAVIOUR_TASKS[family]
    return TaskInfo(family, env_id, *REF_SCORES[scale])


def _networks(obs_dim: int, act_dim: int, cfg: SACConfig) -> tuple[TanhGaussianActor, CriticEnsemble]:
    actor = TanhGaussianActor(act_dim, cfg.hidden_dims, state_dependent_std=True)
    critic = CriticEnsemble(cfg.hidden_dims, layer_norm=False, num_critics=2)
    return actor, critic


def init_sac(key: jax.Array, obs_dim: int, act_dim: int, cfg: SACConfig) -> SACState:
    actor, critic = _networks(obs_dim, act_dim, cfg)
    k_actor, k_critic, key = jax.random.split(key, 3)
    obs = jnp.zeros((1, obs_dim))
    act = jnp.zeros((1, act_dim))
    actor_params = actor.init(k_actor, obs)
    critic_params = critic.init(k_critic, obs, act)
    tx = optax.adam(cfg.lr)
    log_alpha = jnp.zeros(())
    return SACState(
        actor=actor_params,
        critic=critic_params,
        target_critic=critic_params,
        log_alpha=log_alpha,
        actor_opt=tx.init(actor_params),
        critic_opt=tx.init(critic_params),
        alpha_opt=tx.init(log_alpha),
        key=key,
    )


@partial(jax.jit, static_argnames=("act_dim", "cfg"))
def sac_update_chunk(
    state: SACState, batches: dict[str, jax.Array], act_dim: int, cfg: SACConfig
) -> tuple[SACState, dict[str, jax.Array]]:
    """``len(batches['obs'])`` consecutive SAC updates (Haarnoja et al. 2018, Eqs. 5, 7, 18)."""
    actor, critic = _networks(batches["obs"].shape[-1], act_dim, cfg)
    tx = optax.adam(cfg.lr)
    target_entropy = -float(act_dim)

    def one(state: SACState, b: dict[str, jax.Array]):
        key, k_next, k_pi = jax.random.split(state.key, 3)
        alpha = jnp.exp(state.log_alpha)
        next_a, next_logp = tanh_gaussian_sample(k_next, *actor.apply(state.actor, b["next_obs"]))
        next_q = critic.apply(state.target_critic, b["next_obs"], next_a).min(0)
        target = b["rew"] + cfg.gamma * (1.0 - b["done"]) * (next_q - alpha * next_logp)
        target = jax.lax.stop_gradient(target)

        def critic_loss(p):
            q = critic.apply(p, b["obs"], b["act"])
            return losses.ensemble_mse(q, target).sum(), q.mean()

        (c_loss, q_mean), c_grad = jax.value_and_grad(critic_loss, has_aux=True)(state.critic)
        c_upd, critic_opt = tx.update(c_grad, state.critic_opt)
        critic_params = optax.apply_updates(state.critic, c_upd)

        def actor_loss(p):
            a, logp = tanh_gaussian_sample(k_pi, *actor.apply(p, b["obs"]))
            q = critic.apply(critic_params, b["obs"], a).min(0)
            return losses.sac_actor_loss(logp, q, alpha), logp.mean()

        (a_loss, logp_mean), a_grad = jax.value_and_grad(actor_loss, has_aux=True)(state.actor)
        a_upd, actor_opt = tx.update(a_grad, state.actor_opt)
        actor_params = optax.apply_updates(state.actor, a_upd)

        # on the batch's mean log-probability, as this recipe has always stepped the temperature
        al_loss, al_grad = jax.value_and_grad(losses.sac_alpha_loss)(state.log_alpha, logp_mean[None], target_entropy)
        al_upd, alpha_opt = tx.update(al_grad, state.alpha_opt)
        log_alpha = optax.apply_updates(state.log_alpha, al_upd)
        target_critic = optax.incremental_update(critic_params, state.target_critic, cfg.tau)
        new = SACState(actor_params, critic_params, target_critic, log_alpha, actor_opt, critic_opt, alpha_opt, key)
        metrics = {
            "critic_loss": c_loss,
            "actor_loss": a_loss,
            "alpha_loss": al_loss,
            "alpha": alpha,
            "q_mean": q_mean,
            "entropy": -logp_mean,
        }
        return new, metrics

    state, metrics = jax.lax.scan(one, state, batches)
    return state, jax.tree_util.tree_map(jnp.mean, metrics)


@partial(jax.jit, static_argnames=("act_dim", "hidden_dims", "deterministic"))
def sac_act(
    actor_params: Any, obs: jax.Array, key: jax.Array, act_dim: int, hidden_dims: tuple[int, ...], deterministic: bool
) -> jax.Array:
    mean, log_std = TanhGaussianActor(act_dim, hidden_dims, state_dependent_std=True).apply(actor_params, obs)
    if deterministic:
        return jnp.tanh(mean)
    return tanh_gaussian_sample(key, mean, log_std)[0]


class ActorPolicy:
    """A saved SAC actor as a batched numpy policy; stochastic by default (as SAC acts)."""

    def __init__(self, params: Any, act_dim: int, hidden_dims: tuple[int, ...], seed: int, deterministic: bool = False):
        self.params = jax.tree_util.tree_map(jnp.asarray, params)
        self.act_dim = act_dim
        self.hidden_dims = tuple(hidden_dims)
        self.deterministic = deterministic
        self.key = jax.random.PRNGKey(seed)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        self.key, k = jax.random.split(self.key)
        return np.asarray(sac_act(self.params, jnp.asarray(obs), k, self.act_dim, self.hidden_dims, self.deterministic))


class ReplayBuffer:
    """Host-side ring buffer; batches are gathered in numpy and shipped to the jitted update."""

    def __init__(self, capacity: int, obs_dim: int, act_dim: int):
        self.data = {
            "obs": np.zeros((capacity, obs_dim), np.float32),
            "act": np.zeros((capacity, act_dim), np.float32),
            "rew": np.zeros((capacity,), np.float32),
            "next_obs": np.zeros((capacity, obs_dim), np.float32),
            "done": np.zeros((capacity,), np.float32),
        }
        self.capacity = capacity
        self.size = 0
        self.ptr = 0

    def add(self, obs, act, rew, next_obs, done) -> None:
        i = self.ptr
        self.data["obs"][i] = obs
        self.data["act"][i] = act
        self.data["rew"][i] = rew
        self.data["next_obs"][i] = next_obs
        self.data["done"][i] = done
        self.ptr = (self.ptr + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def extend(self, obs, act, rew, next_obs, done) -> None:
        """Add the rows of a segment in order, as ``add`` one at a time would."""
        idx = (self.ptr + np.arange(len(rew))) % self.capacity
        for key, rows in zip(("obs", "act", "rew", "next_obs", "done"), (obs, act, rew, next_obs, done)):
            self.data[key][idx] = rows
        self.ptr = int((self.ptr + len(rew)) % self.capacity)
        self.size = min(self.size + len(rew), self.capacity)

    def sample(self, rng: np.random.Generator, n_batches: int, batch_size: int) -> dict[str, np.ndarray]:
        idx = rng.integers(0, self.size, size=(n_batches, batch_size))
        return {k: v[idx] for k, v in self.data.items()}

    def save(self, path: Path) -> None:
        data = io.BytesIO()
        np.savez(data, size=self.size, ptr=self.ptr, **{k: v[: self.size] for k, v in self.data.items()})
        atomic_write_bytes(path, data.getvalue())

    def load(self, path: Path) -> None:
        with np.load(path, allow_pickle=False) as f:
            self.size, self.ptr = int(f["size"]), int(f["ptr"])
            for k in self.data:
                self.data[k][: self.size] = f[k]


BUFFER_FILE = "buffer.npz"
REBUILT_KEY = "buffer_rebuilt"
"""Manifest field listing each resume whose replay buffer was rebuilt (its step and transitions)."""


def rebuild_buffer(buffer: ReplayBuffer, checkpoints: list[dict[str, Any]], asset_dir: Path, env_id: str,
                   act_dim: int, cfg: SACConfig, step: int) -> list[tuple[int, int]]:
    """Refill an empty replay buffer for a resume at ``step``: the buffer's last ``capacity`` steps, each
    span rolled out by the actor checkpoint that was the newest at the time (stochastic, as SAC acts),
    in fresh episodes. Returns (checkpoint step, transitions) per span.

    What differs from the lost buffer: its samples, and, within a checkpoint interval, the policy
    (training's actor changed every update chunk, the rebuilt span keeps the interval's first).
    """
    from raorl.data.build.rollout import rollout  # it imports this module

    files = {c["step"]: c["file"] for c in checkpoints if c["step"] < step}
    starts = sorted(files)
    if not starts or starts[0] != 0:
        raise ValueError(f"{asset_dir / 'manifest.json'}: field checkpoints has no step-0 actor to rebuild the "
                         f"replay buffer from (resuming at step {step})")
    first = max(0, step - buffer.capacity)
    spans = []
    for begin, end in zip(starts, [*starts[1:], step]):
        n = end - max(begin, first)
        if n <= 0:
            continue
        if not (asset_dir / files[begin]).is_file():
            raise FileNotFoundError(f"{asset_dir / files[begin]}: the step-{begin} actor the replay buffer is rebuilt "
                                    f"from is missing (field checkpoints of {asset_dir / 'manifest.json'})")
        params = load_params(asset_dir / files[begin])
        for ep in rollout(env_id, params, act_dim, cfg.hidden_dims, n, cfg.seed, f"buffer from step {begin}"):
            done = np.zeros(len(ep), np.float32)
            done[-1] = float(ep.terminated)  # as in training: a time-limit cut is not a terminal state
            buffer.extend(ep.observations[:-1], ep.actions, ep.rewards, ep.observations[1:], done)
        spans.append((begin, n))
    return spans


def default_state_dir(task_family: str, seed: int) -> Path:
    return Path.home() / ".cache" / "raorl" / "behaviour" / f"{task_family}-s{seed}"


def default_asset_dir(task_family: str) -> Path:
    return Path(__file__).resolve().parent.parent / "assets" / "behaviour" / task_family


def evaluate_actor(env_id: str, params: Any, act_dim: int, cfg: SACConfig, episodes: int, seed: int) -> dict[str, float]:
    """Mean and std of the stochastic actor's return; on a hand task also its goal-reached rate
    (``goal_reached``, the fraction of episodes that reach the goal by D4RL's rule, raorl.envs.adroit.goal_reached)."""
    policy = ActorPolicy(params, act_dim, cfg.hidden_dims, seed=seed)
    success_steps = np.zeros(episodes, np.int64)

    def count(i: int, _obs: np.ndarray, info: dict) -> None:
        success_steps[i] += bool(info.get("success", False))

    stats = run_episodes(lambda: make_env(env_id), policy, episodes, seed=seed, observe=count)
    ev = {"return_mean": stats.mean, "return_std": stats.std, "length_mean": float(stats.lengths.mean())}
    task = adroit_task(env_id)
    if task in GOAL_STEPS:
        ev["goal_reached"] = float(goal_reached(task, success_steps).mean())
    return ev


def recipe(cfg: SACConfig) -> dict[str, Any]:
    """The manifest's ``config``: the run's settings, without where its state is kept (a machine's path)."""
    return {k: v for k, v in dataclasses.asdict(cfg).items() if k != "state_dir"}


def write_manifest(asset_dir: Path, manifest: dict[str, Any]) -> None:
    """Replace ``asset_dir/manifest.json`` atomically (a killed writer leaves the old one)."""
    atomic_write_bytes(asset_dir / "manifest.json", json.dumps(manifest, indent=1).encode())


def _packaged(asset_dir: Path, family: str) -> list[str]:
    """The manifest's ``packaged`` list once the checkpoints are final: the ones some dataset build reads,
    which the wheel ships (pyproject.toml's package-data names the same files)."""
    from raorl.data.build.manifest import load_manifest, packaged_checkpoints  # it imports this module

    return packaged_checkpoints(load_manifest(family, asset_dir))


MAZE_SELECTION_KEY = "maze_selection"
"""Manifest field with the planner-steered maze scores of goal-reaching checkpoints (raorl.data.antmaze.selection);
a new checkpoint drops it, since the scores no longer cover every candidate."""

FINISHED_KEY = "finished"
"""Manifest field saying training was ended before ``config.total_steps`` on purpose (see finish_behaviour)."""


def finish_behaviour(task: str, reason: str, asset_dir: Path | None = None) -> dict[str, Any]:
    """Declare the shipped checkpoints of ``task`` final before ``config.total_steps`` ("up to 1M steps").

    Records ``{"step": last checkpoint, "reason": ...}`` in the manifest: datasets built from it
    are then marked complete, and ``train_behaviour`` refuses to continue (which would change the
    medium and expert policies and so every dataset) until the field is removed.
    """
    if not reason.strip():
        raise ValueError("give the reason training ends early (--reason)")
    path = Path(asset_dir if asset_dir is not None else default_asset_dir(task_info(task).family)) / "manifest.json"
    if not path.exists():
        raise FileNotFoundError(f"{path} is missing: nothing to finish (train with `raorl behaviour train {task}`)")
    manifest = json.loads(path.read_text())
    if not manifest.get("checkpoints"):
        raise ValueError(f"{path}: field checkpoints is empty; nothing to finish")
    manifest[FINISHED_KEY] = {"step": max(c["step"] for c in manifest["checkpoints"]), "reason": reason.strip(),
                              "time": time.time()}
    manifest["packaged"] = _packaged(path.parent, task_info(task).family)
    write_manifest(path.parent, manifest)
    return manifest


def train_behaviour(cfg: SACConfig, asset_dir: Path | None = None, log: Any = print) -> dict[str, Any]:
    """Train SAC on ``cfg.task``; save actor checkpoints + manifest in ``asset_dir``. Resumes from ``cfg.state_dir``."""
    info = task_info(cfg.task)
    asset_dir = Path(asset_dir) if asset_dir else default_asset_dir(info.family)
    state_dir = Path(cfg.state_dir) if cfg.state_dir else default_state_dir(info.family, cfg.seed)
    if (asset_dir / "manifest.json").exists():
        finished = json.loads((asset_dir / "manifest.json").read_text()).get(FINISHED_KEY)
        if finished:
            raise ValueError(f"{asset_dir / 'manifest.json'}: field {FINISHED_KEY} says training ended at step "
                             f"{finished['step']} ({finished['reason']}); remove that field to train on")
    asset_dir.mkdir(parents=True, exist_ok=True)
    state_dir.mkdir(parents=True, exist_ok=True)

    env = make_env(info.env_id)
    obs_dim = env.observation_space.shape[0]
    act_dim = env.action_space.shape[0]
    assert np.allclose(env.action_space.high, 1.0) and np.allclose(env.action_space.low, -1.0)

    state = init_sac(jax.random.PRNGKey(cfg.seed), obs_dim, act_dim, cfg)
    buffer = ReplayBuffer(min(cfg.buffer_size, cfg.total_steps), obs_dim, act_dim)
    rng = np.random.default_rng(cfg.seed)
    act_key = jax.random.PRNGKey(cfg.seed + 10_000)
    step, episodes = 0, 0
    manifest: dict[str, Any] = {
        "task": info.family,
        "env_id": info.env_id,
        "ref_min_score": info.ref_min,
        "ref_max_score": info.ref_max,
        "config": recipe(cfg),
        "obs_dim": obs_dim,
        "act_dim": act_dim,
        "checkpoints": [],
    }
    meta_path = state_dir / "meta.json"
    if meta_path.exists():
        meta = json.loads(meta_path.read_text())
        state = load_state(state_dir / "state.msgpack", state)
        rng.bit_generator.state = meta["rng_state"]
        act_key = jnp.asarray(np.asarray(meta["act_key"], dtype=np.uint32))
        step, episodes = meta["step"], meta["episodes"]
        manifest = json.loads((asset_dir / "manifest.json").read_text())
        # checkpoints written after the saved state are redone, so the manifest matches the state
        manifest["checkpoints"] = [c for c in manifest["checkpoints"] if c["step"] <= step]
        manifest["config"] = recipe(cfg)  # e.g. a longer total_steps than the first start's
        if (state_dir / BUFFER_FILE).exists():
            buffer.load(state_dir / BUFFER_FILE)
        else:
            spans = rebuild_buffer(buffer, manifest["checkpoints"], asset_dir, info.env_id, act_dim, cfg, step)
            manifest.setdefault(REBUILT_KEY, []).append({"step": step, "transitions": buffer.size})
            log(f"{state_dir / BUFFER_FILE} is missing: rebuilt {buffer.size} transitions from "
                f"{len(spans)} actor checkpoints")
        log(f"resumed {info.env_id} at step {step} from {state_dir}")

    def checkpoint(step: int) -> None:
        params = jax.device_get(state.actor)
        name = f"actor_{step:07d}.safetensors"
        sha = save_params(asset_dir / name, params, {"env_id": info.env_id, "step": str(step)})
        ev = evaluate_actor(info.env_id, params, act_dim, cfg, cfg.eval_episodes, seed=cfg.seed + 1_000_000 + step)
        ev["normalized_mean"] = float(normalized_score(ev["return_mean"], info.ref_min, info.ref_max))
        manifest["checkpoints"] = [c for c in manifest["checkpoints"] if c["step"] != step]
        manifest.pop(MAZE_SELECTION_KEY, None)
        manifest["checkpoints"].append({"step": step, "file": name, "sha256": sha, **ev, "time": time.time()})
        write_manifest(asset_dir, manifest)
        log(f"[{info.family}] step {step:>8d} return {ev['return_mean']:9.1f} ± {ev['return_std']:7.1f} "
            f"(normalised {ev['normalized_mean']:6.1f})"
            + (f", goal reached in {100 * ev['goal_reached']:.0f}% of episodes" if "goal_reached" in ev else ""))

    def save_training_state(step: int) -> None:
        save_state(state_dir / "state.msgpack", state)
        buffer.save(state_dir / BUFFER_FILE)
        meta = {"step": step, "episodes": episodes, "rng_state": rng.bit_generator.state,
                "act_key": np.asarray(act_key).tolist()}
        atomic_write_bytes(meta_path, json.dumps(meta).encode())

    if step == 0:
        checkpoint(0)
    obs, _ = env.reset(seed=cfg.seed + episodes)
    ep_ret, recent = 0.0, []
    t0, last_step = time.time(), step
    metrics: dict[str, float] = {}
    while step < cfg.total_steps:
        act_key, k = jax.random.split(act_key)
        action = np.asarray(sac_act(state.actor, jnp.asarray(obs[None], jnp.float32), k, act_dim, cfg.hidden_dims, False))[0]
        next_obs, rew, term, trunc, _ = env.step(action)
        # a time-limit truncation is not a terminal state: bootstrap through it
        buffer.add(obs, action, rew, next_obs, float(term))
        ep_ret += float(rew)
        obs = next_obs
        step += 1
        if term or trunc:
            episodes += 1
            recent = (recent + [ep_ret])[-10:]
            ep_ret = 0.0
            obs, _ = env.reset(seed=cfg.seed + episodes)
        if step >= cfg.warmup_steps and step % cfg.update_every == 0:
            batches = buffer.sample(rng, cfg.update_every, cfg.batch_size)
            state, m = sac_update_chunk(state, batches, act_dim, cfg)
            metrics = {k: float(v) for k, v in m.items()}
        if step % cfg.checkpoint_every == 0:
            checkpoint(step)
            rate = (step - last_step) / (time.time() - t0)
            t0, last_step = time.time(), step
            log(f"[{info.family}] {rate:.0f} steps/s, train return (last 10) "
                f"{np.mean(recent) if recent else float('nan'):.1f}, " + ", ".join(f"{k} {v:.3g}" for k, v in metrics.items()))
        if step % cfg.state_every == 0 or step == cfg.total_steps:
            save_training_state(step)
    env.close()
    if step % cfg.checkpoint_every == 0:  # the last checkpoint is saved: the shipped set is final
        manifest["packaged"] = _packaged(asset_dir, info.family)
        write_manifest(asset_dir, manifest)
    return manifest
