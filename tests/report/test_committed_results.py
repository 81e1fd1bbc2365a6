"""The results blocks of docs/results.md (which README links to), the generated blocks of the other docs and the
sweeps' committed reports are what
``raorl report`` makes of the committed result files, so every number there comes from a command anyone can
rerun."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from raorl.report import make_report

ROOT = Path(__file__).resolve().parents[2]
RESULTS_DOC = Path("docs/results.md")
RESULTS_BLOCKS: tuple[tuple[Path, str | None], ...] = (
    (Path("results/cpu_protocol_v2"), None), (Path("results/antmaze_cpu"), "antmaze_cpu"),
    (Path("results/pen_cpu"), "pen_cpu"))
"""The sweeps docs/results.md holds a block of, each with the block's name (``raorl report --block``; None =
unnamed)."""
DOC_BLOCKS = ((Path("results/antmaze_cpu"), Path("docs/antmaze_cpu.md")),)
"""The docs that hold an (unnamed) block of a sweep."""
ADVICE_BLOCKS = ((Path("results/radius_study"), Path("README.md"), "radius_study"),)
"""(sweep, file, block name) of the radius study's advice (``raorl report --part radius-advice``)."""
REPORTED = (Path("results/cpu_protocol"), Path("results/cpu_protocol_v2"), Path("results/antmaze_cpu"),
            Path("results/radius_study"), Path("results/rorl_cpu"), Path("results/pen_cpu"),
            Path("results/antmaze_medium_large"))
"""Every sweep whose committed report must regenerate unchanged; for a sweep still landing the report lists the
missing trials, and is regenerated with the trials it commits."""
PILOTS = ((Path("results/antmaze_pilot"), (200_000, 300_000, 400_000)),
          (Path("results/pen_pilot"), (50_000, 100_000, 200_000)))
"""Budget pilots whose committed report (with its ``--budgets`` section) must regenerate unchanged."""


def copy_results(results: Path, tree: Path) -> None:
    """A copy of what the report reads (configs, metrics, DONE markers, robustness results, the sweep spec, the
    checkpoints' step markers, which say where a trial stopped at a committed checkpoint stands; not the weights)."""
    if not (ROOT / results / "sweep.json").exists():
        pytest.skip("not a checkout of the repository (no committed results)")
    shutil.copytree(ROOT / results, tree / results,
                    ignore=shutil.ignore_patterns("*.safetensors", "state.msgpack", "tb", "report", "diagnostics"))


def report_in(tree: Path, results: Path, readme: Path | None = None, block: str | None = None) -> None:
    with pytest.MonkeyPatch.context() as mp:
        mp.chdir(tree)  # a block names the paths it was generated with, relative to the repository
        make_report(results, readme=readme, block=block)


def test_results_doc_blocks_are_regenerated_unchanged(tmp_path: Path) -> None:
    (tmp_path / RESULTS_DOC).parent.mkdir(parents=True)
    shutil.copy(ROOT / RESULTS_DOC, tmp_path / RESULTS_DOC)
    for results, block in RESULTS_BLOCKS:
        copy_results(results, tmp_path)
        report_in(tmp_path, results, RESULTS_DOC, block)
    assert (tmp_path / RESULTS_DOC).read_text() == (ROOT / RESULTS_DOC).read_text()


@pytest.mark.parametrize(("results", "doc"), DOC_BLOCKS, ids=str)
def test_doc_block_is_regenerated_unchanged(results: Path, doc: Path, tmp_path: Path) -> None:
    copy_results(results, tmp_path)
    (tmp_path / doc).parent.mkdir(parents=True, exist_ok=True)
    shutil.copy(ROOT / doc, tmp_path / doc)
    report_in(tmp_path, results, doc)
    assert (tmp_path / doc).read_text() == (ROOT / doc).read_text()


@pytest.mark.parametrize(("results", "doc", "block"), ADVICE_BLOCKS, ids=str)
def test_advice_block_is_regenerated_unchanged(results: Path, doc: Path, block: str, tmp_path: Path) -> None:
    copy_results(results, tmp_path)
    shutil.copy(ROOT / doc, tmp_path / doc)
    with pytest.MonkeyPatch.context() as mp:
        mp.chdir(tmp_path)
        make_report(results, readme=doc, block=block, part="radius-advice")
    assert (tmp_path / doc).read_text() == (ROOT / doc).read_text()


@pytest.mark.parametrize("results", REPORTED, ids=str)
def test_committed_report_is_regenerated_unchanged(results: Path, tmp_path: Path) -> None:
    copy_results(results, tmp_path)
    report_in(tmp_path, results)
    path = results / "report" / "report.md"
    assert (tmp_path / path).read_text() == (ROOT / path).read_text()


@pytest.mark.parametrize(("results", "budgets"), PILOTS, ids=str)
def test_committed_pilot_report_is_regenerated_unchanged(results: Path, budgets: tuple[int, ...],
                                                         tmp_path: Path) -> None:
    copy_results(results, tmp_path)
    with pytest.MonkeyPatch.context() as mp:
        mp.chdir(tmp_path)
        make_report(results, budgets=budgets)
    path = results / "report" / "report.md"
    assert (tmp_path / path).read_text() == (ROOT / path).read_text()


README_ROWS = {"MuJoCo locomotion (9 x 5)": Path("results/cpu_protocol_v2"),
               "AntMaze umaze (x 3), umaze-diverse (x 5; IQL x 3)": Path("results/antmaze_cpu"),
               "Adroit pen expert, cloned (2 x 5)": Path("results/pen_cpu"),
               "AntMaze medium-play, large-play (2 x 5)": Path("results/antmaze_medium_large")}
"""README's results rows that are a sweep's Table 1 average (its committed report, itself regenerated above)."""


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


@pytest.mark.parametrize(("label", "results"), README_ROWS.items(), ids=list(README_ROWS))
def test_readme_results_row_is_its_reports_average(label: str, results: Path) -> None:
    lines = (ROOT / "README.md").read_text().splitlines()
    header = _cells(next(ln for ln in lines if ln.startswith("| benchmark")))
    row = dict(zip(header, _cells(next(ln for ln in lines if ln.startswith(f"| {label} |")))))
    report = (ROOT / results / "report" / "report.md").read_text().split("## Table 1", 1)[1].splitlines()
    table_header = _cells(next(ln for ln in report if ln.startswith("| Dataset |")))
    average = dict(zip(table_header, _cells(next(ln for ln in report if ln.startswith("| Average |")))))
    average["data's level"] = average.pop("Data")
    shown = {k: v for k, v in row.items() if k != "benchmark (datasets x seeds)" and v != "–"}
    assert shown, label
    for column, value in shown.items():
        assert average[column].split(" (")[0] == value, (label, column)
