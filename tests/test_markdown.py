"""raorl.markdown: cells, counts, tables, and splicing a generated block into a host file."""

from __future__ import annotations

from pathlib import Path

import pytest

from raorl.markdown import DASH, count, fmt, splice_block, table


def test_cells_counts_and_tables() -> None:
    assert fmt(66.125, 1.25) == "66.1 ± 1.2" and fmt(102.0, None) == "102.0"
    assert (count(1, "seed"), count(0, "seed"), count(3, "seed")) == ("1 seed", "0 seeds", "3 seeds")
    assert table(["a", "b"], [["1", DASH]]) == ["| a | b |", "|---|---|", "| 1 | – |"]
    # a cell holding "|" stays one cell: escaped as GitHub's tables read it
    assert table(["cpu"], [["AMD EPYC | avx2"]])[2] == "| AMD EPYC \\| avx2 |"


def test_splice_replaces_only_the_lines_between_the_markers(tmp_path: Path) -> None:
    host = tmp_path / "README.md"
    host.write_text("intro\n<!-- s -->\nold\nlines\n<!-- e -->\ntail\n")
    splice_block(host, ["new"], "<!-- s -->", "<!-- e -->")
    assert host.read_text() == "intro\n<!-- s -->\nnew\n<!-- e -->\ntail\n"


@pytest.mark.parametrize("text", ["no markers\n", "<!-- e -->\n<!-- s -->\n", "<!-- s -->\n<!-- s -->\n<!-- e -->\n"])
def test_splice_refuses_a_host_without_one_ordered_pair_of_markers(tmp_path: Path, text: str) -> None:
    host = tmp_path / "doc.md"
    host.write_text(text)
    with pytest.raises(ValueError, match="doc.md: needs one line"):
        splice_block(host, ["x"], "<!-- s -->", "<!-- e -->")
    assert host.read_text() == text
    with pytest.raises(FileNotFoundError, match="no such file"):
        splice_block(tmp_path / "missing.md", ["x"], "<!-- s -->", "<!-- e -->")
