"""``raorl sweep``: its options and what it prints."""

from __future__ import annotations

from pathlib import Path

from raorl.commands.sweep import SweepArgs
from raorl.sweep.grid import expand_grid
from raorl.sweep.run import run_sweep
from raorl.sweep.spec import load_sweep_spec
from raorl.sweep.status import DIVERGED_FILE, ERROR_FILE, format_status, sweep_status
from raorl.sweep.trial import Log


def print_now(message: str) -> None:
    """Print and flush: a sweep's progress is mostly read from a log file while it runs, and stdout to a file is
    block-buffered, so unflushed lines would arrive minutes or trials late."""
    print(message, flush=True)


def run_sweep_cli(args: SweepArgs, log: Log = print_now) -> list[str]:
    """``raorl sweep``: progress goes to ``log`` while it runs; returns the final lines to print."""
    spec = load_sweep_spec(args.config)
    out = args.out or Path("runs") / "sweeps" / spec.name
    trials = expand_grid(spec)
    if args.status:
        return [f"sweep {spec.name}: {len(trials)} trials in {out}", *format_status(sweep_status(trials, out))]
    result = run_sweep(spec, out, address=args.address, max_concurrent=args.max_concurrent, backend=args.backend,
                       log=log, only=args.only, until=args.until)
    lines = format_status(result.status)
    lines += [f"FAILED {name}: {msg}" for name, msg in result.failed.items()]
    lines.append(f"results: {result.out_dir / 'trials'}; tables: raorl report {result.out_dir}")
    if result.failed:
        raise RuntimeError(f"{len(result.failed)} of {len(trials)} trials failed ({', '.join(result.failed)}); "
                           f"tracebacks in each trial's {ERROR_FILE}; rerun the same command to retry (a trial "
                           f"whose training diverged stays refused until its {DIVERGED_FILE} file is deleted)")
    return lines
