"""Every command line README.md and docs/*.md show a user parses with the real parsers, without running.

Collected: inline code spans that start with ``raorl `` (table cells included, where ``\\|`` is a ``|``) and
every ``raorl ...`` command of a shell code block (a ``\\``-continued line joined, ``a && b`` and ``a; b`` split,
pipes and redirections cut off), and the same for the repository's scripts (``scripts/*.py``, ``benchmarks/*``).
Each is expanded the way a reader reads it: ``[...]`` optional parts are included, every alternative of
``a|b``, ``{a,b}`` and ``[x | y]`` is tried at least once, placeholders (DIR, ID_OR_PATH, N, E, ``<level>``, ...)
are filled with sample values. A ``raorl`` line goes through :func:`raorl.cli.parse`; a script's through the
argparse parser or tyro config it builds, stopped once parsed; a shell script must exist and pass ``bash -n``.
A failure names the file and line. A span that names only a command (``raorl report``) must name one that exists.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import re
import runpy
import shlex
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
import tyro

from raorl.cli import COMMANDS, parse

ROOT = Path(__file__).resolve().parent.parent
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

PLACEHOLDERS = {
    "DIR": "runs/example", "RUN": "runs/example", "RUN_DIR": "runs/example", "RESULTS_DIR": "results/example",
    "ID": "raorl/hopper/medium-v0", "ID_OR_PATH": "raorl/hopper/medium-v0", "NAME_OR_PATH": "raorl/hopper/medium-v0",
    "DATASET": "raorl/hopper/medium-v0", "N": "1000", "K": "2", "S": "0", "STEP": "20000", "E": "0.05", "A": "0.9",
    "SPEC": "tiny", "CONFIG.yaml": "tiny.yaml", "PATTERN": "*__s0", "TASK": "hopper", "TEXT": "why", "FILE": "README.md",
    "NAME": "radius_study", "PNG": "out.png", "OUT": "out", "B": "200000", "SCRATCH_DIR": "/tmp/x", "CORE": "0",
}
"""Sample values of the placeholders the docs write for a value (a new placeholder is added here)."""
ANGLED = {"id": "raorl/hopper/medium-v0", "task": "hopper", "level": "medium", "spec": "tiny", "name": "tiny"}
"""Sample values of ``<...>`` placeholders inside a word (``raorl/<task>/<level>-v0``)."""
AFTER_FLAG = {"--eps": "0.05", "--ratios": "0.5", "--algo": "rebrac", "--batch-size": "256", "--set": "actor_bc=0.1",
              "--reason": "why"}
"""What a bare ``...`` stands for after these options (``--algo ...``)."""
PREFIXES = re.compile(r"^(?:\$\s+|do\s+|then\s+|nohup\s+|time\s+|/usr/bin/time(?:\s+-v)?\s+|taskset\s+-c\s+\S+\s+|"
                      r"timeout\s+\S+\s+|[A-Z_][A-Z0-9_]*=\S*\s+)+")
"""What may stand before a command in a shell line: a prompt, env assignments, taskset, nohup, time."""
SCRIPT = re.compile(r"((?:scripts|benchmarks)/[\w.-]+\.(?:py|sh))")


@dataclass(frozen=True)
class Found:
    """One documented command line: where it is and its text (placeholders and alternatives still in it)."""

    where: str
    text: str


def _logical_lines(block: str, first: int) -> list[tuple[int, str]]:
    """(line number, text) of each line of a code block, a ``\\``-continued line joined to its start's number."""
    out: list[tuple[int, str]] = []
    joining = False
    for k, raw in enumerate(block.splitlines()):
        if joining:
            out[-1] = (out[-1][0], out[-1][1] + " " + raw.strip())
        else:
            out.append((first + k, raw))
        joining = out[-1][1].endswith("\\")
        if joining:
            out[-1] = (out[-1][0], out[-1][1][:-1].rstrip())
    return out


def _segments(line: str) -> list[str]:
    """The commands of one shell line: split at && || ;, cut at a pipe, a redirection or a comment."""
    out = []
    for part in re.split(r"\s*(?:&&|\|\||;)\s*", line):
        part = re.split(r"\s+(?:\||>>?|2>&1|2>|#|&$)", part.strip())[0]
        out.append(PREFIXES.sub("", part.strip()))
    return out


def _is_command(text: str) -> bool:
    return text.startswith("raorl ") or bool(SCRIPT.match(re.sub(r"^python3?\s+", "", text)))


def collect(paths: list[Path]) -> list[Found]:
    """Every documented command line of these markdown files (module docstring)."""
    found = []
    for path in paths:
        text = path.read_text()
        name = path.relative_to(ROOT) if path.is_relative_to(ROOT) else path.name
        for block in re.finditer(r"^```(\w*)\n(.*?)^```", text, re.M | re.S):
            if block.group(1) not in ("", "bash", "sh", "shell", "console"):
                continue
            for n, line in _logical_lines(block.group(2), text[: block.start(2)].count("\n") + 1):
                found += [Found(f"{name}:{n}", seg) for seg in _segments(line) if _is_command(seg)]
        prose = re.sub(r"^```.*?^```", lambda m: "\n" * m.group(0).count("\n"), text, flags=re.M | re.S)
        for n, line in enumerate(prose.splitlines(), 1):
            spans = (span.replace("\\|", "|").strip() for span in re.findall(r"`([^`]+)`", line))
            found += [Found(f"{name}:{n}", span) for span in spans if _is_command(span)]
    return found


def _tokens(text: str) -> list[str]:
    out = []
    for word in text.split():
        while word.startswith("[") and len(word) > 1:
            out.append("[")
            word = word[1:]
        tail = []
        while word.endswith("]") and len(word) > 1 and word.count("[") < word.count("]"):
            tail.append("]")
            word = word[:-1]
        out += [word, *tail]
    return out


def _parse_seq(tokens: list[str], i: int) -> tuple[list, int]:
    """[alternatives...] of the tokens from i to the closing ']' (or the end): each a list of items."""
    alternatives: list[list] = [[]]
    while i < len(tokens):
        tok = tokens[i]
        if tok == "]":
            return alternatives, i + 1
        if tok == "|":
            alternatives.append([])
            i += 1
        elif tok == "[":
            group, i = _parse_seq(tokens, i + 1)
            alternatives[-1].append(("group", group))
        else:
            alternatives[-1].append(("word", tok))
            i += 1
    return alternatives, i


def _choices(items: list) -> int:
    n = 1
    for kind, value in items:
        if kind == "group":
            n = max(n, len(value), *(_choices(alt) for alt in value))
        else:
            brace = re.fullmatch(r"\{(.+)\}", value)
            n = max(n, len(brace.group(1).split(",")) if brace else len(value.split("|")))
    return n


def _pick(items: list, k: int) -> list[str]:
    out: list[str] = []
    for kind, value in items:
        if kind == "group":
            out += _pick(value[k % len(value)], k)
        else:
            brace = re.fullmatch(r"\{(.+)\}", value)
            options = brace.group(1).split(",") if brace else value.split("|")
            out.append(options[k % len(options)])
    return out


def variants(text: str) -> list[list[str]]:
    """Every reading of one documented line, each alternative in at least one of them."""
    alternatives, _ = _parse_seq(_tokens(text), 0)
    top = alternatives[0] if len(alternatives) == 1 else [("group", alternatives)]
    return [_pick(top, k) for k in range(_choices(top))]


def fill(words: list[str], where: str) -> list[str]:
    out: list[str] = []
    for word in words:
        base = word.removesuffix("...")
        if word == "...":
            flag = out[-1] if out else ""
            if flag not in AFTER_FLAG:
                raise AssertionError(f"{where}: no sample value for '...' after {flag!r} (add one to AFTER_FLAG)")
            out.append(AFTER_FLAG[flag])
        elif base in PLACEHOLDERS:
            out.append(PLACEHOLDERS[base])
        elif re.fullmatch(r"[A-Z][A-Z0-9_]+", base):
            raise AssertionError(f"{where}: unknown placeholder {word} (add a sample value to PLACEHOLDERS)")
        else:
            out.append(re.sub(r"<(\w+)>", lambda m: ANGLED[m.group(1)], re.sub(r"\$\{?\w+\}?", "x", word)))
    return out


def _command_words(argv: list[str]) -> list[str]:
    if argv and argv[0].startswith("-"):  # `raorl --help`: an option of raorl itself, parsed as such
        return []
    groups = {name.split()[0] for name in COMMANDS if " " in name}
    return argv[:2] if argv and argv[0] in groups else argv[:1]


class Parsed(Exception):
    """Raised by the patched parsers once a script's arguments have parsed."""


def parse_script(argv: list[str]) -> None:
    """Run a script as ``python script args`` would, up to the moment its parser returns."""
    path = ROOT / argv[0]
    assert path.is_file(), f"{argv[0]} does not exist"
    if path.suffix == ".sh":
        subprocess.run(["bash", "-n", str(path)], check=True)
        return
    real_parse, real_cli = argparse.ArgumentParser.parse_args, tyro.cli

    def parse_args(self, args=None, namespace=None):  # noqa: ANN001, ANN202
        real_parse(self, args, namespace)
        raise Parsed

    def cli(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
        real_cli(*args, **kwargs)
        raise Parsed

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(argparse.ArgumentParser, "parse_args", parse_args)
        mp.setattr(tyro, "cli", cli)
        mp.setattr(sys, "argv", [str(path), *argv[1:]])
        mp.syspath_prepend(str(path.parent))
        with pytest.raises(Parsed):
            runpy.run_path(str(path), run_name="__main__")


def check_raorl(found: Found, capsys: pytest.CaptureFixture) -> None:
    """Parse every reading of a documented ``raorl`` line; a command named alone must exist."""
    for words in variants(found.text):
        argv = fill(words, found.where)[1:]
        line = shlex.join(["raorl", *argv])
        if not argv[0].startswith("-") and len(argv) == len(_command_words(argv)):
            assert any(name == " ".join(argv) or name.startswith(" ".join(argv) + " ") for name in COMMANDS), \
                f"{found.where}: `{line}` names no raorl command"
            continue
        try:
            parse(argv)
        except SystemExit as e:
            if e.code != 0:
                pytest.fail(f"{found.where}: `{line}` does not parse:\n{capsys.readouterr().err}")


def check_script(found: Found, capsys: pytest.CaptureFixture) -> None:
    """Parse every reading of a documented script line; a script named alone must exist."""
    for words in variants(re.sub(r"^python3?\s+", "", found.text)):
        argv = fill(words, found.where)
        if len(argv) == 1:
            assert (ROOT / argv[0]).is_file(), f"{found.where}: {argv[0]} does not exist"
            continue
        try:
            with contextlib.redirect_stdout(io.StringIO()):
                parse_script(argv)
        except SystemExit as e:  # --help, or the parser's error
            if e.code not in (0, None):
                pytest.fail(f"{found.where}: `{shlex.join(argv)}` does not parse:\n{capsys.readouterr().err}")
        except (AssertionError, subprocess.CalledProcessError) as e:
            pytest.fail(f"{found.where}: `{shlex.join(argv)}` does not parse: {e}\n{capsys.readouterr().err}")


FOUND = collect(DOCS)


def test_the_docs_show_commands() -> None:
    """The collector finds what it is for: table cells, prose spans and shell blocks, raorl's and the scripts'."""
    texts = [f.text for f in FOUND]
    assert sum(t.startswith("raorl ") for t in texts) > 100 and any("benchmarks/throughput.py --" in t for t in texts)
    assert any(t.startswith("raorl train --dataset ID_OR_PATH [--algo rebrac|td3bc") for t in texts)


@pytest.mark.parametrize("found", [f for f in FOUND if f.text.startswith("raorl ")], ids=lambda f: f.where)
def test_documented_raorl_command_parses(found: Found, capsys: pytest.CaptureFixture,
                                         monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("COLUMNS", "200")
    check_raorl(found, capsys)


@pytest.mark.parametrize("found", [f for f in FOUND if not f.text.startswith("raorl ")], ids=lambda f: f.where)
def test_documented_script_arguments_parse(found: Found, capsys: pytest.CaptureFixture) -> None:
    check_script(found, capsys)


def test_readings_try_every_alternative() -> None:
    line = "raorl train --algo {rebrac,iql} [--alpha A --eps E [--eps-unit state_std] | --no-adversary] --out DIR"
    assert [fill(v, "x") for v in variants(line)] == [
        ["raorl", "train", "--algo", "rebrac", "--alpha", "0.9", "--eps", "0.05", "--eps-unit", "state_std",
         "--out", "runs/example"],
        ["raorl", "train", "--algo", "iql", "--no-adversary", "--out", "runs/example"]]
    assert variants("raorl data info|list") == [["raorl", "data", "info"], ["raorl", "data", "list"]]


def test_a_renamed_flag_fails_naming_the_file_and_line(tmp_path: Path, capsys: pytest.CaptureFixture,
                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("COLUMNS", "200")
    doc = tmp_path / "doc.md"
    doc.write_text("| `raorl train [--no-adversary \\| --adversary]` | train |\n\n```bash\n"
                   "MPLBACKEND=Agg raorl train --steps 10 \\\n   --no-adversry && raorl report\n```\n")
    bad, named, good = collect([doc])
    assert (good.where, bad.where, named.where) == ("doc.md:1", "doc.md:4", "doc.md:4")
    check_raorl(good, capsys)
    check_raorl(named, capsys)
    with pytest.raises(pytest.fail.Exception, match=r"doc\.md:4: `raorl train --steps 10 --no-adversry` does not"):
        check_raorl(bad, capsys)
