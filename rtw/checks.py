"""The one config convention of the package, and the one check of names given from outside.

Every config is a dataclass whose fields each carry a one-line docstring; a quantity with a unit says
it in its name (``goal_radius_m``, ``max_time_s``, ``fov_deg``, ``stall_speed_mps``; ``control_dt`` is
the control period in seconds). Overrides arrive by name (profile tables, ``rtw.envs.make(...,
**overrides)``, saved ``config.json``); :func:`check_names` rejects the ones a config does not have,
naming them, the known names and, for a renamed field, its new name; :func:`check_types` the values
that are not of a field's type.
"""

from __future__ import annotations

import dataclasses
import numbers
import types
import typing
from collections.abc import Iterable, Mapping
from typing import Any


def field_names(cls: Any) -> list[str]:
    """The field names of dataclass ``cls`` (a class or an instance), in declaration order."""
    return [f.name for f in dataclasses.fields(cls)]


def check_names(
    names: Iterable[str],
    known: Iterable[str],
    what: str,
    *,
    prefix: str = "",
    error: type[Exception] = TypeError,
    renamed: Mapping[str, str] | None = None,
) -> None:
    """Raise ``error`` if any of ``names`` is not in ``known``.

    The message reads ``{prefix}unknown {what}: [names]; known: [...]``, and names the new name of any
    entry of ``renamed`` (old name -> new name) among the unknown ones.
    """
    known = sorted(known)
    unknown = sorted(set(names) - set(known))
    if unknown:
        hints = "".join(f"; {old!r} is now {renamed[old]!r}" for old in unknown if renamed and old in renamed)
        raise error(f"{prefix}unknown {what}: {unknown}{hints}; known: {known}")


def check_fields(cls: Any, names: Iterable[str], *, renamed: Mapping[str, str] | None = None, **kwargs: Any) -> None:
    """:func:`check_names` against the fields of dataclass ``cls`` (``what`` defaults to
    ``"<ClassName> field(s)"``; ``prefix`` and ``error`` as there)."""
    kwargs.setdefault("what", f"{cls.__name__} field(s)")
    check_names(names, field_names(cls), renamed=renamed, **kwargs)


def check_types(obj: Any, prefix: str = "") -> None:
    """Raise ``ValueError`` naming the first field of dataclass instance ``obj`` whose value is not of the
    type its annotation says (an integer passes for a float, a tuple for a list; a bool is no number)."""
    hints = typing.get_type_hints(type(obj))
    for f in dataclasses.fields(obj):
        value, kind = getattr(obj, f.name), hints[f.name]
        if not _is_a(value, kind):
            name = kind.__name__ if isinstance(kind, type) else str(kind).replace("typing.", "")
            raise ValueError(f"{prefix}{f.name} must be of type {name}, got {value!r}")


def _is_a(value: Any, kind: Any) -> bool:
    origin, args = typing.get_origin(kind), typing.get_args(kind)
    if kind is Any:
        return True
    if origin in (typing.Union, types.UnionType):
        return any(_is_a(value, a) for a in args)
    if origin is list:
        return isinstance(value, list | tuple) and all(_is_a(v, args[0]) for v in value)
    if origin is dict:
        return isinstance(value, dict)
    if kind in (int, float):
        number = numbers.Integral if kind is int else numbers.Real
        return isinstance(value, number) and not isinstance(value, bool)
    return isinstance(value, kind)
