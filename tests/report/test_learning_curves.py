"""The report's learning curves (raorl.report.figures): per method the mean and its 95% bootstrap interval over seeds
at each evaluation, and the data's level as a line; read back from the bands and from the figure's artists."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure

import raorl.curves as curves
from raorl.curves import Band, draw
from raorl.report import find_runs
from raorl.report.figures import INTERVAL, dataset_curves, interval_band, learning_curves, seed_note
from tests.report.test_finals import EVERY, PLAY, trial
from tests.report.test_report import ME, write_run


def rows(at: dict[int, list[float]]) -> list[dict[str, Any]]:
    """metrics.jsonl rows: step -> each seed's score there."""
    return [{"step": step, "seed": seed, "score_mean": v}
            for step, values in at.items() for seed, v in enumerate(values)]


def test_interval_band_by_hand() -> None:
    # three seeds 10, 20, 30: a resample is all 10 (or all 30) with probability 1/27 = 3.7% > 2.5%, so the 95%
    # percentile interval of the resampled means is [10, 30]; one seed, or equal seeds, give a point
    band = interval_band(rows({50: [40.0], 25: [10.0, 20.0, 30.0], 75: [5.0, 5.0, 5.0]}))
    assert band == Band((25, 50, 75), (20.0, 40.0, 5.0), (10.0, 40.0, 5.0), (30.0, 40.0, 5.0))


def test_dataset_curves_label_each_method_with_its_seeds_and_carry_the_data_level(tmp_path: Path) -> None:
    trial(tmp_path, "mp_base", PLAY, False, [[0.0, 0.0, 0.0], [10.0, 20.0, 30.0]], None)
    trial(tmp_path, "mp_raorl", PLAY, True, [[0.0, 0.0], [50.0, 50.0]], None)
    write_run(tmp_path, "me", ME, "rebrac", False, [50.0])  # a run that predates the data record
    got = dataset_curves(find_runs(tmp_path))
    assert list(got) == [PLAY, ME]  # in the order of their ids, as the figure files are listed
    assert list(got[PLAY].bands) == ["RAORL (2 seeds)", "ReBRAC (3 seeds)"] and got[PLAY].level == 6.2
    assert got[PLAY].bands["ReBRAC (3 seeds)"] == Band((25, 50), (0.0, 20.0), (0.0, 10.0), (0.0, 30.0))
    assert got[ME].level is None


def test_the_legend_says_from_which_step_a_curve_rests_on_fewer_seeds() -> None:
    # seed 2 still running (evaluated to 25k only), as while a sweep is under way; one seed at 75k has no band
    assert seed_note(rows({25_000: [1.0, 2.0, 3.0], 50_000: [4.0, 5.0], 75_000: [6.0]})) == "3 seeds; fewer from 50k"
    assert seed_note(rows({10: [1.0, 2.0], 20: [3.0]})) == "2 seeds; fewer from 20"
    assert seed_note(rows({25_000: [1.0, 2.0], 50_000: [3.0, 4.0]})) == "2 seeds"
    assert seed_note(rows({25_000: [1.0]})) == "1 seed"


def test_a_running_trial_shows_in_its_method_label(tmp_path: Path) -> None:
    trial(tmp_path, "mp_raorl", PLAY, True, [[0.0, 0.0, 0.0], [50.0, 40.0]], None)
    (label,) = dataset_curves(find_runs(tmp_path))[PLAY].bands
    assert label == f"RAORL (3 seeds; fewer from {2 * EVERY})"


def test_draw_shades_each_band_and_draws_the_data_level() -> None:
    ax = Figure().subplots()
    draw(ax, {"RAORL": Band((25, 50), (20.0, 40.0), (10.0, 35.0), (30.0, 45.0))}, data_level=6.2)
    (band,) = [c for c in ax.collections if isinstance(c, PolyCollection)]
    vertices = band.get_paths()[0].vertices
    assert {float(y) for x, y in vertices if x == 25} == {10.0, 30.0}
    assert {float(y) for x, y in vertices if x == 50} == {35.0, 45.0}
    mean, level = ax.get_lines()
    assert list(mean.get_ydata()) == [20.0, 40.0] and mean.get_label() == "RAORL"
    assert level.get_linestyle() == "--" and list(level.get_ydata()) == [6.2, 6.2]


def test_the_report_figure_has_the_interval_band_and_the_data_line(tmp_path: Path,
                                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    saved: dict[str, Figure] = {}
    real = curves.Figure.savefig

    def keep(fig: Figure, path: Path, **kwargs: Any) -> None:  # the figure as saved, to read its artists back
        saved[Path(path).name] = fig
        real(fig, path, **kwargs)

    monkeypatch.setattr(curves.Figure, "savefig", keep)
    trial(tmp_path, "mp_base", PLAY, False, [[0.0, 0.0, 0.0], [10.0, 20.0, 30.0]], None)
    write_run(tmp_path, "me", ME, "rebrac", False, [50.0])
    paths = learning_curves(find_runs(tmp_path), tmp_path / "out")
    assert sorted(p.name for p in paths) == ["antmaze-medium-play-v0.png", "hopper-medium-expert-v0.png"]
    assert all(p.is_file() for p in paths)
    ax = saved["antmaze-medium-play-v0.png"].axes[0]
    assert ax.get_title() == f"{PLAY}\n{INTERVAL}" and ax.get_ylabel() == "success (%)"
    (band,) = [c for c in ax.collections if isinstance(c, PolyCollection)]
    assert {float(y) for x, y in band.get_paths()[0].vertices if x == 50} == {10.0, 30.0}
    mean, level = ax.get_lines()
    np.testing.assert_allclose(mean.get_ydata(), [0.0, 20.0])
    assert level.get_label() == "the data's level (6.2)" and list(level.get_ydata()) == [6.2, 6.2]
    hopper = saved["hopper-medium-expert-v0.png"].axes[0]
    assert hopper.get_ylabel() == "normalised score" and len(hopper.get_lines()) == 1  # no recorded level, no line
