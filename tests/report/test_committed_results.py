"""README's results block and the complete protocols' committed reports are what ``raorl report`` makes of the
committed result files, so every number there comes from a command anyone can rerun."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from raorl.report import make_report

ROOT = Path(__file__).resolve().parents[2]
README_RESULTS = Path("results/cpu_protocol_v2")
"""The protocol README's block is generated from (complete: no trial of it is still landing)."""
COMPLETE = (Path("results/cpu_protocol"), Path("results/cpu_protocol_v2"))
"""Every protocol whose trials have all landed: its committed report must regenerate unchanged."""


def regenerate(results: Path, tree: Path, readme: bool) -> Path:
    """A copy of what the report reads (configs, metrics, DONE markers, robustness results, the sweep spec; not
    the weights), with README.md when ``readme``, and the report made from it in place."""
    if not (ROOT / results / "sweep.json").exists():
        pytest.skip("not a checkout of the repository (no committed results)")
    shutil.copytree(ROOT / results, tree / results, ignore=shutil.ignore_patterns(
        "*.safetensors", "checkpoint", "tb", "report", "diagnostics"))
    if readme:
        shutil.copy(ROOT / "README.md", tree / "README.md")
    with pytest.MonkeyPatch.context() as mp:
        mp.chdir(tree)  # the block names the paths it was generated with, relative to the repository
        make_report(results, readme=Path("README.md") if readme else None)
    return tree


def test_readme_block_is_regenerated_unchanged(tmp_path: Path) -> None:
    tree = regenerate(README_RESULTS, tmp_path, readme=True)
    assert (tree / "README.md").read_text() == (ROOT / "README.md").read_text()


@pytest.mark.parametrize("results", COMPLETE, ids=str)
def test_committed_report_is_regenerated_unchanged(results: Path, tmp_path: Path) -> None:
    path = results / "report" / "report.md"
    assert (regenerate(results, tmp_path, readme=False) / path).read_text() == (ROOT / path).read_text()
