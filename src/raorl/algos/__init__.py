"""The base algorithms and their per-dataset configurations.

``get_config(algo, spec, profile, **overrides)`` builds an algorithm's Config in layers, later ones
winning: the Config defaults; ``configs/adversary/<family>.yaml`` (the adversary's eps_scale and
alpha per dataset, shared by every base algorithm); ``configs/<algo>/<family>.yaml``; that file's
``profiles.<profile>`` section; the overrides. Each YAML file (and each profile section) has
``defaults:`` for the whole family and ``levels:`` per dataset level. Unknown families use the
Config defaults, unknown levels the family defaults.

Profiles name the training budget a set of hyperparameters was tuned for (:data:`PROFILES`):
``d4rl-1m`` is the top level of each file (CORL's values, tuned on D4RL at 1M updates of batch
1024, which a profile section therefore never needs to repeat; for sac_n and rorl the values RORL published,
tuned on D4RL at 3M x 256), ``cpu-60k`` the values selected for 60k updates of batch 256 on the locally built
datasets (docs/tuning.md), ``rorl-attack`` RORL's settings for its adversarial experiments (rorl only). :func:`resolve_profile`
says which one ``auto`` means for a dataset and budget.

Override names are the Config's field names, plus, for its ``adversary`` field:

* ``adversary=True/False``: switch the relaxed state adversary on or off (``enabled``);
* the AdversaryConfig field names themselves: ``eps_scale``, ``alpha``, ``method``, ``pgd_steps``,
  ``pgd_random_start``, ``action``, ``penalty_at``, ``clip_to_data``, ``radius_unit``.

Values are checked by :mod:`raorl.validation` against the rules the Config fields declare; any
problem raises a one-line ``ValueError`` naming the file (or ``overrides``) and the field.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any, Literal

from raorl.adversary import AdversaryConfig
from raorl.algos import iql, rebrac, rorl, sac_n, td3bc
from raorl.commands.train import Profile
from raorl.data.spec import DatasetSpec
from raorl.data.spec import parse as parse_spec
from raorl.validation import RULES, ConfigError, jsonable, parse, read_yaml, unknown_field

ALGOS: dict[str, types.ModuleType] = {"rebrac": rebrac, "td3bc": td3bc, "iql": iql, "sac_n": sac_n, "rorl": rorl}

PROFILES: tuple[str, ...] = typing.get_args(Profile)[1:]
"""Named hyperparameter sets; d4rl-1m is every YAML file's top level, the others its ``profiles`` sections."""
SectionProfile = Literal[PROFILES[1:]]  # type: ignore[valid-type]
PROFILE_ALGOS: dict[str, tuple[str, ...]] = {"rorl-attack": ("rorl",)}
"""Profiles that name one method's published settings, and the algorithms they belong to (the others: every one)."""
CPU_PROFILE_MAX_STEPS = 200_000
"""``auto`` picks cpu-60k for a locally built dataset trained for at most this many updates."""


def resolve_profile(profile: Profile, spec: DatasetSpec, steps: int) -> str:
    """The profile ``auto`` stands for: cpu-60k for the locally built raorl/* datasets at CPU budgets
    (at most :data:`CPU_PROFILE_MAX_STEPS` updates), d4rl-1m (CORL's values) for D4RL and Minari data
    and for long runs such as the paper's 1M updates. A named profile is returned as it is."""
    if profile != "auto":
        return profile
    return "cpu-60k" if spec.source == "raorl" and steps <= CPU_PROFILE_MAX_STEPS else "d4rl-1m"


ADVERSARY_FIELDS: frozenset[str] = frozenset(f.name for f in dataclasses.fields(AdversaryConfig)) - {"enabled"}


def get_config(algo: str, dataset: DatasetSpec | str, profile: str = "d4rl-1m", **overrides: Any) -> Any:
    """The Config of ``algo`` for ``dataset`` under a named profile: defaults < configs/ < profile < ``overrides``.

    Each layer is checked as it is applied, so an error names the file (or ``overrides``) it came from."""
    if algo not in ALGOS:
        raise ConfigError(f"get_config: field algo: unknown algorithm {algo!r}; choose one of {', '.join(ALGOS)}")
    if profile not in PROFILES:
        raise ConfigError(f"get_config: field profile: unknown profile {profile!r}; choose one of {', '.join(PROFILES)}")
    if algo not in PROFILE_ALGOS.get(profile, ALGOS):
        raise ConfigError(f"get_config: field profile: {profile!r} is a profile of {', '.join(PROFILE_ALGOS[profile])} only")
    spec = parse_spec(dataset) if isinstance(dataset, str) else dataset
    kind = ALGOS[algo].Config
    record = jsonable(kind())
    if spec.family is not None:
        for source in ("adversary", algo):
            path, values = _family_values(source, spec.family, spec.level, profile, spec.small)
            record = _layer(record, values, path)
            parse(kind, record, path)
    return parse(kind, _layer(record, overrides, "overrides"), "overrides")


def config_from_record(algo: str, record: Mapping[str, Any], where: str) -> Any:
    """The Config a run saved (the ``algo`` block of its config.json), checked like configs/ values.

    Fields the record lacks take today's defaults (records written before a field existed)."""
    if algo not in ALGOS:
        raise ConfigError(f"{where}: field algo: unknown algorithm {algo!r}; choose one of {', '.join(ALGOS)}")
    return parse(ALGOS[algo].Config, record, where)


def _layer(record: dict[str, Any], values: Mapping[str, Any], where: str) -> dict[str, Any]:
    """``record`` (a Config as JSON) with ``values`` (override names, see the module doc) written into it."""
    replaced = values.get("adversary")
    # a whole AdversaryConfig goes in first, so the adversary's own field names apply over it
    adversary = jsonable(replaced) if isinstance(replaced, AdversaryConfig) else dict(record["adversary"])
    out = {**record, "adversary": adversary}
    for name, value in values.items():
        if name == "adversary":
            if not isinstance(value, AdversaryConfig):
                out["adversary"]["enabled"] = value
        elif name in ADVERSARY_FIELDS:
            out["adversary"][name] = value
        elif name in record:
            out[name] = value
        else:
            raise unknown_field(where, name, set(record) | ADVERSARY_FIELDS)
    return out


@dataclass(frozen=True)
class _Section:
    """``defaults:`` of a family and ``levels:`` per dataset level, each a mapping of override names to values."""

    __pydantic_config__ = RULES

    defaults: dict[str, Any] | None = None
    levels: dict[str, dict[str, Any] | None] | None = None


@dataclass(frozen=True)
class _FamilyFile(_Section):
    """A configs/<source>/<family>.yaml file: the d4rl-1m values at the top, other profiles in sections."""

    profiles: dict[SectionProfile, _Section | None] | None = None


@cache
def _read_yaml(source: str, family: str) -> tuple[str, dict[str, Any]]:
    path = resources.files("raorl") / "configs" / source / f"{family}.yaml"
    if not path.is_file():
        return str(path), {}
    data = read_yaml(Path(str(path))) or {}
    parse(_FamilyFile, data, str(path))
    return str(path), data


def _family_values(source: str, family: str, level: str | None, profile: str = "d4rl-1m",
                   small: bool = False) -> tuple[str, dict[str, Any]]:
    """The YAML values of a dataset: defaults, then its level, then (for a -small dataset) ``<level>-small``;
    under a profile other than d4rl-1m the profile section's defaults and levels follow in the same order."""
    path, data = _read_yaml(source, family)
    keys = [level] + ([f"{level}-small"] if small and level else [])
    sections = [data] + ([(data.get("profiles") or {}).get(profile) or {}] if profile != "d4rl-1m" else [])
    values: dict[str, Any] = {}
    for section in sections:
        values.update(section.get("defaults") or {})
        for key in keys:
            values.update((section.get("levels") or {}).get(key) or {})
    return path, values
