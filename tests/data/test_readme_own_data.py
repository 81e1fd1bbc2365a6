"""README's *Your own data* commands, run as written on files of any name (a D4RL-layout file and a Minari
folder), with a few updates instead of the default budget."""

from __future__ import annotations

import shlex
import shutil
from pathlib import Path

import pytest

from raorl.cli import main

ROOT = Path(__file__).resolve().parents[2]
FAST = ["--steps", "20", "--eval-every", "20", "--eval-episodes", "1", "--batch-size", "16",
        "--set", "hidden_dims=[16,16]"]


def readme_commands() -> list[str]:
    readme = (ROOT / "README.md").read_text()
    block = readme[readme.index("## Your own data"):].split("```bash\n", 1)[1].split("```", 1)[0]
    return [line for line in block.splitlines() if line.startswith("raorl ")]


def test_readme_own_data_commands_run_as_written(hopper_hdf5: Path, minari_dataset: Path, tmp_path: Path,
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    shutil.copy(hopper_hdf5, tmp_path / "my_logs.hdf5")  # a name that says nothing of its task
    commands = readme_commands()
    assert len(commands) == 3 and sum("--env-id Hopper-v5" in c for c in commands) == 3
    for line in commands:
        args = shlex.split(line.replace("~/.minari/datasets/my/robot-v0", str(minari_dataset)))[1:]
        if args[0] == "train":
            args += FAST
        assert main(args) == 0, line
    assert (tmp_path / "runs" / "mine" / "agent_seed0.safetensors").exists()
    assert (tmp_path / "runs" / "mine-minari" / "agent_seed0.safetensors").exists()
