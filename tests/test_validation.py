"""raorl.validation: the one set of rules every config follows, and its one-line errors."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from raorl.robustness_grid import RobustnessGrid
from raorl.train import TrainConfig
from raorl.validation import ConfigError, UnitInterval, check_fields, parse


def test_lists_become_tuples_and_numbers_are_converted_only_losslessly() -> None:
    cfg = parse(TrainConfig, {"steps": 1e3, "alpha": 1, "set": ["a=1"], "out": "runs/x"}, "spec.yaml")
    assert (cfg.steps, cfg.alpha, cfg.set, cfg.out) == (1000, 1.0, ("a=1",), Path("runs/x"))
    assert isinstance(cfg.steps, int) and isinstance(cfg.alpha, float)


@pytest.mark.parametrize(("data", "message"), [
    ({"steps": 2.5}, "field steps: Input should be a valid integer (got 2.5)"),
    ({"steps": "100"}, "field steps: Input should be a valid integer (got '100')"),
    ({"steps": True}, "field steps: Input should be a valid integer (got True)"),
    ({"adversary": 1}, "field adversary: Input should be a valid boolean (got 1)"),
    ({"alpha": math.nan}, "field alpha: Input should be a finite number (got nan)"),
    ({"eps": 1.5}, "field eps: Input should be less than or equal to 1 (got 1.5)"),
    ({"steps": 0}, "field steps: Input should be greater than or equal to 1 (got 0)"),
    ({"algo": "cql"}, "field algo: Input should be 'rebrac', 'td3bc', 'iql', 'sac_n' or 'rorl' (got 'cql')"),
    ({"stesp": 5}, "field stesp: unknown field; known: adversary, algo, alpha, batch_size, dataset, eps,"),
])
def test_errors_are_one_line_naming_the_file_and_the_field(data: dict[str, Any], message: str) -> None:
    with pytest.raises(ConfigError) as err:
        parse(TrainConfig, data, "spec.yaml")
    assert str(err.value).startswith(f"spec.yaml: {message}")


def test_construction_applies_the_same_rules() -> None:
    with pytest.raises(ConfigError, match=r"^field eval_every: Input should be greater than or equal to 1 \(got 0\)$"):
        TrainConfig(eval_every=0)
    with pytest.raises(ConfigError, match=r"^field steps: Input should be greater"):
        dataclasses.replace(TrainConfig(), steps=-1)
    assert TrainConfig(set=["a=1"]).set == ("a=1",)  # normalised as parse would
    # a rule between fields, from __post_init__, keeps its own location inside a larger record
    with pytest.raises(ConfigError, match=r"^grid\.yaml: field \(top level\): give exactly one of attack or dynamics$"):
        parse(RobustnessGrid, {"attack": "min_q", "dynamics": "mass"}, "grid.yaml")
    with pytest.raises(ConfigError, match=r"^field ratios\[1\]: Input should be greater than 0 \(got 0.0\)$"):
        RobustnessGrid(dynamics="mass", ratios=(0.5, 0.0))


def test_check_fields_takes_rules_for_fields_declared_elsewhere() -> None:
    @dataclasses.dataclass(frozen=True)
    class Plain:
        x: float = 0.5

    check_fields(Plain(2.0))
    with pytest.raises(ConfigError, match=r"^field inner\.x: Input should be less than or equal to 1 \(got 2.0\)$"):
        check_fields(Plain(2.0), {"x": UnitInterval}, at=("inner",))


FIELDS = [f.name for f in dataclasses.fields(TrainConfig)] + ["unknown"]
JSON_VALUES = st.recursive(st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=5),
                           lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=3), inner, max_size=3),
                           max_leaves=6)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.dictionaries(st.sampled_from(FIELDS), JSON_VALUES, max_size=4))
def test_any_data_gives_a_config_or_a_one_line_error(data: dict[str, Any]) -> None:
    try:
        cfg = parse(TrainConfig, data, "any.yaml")
    except ConfigError as err:
        text = str(err)
        assert text.startswith("any.yaml: field ") and "\n" not in text
    else:
        assert isinstance(cfg, TrainConfig) and cfg.steps >= 1 and (cfg.eps is None or 0 <= cfg.eps <= 1)
        hash(cfg)
