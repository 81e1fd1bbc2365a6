"""Compute a finished sweep's robustness points again, where the evaluation code has changed since.

For every trial of ``RESULTS_DIR/trials`` whose DONE lists a robustness sweep of the given
perturbation (an attack or a changed-dynamics factor), that sweep's points are evaluated again with
the sweep's own settings (DONE records each sweep as the JSON of its evaluate keyword arguments),
replacing the old points in the trial's ``robustness/`` folder and keeping its other points
(:func:`raorl.robustness.evaluate_robustness` with ``redo=True``). DONE gains a ``robustness_redone``
entry per sweep (the sweep, the reason, when, and the seconds it took). Usage, from the repository root:

    python scripts/redo_robustness.py results/cpu_protocol_v2 mass --reason "masses recompute MuJoCo's constants"

Changed masses were evaluated again this way after ``ScaledDynamics`` began recomputing MuJoCo's derived
constants (``mj_setConst``), for cpu_protocol_v2's committed results (docs/cpu_protocol_v2.md). Only runs
whose agent files hold the observation transform they were trained with reproduce their other sweeps'
nominal points; the first protocol's, converted with a rebuilt dataset's mean, do not (docs/cpu_protocol.md).
"""

from __future__ import annotations

import argparse
import json
import time
from datetime import datetime, timezone
from pathlib import Path

from raorl.sweep.status import DONE_FILE, read_done, write_done


def redo_targets(results_dir: Path, perturbation: str) -> list[tuple[Path, str]]:
    """(trial directory, sweep key) of every finished trial's robustness sweep of ``perturbation``, in path order."""
    targets = []
    for done in sorted((results_dir / "trials").glob(f"*/{DONE_FILE}")):
        for key in read_done(done.parent)["robustness"]:
            kwargs = json.loads(key)
            if perturbation in (kwargs.get("attack"), kwargs.get("dynamics")):
                targets.append((done.parent, key))
    return targets


def record_redo(run_dir: Path, key: str, reason: str, seconds: float) -> None:
    """Add the redo to the trial's DONE, atomically."""
    marker = read_done(run_dir)
    marker.setdefault("robustness_redone", []).append(
        {"sweep": key, "reason": reason, "at": datetime.now(timezone.utc).isoformat(timespec="seconds"),
         "seconds": round(seconds, 1)})
    write_done(run_dir, marker)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results_dir", type=Path, help="a sweep's output directory (with trials/)")
    parser.add_argument("perturbation", help="attack (random, min_q, action_diff) or dynamics (mass, friction, ...)")
    parser.add_argument("--reason", required=True, help="why the points are computed again (recorded in DONE)")
    args = parser.parse_args()

    from raorl import robustness

    targets = redo_targets(args.results_dir, args.perturbation)
    if not targets:
        raise SystemExit(f"{args.results_dir}: no finished trial has a {args.perturbation} sweep")
    total = 0.0
    for i, (run_dir, key) in enumerate(targets, start=1):
        t0 = time.time()
        agents = robustness.load_agents(run_dir)
        robustness.evaluate_robustness(agents, **json.loads(key), out_dir=run_dir / "robustness", progress=False,
                                       redo=True)
        seconds = time.time() - t0
        total += seconds
        record_redo(run_dir, key, args.reason, seconds)
        print(f"[{i}/{len(targets)}] {run_dir.name}: {seconds:.0f} s", flush=True)
    print(f"{len(targets)} sweeps in {total / 60:.1f} min")


if __name__ == "__main__":
    main()
