"""The ``raorl`` command's parsing: help, errors, and what it loads before a command runs."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from raorl.cli import COMMANDS, main, parse

HEAVY = ("jax", "flax", "optax", "gymnasium", "mujoco", "matplotlib", "scipy", "rliable", "h5py", "minari", "ray")


def test_parsing_loads_no_numerical_library() -> None:
    """Every command's options are parsed before JAX, Gymnasium or matplotlib load: `raorl --help` stays fast."""
    code = ("import sys; from raorl.cli import main; rc = main(['train', '--help']); "
            f"print(sorted(m for m in {HEAVY!r} if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip().splitlines()[-1] == "[]"


@pytest.mark.parametrize("name", list(COMMANDS))
def test_every_command_has_help_from_its_docstring(name: str, capsys: pytest.CaptureFixture,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("COLUMNS", "200")
    kind, _ = COMMANDS[name]
    assert main([*name.split(), "--help"]) == 0
    out = capsys.readouterr().out
    assert f"usage: raorl {name}" in out and kind.__doc__.splitlines()[0].strip() in out


def test_bad_flag_value_names_the_option_and_the_value(capsys: pytest.CaptureFixture,
                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("COLUMNS", "200")  # tyro's error box on one row per message
    assert main(["train", "--steps", "abc"]) == 2
    assert "Error parsing --steps: invalid literal for int() with base 10: 'abc'" in capsys.readouterr().err
    # a value the config's rules refuse: the same box, with the field and the value
    assert main(["train", "--alpha", "1.5"]) == 2
    assert "field alpha: Input should be less than or equal to 1 (got 1.5)" in capsys.readouterr().err


def test_unknown_command_lists_the_commands(capsys: pytest.CaptureFixture, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("COLUMNS", "200")
    assert main(["trian"]) == 2
    assert "Available subcommands: train, eval, export, robustness, offline-robustness, sweep" in capsys.readouterr().err
    assert main([]) == 0 and main(["data", "--help"]) == 0
    out = capsys.readouterr().out
    assert "• train" in out and "• info" in out and "usage: raorl data" in out


def test_adversary_flags_as_the_docs_write_them() -> None:
    """--adversary / --no-adversary (README's Commands table); left out: on, except for rorl."""
    assert parse(["train", "--no-adversary"]).adversary is False
    assert parse(["train", "--adversary"]).adversary is True
    assert parse(["train"]).adversary is True
    assert parse(["train", "--algo", "rorl"]).adversary is False
    assert parse(["train", "--algo", "rorl", "--adversary"]).adversary is True
    assert parse(["behaviour", "train", "pen", "--total-steps", "10"]).task == "pen"


@pytest.mark.parametrize("argv", [["train", "--adversary", "None"], ["train", "--adversary", "False"],
                                  ["train", "--alpha", "None"], ["robustness", "run", "--attack", "None"]])
def test_none_is_no_value_on_the_command_line(argv: list[str], capsys: pytest.CaptureFixture) -> None:
    """An option left out means its default; the word None is not a value of it."""
    with pytest.raises(SystemExit) as e:
        parse(argv)
    assert e.value.code == 2


@pytest.mark.parametrize("name", list(COMMANDS))
def test_help_says_in_words_what_leaving_an_option_out_means(name: str, capsys: pytest.CaptureFixture,
                                                            monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("COLUMNS", "200")
    assert main([*name.split(), "--help"]) == 0
    out = capsys.readouterr().out
    assert "{None" not in out and "(default: None)" not in out and "(default: )" not in out
    if name == "train":
        assert "--adversary, --no-adversary" in out and "(default: on, except for rorl)" in out


@pytest.mark.parametrize("argv", [["--help"], ["data", "list"]])
def test_a_first_command_prints_no_warning(argv: list[str]) -> None:
    """What a new user runs first prints what concerns them, no library's notice or warning."""
    done = subprocess.run([sys.executable, "-W", "default", "-m", "raorl.cli", *argv], capture_output=True, text=True,
                          env={**os.environ, "COLUMNS": "120"})
    assert done.returncode == 0 and done.stdout
    assert done.stderr == ""


def test_gymnasium_robotics_adroit_notice_is_dropped_but_not_the_others() -> None:
    """raorl's Adroit tasks restore D4RL's reward (raorl.envs.adroit), so Gymnasium-Robotics' notice that its v1
    rewards changed is not printed once raorl.envs is imported; a notice of another kind still would be."""
    code = ("import raorl.envs, gymnasium_robotics, farama_notifications as f; "
            "print(sorted(f.notifications.get('gymnasium_robotics', {})))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "Adroit" not in done.stderr and done.stdout.strip() == "[]"
    code = ("import farama_notifications as f, gymnasium_robotics as g; f.notifications['gymnasium_robotics']"
            "[g.__version__] = 'another notice'; from raorl.envs.adroit import drop_adroit_reward_notice; "
            "drop_adroit_reward_notice(); print(f.notifications['gymnasium_robotics'])")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "another notice" in done.stdout
