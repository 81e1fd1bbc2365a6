"""Summary over runs of the output of scripts/attack_episodes.py: one markdown row per condition.

Reads the lines ``attack_episodes.py`` prints (a header per run naming its task, then one line per
condition) and gives, per task and condition (clean, or attack and radius), the range and mean over
runs of the mean discounted return (where printed: files written before that column have none) and
in how many runs it is below the same run's clean one,
the mean episode return, how many episodes lasted the full time limit, the distance those covered,
and the lengths of the others. Usage, from the repository root:

    python scripts/attack_summary.py results/cpu_protocol_v2/diagnostics/attack_episodes.txt

docs/cpu_protocol_v2.md's figures are this script's output for that file and for the first
protocol's (results/cpu_protocol/diagnostics/attack_episodes.txt).
"""

from __future__ import annotations

import argparse
import re
from dataclasses import dataclass, field
from pathlib import Path

HEADER = re.compile(r"^\S+ seed \d+, (?P<env>\S+), episodes")
"""The line that starts one run's output, naming its task."""
LINE = re.compile(r"^\s+(?P<kind>\w+)\s+eps (?P<eps>\S+)\s+return\s+(?P<ret>\S+)\s+(?:discounted\s+(?P<disc>\S+)\s+)?"
                  r"lengths \[(?P<lengths>[^\]]*)\]\s+distance \(m\) \[(?P<dist>[^\]]*)\]")
"""One condition of one run, as attack_episodes.py prints it."""
TIME_LIMIT = 1000
"""Episode length of the MuJoCo tasks' time limit."""


@dataclass
class Condition:
    """Everything the runs printed for one condition."""

    returns: list[float] = field(default_factory=list)
    discounted: list[float] = field(default_factory=list)
    lengths: list[int] = field(default_factory=list)
    distances: list[float] = field(default_factory=list)


def read(text: str) -> dict[tuple[str, str], Condition]:
    """(task, condition label: 'clean', 'min_q eps 0.05', ...) -> its values over the runs, in the order first seen."""
    out: dict[tuple[str, str], Condition] = {}
    env = "?"
    for line in text.splitlines():
        if (h := HEADER.match(line)) is not None:
            env = h["env"].rstrip(",")
            continue
        m = LINE.match(line)
        if m is None:
            continue
        label = "clean" if m["kind"] == "clean" else f"{m['kind']} eps {m['eps']}"
        c = out.setdefault((env, label), Condition())
        c.returns.append(float(m["ret"]))
        if m["disc"] is not None:
            c.discounted.append(float(m["disc"]))
        c.lengths += [int(x) for x in m["lengths"].split(",")]
        c.distances += [float(x) for x in m["dist"].split(",")]
    return out


def rows(conditions: dict[tuple[str, str], Condition]) -> list[str]:
    """The markdown table of :func:`read`'s result."""
    out = ["| task | condition | runs | discounted return: range (mean) | below clean in | episode return, mean | "
           f"episodes lasting {TIME_LIMIT} steps | their distance (m) | lengths of the others |",
           "|---|---|---:|---|---:|---:|---:|---|---|"]
    for (env, label), c in conditions.items():
        clean = conditions.get((env, "clean"))
        # every run prints its clean line first, so the i-th value of each condition is the i-th run's
        paired = clean is not None and label != "clean" and c.discounted and len(clean.discounted) == len(c.discounted)
        below = f"{sum(a < b for a, b in zip(c.discounted, clean.discounted))} of {len(c.discounted)}" if paired else "-"
        full = [d for n, d in zip(c.lengths, c.distances) if n == TIME_LIMIT]
        short = [n for n in c.lengths if n < TIME_LIMIT]
        d = c.discounted
        discounted = f"{min(d):.1f}-{max(d):.1f} ({sum(d) / len(d):.1f})" if d else "-"
        out.append(f"| {env} | {label} | {len(c.returns)} | {discounted} | {below} | {sum(c.returns) / len(c.returns):.0f} | "
                   f"{len(full)} of {len(c.lengths)} | {f'{min(full):.1f}-{max(full):.1f}' if full else '-'} | "
                   f"{f'{min(short)}-{max(short)}' if short else '-'} |")
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("file", type=Path, help="output of scripts/attack_episodes.py")
    args = parser.parse_args()
    conditions = read(args.file.read_text())
    if not conditions:
        raise SystemExit(f"{args.file}: no line of attack_episodes.py's output")
    print("\n".join(rows(conditions)))


if __name__ == "__main__":
    main()
