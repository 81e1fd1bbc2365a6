"""One's own data in a file of any name: the task named by --env-id (and optionally --ref-min-score /
--ref-max-score), recorded in config.json; without it, the error says which flag to add."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from raorl.cli import main
from raorl.commands.train import TaskFlags
from raorl.data import DatasetError, load
from raorl.data.task import RETURN_REF, evaluable, with_task

FAST = ["--steps", "20", "--eval-every", "20", "--eval-episodes", "1", "--batch-size", "32",
        "--set", "hidden_dims=[16,16]"]


@pytest.fixture()
def logs(hopper_hdf5: Path, tmp_path: Path) -> Path:
    """The hopper rollouts under a name that says nothing of their task."""
    return Path(shutil.copy(hopper_hdf5, tmp_path / "logs.hdf5"))


def test_a_file_naming_no_task_is_refused_saying_which_flag_to_add(logs: Path, tmp_path: Path,
                                                                    capsys: pytest.CaptureFixture) -> None:
    assert load(logs).env_id is None
    assert main(["train", "--dataset", str(logs), *FAST, "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert f"{logs}: field env_id: the dataset names no environment" in err and "add --env-id <Gymnasium id" in err


def test_env_id_and_references_train_and_are_recorded(logs: Path, tmp_path: Path,
                                                     capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "named"
    assert main(["train", "--dataset", str(logs), "--env-id", "Hopper-v5", "--ref-min-score", "-20.27",
                 "--ref-max-score", "3234.3", *FAST, "--out", str(out)]) == 0
    record = json.loads((out / "config.json").read_text())
    assert (record["env_id"], record["ref_min_score"], record["ref_max_score"]) == ("Hopper-v5", -20.27, 3234.3)
    assert record["train"]["task"] == {"env_id": "Hopper-v5", "ref_min_score": -20.27, "ref_max_score": 3234.3}
    assert main(["eval", str(out), "--episodes", "1"]) == 0  # the recorded task is where it evaluates


def test_without_references_scores_are_returns(logs: Path, tmp_path: Path) -> None:
    out = tmp_path / "returns"
    assert main(["train", "--dataset", str(logs), "--env-id", "Hopper-v5", *FAST, "--out", str(out)]) == 0
    record = json.loads((out / "config.json").read_text())
    assert (record["ref_min_score"], record["ref_max_score"]) == RETURN_REF
    ds = load(logs)
    returns = [float(ds.rewards[a:b].sum()) for a, b in zip(ds.episode_starts, ds.episode_ends)]
    assert record["data"]["level"] == pytest.approx(evaluable(with_task(ds, TaskFlags("Hopper-v5"))).data_level)
    assert min(returns) <= record["data"]["level"] <= max(returns)  # the data's level is a return too


def test_data_info_takes_the_same_flags(logs: Path, capsys: pytest.CaptureFixture) -> None:
    assert main(["data", "info", str(logs), "--env-id", "Hopper-v5", "--ref-min-score", "0",
                 "--ref-max-score", "1000"]) == 0
    printed = capsys.readouterr().out
    assert "environment   Hopper-v5" in printed and "(reference 0 .. 1000)" in printed


@pytest.mark.parametrize(("flags", "message"), [
    (TaskFlags("Nope-v9"), "--env-id Nope-v9: not a registered Gymnasium environment"),
    (TaskFlags("Walker2d-v5"), "does not match the environment Walker2d-v5"),  # hopper's 11 observations, not 17
])
def test_a_wrong_task_is_refused_naming_it(logs: Path, flags: TaskFlags, message: str) -> None:
    with pytest.raises(DatasetError, match=message):
        with_task(load(logs), flags)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"ref_min_score": 0.0}, "give both --ref-min-score and --ref-max-score"),
    ({"ref_min_score": 5.0, "ref_max_score": 1.0}, "must exceed --ref-min-score"),
])
def test_references_come_in_pairs(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        TaskFlags("Hopper-v5", **kwargs)
