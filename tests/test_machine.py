"""raorl.machine: the CPU model recorded beside runs and dataset builds."""

from __future__ import annotations

import os
import platform
import sys
from pathlib import Path

import pytest

from raorl import machine
from raorl.machine import cpu_identity, cpu_model


def test_cpu_model_reads_the_first_model_name(tmp_path: Path) -> None:
    info = tmp_path / "cpuinfo"
    info.write_text("processor\t: 0\nvendor_id\t: AuthenticAMD\nmodel name\t: AMD EPYC 7B13\n\n"
                    "processor\t: 1\nmodel name\t: AMD EPYC 7B13\n")
    assert cpu_model(info) == "AMD EPYC 7B13"


def test_cpu_model_falls_back_without_a_model_name(tmp_path: Path) -> None:
    info = tmp_path / "cpuinfo"
    info.write_text("processor\t: 0\nmodel name\t:   \n")  # present but empty
    fallback = platform.processor() or "unknown"
    assert cpu_model(info) == fallback
    assert cpu_model(tmp_path / "missing") == fallback


def test_cpu_identity_names_model_numbers_and_vector_width(tmp_path: Path) -> None:
    info = tmp_path / "cpuinfo"
    info.write_text("processor\t: 0\nvendor_id\t: AuthenticAMD\ncpu family\t: 25\nmodel\t\t: 17\n"
                    "model name\t: AMD EPYC\nstepping\t: 1\nflags\t\t: fpu sse4_2 avx avx2 avx512f avx512bw\n\n"
                    "processor\t: 1\ncpu family\t: 99\nmodel name\t: other\n")
    assert cpu_identity(info) == f"AMD EPYC | family 25 model 17 stepping 1 | {platform.machine()} avx512f"
    info.write_text("model name\t: Intel(R) Xeon(R) Processor\nflags\t\t: sse4_2 avx avx2\n")
    assert cpu_identity(info) == f"Intel(R) Xeon(R) Processor | family ? model ? stepping ? | {platform.machine()} avx2"


def test_single_thread_xla_adds_the_one_thread_flags_to_any_other_flags() -> None:
    assert machine.single_thread_xla("") == machine.SINGLE_THREAD_XLA_FLAGS
    assert machine.single_thread_xla("--xla_dump_to=/tmp/x") == f"--xla_dump_to=/tmp/x {machine.SINGLE_THREAD_XLA_FLAGS}"


@pytest.mark.parametrize("flags", ["--xla_cpu_multi_thread_eigen=true", "intra_op_parallelism_threads=2",
                                   "--xla_dump_to=/tmp/x --xla_cpu_multi_thread_eigen=true"])
def test_single_thread_xla_leaves_a_users_thread_setting_alone(flags: str) -> None:
    assert machine.single_thread_xla(flags) == flags


def test_the_raorl_command_runs_xla_on_one_thread_and_python_callers_keep_their_environment(
        monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    from raorl import cli

    monkeypatch.setenv("XLA_FLAGS", "--xla_dump_to=/tmp/x")
    monkeypatch.setattr(sys, "argv", ["raorl", "--help"])
    assert cli.main([]) == 0
    assert os.environ["XLA_FLAGS"] == "--xla_dump_to=/tmp/x"
    assert cli.entry() == 0
    assert os.environ["XLA_FLAGS"] == f"--xla_dump_to=/tmp/x {machine.SINGLE_THREAD_XLA_FLAGS}"


def test_single_thread_xla_can_override_a_users_thread_setting() -> None:
    # Ray trials and the benchmark's one-thread setting: the one-thread flags go last, so they win
    assert machine.single_thread_xla("--xla_cpu_multi_thread_eigen=true", keep_threading=False) == (
        f"--xla_cpu_multi_thread_eigen=true {machine.SINGLE_THREAD_XLA_FLAGS}")
