"""Validation of the configuration dataclasses: every field checked at construction, by kind.

A config's ``__post_init__`` calls :func:`check_fields` with each of its fields under one kind;
a field left out is an error too, so a new field cannot go unchecked. Each failure raises
``ValueError`` naming the class, the field, the allowed range and the value given.
"""

from __future__ import annotations

import math
from dataclasses import fields
from typing import Any, Mapping

import numpy as np

#: Kind name -> (low, high, low inclusive, high inclusive, words for the message).
KINDS: dict[str, tuple[float, float, bool, bool, str]] = {
    "finite": (-math.inf, math.inf, False, False, "a finite number"),
    "positive": (0.0, math.inf, False, False, "a finite number > 0"),
    "nonnegative": (0.0, math.inf, True, False, "a finite number >= 0"),
    "fraction": (0.0, 1.0, False, True, "a number in (0, 1]"),
}


def _is_number(value: Any) -> bool:
    return not isinstance(value, (bool, np.bool_)) and isinstance(value, (int, float, np.integer, np.floating))


def check_number(where: str, value: Any, kind: str = "finite", bounds: tuple[float, float] | None = None) -> float:
    """``value`` as a float if it is a number of ``kind`` (:data:`KINDS`), or a finite number in the
    closed interval ``bounds`` when given; else ``ValueError`` naming ``where``."""
    if bounds is not None:
        low, high = bounds
        if not (_is_number(value) and math.isfinite(value) and low <= value <= high):
            raise ValueError(f"{where} must be a number in [{low}, {high}], got {value!r}")
        return float(value)
    low, high, low_in, high_in, words = KINDS[kind]
    ok = _is_number(value) and math.isfinite(value) and (low <= value if low_in else low < value) \
        and (value <= high if high_in else value < high)
    if not ok:
        raise ValueError(f"{where} must be {words}, got {value!r}")
    return float(value)


def check_range(where: str, value: Any, kind: str = "finite",
                bounds: tuple[float, float] | None = None) -> tuple[float, float]:
    """``value`` as a ``(low, high)`` pair with ``low <= high``, each a number of ``kind`` (or
    inside ``bounds``, see :func:`check_number`), else ``ValueError``."""
    try:
        low, high = value
    except (TypeError, ValueError):
        raise ValueError(f"{where} must be a (low, high) pair of numbers, got {value!r}") from None
    low, high = check_number(where, low, kind, bounds), check_number(where, high, kind, bounds)
    if low > high:
        raise ValueError(f"{where} must be a (low, high) pair with low <= high, got {value!r}")
    return low, high


def check_fields(config: Any, bounds: Mapping[str, tuple[float, float]] | None = None,
                 choices: Mapping[str, tuple[Any, ...]] | None = None, **kinds: tuple[str, ...]) -> None:
    """Check every field of the dataclass instance ``config``.

    :param bounds: field -> closed interval, for the fields of kind ``"bounded"`` (a number inside
        it) and ``"bounded_range"`` (a pair inside it).
    :param choices: field -> its allowed values (each such field is checked against them).
    :param kinds: kind -> field names; the kinds are those of :data:`KINDS`, plus ``"flag"`` (a
        bool), ``"<kind>_range"`` (a ``(low, high)`` pair of that kind) and ``"bounded_range"`` (a
        pair inside ``bounds[field]``). Every field must be named.
    """
    owner = type(config).__name__
    choices = dict(choices or {})
    named = {name: kind for kind, names in kinds.items() for name in names}
    named.update({name: "choice" for name in choices})
    unchecked = [f.name for f in fields(config) if f.name not in named]
    if unchecked:
        raise TypeError(f"{owner}: fields {unchecked} have no validation rule")  # a programming error
    for name, kind in named.items():
        value, where = getattr(config, name), f"{owner}.{name}"
        if kind == "choice":
            if value not in choices[name]:
                raise ValueError(f"{where} must be one of {list(choices[name])}, got {value!r}")
        elif kind == "flag":
            if not isinstance(value, (bool, np.bool_)):
                raise ValueError(f"{where} must be True or False, got {value!r}")
        elif kind == "bounded":
            check_number(where, value, bounds=bounds[name])
        elif kind == "bounded_range":
            object.__setattr__(config, name, check_range(where, value, bounds=bounds[name]))
        elif kind.endswith("_range"):
            object.__setattr__(config, name, check_range(where, value, kind[: -len("_range")]))
        else:
            check_number(where, value, kind)
