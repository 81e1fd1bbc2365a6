"""README's results block and the first protocol's committed report are what ``raorl report`` makes of the
committed result files, so every number there comes from a command anyone can rerun."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from raorl.report import make_report

ROOT = Path(__file__).resolve().parents[2]
RESULTS = Path("results/cpu_protocol")
"""The protocol README's block is generated from (complete: no trial of it is still landing)."""


@pytest.fixture(scope="module")
def regenerated(tmp_path_factory: pytest.TempPathFactory) -> Path:
    if not (ROOT / RESULTS / "sweep.json").exists():
        pytest.skip("not a checkout of the repository (no committed results)")
    tree = tmp_path_factory.mktemp("clone")
    # what the report reads: configs, metrics, DONE markers, robustness results and the sweep spec (not the weights)
    shutil.copytree(ROOT / RESULTS, tree / RESULTS, ignore=shutil.ignore_patterns(
        "*.safetensors", "checkpoint", "tb", "report", "diagnostics"))
    shutil.copy(ROOT / "README.md", tree / "README.md")
    with pytest.MonkeyPatch.context() as mp:
        mp.chdir(tree)  # the block names the paths it was generated with, relative to the repository
        make_report(RESULTS, readme=Path("README.md"))
    return tree


def test_readme_block_is_regenerated_unchanged(regenerated: Path) -> None:
    assert (regenerated / "README.md").read_text() == (ROOT / "README.md").read_text()


def test_committed_report_is_regenerated_unchanged(regenerated: Path) -> None:
    path = RESULTS / "report" / "report.md"
    assert (regenerated / path).read_text() == (ROOT / path).read_text()
