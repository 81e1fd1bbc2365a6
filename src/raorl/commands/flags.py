"""How an option that may be left out reads on the command line and in ``--help``.

A field ``x: X | None = None`` would make tyro print ``--x {None}|X ... (default: None)`` and accept the word
``None`` as a value; a ``bool | None`` would become ``--x {None,True,False}`` instead of the pair
``--x / --no-x``. :data:`Maybe` drops ``None`` from what the command line takes (the value stays None only when
the flag is left out), and :func:`left_out` says in words what leaving it out means:
``x: Annotated[Maybe[X], left_out("from configs/")] = None``.
"""

from __future__ import annotations

from typing import Annotated, Any, TypeVar

import tyro

T = TypeVar("T")

Maybe = Annotated[T | None, tyro.conf.DisallowNone]
"""A value the user may leave out (None then); the command line takes only values of T (a bool: --x / --no-x)."""


def left_out(meaning: str) -> Any:
    """tyro metadata for a :data:`Maybe` field: ``--help`` ends its line with ``(default: <meaning>)``."""
    return tyro.conf.arg(help_behavior_hint=f"(default: {meaning})")


REQUIRED: Any = tyro.conf.arg(help_behavior_hint="(required)")
"""tyro metadata for a positional list the command needs at least one of (tyro would print ``(default: )``)."""
