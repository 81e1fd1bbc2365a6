"""raorl.curves: one line per label, the mean over seeds at each step with a +-std band."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.collections import PolyCollection
from matplotlib.image import imread

import raorl.curves as curves


def test_mean_line_and_std_band_per_label(tmp_path: Path, monkeypatch) -> None:
    seen = {}
    real = curves.Figure.savefig

    def keep(fig, path, **kwargs):  # the figure as saved, to read its lines back
        seen["fig"] = fig
        return real(fig, path, **kwargs)

    monkeypatch.setattr(curves.Figure, "savefig", keep)
    rows = [{"step": s, "seed": k, "score_mean": v} for s, vals in ((0, (10.0, 20.0)), (5, (30.0, 50.0)))
            for k, v in enumerate(vals)]
    path = curves.plot_score_curves({"RAORL": rows, "ReBRAC": rows[:2]}, tmp_path / "sub" / "c.png", "hopper")
    assert path.is_file() and imread(path).shape[2] in (3, 4)
    ax = seen["fig"].axes[0]
    (raorl, rebrac) = ax.get_lines()
    assert raorl.get_label() == "RAORL" and list(raorl.get_xdata()) == [0, 5]
    np.testing.assert_allclose(raorl.get_ydata(), [15.0, 40.0])  # means over the two seeds
    band = [c for c in ax.collections if isinstance(c, PolyCollection)][0]
    ys = band.get_paths()[0].vertices[:, 1]
    assert np.isclose(ys.min(), 10.0) and np.isclose(ys.max(), 50.0)  # mean +- std (5 and 10)
    np.testing.assert_allclose(rebrac.get_ydata(), [15.0])
    assert ax.get_title() == "hopper"


def test_the_data_level_is_a_dashed_line(tmp_path: Path, monkeypatch) -> None:
    seen = {}
    real = curves.Figure.savefig
    monkeypatch.setattr(curves.Figure, "savefig", lambda fig, path, **kw: (seen.setdefault("fig", fig),
                                                                           real(fig, path, **kw))[1])
    rows = [{"step": 5, "seed": 0, "score_mean": 30.0}]
    curves.plot_score_curves({"RAORL": rows}, tmp_path / "c.png", "hopper", data_level=28.6)
    lines = seen["fig"].axes[0].get_lines()
    level = [line for line in lines if line.get_linestyle() == "--"]
    assert len(lines) == 2 and len(level) == 1
    assert list(level[0].get_ydata()) == [28.6, 28.6] and level[0].get_label() == "the data's level (28.6)"
