"""The base algorithms and their per-dataset configurations.

``get_config(algo, spec, profile, **overrides)`` builds an algorithm's Config in layers, later ones
winning: the Config defaults; ``configs/adversary/<family>.yaml`` (the adversary's eps_scale and
alpha per dataset, shared by every base algorithm); ``configs/<algo>/<family>.yaml``; that file's
``profiles.<profile>`` section; the overrides. Each YAML file (and each profile section) has
``defaults:`` for the whole family and ``levels:`` per dataset level. Unknown families use the
Config defaults, unknown levels the family defaults.

Profiles name the training budget a set of hyperparameters was tuned for (:data:`PROFILES`):
``d4rl-1m`` is the top level of each file (CORL's values, tuned on D4RL at 1M updates of batch
1024, which a profile section therefore never needs to repeat), ``cpu-60k`` the values selected for
60k updates of batch 256 on the locally built datasets (docs/tuning.md). :func:`resolve_profile`
says which one ``auto`` means for a dataset and budget.

Override names are the Config's field names, plus, for its ``adversary`` field:

* ``adversary=True/False``: switch the relaxed state adversary on or off (``enabled``);
* the AdversaryConfig field names themselves: ``eps_scale``, ``alpha``, ``method``, ``pgd_steps``,
  ``pgd_random_start``, ``action``, ``penalty_at``, ``clip_to_data``.

Values are checked against the field types (lists become tuples, integral floats become ints) and
ranges; any problem raises a one-line ``ValueError`` naming the field (and the file it came from).
"""

from __future__ import annotations

import dataclasses
import math
import re
import types
import typing
from collections.abc import Callable, Mapping
from functools import cache
from importlib import resources
from typing import Any, Literal

import yaml

from raorl.adversary import AdversaryConfig
from raorl.algos import iql, rebrac, td3bc
from raorl.data.spec import DatasetSpec
from raorl.data.spec import parse as parse_spec

ALGOS: dict[str, types.ModuleType] = {"rebrac": rebrac, "td3bc": td3bc, "iql": iql}

Profile = Literal["auto", "d4rl-1m", "cpu-60k"]
PROFILES: tuple[str, ...] = ("d4rl-1m", "cpu-60k")
"""Named hyperparameter sets; d4rl-1m is every YAML file's top level, the others its ``profiles`` sections."""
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

_RULES: dict[str, tuple[Callable[[Any], bool], str]] = {
    "alpha": (lambda v: 0.0 <= v <= 1.0, "must be in [0, 1]"),
    "eps_scale": (lambda v: v >= 0.0, "must be >= 0"),
    "pgd_steps": (lambda v: v >= 1, "must be >= 1"),
    "batch_size": (lambda v: v >= 1, "must be >= 1"),
    "gamma": (lambda v: 0.0 <= v <= 1.0, "must be in [0, 1]"),
    "tau": (lambda v: 0.0 < v <= 1.0, "must be in (0, 1]"),
    "policy_noise": (lambda v: v >= 0.0, "must be >= 0"),
    "noise_clip": (lambda v: v >= 0.0, "must be >= 0"),
    "policy_freq": (lambda v: v >= 1, "must be >= 1"),
    "num_critics": (lambda v: v >= 1, "must be >= 1"),
    "actor_bc": (lambda v: v >= 0.0, "must be >= 0"),
    "critic_bc": (lambda v: v >= 0.0, "must be >= 0"),
    "td3_alpha": (lambda v: v >= 0.0, "must be >= 0"),
    "expectile": (lambda v: 0.0 < v < 1.0, "must be in (0, 1)"),
    "temperature": (lambda v: v >= 0.0, "must be >= 0"),
    "total_steps": (lambda v: v >= 1, "must be >= 1"),
    "hidden_dims": (lambda v: len(v) >= 1 and all(w >= 1 for w in v), "must be a non-empty list of widths >= 1"),
    "reward_scale": (math.isfinite, "must be finite"),
    "reward_bias": (math.isfinite, "must be finite"),
}
_LR_RULE = (lambda v: v > 0.0, "must be > 0")


def get_config(algo: str, dataset: DatasetSpec | str, profile: str = "d4rl-1m", **overrides: Any) -> Any:
    """The Config of ``algo`` for ``dataset`` under a named profile: defaults < configs/ < profile < ``overrides``."""
    if algo not in ALGOS:
        raise ValueError(f"algo={algo!r}: unknown algorithm; choose one of {', '.join(ALGOS)}")
    if profile not in PROFILES:
        raise ValueError(f"profile={profile!r}: unknown profile; choose one of {', '.join(PROFILES)}")
    spec = parse_spec(dataset) if isinstance(dataset, str) else dataset
    cfg = ALGOS[algo].Config()
    if spec.family is not None:
        for source in ("adversary", algo):
            path, values = _family_values(source, spec.family, spec.level, profile, spec.small)
            cfg = validate(_apply(cfg, values, where=path), where=path)
    return validate(_apply(cfg, overrides, where="override"), where="override")


def config_from_record(algo: str, record: Mapping[str, Any], where: str) -> Any:
    """The Config a run saved (the ``algo`` block of its config.json), checked like configs/ values.

    Fields the record lacks take today's defaults (records written before a field existed)."""
    if algo not in ALGOS:
        raise ValueError(f"algo={algo!r} ({where}): unknown algorithm; choose one of {', '.join(ALGOS)}")
    if not isinstance(record, Mapping):
        raise ValueError(f"{where}: expected a mapping of config fields, got {type(record).__name__}")
    values = dict(record)
    adv = values.pop("adversary", None) or {}
    if not isinstance(adv, Mapping):
        raise ValueError(f"{where}: field adversary must be a mapping of adversary fields")
    flat = {**values, **{k: v for k, v in adv.items() if k != "enabled"}, "adversary": adv.get("enabled", False)}
    return validate(_apply(ALGOS[algo].Config(), flat, where=where), where=where)


def validate(cfg: Any, where: str = "config") -> Any:
    """``cfg`` unchanged if every field is in range, else a one-line ValueError naming the field."""
    for name, value in _flat_items(cfg):
        rule = _LR_RULE if name.endswith("_lr") else _RULES.get(name)
        if rule is not None and not rule[0](value):
            raise ValueError(f"{name}={value!r} ({where}): {rule[1]}")
    return cfg


def _flat_items(cfg: Any) -> list[tuple[str, Any]]:
    items = []
    for f in dataclasses.fields(cfg):
        value = getattr(cfg, f.name)
        items += _flat_items(value) if dataclasses.is_dataclass(value) else [(f.name, value)]
    return items


@cache
def _read_yaml(source: str, family: str) -> tuple[str, dict[str, Any]]:
    path = resources.files("raorl") / "configs" / source / f"{family}.yaml"
    if not path.is_file():
        return str(path), {}
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as e:
        raise ValueError(f"{path}: not valid YAML ({e})".replace("\n", " ")) from e
    if not isinstance(data, dict) or set(data) - {"defaults", "levels", "profiles"}:
        raise ValueError(f"{path}: expected a mapping with only 'defaults', 'levels' and 'profiles' keys")
    profiles = data.get("profiles") or {}
    if not isinstance(profiles, dict):
        raise ValueError(f"{path}: profiles must be a mapping of profile names to sections")
    sections = [("", data)]
    for name, section in profiles.items():
        if name not in PROFILES or name == "d4rl-1m":
            raise ValueError(f"{path}: profiles.{name}: unknown profile (the top level is d4rl-1m; "
                             f"sections: {', '.join(p for p in PROFILES if p != 'd4rl-1m')})")
        if not isinstance(section, dict) or set(section) - {"defaults", "levels"}:
            raise ValueError(f"{path}: profiles.{name}: expected a mapping with only 'defaults' and 'levels' keys")
        sections.append((f"profiles.{name}.", section))
    for prefix, section in sections:
        levels = section.get("levels") or {}
        if not isinstance(levels, dict):
            raise ValueError(f"{path}: {prefix}levels must be a mapping of level names to fields")
        for key, values in [("defaults", section.get("defaults") or {})] + [(f"levels.{k}", v) for k, v in levels.items()]:
            if not isinstance(values, dict):
                raise ValueError(f"{path}: {prefix}{key} must be a mapping of field names to values")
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


def _apply(cfg: Any, values: Mapping[str, Any], where: str) -> Any:
    """``cfg`` with ``values`` (override names, see module doc) type-checked and applied."""
    top: dict[str, Any] = {}
    adv: dict[str, Any] = {}
    adv_cfg = cfg.adversary
    hints = typing.get_type_hints(type(cfg))
    adv_hints = typing.get_type_hints(AdversaryConfig)
    for name, value in values.items():
        if name == "adversary":
            if isinstance(value, AdversaryConfig):
                adv_cfg = value
            else:
                adv["enabled"] = _coerce(name, value, bool, where)
        elif name in ADVERSARY_FIELDS:
            adv[name] = _coerce(name, value, adv_hints[name], where)
        elif name in hints:
            top[name] = _coerce(name, value, hints[name], where)
        else:
            known = sorted(set(hints) | ADVERSARY_FIELDS)
            raise ValueError(f"{name}={value!r} ({where}): unknown field; known: {', '.join(known)}")
    return dataclasses.replace(cfg, adversary=dataclasses.replace(adv_cfg, **adv), **top)


def _coerce(name: str, value: Any, hint: Any, where: str) -> Any:
    """``value`` as the field's type, or a ValueError naming the field."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)

    def bad(expected: str) -> ValueError:
        return ValueError(f"{name}={value!r} ({where}): expected {expected}")

    if origin in (typing.Union, types.UnionType) and type(None) in args:
        (inner,) = [a for a in args if a is not type(None)]
        return None if value is None else _coerce(name, value, inner, where)
    if hint is bool:
        if not isinstance(value, bool):
            raise bad("true or false")
        return value
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not float(value).is_integer():
            raise bad("an integer")
        return int(value)
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise bad("a number")
        return float(value)
    if origin is Literal:
        if value not in args:
            raise bad(f"one of {', '.join(map(repr, args))}")
        return value
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise bad("a list of integers")
        return tuple(_coerce(name, v, args[0], where) for v in value)
    raise bad(f"a value of type {hint}")
