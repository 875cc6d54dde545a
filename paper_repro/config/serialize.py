"""Configs to plain dicts and back: ``describe`` for run folders and checkpoints, ``from_dict`` to read them.

``from_dict(cls, data)`` rebuilds any config dataclass from ``dataclasses.asdict`` output or its
JSON: nested configs from their dicts, tuples from JSON lists, each by the field's type hint. A
field missing from ``data`` keeps its default (files written before the field existed still
load); a key the class does not have is an error naming it. The rebuilt config is validated by
its own ``__post_init__``, as any other.
"""

from __future__ import annotations

import copy
import dataclasses
import types
import typing
from typing import Any, Mapping, TypeVar

from paper_repro.config.scale import ConfigError

C = TypeVar("C")


# A field's metadata flag: left out of ``describe`` while it holds its default. For a field added
# after runs and checkpoints were written, so their hashes, which ``describe`` feeds, still match.
OMIT_AT_DEFAULT = "omit_at_default"


def added_field(default: Any) -> Any:
    """A dataclass field that ``describe`` leaves out at ``default`` (see ``OMIT_AT_DEFAULT``)."""
    return dataclasses.field(default=default, metadata={OMIT_AT_DEFAULT: True})


def describe(config: Any) -> dict[str, Any]:
    """A plain-dict view of a (nested) config, for run directories and checkpoints:
    ``dataclasses.asdict``, less the added fields that hold their defaults."""
    return _described(config)


def _described(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {field.name: _described(getattr(value, field.name)) for field in dataclasses.fields(value)
                if not (field.metadata.get(OMIT_AT_DEFAULT) and getattr(value, field.name) == field.default)}
    if isinstance(value, (list, tuple)):
        return type(value)(_described(item) for item in value)
    if isinstance(value, dict):
        return {key: _described(item) for key, item in value.items()}
    return copy.deepcopy(value)


def from_dict(cls: type[C], data: Mapping[str, Any]) -> C:
    """Rebuild the config dataclass ``cls`` from its ``describe`` / ``dataclasses.asdict`` (or JSON) form."""
    if not (isinstance(cls, type) and dataclasses.is_dataclass(cls)):
        raise TypeError(f"from_dict rebuilds a dataclass; {cls!r} is not a dataclass type")
    if not isinstance(data, Mapping):
        raise ConfigError(f"{cls.__name__} must be rebuilt from a mapping of its fields, got {type(data).__name__}")
    fields = {field.name for field in dataclasses.fields(cls) if field.init}
    unknown = sorted(set(data) - fields)
    if unknown:
        raise ConfigError(f"{cls.__name__} has no field {', '.join(map(repr, unknown))}; "
                          f"its fields: {', '.join(sorted(fields))}")
    hints = typing.get_type_hints(cls)
    return cls(**{name: _rebuild(hints[name], value) for name, value in data.items()})


def _rebuild(hint: Any, value: Any) -> Any:
    """``value`` as the type ``hint`` asks for: dicts into dataclasses, lists into tuples."""
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):
        return from_dict(hint, value) if isinstance(value, Mapping) else value
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        if value is None:
            return None
        for option in args:
            rebuilt = _rebuild(option, value)
            if rebuilt is not value:
                return rebuilt
        return value
    if origin is tuple and isinstance(value, (list, tuple)):
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_rebuild(args[0], item) for item in value)
        if len(args) == len(value):
            return tuple(_rebuild(option, item) for option, item in zip(args, value))
        return tuple(value)  # the wrong length: the config's own check names it
    if origin is dict and isinstance(value, Mapping):
        return {key: _rebuild(args[1], item) for key, item in value.items()} if args else dict(value)
    return value
