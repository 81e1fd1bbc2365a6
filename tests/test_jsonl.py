"""JSON-lines files: rows appended, a cut last line dropped (and reported), a broken complete line an error."""

from __future__ import annotations

from pathlib import Path

import pytest

from raorl.jsonl import append_rows, read_rows, write_rows


def test_rows_round_trip_with_line_numbers(tmp_path: Path) -> None:
    path = tmp_path / "m.jsonl"
    assert read_rows(path) == ([], False)  # missing file: no rows
    append_rows(path, [{"step": 1}, {"step": 2}])
    append_rows(path, [{"step": 3}])
    assert read_rows(path) == ([(1, {"step": 1}), (2, {"step": 2}), (3, {"step": 3})], False)
    write_rows(path, [{"step": 1}])
    assert path.read_text() == '{"step": 1}\n'


def test_a_cut_last_line_is_dropped_and_reported(tmp_path: Path) -> None:
    path = tmp_path / "m.jsonl"
    path.write_text('{"step": 1}\n\n{"step": 2}\n{"step": 3, "se')
    assert read_rows(path) == ([(1, {"step": 1}), (3, {"step": 2})], True)


def test_a_broken_complete_line_names_file_and_line(tmp_path: Path) -> None:
    path = tmp_path / "m.jsonl"
    path.write_text('{"step": 1}\n{"step": 2, "se\n')
    with pytest.raises(KeyError, match=r"m\.jsonl:2: not a JSON object"):
        read_rows(path, error=KeyError)
