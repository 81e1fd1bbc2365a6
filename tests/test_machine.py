"""raorl.machine: the CPU model recorded beside runs and dataset builds."""

from __future__ import annotations

import platform
from pathlib import Path

from raorl.machine import cpu_model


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
